#!/usr/bin/env python
"""Benchmark the exact solver, ``minjerk plan --solver exact``, numpy.savetxt and ``minjerk --help``.

For each N (samples - 1) a knot YAML is generated in a temporary folder:
6 joints (``--joints``), h = 1 ms (``--h``), a knot every ``--interval-samples``
samples (default 1000, i.e. every second at 1 kHz), knot values uniform in
[-90, 90].  N = 10^6 is then the 1 kHz path of 1000 s with a knot every second
(L = 1001 knots, M = 1000 samples per interval).

Measured, each N in its own child process so peak memory does not carry over:

* solve: ``Problem.from_knots`` + ``solvers.exact.solve`` (median of
  ``--repeats``), its tracemalloc peak and the child's peak RSS;
* savetxt: ``numpy.savetxt`` of the (N+1, 1+J) array (time, joints) with the
  tool's formats ('%.12g' time, '%.17g' values) (median of ``--savetxt-repeats``);
* the tool's own CSV writer (``output.csv.write_trajectory``) in-process, once;
* CLI: ``minjerk plan FILE --solver exact --no-plots -q --out DIR`` as a
  subprocess: wall time (median of ``--cli-repeats``) and peak RSS (wait4).

Plus ``minjerk --help`` (median of ``--help-runs``, after one warm-up run).

``--dense L:M,...`` instead times the exact solve with dense knots (L knots, M
samples per interval, 6 joints) side by side with a plain banded solve:
``scipy.linalg.solveh_banded`` on the sample-basis normal equations (assembled
with scipy.sparse from the stencil, outside the timing), and with the
piecewise factorization forced; their answers are compared with the piecewise
one in units of the knots' span.  ``exact.method = auto`` takes the sample
basis where it is accurate (docs/exact_solver.md).

Quick run:  python bench/bench_exact.py --sizes 1e3,1e4 --repeats 2 --cli-repeats 1
Full run:   python bench/bench_exact.py
Dense:      python bench/bench_exact.py --dense 50001:20,50001:19,50001:21 --repeats 7
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    REPO,
    fmt_mib,
    fmt_s,
    machine,
    median,
    minjerk_exe,
    print_machine,
    run_child,
    table,
)

TIME_FORMAT = "%.12g"
VALUE_FORMAT = "%.17g"
TARGET_SOLVE_1E6 = 0.3
TARGET_PLAN_RATIO = 1.5
TARGET_HELP = 0.3


def write_knots(path: Path, n: int, joints: int, h: float, per_interval: int, seed: int) -> int:
    """A knot YAML with N = n samples after the first; returns L."""
    import numpy as np

    if n % per_interval:
        raise SystemExit(f"N = {n} is not a multiple of --interval-samples = {per_interval}")
    knots = n // per_interval + 1
    rng = np.random.default_rng(seed)
    values = rng.uniform(-90.0, 90.0, size=(knots, joints))
    names = [f"j{i + 1}" for i in range(joints)]
    lines = [
        f"name: bench N={n}",
        "units: deg",
        f"joints: [{', '.join(names)}]",
        f"sample_period: {h!r}",
        f"duration: {n * h!r}",
        "knots:",
    ]
    lines += ["  - [" + ", ".join(f"{v:.6f}" for v in row) + "]" for row in values]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return knots


# ---------------------------------------------------------------------------
# child: everything measured in-process for one knot file


def child(args: argparse.Namespace) -> None:
    import resource
    import tracemalloc

    import numpy as np

    from minjerk_cli.io.config import load_config
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.output.csv import write_trajectory
    from minjerk_cli.solvers import exact

    def rss() -> int:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024

    out = Path(args.out)
    res: dict = {}
    t0 = time.perf_counter()
    knots = load_knots(args.child)
    res["load_knots"] = time.perf_counter() - t0
    config = load_config()
    res["rss_before_solve"] = rss()

    # the first call also imports scipy.linalg (the solver imports it lazily): timed apart
    t0 = time.perf_counter()
    result = exact.solve(Problem.from_knots(knots), config)
    res["solve_first"] = time.perf_counter() - t0
    solve_times = []
    for _ in range(args.repeats):
        result = None  # free the previous trajectory first
        t0 = time.perf_counter()
        problem = Problem.from_knots(knots)
        result = exact.solve(problem, config)
        solve_times.append(time.perf_counter() - t0)
    res["solve"] = solve_times
    res["rss_after_solve"] = rss()
    samples = result.samples
    result = None
    if not args.no_tracemalloc:
        tracemalloc.start()
        problem = Problem.from_knots(knots)
        traced = exact.solve(problem, config)
        res["tracemalloc_peak"] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        del traced
    res["samples_shape"] = list(samples.shape)
    res["unknowns"] = 8 * (knots.n_knots - 1)

    times = np.arange(samples.shape[0]) * knots.sample_period
    header = ",".join(("time",) + knots.joints)
    if args.savetxt_repeats:
        arr = np.column_stack([times, samples])
        fmt = [TIME_FORMAT] + [VALUE_FORMAT] * samples.shape[1]
        st = []
        for _ in range(args.savetxt_repeats):
            t0 = time.perf_counter()
            np.savetxt(out / "savetxt.csv", arr, fmt=fmt, delimiter=",", header=header, comments="")
            st.append(time.perf_counter() - t0)
        res["savetxt"] = st
        res["savetxt_bytes"] = (out / "savetxt.csv").stat().st_size
        del arr
    if args.tool_writer:
        t0 = time.perf_counter()
        write_trajectory(out / "tool_writer.csv", times, samples, knots.joints)
        res["tool_writer"] = time.perf_counter() - t0
        res["tool_writer_bytes"] = (out / "tool_writer.csv").stat().st_size
        if args.savetxt_repeats:
            res["tool_writer_equals_savetxt"] = _same_file(out / "tool_writer.csv", out / "savetxt.csv")
        (out / "tool_writer.csv").unlink()
    if args.savetxt_repeats:
        (out / "savetxt.csv").unlink()
    res["rss_peak"] = rss()
    json.dump(res, sys.stdout)


def dense_child(n_knots: int, m: int, repeats: int, seed: int) -> None:
    """Exact solve with dense knots against the plain banded solve (one child per case, JSON on stdout)."""
    import numpy as np
    import scipy.sparse as sp
    from scipy.linalg import solveh_banded

    import minjerk_cli as mj
    from minjerk_cli.io.config import defaults
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.solvers import exact

    values = np.random.default_rng(seed).uniform(-90.0, 90.0, (n_knots, 6))
    knots = mj.Knots(times=np.arange(n_knots) * m * 1e-3, values=values, sample_period=1e-3)
    config = defaults()
    problem = Problem.from_knots(knots)
    # the plain solve: the normal equations of sum S_i^2 in the free samples, from the stencil
    n = problem.n
    rows = np.repeat(np.arange(n - 1), 4)
    cols = np.clip(np.repeat(np.arange(1, n), 4) + np.tile([-2, -1, 1, 2], n - 1), 0, n)
    d = sp.csr_matrix((np.tile([-1.0, 2.0, -2.0, 1.0], n - 1), (rows, cols)), shape=(n - 1, n + 1)).tocsc()
    free, fixed_index = problem.free_index, problem.fixed_index
    gram = (d[:, free].T @ d[:, free]).todia()
    ab = np.zeros((5, free.size))
    for k in range(5):
        ab[4 - k, k:] = gram.diagonal(k)
    rhs = -(d[:, free].T @ (d[:, fixed_index] @ problem.fixed_values))

    def plain():
        out = np.empty((n + 1, values.shape[1]))
        out[fixed_index] = problem.fixed_values
        out[free] = solveh_banded(ab, rhs)
        return out

    def solve(method):
        config["exact"]["method"] = method
        return exact.solve(Problem.from_knots(knots), config).samples

    runs = {"auto": lambda: solve("auto"), "plain": plain, "piecewise": lambda: solve("piecewise")}
    times = {name: [] for name in runs}
    answers = {name: fn() for name, fn in runs.items()}  # warm-up
    for _ in range(repeats):
        for name, fn in runs.items():  # interleaved: the load is the same for all three
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    span = float(np.ptp(values, axis=0).max())
    best = answers["piecewise"]
    json.dump({"times": times, "sample_basis": exact.uses_sample_basis(problem),
               "error": {name: float(np.abs(a - best).max() / span) for name, a in answers.items()}}, sys.stdout)


def dense_main(args: argparse.Namespace) -> None:
    print("## exact solve with dense knots, against a plain banded solve\n")
    print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
    print_machine()
    rows = []
    for case in args.dense.split(","):
        n_knots, m = (int(x) for x in case.split(":"))
        r = run_child([sys.executable, __file__, "--dense-child", f"{n_knots}:{m}", "--repeats", str(args.repeats),
                       "--seed", str(args.seed)])
        if r.returncode != 0:
            rows.append([f"{n_knots:,}", m, "failed: " + r.stderr.strip().splitlines()[-1]] + ["-"] * 7)
            continue
        res = json.loads(r.stdout)
        t = res["times"]
        rows.append([f"{n_knots:,}", m, "sample basis" if res["sample_basis"] else "piecewise",
                     f"{fmt_s(median(t['auto']))} / {fmt_s(min(t['auto']))}",
                     f"{fmt_s(median(t['plain']))} / {fmt_s(min(t['plain']))}",
                     f"{fmt_s(median(t['piecewise']))} / {fmt_s(min(t['piecewise']))}",
                     f"{median(t['auto']) / median(t['plain']):.2f} / {min(t['auto']) / min(t['plain']):.2f}",
                     f"{res['error']['auto']:.1e}", f"{res['error']['plain']:.1e}"])
    print(table(["L", "M", "auto solves in", "exact (auto): median / min", "plain banded: median / min",
                 "piecewise: median / min", "auto / plain: median / min", "auto error / span",
                 "plain error / span"], rows))
    print("\nexact = Problem.from_knots + solvers.exact.solve; plain = scipy.linalg.solveh_banded on the "
          "sample-basis normal equations (assembled beforehand) and the samples array filled; errors against "
          "the piecewise factorization, in units of the largest knot span; runs interleaved, "
          f"{args.repeats} of each after a warm-up. Target: auto <= 1x plain, error <= 1e-9 of the span.")


def _same_file(a: Path, b: Path) -> bool:
    import filecmp

    return filecmp.cmp(a, b, shallow=False)


def breakdown(args: argparse.Namespace) -> None:
    """Stages of one ``minjerk plan --solver exact`` (what the CLI does, timed in-process)."""
    t0 = time.perf_counter()
    import numpy as np  # noqa: F401

    from minjerk_cli.api import plan
    from minjerk_cli.core import metrics
    from minjerk_cli.io.config import load_config
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.output.csv import write_trajectory
    from minjerk_cli.output.report import report
    from minjerk_cli.solvers import exact
    stages = [("imports (numpy, minjerk_cli modules)", time.perf_counter() - t0)]
    path = Path(args.breakdown)
    out = Path(args.out)

    def stage(name, fn):
        t = time.perf_counter()
        value = fn()
        stages.append((name, time.perf_counter() - t))
        return value

    knots = stage("load_knots", lambda: load_knots(path))
    config = load_config()
    result = stage("Problem.from_knots + exact.solve (first call: loads LAPACK)",
                   lambda: exact.solve(Problem.from_knots(knots), config))
    result = stage("Problem.from_knots + exact.solve", lambda: exact.solve(Problem.from_knots(knots), config))
    derivs = stage("metrics.differences (velocity, acceleration, jerk)",
                   lambda: metrics.differences(result.samples, result.problem.h))
    stage("metrics.score", lambda: metrics.score(result, derivs))
    traj = stage("for comparison: mj.plan(knots, 'exact') (solve, differences, score)", lambda: plan(knots, "exact"))
    stage("mj.report(traj)", lambda: report(traj))
    stage("write_trajectory (trajectory.csv)",
          lambda: write_trajectory(out / "trajectory.csv", traj.times, traj.result.samples, knots.joints))
    print(table(["stage", "wall"], [[name, fmt_s(t)] for name, t in stages]))


# ---------------------------------------------------------------------------
# parent


def parse_sizes(text: str) -> list[int]:
    return [int(float(x)) for x in text.split(",") if x.strip()]


def measure_help(runs: int) -> tuple[list[float], list[int], list[float]]:
    exe = minjerk_exe()
    run_child([exe, "--help"])  # warm-up: page cache, .pyc files
    walls, rss, cpu = [], [], []
    for _ in range(runs):
        r = run_child([exe, "--help"])
        if r.returncode != 0:
            raise SystemExit(f"minjerk --help failed: {r.stderr}")
        walls.append(r.wall)
        rss.append(r.maxrss)
        cpu.append(r.cpu)
    return walls, rss, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e3,1e4,1e5,1e6,1e7", help="comma-separated N (samples - 1)")
    ap.add_argument("--joints", type=int, default=6)
    ap.add_argument("--h", type=float, default=1e-3, help="sample period [s]")
    ap.add_argument("--interval-samples", type=int, default=1000, help="M: samples between knots")
    ap.add_argument("--repeats", type=int, default=5, help="solve repeats (median)")
    ap.add_argument("--savetxt-repeats", type=int, default=3)
    ap.add_argument("--cli-repeats", type=int, default=3)
    ap.add_argument("--big", type=int, default=10**7,
                    help="for N >= this, every repeat count is capped at --big-repeats")
    ap.add_argument("--big-repeats", type=int, default=1)
    ap.add_argument("--help-runs", type=int, default=5)
    ap.add_argument("--no-cli", action="store_true", help="skip the minjerk plan subprocess")
    ap.add_argument("--no-tool-writer", action="store_true", help="skip the in-process tool CSV writer")
    ap.add_argument("--no-tracemalloc", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="also write the raw measurements to this file")
    ap.add_argument("--help-only", action="store_true", help="only time `minjerk --help`")
    ap.add_argument("--breakdown", type=float, metavar="N",
                    help="instead: time the stages of one plan at N samples, in a child process")
    ap.add_argument("--dense", metavar="L:M,...", help="instead: exact solves with dense knots (L knots, M samples "
                    "apart) against a plain banded solve")
    ap.add_argument("--dense-child", help=argparse.SUPPRESS)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--breakdown-child", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--tool-writer", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.dense_child:
        dense_child(*(int(x) for x in args.dense_child.split(":")), args.repeats, args.seed)
        return
    if args.dense:
        dense_main(args)
        return
    if args.child:
        child(args)
        return
    if args.breakdown_child:
        args.breakdown = args.breakdown_child
        breakdown(args)
        return
    if args.breakdown:
        n = int(args.breakdown)
        print(f"## stages of `minjerk plan --solver exact` at N = {n:,}\n")
        print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
        print_machine()
        with tempfile.TemporaryDirectory(prefix="minjerk-bench-") as tmp:
            knot_file = Path(tmp) / f"knots_{n}.yaml"
            write_knots(knot_file, n, args.joints, args.h, args.interval_samples, args.seed)
            r = run_child([sys.executable, __file__, "--breakdown-child", str(knot_file), "--out", tmp])
            print(r.stdout if r.returncode == 0 else f"failed: {r.stderr}")
        return
    if args.help_only:
        print("## `minjerk --help`\n")
        print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
        print_machine()
        walls, rss, cpu = measure_help(args.help_runs)
        print(help_table(walls, rss, cpu))
        print(f"\nTarget under {TARGET_HELP} s: {'met' if median(walls) < TARGET_HELP else 'NOT met'}")
        return

    info = machine()
    print("## exact solver, `minjerk plan --solver exact`, numpy.savetxt\n")
    print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
    print_machine(info)
    exe = minjerk_exe()
    raw = {"machine": info, "sizes": []}
    rows = []
    with tempfile.TemporaryDirectory(prefix="minjerk-bench-") as tmp:
        tmp = Path(tmp)
        for n in parse_sizes(args.sizes):
            big = n >= args.big
            cap = (lambda k: min(k, args.big_repeats)) if big else (lambda k: k)
            knot_file = tmp / f"knots_{n}.yaml"
            n_knots = write_knots(knot_file, n, args.joints, args.h, args.interval_samples, args.seed)
            cmd = [sys.executable, __file__, "--child", str(knot_file), "--out", str(tmp),
                   "--repeats", str(max(1, cap(args.repeats))), "--savetxt-repeats", str(cap(args.savetxt_repeats))]
            if not args.no_tool_writer:
                cmd.append("--tool-writer")
            if args.no_tracemalloc:
                cmd.append("--no-tracemalloc")
            print(f"[N = {n:.0e}: in-process solve/savetxt ...]", file=sys.stderr, flush=True)
            r = run_child(cmd)
            entry = {"n": n, "knots": n_knots}
            if r.returncode != 0:
                entry["child_error"] = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
                print(f"  child failed: {entry['child_error']}", file=sys.stderr)
            else:
                entry.update(json.loads(r.stdout))
                entry["child_maxrss"] = r.maxrss
            if not args.no_cli:
                walls, rss, err = [], [], None
                outdir = tmp / f"out_{n}"
                for i in range(max(1, cap(args.cli_repeats))):
                    print(f"[N = {n:.0e}: minjerk plan run {i + 1} ...]", file=sys.stderr, flush=True)
                    c = run_child([exe, "plan", str(knot_file), "--solver", "exact", "--no-plots", "-q",
                                   "--out", str(outdir)])
                    if c.returncode != 0:
                        err = c.stderr.strip().splitlines()[-1] if c.stderr.strip() else f"exit {c.returncode}"
                        break
                    walls.append(c.wall)
                    rss.append(c.maxrss)
                entry.update({"cli": walls, "cli_maxrss": max(rss) if rss else None, "cli_error": err})
                csv = outdir / "trajectory.csv"
                if csv.exists():
                    entry["cli_csv_bytes"] = csv.stat().st_size
                    csv.unlink()
            raw["sizes"].append(entry)
            rows.append(row_of(entry))
            print(f"  {rows[-1]}", file=sys.stderr, flush=True)
            knot_file.unlink()

    headers = ["N", "L", "solve (median)", "solve (min)", "solve, first call", "solve peak (tracemalloc)", "solve child peak RSS",
               "savetxt (median)", "tool CSV writer", "`minjerk plan` wall (median)", "plan peak RSS",
               "plan / savetxt", "CSV size"]
    print(table(headers, rows))
    print()
    print("solve = Problem.from_knots + solvers.exact.solve, after one untimed warm-up call (the first "
          "call, shown apart, also loads LAPACK); solve peak (tracemalloc) = peak traced allocation "
          "of one solve; solve child peak RSS = peak RSS of the child up to the end of the solves (base = after "
          "imports and loading the knots); savetxt = numpy.savetxt of the (N+1, 1+J) array with '%.12g' time "
          "and '%.17g' values; tool CSV writer = output.csv.write_trajectory in-process, once (shortest round-trip digits, polars); plan = the "
          "whole CLI as a subprocess (interpreter start, imports, YAML, solve, metrics, report.json, CSV); "
          "plan peak RSS = ru_maxrss of that child (wait4).")
    print()

    walls, rss, cpu = measure_help(args.help_runs)
    raw["help"] = {"wall": walls, "maxrss": rss, "cpu": cpu}
    print(help_table(walls, rss, cpu))
    print()
    print(targets(raw))
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=1), encoding="utf-8")


def help_table(walls, rss, cpu) -> str:
    return table(["command", "runs", "wall median", "wall min", "wall max", "CPU (user+sys) median", "peak RSS",
                  "load average (1 min) after"],
                 [["`minjerk --help`", len(walls), fmt_s(median(walls)), fmt_s(min(walls)), fmt_s(max(walls)),
                   fmt_s(median(cpu)), fmt_mib(max(rss)), f"{os.getloadavg()[0]:.2f}"]])


def row_of(e: dict) -> list:
    solve = e.get("solve") or []
    sav = e.get("savetxt") or []
    cli = e.get("cli") or []
    ratio = median(cli) / median(sav) if cli and sav else float("nan")
    if e.get("child_error"):
        solve_cell = f"failed: {e['child_error']}"
    else:
        solve_cell = fmt_s(median(solve)) + (f" (n={len(solve)})" if solve else "")
    cli_cell = f"failed: {e['cli_error']}" if e.get("cli_error") else (
        fmt_s(median(cli)) + f" (n={len(cli)})" if cli else "-")
    return [
        f"10^{round(math.log10(e['n']))}" if e["n"] == 10 ** round(math.log10(e["n"])) else f"{e['n']:,}",
        f"{e['knots']:,}",
        solve_cell,
        fmt_s(min(solve)) if solve else "-",
        fmt_s(e.get("solve_first")),
        fmt_mib(e.get("tracemalloc_peak")),
        (f"{fmt_mib(e['rss_after_solve'])} (base {fmt_mib(e['rss_before_solve'])})"
         if "rss_after_solve" in e else "-"),
        fmt_s(median(sav)) + (f" (n={len(sav)})" if sav else "") if sav else "-",
        fmt_s(e.get("tool_writer")),
        cli_cell,
        fmt_mib(e.get("cli_maxrss")),
        f"{ratio:.2f}" if ratio == ratio else "-",
        fmt_mib(e.get("cli_csv_bytes") or e.get("savetxt_bytes")),
    ]


def targets(raw: dict) -> str:
    lines = ["Targets:"]
    by_n = {e["n"]: e for e in raw["sizes"]}
    e = by_n.get(10**6)
    if e and e.get("solve"):
        s = median(e["solve"])
        lines.append(f"- solve 10^6 x J under {TARGET_SOLVE_1E6} s: {fmt_s(s)} -> "
                     f"{'met' if s < TARGET_SOLVE_1E6 else 'NOT met'} ({s / TARGET_SOLVE_1E6:.2f} of the budget)")
    if e and e.get("cli") and e.get("savetxt"):
        ratio = median(e["cli"]) / median(e["savetxt"])
        lines.append(f"- plan --no-plots 10^6 x J within {TARGET_PLAN_RATIO}x savetxt: {ratio:.2f}x -> "
                     f"{'met' if ratio <= TARGET_PLAN_RATIO else 'NOT met'}")
    h = median(raw["help"]["wall"])
    lines.append(f"- `minjerk --help` under {TARGET_HELP} s: {fmt_s(h)} -> "
                 f"{'met' if h < TARGET_HELP else 'NOT met'} ({h / TARGET_HELP:.2f} of the budget)")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
