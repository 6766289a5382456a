#!/usr/bin/env python
"""Benchmark knot timing: ``core.retime.retime`` on the two small tables, and ``mj.retime`` as the knots grow.

Part ``core`` (the 8- and 20-knot benches): ``core.retime.retime`` per
objective, 6 joints, limits v = 150/300 deg/s, a = 300/600 deg/s^2,
j = 1500/3000 deg/s^3 (joints 1-3/4-6):

* PUMA 560, 8 knots over 35 s (sample_knots/puma560.yaml, inlined here);
* 20 knots over 40 s, values uniform in [-90, 90] deg (seed ``--seed``).

Each case runs ``--repeats`` times after one warm-up, in a child process per
BLAS setting (the default and ``OPENBLAS_NUM_THREADS=1``).  The durations are
compared with the ones the previous optimizer found (``PREVIOUS``, recorded
before it was replaced): equal to 1e-6 relative is the target.

Part ``scale``: ``mj.retime(knots, "time")`` and ``"jerk"`` as the API runs
them (the limits met on the 1 kHz grid, the times snapped onto it), on random
smooth knots (a random walk of steps uniform in [-40, 40] deg, 2 s apart,
6 joints, v = 120 deg/s, a = 250 deg/s^2, j = 1200 deg/s^3: feasible), one
child process per size.  The growth exponent is log(t_500 / t_50) / log 10.

``--reference DIR`` runs the same cases with the package found in DIR (e.g. an
export of the previous commit: ``git archive HEAD minjerk_cli | tar -x -C DIR``)
side by side, each under ``--timeout`` seconds, and reports the ratios.

Quick run:  python bench/bench_retime.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, compile_package, fmt_s, median, print_machine, run_child, table  # noqa: E402

TARGETS = {("time", 8): 0.5, ("time", 20): 2.0}
#: ``mj.retime`` targets [s] by (objective, knots), and the largest growth exponent from 50 to 500 knots.
SCALE_TARGETS = {("time", 100): 5.0, ("time", 500): 30.0, ("jerk", 500): 10.0}
MAX_EXPONENT = 1.5
#: Durations [s] the previous optimizer (SLSQP, differenced Jacobians) found on the core benches.
PREVIOUS = {("PUMA 8x6", "time"): 6.290913986237731, ("PUMA 8x6", "time-jerk"): 8.404881213763778,
            ("random 20x6", "time"): 24.24489669904576, ("random 20x6", "time-jerk"): 27.85228657535927}
PUMA = [
    [10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
    [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
    [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20],
]


def cases(seed: int):
    import numpy as np

    v = np.array([150.0, 150, 150, 300, 300, 300])
    limits = {"velocity": v, "acceleration": 2 * v, "jerk": 10 * v}
    puma = (np.linspace(0.0, 35.0, 8), np.array(PUMA, dtype=float))
    rng = np.random.default_rng(seed)
    random20 = (np.linspace(0.0, 40.0, 20), rng.uniform(-90.0, 90.0, (20, 6)))
    for name, (times, values) in (("PUMA 8x6", puma), ("random 20x6", random20)):
        yield name, times, values, "jerk", {}
        yield name, times, values, "time", limits
        yield name, times, values, "time-jerk", {"weight": 0.9, **limits}


def smooth_knots(n_knots: int, seed: int):
    """The random smooth table of part ``scale``."""
    import numpy as np

    import minjerk_cli as mj

    rng = np.random.default_rng(seed)
    values = np.cumsum(rng.uniform(-40.0, 40.0, (n_knots, 6)), axis=0)
    limits = {f"j{j + 1}": {"velocity": 120.0, "acceleration": 250.0, "jerk": 1200.0} for j in range(6)}
    return mj.Knots(times=np.arange(n_knots) * 2.0, values=values, sample_period=0.001, limits=limits)


def child_core(repeats: int, seed: int) -> None:
    from minjerk_cli.core.retime import retime

    rows = []
    for name, times, values, objective, kwargs in cases(seed):
        retime(times, values, objective, **kwargs)  # warm-up: imports, caches
        wall, cpu = [], []
        for _ in range(repeats):
            w, c = time.perf_counter(), time.process_time()
            out = retime(times, values, objective, **kwargs)
            wall.append(time.perf_counter() - w)
            cpu.append(time.process_time() - c)
        rows.append({"case": name, "knots": len(times), "objective": objective, "wall": wall, "cpu": cpu,
                     "iterations": out.iterations, "duration": out.duration, "jerk_cost": out.jerk_cost,
                     "baseline_duration": out.baseline_duration, "baseline_jerk_cost": out.baseline_jerk_cost})
    print(json.dumps(rows))


def child_scale(objective: str, n_knots: int, repeats: int, seed: int, shape: str | None) -> None:
    import minjerk_cli as mj

    extra = {} if shape is None else {"shape": shape}
    mj.retime(smooth_knots(5, seed), objective, **extra)  # warm-up: imports
    knots = smooth_knots(n_knots, seed)
    wall = []
    for _ in range(repeats):
        w = time.perf_counter()
        out = mj.retime(knots, objective, **extra)
        wall.append(time.perf_counter() - w)
    print(json.dumps({"wall": wall, "duration": out.duration}))


def run_core(args, package: str | None) -> list[dict]:
    out = []
    for setting in args.threads.split(","):
        env = _env(package)
        if setting == "default":
            env.pop("OPENBLAS_NUM_THREADS", None)
        else:
            env["OPENBLAS_NUM_THREADS"] = setting
        cmd = [sys.executable, __file__, "--child-core", "--repeats", str(args.repeats), "--seed", str(args.seed)]
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        for row in json.loads(done.stdout):
            row["threads"] = setting
            out.append(row)
    return out


def run_scale(args, package: str | None, timeout: float | None) -> dict:
    results = {}
    for objective, sizes in (("time", args.time_sizes), ("jerk", args.jerk_sizes)):
        stopped = False
        for n in (int(x) for x in sizes.split(",") if x):
            if stopped:  # a smaller table did not finish in time: this one would not either
                results[(objective, n)] = {"failed": None}
                continue
            cmd = [sys.executable, __file__, "--child-scale", objective, str(n), "--repeats",
                   str(args.scale_repeats), "--seed", str(args.seed)]
            if args.shape and objective == "time":
                cmd += ["--shape", args.shape]
            print(f"[{'reference' if package else 'current'} {objective} {n} knots ...]", file=sys.stderr, flush=True)
            run = run_child(cmd, timeout=timeout, env=_env(package), cwd=REPO)
            results[(objective, n)] = json.loads(run.stdout) if run.returncode == 0 else {"failed": run.wall}
            stopped = run.returncode != 0
    return results


def _env(package: str | None) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = package if package else str(REPO)
    return env


def core_table(rows: list[dict], reference: list[dict] | None) -> str:
    out = []
    for i, row in enumerate(rows):
        wall = median(row["wall"])
        target = TARGETS.get((row["objective"], row["knots"]))
        ok = "-" if target is None else ("yes" if wall < target else "NO")
        previous = PREVIOUS.get((row["case"], row["objective"]))
        equal = "-" if previous is None else f"{row['duration'] / previous - 1:+.1e}"
        ratio = "-" if reference is None else f"{wall / median(reference[i]['wall']):.2f}"
        if row["objective"] == "jerk":
            result = f"J -{100 * (1 - row['jerk_cost'] / row['baseline_jerk_cost']):.1f} % at T = {row['duration']:g} s"
        else:
            result = (f"T = {row['duration']:.6f} s vs {row['baseline_duration']:.4f} s "
                      f"(-{100 * (1 - row['duration'] / row['baseline_duration']):.1f} %)")
        out.append([row["case"], row["objective"], row["threads"], fmt_s(wall), fmt_s(min(row["wall"])),
                    fmt_s(median(row["cpu"])), row["iterations"], ratio,
                    "-" if target is None else f"< {target:g} s: {ok}", equal, result])
    return table(["case", "objective", "BLAS threads", "wall (median)", "wall (min)", "CPU", "iterations",
                  "/ reference", "target", "T vs previous", "result"], out, align="llllrrrrlll")


def scale_table(results: dict, reference: dict | None, timeout: float) -> str:
    out = []
    for (objective, n), res in results.items():
        if "failed" in res:
            out.append([objective, n, "failed", "-", "-", "-", "-"])
            continue
        wall = median(res["wall"])
        target = SCALE_TARGETS.get((objective, n))
        ref = None if reference is None else reference.get((objective, n))
        if ref is None:
            ref_cell = ratio = "-"
        elif "failed" in ref:
            ref_cell = f"> {timeout:g} s ({'stopped' if ref['failed'] else 'not run'})"
            ratio = f"< {wall / timeout:.3f}"
        else:
            ref_cell, ratio = fmt_s(median(ref["wall"])), f"{wall / median(ref['wall']):.3f}"
        ok = "-" if target is None else f"< {target:g} s: {'yes' if wall < target else 'NO'}"
        out.append([objective, n, fmt_s(wall), fmt_s(min(res["wall"])), ref_cell, ratio, ok,
                    f"{res['duration']:.3f} s"])
    lines = [table(["objective", "knots", "wall (median)", "wall (min)", "reference", "ratio", "target", "T"],
                   out, align="lrrrrrll")]
    for objective in ("time", "jerk"):
        a, b = results.get((objective, 50)), results.get((objective, 500))
        if a and b and "failed" not in a and "failed" not in b:
            exponent = math.log(median(b["wall"]) / median(a["wall"])) / math.log(10.0)
            lines.append(f"- {objective}: growth exponent 50 -> 500 knots {exponent:.2f} (target <= {MAX_EXPONENT}: "
                         f"{'met' if exponent <= MAX_EXPONENT else 'NOT met'})")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="core,scale")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--scale-repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", default="default,1",
                        help="comma-separated OPENBLAS_NUM_THREADS settings ('default' leaves it unset)")
    parser.add_argument("--time-sizes", default="50,100,200,500")
    parser.add_argument("--jerk-sizes", default="50,200,500")
    parser.add_argument("--reference", help="a folder holding another minjerk_cli, run side by side")
    parser.add_argument("--timeout", type=float, default=60.0, help="per reference run of part scale [s]")
    parser.add_argument("--shape", choices=("free", "min-jerk"),
                        help="part scale, objective time: pass shape= to mj.retime (default: its default)")
    parser.add_argument("--child-core", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--child-scale", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child_core:
        child_core(args.repeats, args.seed)
        return
    if args.child_scale:
        child_scale(args.child_scale[0], int(args.child_scale[1]), args.repeats, args.seed, args.shape)
        return

    print("## retime benchmark\n")
    print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
    print_machine()
    parts = args.parts.split(",")
    if args.reference:  # byte-compiled like the current package (print_machine), so neither recompiles per child
        compile_package(Path(args.reference))
    if "core" in parts:
        rows = run_core(args, None)
        reference = run_core(args, args.reference) if args.reference else None
        print(f"core.retime.retime, median of {args.repeats} runs after one warm-up\n")
        print(core_table(rows, reference) + "\n")
    if "scale" in parts:
        results = run_scale(args, None, None)
        reference = run_scale(args, args.reference, args.timeout) if args.reference else None
        shape = f", shape={args.shape!r} for time" if args.shape else ""
        print(f"mj.retime on random smooth knots at 1 kHz{shape}, median of {args.scale_repeats} runs, a child per "
              "size\n")
        print(scale_table(results, reference, args.timeout) + "\n")
    print("load average at the end: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
