#!/usr/bin/env python
"""Benchmark a batch of knot tables planned in one call against a loop of single plans.

The tables are the PUMA 560 sample (``sample_knots/puma560.yaml``: 8 knots x 6
joints, h = 0.5 s, 71 samples) with every knot value moved by a normal offset
(sd 30 deg, seed ``--seed``): ``mj.plan(knots, method="exact", values=V)``
with V of shape (B, 8, 6), B = ``--tables`` (default 10^4).

In one process, after a warm-up (imports, BLAS threads, and one untimed batch
so the first-touch page faults of the large arrays are paid once), each of
``--repeats`` rounds times, side by side:

* the batch plan of all B tables;
* a loop of single plans ``mj.plan(mj.Knots(times=..., values=V[b], ...))``
  over ``--singles`` tables spread over the batch, extrapolated to B.

Every single plan of the loop is checked against its row of the batch:
``np.array_equal`` on the positions (the exact method solves every column
with the same LU and evaluates every table with products of one shape), and
the costs to 1e-12.  Then one more batch is timed stage by stage.

``--equality`` instead checks batch rows against single plans over random
tables: 2-40 knots, 1-6 joints, 1-501 tables, equal, uneven and very long
(> EVAL_CHUNK) intervals, h from 1e-4 to 0.5 s, with the dense and with the
banded solve (``DENSE_MAX`` 256 and 0).

Quick run:  python bench/bench_batch.py --tables 2000 --singles 100
Full run:   python bench/bench_batch.py          (about 15 s)
Equality:   python bench/bench_batch.py --equality   (about a minute)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_s, median, print_machine, table  # noqa: E402

TARGET_BATCH = 1.0  # s, for 10^4 PUMA tables


def equality(seed: int) -> None:
    """Batch rows against single plans over random tables (see the module docstring)."""
    import itertools

    import numpy as np

    import minjerk_cli as mj
    from minjerk_cli.core import piecewise

    rng = np.random.default_rng(seed)
    cases = []
    for knots, joints, tables in itertools.product((2, 3, 8, 20, 40), (1, 2, 6), (1, 2, 7, 64, 501)):
        for kind in ("equal", "uneven", "long"):
            h = {"equal": 0.01, "uneven": 0.01, "long": 1e-4}[kind]
            if kind == "equal":
                steps = np.full(knots - 1, 500)
            elif kind == "uneven":
                steps = rng.integers(3, 400, knots - 1)
            else:  # one interval longer than an evaluation block
                steps = rng.integers(3, 300, knots - 1)
                steps[0] = piecewise.EVAL_CHUNK + int(rng.integers(1, 5000))
            if steps.sum() * joints * tables <= 2e7:
                cases.append((np.concatenate([[0], np.cumsum(steps)]) * h, h, joints, tables))
    checked, unequal = 0, []
    default = piecewise.DENSE_MAX
    try:
        for dense_max in (default, 0):
            piecewise.DENSE_MAX = dense_max
            for times, h, joints, tables in cases:
                values = rng.uniform(-90.0, 90.0, (tables, times.size, joints))
                batch = mj.plan(mj.Knots(times=times, values=values[0], sample_period=h), method="exact",
                                values=values)
                for b in sorted({0, tables // 2, tables - 1}):
                    one = mj.plan(mj.Knots(times=times, values=values[b], sample_period=h), method="exact")
                    checked += 1
                    if not np.array_equal(batch.positions[b], one.positions):
                        unequal.append((dense_max, times.size, joints, tables, b))
    finally:
        piecewise.DENSE_MAX = default
    print(f"- {checked} single plans against their batch rows ({len(cases)} tables x DENSE_MAX {default} and 0): "
          f"{'all equal (np.array_equal)' if not unequal else f'{len(unequal)} DIFFER: {unequal[:5]}'}")
    if unequal:
        raise SystemExit(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tables", type=int, default=10_000, help="B, tables in the batch")
    ap.add_argument("--singles", type=int, default=300, help="single plans timed per round")
    ap.add_argument("--repeats", type=int, default=5, help="rounds (median)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--equality", action="store_true", help="check batch rows against single plans over random tables")
    args = ap.parse_args()
    if args.equality:
        print("## Batch rows against single plans, random tables\n")
        print("Command: `python bench/bench_batch.py " + " ".join(sys.argv[1:]) + "`\n")
        print_machine()
        equality(args.seed)
        return

    import numpy as np

    import minjerk_cli as mj
    from minjerk_cli.core import metrics
    from minjerk_cli.core.piecewise import DENSE_MAX, PiecewiseFactor, check_constraints
    from minjerk_cli.model.problem import Problem

    print(f"## Batch of {args.tables:,} PUMA tables vs single plans\n")
    print("Command: `python bench/bench_batch.py " + " ".join(sys.argv[1:]) + "`\n")
    print_machine()
    knots = mj.load_knots(REPO / "sample_knots" / "puma560.yaml")
    rng = np.random.default_rng(args.seed)
    values = knots.values[None] + rng.normal(0.0, 30.0, (args.tables, knots.n_knots, knots.n_joints))
    picks = np.unique(np.linspace(0, args.tables - 1, min(args.singles, args.tables)).round().astype(int))

    def single(b: int):
        table_b = mj.Knots(times=knots.times, values=values[b], sample_period=knots.sample_period,
                           joints=knots.joints)
        return mj.plan(table_b, method="exact")

    mj.plan(knots, method="exact", values=values[:100])  # imports, BLAS threads
    single(0)
    mj.plan(knots, method="exact", values=values)  # first-touch page faults of the big arrays
    batch_t, single_t, ratio = [], [], []
    unequal, cost_dev = 0, 0.0
    for _ in range(args.repeats):
        start = time.perf_counter()
        batch = mj.plan(knots, method="exact", values=values)
        batch_t.append(time.perf_counter() - start)
        start = time.perf_counter()
        singles = [single(int(b)) for b in picks]
        per_table = (time.perf_counter() - start) / picks.size
        single_t.append(per_table)
        ratio.append(per_table * args.tables / batch_t[-1])
        cost = batch.batch_score.cost
        for b, one in zip(picks, singles, strict=True):
            unequal += not np.array_equal(batch.positions[b], one.positions)
            cost_dev = max(cost_dev, float(np.max(np.abs(cost[b] - one.score.cost) / np.abs(one.score.cost))))
        del batch, singles
    if unequal:
        raise SystemExit(f"{unequal} single plans differ from their batch rows")

    # stages of one more batch, in the order plan() runs them
    stages = []

    def stage(name, fn):
        t = time.perf_counter()
        out = fn()
        stages.append([name, fmt_s(time.perf_counter() - t)])
        return out

    problem = stage("Problem.from_knots", lambda: Problem.from_knots(knots, values))
    factor = stage("PiecewiseFactor (the 56 x 56 system, equilibrated)", lambda: PiecewiseFactor(problem))
    coef = stage(f"coefficients (dense solve, {problem.n_joints:,} right-hand sides)", lambda: factor.coefficients(problem.fixed_values))
    samples = stage("samples (evaluation on the grid)", lambda: factor.samples(coef))
    stage("check_constraints", lambda: check_constraints(problem, samples, problem.fixed_values, "bench"))
    stage("metrics.score_samples (what the plan scores with)", lambda: metrics.score_samples(problem, samples))
    stage("for comparison: metrics.differences (made only when asked for)",
          lambda: metrics.differences(samples, problem.h))

    b_med = median(batch_t)
    rows = [
        [f"`mj.plan(knots, method=\"exact\", values=V)`, B = {args.tables:,}", fmt_s(b_med),
         f"{fmt_s(min(batch_t))} – {fmt_s(max(batch_t))}", fmt_s(b_med / args.tables)],
        [f"loop of single plans ({picks.size} tables, extrapolated to B)", fmt_s(median(single_t) * args.tables),
         f"{fmt_s(min(single_t) * args.tables)} – {fmt_s(max(single_t) * args.tables)}", fmt_s(median(single_t))],
    ]
    print(table(["case", "median", "range", "per table"], rows, "lrrr"))
    print()
    print(f"- rounds: {args.repeats}, interleaved; batch faster than the loop by {median(ratio):.0f}x "
          f"(median of the per-round ratios)")
    print(f"- {picks.size} single plans per round, all equal to their batch rows (np.array_equal); "
          f"largest relative cost difference {cost_dev:.1e}")
    print(f"- the system has {8 * (knots.n_knots - 1)} unknowns: factored dense (DENSE_MAX = {DENSE_MAX})")
    print(f"- target: batch under {TARGET_BATCH:g} s: {'met' if b_med < TARGET_BATCH else 'NOT met'} "
          f"({b_med / TARGET_BATCH:.2f} of the budget)\n")
    print(table(["stage of one batch plan", "wall"], stages))


if __name__ == "__main__":
    main()
