#!/usr/bin/env python
"""Benchmark the scoring of a trajectory against the exact solve of the same problem.

The problem: 1000 s at 1 kHz with a knot every second (1001 knots, N = 10^6),
6 joints, knot values uniform in [-90, 90] deg (seed ``--seed``), built with
``mj.Knots(times=np.arange(1001.0), values=..., sample_period=0.001)``.

In one process, after a warm-up, each of ``--repeats`` rounds times, one
after the other:

* solve: ``Problem.from_knots`` + ``solvers.exact.solve``;
* score: ``metrics.score_samples(result.problem, result.samples)``: Eq. (19)
  differences, Eq. (20) cost, controller cost, zig-zag, peaks and their
  times, knot errors, position range, limit checks (on a fresh problem:
  the sample times of the peaks are computed alone, the grid of times never);
* ``metrics.differences``: the three (N+1, 6) arrays of Eq. (19), which
  ``mj.plan`` computes only when they are asked for (CSV derivative
  columns, plots), since the score computes the same values tile by tile;
* for reference, the previous whole-array implementation of the same figures
  (``bench/_reference_score.py``, with the three- and five-point stencils of
  Eq. (19) as written rather than the cascade of first differences).

After the rounds it checks that the peaks and their times equal those of the
whole arrays of ``metrics.differences`` bit for bit, and how far the
previous implementation's figures are from the current ones.

The ratios are medians of the per-round ratios.

Quick run:  python bench/bench_score.py --repeats 5 --no-reference
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import fmt_s, median, print_machine, table  # noqa: E402

TARGET_RATIO = 2.0


def _first_peak_row(values):
    """The row of the largest |value| per column, the maximum on a tie (as the score reports it)."""
    import numpy as np

    neg = -values.min(axis=0) > values.max(axis=0)
    return np.where(neg, values.argmin(axis=0), values.argmax(axis=0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--seconds", type=int, default=1000, help="duration [s] at 1 kHz, a knot every second")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--no-reference", dest="reference", action="store_false",
                    help="skip the previous implementation (it takes about a second a round)")
    ap.add_argument("--variants", action="store_true",
                    help="also time score_samples with other tile, lane and alignment settings, side by side")
    args = ap.parse_args()

    import numpy as np

    import minjerk_cli as mj
    from minjerk_cli.core import metrics
    from minjerk_cli.io.config import defaults
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.solvers import exact

    n = args.seconds * 1000
    print(f"## Scoring vs the exact solve, {n + 1:,} samples x 6 joints\n")
    print("Command: `python bench/bench_score.py " + " ".join(sys.argv[1:]) + "`\n")
    print_machine()
    rng = np.random.default_rng(args.seed)
    knots = mj.Knots(times=np.arange(args.seconds + 1.0), values=rng.uniform(-90, 90, (args.seconds + 1, 6)),
                     sample_period=0.001)
    config = defaults()
    for _ in range(2):  # imports, BLAS threads, the allocator's first big arrays
        result = exact.solve(Problem.from_knots(knots), config)
        metrics.differences(result.samples, result.problem.h)
        metrics.score_samples(result.problem, result.samples)
    import _reference_score as reference

    times = {"solve": [], "score": [], "path": [], "reference": []}
    for _ in range(args.repeats):
        result = None
        t0 = time.perf_counter()
        result = exact.solve(Problem.from_knots(knots), config)
        t1 = time.perf_counter()
        metrics.score_samples(result.problem, result.samples)
        t2 = time.perf_counter()
        metrics.differences(result.samples, result.problem.h)
        t3 = time.perf_counter()
        if args.reference:
            old = reference.score_samples(result.problem, result.samples)
            times["reference"].append(time.perf_counter() - t3)
        times["solve"].append(t1 - t0)
        times["score"].append(t2 - t1)
        times["path"].append(t3 - t2)
    solve = times["solve"]

    def ratio(name):
        return median([a / b for a, b in zip(times[name], solve, strict=True)])

    rows = [
        ["exact solve (`Problem.from_knots` + `exact.solve`)", fmt_s(median(solve)), fmt_s(min(solve)), "1"],
        ["`metrics.score_samples(problem, samples)`", fmt_s(median(times["score"])), fmt_s(min(times["score"])),
         f"{ratio('score'):.2f}"],
        ["`metrics.differences` (Eq. 19 arrays, made when asked for)", fmt_s(median(times["path"])),
         fmt_s(min(times["path"])), f"{ratio('path'):.2f}"],
    ]
    if args.reference:
        rows.append(["reference: the previous whole-array scoring (`bench/_reference_score.py`)",
                     fmt_s(median(times["reference"])), fmt_s(min(times["reference"])), f"{ratio('reference'):.2f}"])
        ref = {f: old[f] for f in ("cost", "cost_controller", "peak_jerk_controller", "zigzag_max")}
        ref.update({f"peak {q}": old["peak"][q][0] for q in old["peak"]})
    new = metrics.score_samples(result.problem, result.samples)
    whole = metrics.differences(result.samples, result.problem.h)
    same = all(np.array_equal(new.peak[q], np.abs(d).max(axis=0))
               and np.array_equal(new.peak_time[q], result.problem.times[_first_peak_row(d)]) for q, d in whole.items())
    same &= (np.array_equal(new.position_max, result.samples.max(axis=0))
             and np.array_equal(new.position_min, result.samples.min(axis=0)))
    if args.reference:
        got = {f: getattr(new, f) for f in ("cost", "cost_controller", "peak_jerk_controller", "zigzag_max")}
        got.update({f"peak {q}": new.peak[q] for q in new.peak})
        rel = {f: float(np.max(np.abs(got[f] - ref[f]) / np.abs(ref[f]))) for f in ref}
    print(table(["call", "median", "min", "× solve (median of rounds)"], rows))
    print()
    r = ratio("score")
    print(f"- peaks, their times and the position range vs the whole arrays of `metrics.differences`: "
          f"{'identical' if same else 'DIFFER'}")
    if args.reference:
        worst = max(rel, key=rel.get)
        print(f"- current vs previous implementation: costs, controller peak, zig-zag and peaks within "
              f"{rel[worst]:.1e} (relative; largest: {worst})")
    print(f"- {args.repeats} rounds; target: score_samples at most {TARGET_RATIO:g}x the solve: "
          f"{'met' if r <= TARGET_RATIO else 'NOT met'} ({r:.2f}x)")
    if args.variants:
        variants(metrics, result, args.repeats)


def variants(metrics, result, repeats: int) -> None:
    """score_samples under other sweep settings, each round timing every setting once, in turn."""
    import time

    from minjerk_cli.core import sweep

    default = {"TILE_ELEMENTS": sweep.TILE_ELEMENTS, "LANE_WIDTH": sweep.LANE_WIDTH, "ALIGN": sweep.ALIGN,
               "SWEEP_THREADS": sweep.SWEEP_THREADS}
    settings = [
        ("the defaults", {}),
        ("one thread (SWEEP_THREADS = 1)", {"SWEEP_THREADS": 1}),
        ("one thread, tiles of 32,768 values (0.4.1)", {"SWEEP_THREADS": 1, "TILE_ELEMENTS": 1 << 15}),
        ("outputs not aligned to cache lines (ALIGN = 8)", {"ALIGN": 8}),
        ("lanes 1,024 wide", {"LANE_WIDTH": 1024}),
        ("tiles of 32,768 values", {"TILE_ELEMENTS": 1 << 15}),
        ("tiles of 65,536 values", {"TILE_ELEMENTS": 1 << 16}),
        ("tiles of 262,144 values", {"TILE_ELEMENTS": 1 << 18}),
        ("two threads at most", {"SWEEP_THREADS": 2}),
    ]
    times = {name: [] for name, _ in settings}
    try:
        for rnd in range(repeats + 1):
            for name, change in settings:
                for key, value in {**default, **change}.items():
                    setattr(sweep, key, value)
                t0 = time.perf_counter()
                metrics.score_samples(result.problem, result.samples)
                if rnd:  # the first round warms every setting up
                    times[name].append(time.perf_counter() - t0)
    finally:
        for key, value in default.items():
            setattr(sweep, key, value)
    base = times["the defaults"]
    rows = [[name, fmt_s(median(t)), f"{median([a / b for a, b in zip(t, base, strict=True)]):.2f}"]
            for name, t in times.items()]
    print(f"\n### score_samples under other settings ({repeats} rounds, settings interleaved)\n")
    print(table(["setting", "median", "× the defaults (median of rounds)"], rows))


if __name__ == "__main__":
    main()
