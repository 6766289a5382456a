#!/usr/bin/env python
"""Benchmark :func:`minjerk_cli.core.retime.retime`: wall and CPU time per objective and table size.

Tables (6 joints, deg; limits v = 150/300 deg/s, a = 300/600 deg/s^2,
j = 1500/3000 deg/s^3 for joints 1-3/4-6):

* PUMA 560, 8 knots over 35 s (sample_knots/puma560.yaml, inlined here);
* 20 knots over 40 s, values uniform in [-90, 90] deg (seed ``--seed``).

Each case runs ``--repeats`` times after one warm-up, in a child process per
BLAS setting: SLSQP's small LAPACK calls get much slower when OpenBLAS
spreads them over threads on a busy machine, so the table shows both the
default and ``OPENBLAS_NUM_THREADS=1``.

Quick run:  python bench/bench_retime.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt_s, median, print_machine, table  # noqa: E402

TARGETS = {("time", 8): 0.5, ("time", 20): 2.0}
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


def child(repeats: int, seed: int) -> None:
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
        if objective == "jerk":
            gain = 1.0 - out.jerk_cost / out.baseline_jerk_cost
            result = f"J -{100 * gain:.1f} % at T = {out.duration:g} s"
        else:
            gain = 1.0 - out.duration / out.baseline_duration
            result = f"T = {out.duration:.4f} s vs {out.baseline_duration:.4f} s (-{100 * gain:.1f} %)"
        rows.append({"case": name, "knots": len(times), "objective": objective, "wall": median(wall),
                     "cpu": median(cpu), "iterations": out.iterations, "result": result})
    print(json.dumps(rows))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", default="default,1",
                        help="comma-separated OPENBLAS_NUM_THREADS settings ('default' leaves it unset)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.repeats, args.seed)
        return

    print("## retime benchmark\n")
    print_machine()
    out = []
    for setting in args.threads.split(","):
        env = dict(os.environ)
        if setting == "default":
            env.pop("OPENBLAS_NUM_THREADS", None)
        else:
            env["OPENBLAS_NUM_THREADS"] = setting
        cmd = [sys.executable, __file__, "--child", "--repeats", str(args.repeats), "--seed", str(args.seed)]
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        for row in json.loads(done.stdout):
            target = TARGETS.get((row["objective"], row["knots"]))
            ok = "-" if target is None else ("yes" if row["wall"] < target else "NO")
            out.append([row["case"], row["objective"], setting, fmt_s(row["wall"]), fmt_s(row["cpu"]),
                        row["iterations"], "-" if target is None else f"< {target:g} s: {ok}", row["result"]])
    print(f"median of {args.repeats} runs after one warm-up; load average at the end: "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + "\n")
    print(table(["case", "objective", "BLAS threads", "wall", "CPU", "iterations", "target", "result"], out,
                align="lllrrrll"))


if __name__ == "__main__":
    main()
