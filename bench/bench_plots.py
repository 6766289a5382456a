"""Wall time of the PNG plots (``minjerk_cli.output.plots``).

Every case runs in fresh child processes: the first call in a child includes
importing matplotlib (what one ``minjerk plan`` pays), further calls in the
same child are "warm".  The data is built before the clock starts.

Cases
-----
* ``plot_plan`` on the PUMA 560 knots of Simon (1993), Table 1: 71 samples x
  6 joints, 7 PNGs (the quintic spline through the knots stands in for a plan);
* ``plot_plan`` on the same motion sampled 10^6 times (decimation at work);
* ``plot_compare`` of three methods on the PUMA data (one PNG);
* ``plot_sweep`` of 12 values x 6 joints (one PNG);
* the import of matplotlib's Figure and Agg canvas alone;
* ``minjerk plan puma560.yaml`` (the default method) with and without plots,
  interleaved, when the CLI runs (target: the run with plots takes at most
  2.5x the run without them).

Usage::

    python bench/bench_plots.py [--repeat 3] [--cli-repeats 5] [--keep DIR] [--reference DIR]
    python bench/bench_plots.py --cases import --repeat 1     (quick: the CLI ratio and one case)
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _common import REPO, compile_package, fmt_s, median, minjerk_exe, print_machine, run_child, table  # noqa: E402

PUMA_KNOTS = [[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
              [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
              [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]]
PUMA_TITLE = "PUMA 560 knots (Simon 1993, Table 1) (exact)"
JOINTS = tuple(f"j{i + 1}" for i in range(6))
TARGET_CLI = 2.5
CASES = ("plan_puma", "plan_1e6", "compare_puma", "sweep", "import")
LABELS = {
    "plan_puma": "plot_plan, PUMA 71 x 6 (7 PNGs)",
    "plan_1e6": "plot_plan, 10^6+1 x 6 (7 PNGs)",
    "compare_puma": "plot_compare, 3 methods, PUMA (1 PNG)",
    "sweep": "plot_sweep, 12 values x 6 joints (1 PNG)",
    "import": "import matplotlib Figure + Agg only",
}


def puma_data(samples: int = 71) -> dict:
    """Times, positions and derivatives of the quintic spline through the PUMA knots."""
    import numpy as np

    from minjerk_cli.splines.quintic import QuinticSpline

    knots = np.array(PUMA_KNOTS, dtype=float)
    knot_times = np.arange(knots.shape[0]) * 5.0
    times = np.linspace(0.0, 35.0, samples)
    spline = QuinticSpline(knot_times, knots)
    derivatives = {q: spline(times, k) for k, q in enumerate(("velocity", "acceleration", "jerk"), start=1)}
    return {"times": times, "positions": spline(times), "derivatives": derivatives, "knot_times": knot_times,
            "knot_values": knots}


def compare_methods(data: dict) -> dict:
    """Three interpolants of the PUMA knots with their derivatives (stand-ins for solvers)."""
    from scipy.interpolate import CubicSpline, make_interp_spline

    t, kt, kv = data["times"], data["knot_times"], data["knot_values"]
    out = {"quintic": {"position": data["positions"], **data["derivatives"]}}
    cubic = CubicSpline(kt, kv, bc_type="clamped")
    septic = make_interp_spline(kt, kv, k=7, bc_type=([(1, 0 * kv[0]), (2, 0 * kv[0]), (3, 0 * kv[0])],
                                                      [(1, 0 * kv[0]), (2, 0 * kv[0]), (3, 0 * kv[0])]))
    for name, f in (("cubic", cubic), ("septic", septic)):
        out[name] = {q: f(t, k) for k, q in enumerate(("position", "velocity", "acceleration", "jerk"))}
    return out


def sweep_data() -> dict:
    import numpy as np

    values = np.logspace(-3, 0, 12)
    rng = np.random.default_rng(0)
    cost = 1e4 * (1 + 0.2 * np.log10(values))[:, None] * (1 + np.arange(6))[None, :]
    rms = values[:, None] * rng.uniform(0.5, 1.5, (1, 6))
    return {"key": "network.tau", "values": values, "cost": cost, "rms": rms, "worst": 2 * rms,
            "joints": JOINTS, "units": "deg"}


def child(case: str, outdir: Path, warm: int) -> None:
    """Time one case in this fresh process and print JSON {"fresh": s, "warm": [s, ...]}."""
    if case == "import":
        import numpy  # noqa: F401  (every caller has it already)

        start, cpu = time.perf_counter(), time.process_time()
        import matplotlib.backends.backend_agg  # noqa: F401
        import matplotlib.figure  # noqa: F401

        print(json.dumps({"fresh": time.perf_counter() - start, "fresh_cpu": time.process_time() - cpu,
                          "warm": [], "warm_cpu": []}))
        return
    from minjerk_cli.output import plots

    if case in ("plan_puma", "plan_1e6"):
        data = puma_data(71 if case == "plan_puma" else 1_000_001)

        def call():
            return plots.plot_plan(outdir, joints=JOINTS, units="deg", title=PUMA_TITLE, **data)
    elif case == "compare_puma":
        data = puma_data()
        methods = compare_methods(data)

        def call():
            return plots.plot_compare(outdir / "compare.png", data["times"], methods, data["knot_times"],
                                      data["knot_values"], JOINTS, "deg")
    elif case == "sweep":
        data = sweep_data()

        def call():
            return plots.plot_sweep(outdir / "sweep.png", **data)
    else:
        raise SystemExit(f"unknown case {case!r}")
    walls, cpus = [], []
    for _ in range(1 + warm):
        start, cpu = time.perf_counter(), time.process_time()
        call()
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    print(json.dumps({"fresh": walls[0], "fresh_cpu": cpus[0], "warm": walls[1:], "warm_cpu": cpus[1:]}))


def cli_ratio(repeat: int, outdir: Path, reference: Path | None = None) -> tuple[list, str]:
    """Median wall of ``minjerk plan`` with and without plots, or why it could not run.

    With ``reference`` (a folder holding another ``minjerk_cli``), the same two
    commands also run with that package first on the path, in the same rounds.
    """
    try:
        exe = minjerk_exe()
    except SystemExit as exc:
        return [], str(exc)
    knots = REPO / "sample_knots" / "puma560.yaml"
    envs = {"": None}
    if reference is not None:
        compile_package(reference)
        envs["reference "] = {**os.environ, "PYTHONPATH": str(reference)}
    runs = [(who, flag) for who in envs for flag in ("--no-plots", "--plots")]
    walls: dict[tuple, list[float]] = {run: [] for run in runs}
    cpus: dict[tuple, list[float]] = {run: [] for run in runs}
    for who, flag in runs:  # warm-up: page cache, bytecode, matplotlib's font cache
        run_child([exe, "plan", str(knots), "-q", "--out", str(outdir / "cli"), flag], timeout=120, env=envs[who])
    for _ in range(repeat):
        for who, flag in runs:  # interleaved, so a change in machine load hits all alike
            run = run_child([exe, "plan", str(knots), "-q", "--out", str(outdir / "cli"), flag], timeout=120,
                            env=envs[who])
            if run.returncode != 0:
                last = (run.stderr.strip().splitlines() or ["no output"])[-1]
                return [], f"`minjerk plan` failed (exit {run.returncode}): {last}"
            walls[who, flag].append(run.wall)
            cpus[who, flag].append(run.cpu)
    rows = []
    for who in envs:
        w0, w1 = median(walls[who, "--no-plots"]), median(walls[who, "--plots"])
        c0, c1 = median(cpus[who, "--no-plots"]), median(cpus[who, "--plots"])
        ratio = median([b / a for a, b in zip(walls[who, "--no-plots"], walls[who, "--plots"], strict=True)])
        verdict = "met" if ratio <= TARGET_CLI else "NOT met"
        rows += [[f"{who}minjerk plan puma560.yaml --no-plots", fmt_s(w0), fmt_s(c0), "-", "-"],
                 [f"{who}minjerk plan puma560.yaml --plots", fmt_s(w1), fmt_s(c1),
                  f"{ratio:.2f}x (target <= {TARGET_CLI:g}x: {verdict})", f"{c1 / c0:.2f}x"]]
    if reference is not None:
        for flag in ("--no-plots", "--plots"):
            paired = median([a / b for a, b in zip(walls["", flag], walls["reference ", flag], strict=True)])
            rows.append([f"this package / reference, {flag}", "-", "-", f"{paired:.2f}x (median of rounds)", "-"])
    return rows, ""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="fresh processes per case (median)")
    parser.add_argument("--warm", type=int, default=3, help="further calls per process (warm median)")
    parser.add_argument("--keep", type=Path, help="write the PNGs here instead of a temporary folder")
    parser.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), help="cases to run")
    parser.add_argument("--no-cli", action="store_true", help="skip the minjerk plan comparison")
    parser.add_argument("--cli-repeats", type=int, default=5, help="rounds of the CLI comparison (median)")
    parser.add_argument("--reference", type=Path, help="a folder holding another minjerk_cli: the CLI comparison "
                                                       "runs it too, in the same rounds")
    parser.add_argument("--child", nargs=2, metavar=("CASE", "OUTDIR"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(args.child[0], Path(args.child[1]), args.warm)
        return

    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        print_machine()
        rows = []
        for case in args.cases:
            outdir = root / case
            outdir.mkdir(parents=True, exist_ok=True)
            fresh, warm, fresh_cpu, warm_cpu = [], [], [], []
            for _ in range(args.repeat):
                run = run_child([sys.executable, __file__, "--warm", str(args.warm), "--child", case, str(outdir)],
                                timeout=600)
                if run.returncode != 0:
                    raise SystemExit(f"{case}: child failed (exit {run.returncode}):\n{run.stderr}")
                got = json.loads(run.stdout.strip().splitlines()[-1])
                fresh.append(got["fresh"])
                fresh_cpu.append(got["fresh_cpu"])
                warm += got["warm"]
                warm_cpu += got["warm_cpu"]
            rows.append([LABELS[case], fmt_s(median(fresh)), fmt_s(median(fresh_cpu)),
                         fmt_s(median(warm)) if warm else "-", fmt_s(median(warm_cpu)) if warm else "-"])
        print(table(["case", "fresh process, wall (incl. import)", "CPU", "warm, wall", "CPU"], rows))
        if args.no_cli:
            return
        cli_rows, why = cli_ratio(args.cli_repeats, root, args.reference)
        print()
        if cli_rows:
            print(table(["command", "wall (median)", "CPU (median)", "wall ratio (median of rounds)", "CPU ratio"],
                        cli_rows))
        else:
            print(f"CLI comparison skipped: {why}")


if __name__ == "__main__":
    main()
