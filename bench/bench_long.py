#!/usr/bin/env python
"""Benchmark the exact solve of one very long knot interval against many short ones.

Both problems have N = ``--samples`` (default 10^7) samples x 6 joints at
h = 1 ms, knot values uniform in [-90, 90] deg:

* one interval: two knots, T = N h (10^4 s);
* many intervals: a knot every second (N / 1000 intervals of 1000 samples).

Each of ``--repeats`` rounds solves both (``Problem.from_knots`` +
``exact.solve``), one after the other, after a warm-up.  ``--chunks`` repeats
the comparison for other values of ``core.piecewise.EVAL_CHUNK`` (samples per
evaluation block of a long interval), each in its own child process.

Quick run:  python bench/bench_long.py --samples 2000000
Full run:   python bench/bench_long.py --chunks 4096,16384,65536   (about a minute)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt_s, median, print_machine, run_child, table  # noqa: E402

TARGET_RATIO = 2.0


def child(samples: int, repeats: int, chunk: int | None) -> None:
    import numpy as np

    import minjerk_cli as mj
    from minjerk_cli.core import piecewise
    from minjerk_cli.io.config import defaults
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.solvers import exact

    if chunk:
        piecewise.EVAL_CHUNK = chunk
    config = defaults()
    rng = np.random.default_rng(0)
    seconds = samples // 1000
    one = mj.Knots(times=[0.0, float(seconds)], values=rng.uniform(-90, 90, (2, 6)), sample_period=1e-3)
    many = mj.Knots(times=np.arange(seconds + 1.0), values=rng.uniform(-90, 90, (seconds + 1, 6)),
                    sample_period=1e-3)
    cases = {"one": one, "many": many}
    for k in cases.values():  # warm-up
        exact.solve(Problem.from_knots(k), config)
    times = {name: [] for name in cases}
    for _ in range(repeats):
        for name, k in cases.items():
            result = None
            t = time.perf_counter()
            result = exact.solve(Problem.from_knots(k), config)
            times[name].append(time.perf_counter() - t)
        del result
    print(json.dumps({"chunk": piecewise.EVAL_CHUNK, **times}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=10**7)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--chunks", default="", help="comma-separated EVAL_CHUNK values to compare (default: the module's)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.samples, args.repeats, args.chunk or None)
        return
    print(f"## One interval of {args.samples:,} samples vs {args.samples // 1000:,} intervals\n")
    print("Command: `python bench/bench_long.py " + " ".join(sys.argv[1:]) + "`\n")
    print_machine()
    rows = []
    for chunk in [int(c) for c in args.chunks.split(",") if c.strip()] or [0]:
        run = run_child([sys.executable, __file__, "--child", "--samples", str(args.samples),
                         "--repeats", str(args.repeats), "--chunk", str(chunk)])
        if run.returncode != 0:
            raise SystemExit(run.stderr)
        got = json.loads(run.stdout.strip().splitlines()[-1])
        ratios = [a / b for a, b in zip(got["one"], got["many"], strict=True)]
        r = median(ratios)
        rows.append([f"{got['chunk']:,}", fmt_s(median(got["one"])), fmt_s(median(got["many"])), f"{r:.2f}",
                     "met" if r <= TARGET_RATIO else "NOT met", f"{run.maxrss / 2**30:.1f} GiB"])
    print(table(["EVAL_CHUNK", "one interval (median)", "many intervals (median)", "ratio (median of rounds)",
                 f"target <= {TARGET_RATIO:g}x", "child peak RSS"], rows))
    print(f"\n- {args.repeats} rounds per row, the two solves interleaved")


if __name__ == "__main__":
    main()
