#!/usr/bin/env python
"""Benchmark the default method (quintic) small and at scale.

* ``small``: ``mj.plan(knots, method="quintic")`` of ``sample_knots/puma560.yaml``
  (8 knots x 6 joints, h = 0.5 s) against scipy's ``make_interp_spline(k=5,
  bc_type=rest)`` plus one evaluation on the same grid, interleaved
  ``--repeats`` times after a warm-up; ratio = median of the per-round ratios.
* ``scale``: ``mj.plan`` of N x 6 samples at h = 1 ms with a knot every second,
  ``--rounds`` fresh child processes per N, interleaved (peak RSS from
  ``os.wait4``; time of the call at N in the child, after a warm-up call at
  10^4); medians per N, since the first touch of fresh memory on a VM varies.

Quick run:  python bench/bench_quintic.py --sizes 1e5,1e6
Full run:   python bench/bench_quintic.py            (10^5, 10^6, 10^7, 5 rounds; about a minute)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_mib, fmt_s, median, print_machine, run_child, table  # noqa: E402

TARGET_SMALL = 2.0
TARGET_BYTES = 150.0
TARGET_FLAT = 1.3


def small(repeats: int) -> None:
    import numpy as np
    from scipy.interpolate import make_interp_spline

    import minjerk_cli as mj

    knots = mj.load_knots(str(REPO / "sample_knots" / "puma560.yaml"))
    t = np.arange(int(round(knots.duration / knots.sample_period)) + 1) * knots.sample_period
    rest = [(1, np.zeros(6)), (2, np.zeros(6))]

    def ours():
        return mj.plan(knots, method="quintic")

    def scipy_ref():
        return make_interp_spline(knots.times, knots.values, k=5, bc_type=(rest, rest))(t)

    cases = {"mj.plan(quintic)": ours, "make_interp_spline + evaluation": scipy_ref}
    for f in cases.values():
        f()
    runs = {name: [] for name in cases}
    for _ in range(repeats):
        for name, f in cases.items():
            t0 = time.perf_counter()
            f()
            runs[name].append(time.perf_counter() - t0)
    ratio = median([a / b for a, b in zip(*runs.values(), strict=True)])
    rows = [[name, fmt_s(median(v)), fmt_s(min(v))] for name, v in runs.items()]
    print(table(["call (PUMA 8 x 6, h = 0.5 s)", "median", "min"], rows))
    print(f"\n- ratio (median of {repeats} rounds): {ratio:.2f}x (target <= {TARGET_SMALL:g}x: "
          f"{'met' if ratio <= TARGET_SMALL else 'NOT met'})\n")


def child(samples: int) -> None:
    import numpy as np

    import minjerk_cli as mj

    def table_of(n):
        seconds = max(1, n // 1000)
        rng = np.random.default_rng(1)
        return mj.Knots(times=np.arange(seconds + 1.0), values=rng.uniform(-90, 90, (seconds + 1, 6)),
                        sample_period=1e-3)

    mj.plan(table_of(10_000))  # warm-up: imports and first calls
    knots = table_of(samples)
    t0 = time.perf_counter()
    traj = mj.plan(knots)
    wall = time.perf_counter() - t0
    print(json.dumps({"samples": int(traj.positions.shape[0]), "wall": wall}))


def scale(sizes: list[int], rounds: int) -> None:
    """``rounds`` fresh children per size, interleaved over the sizes; medians per size."""
    walls: dict[int, list[float]] = {n: [] for n in sizes}
    rss: dict[int, list[int]] = {n: [] for n in sizes}
    samples: dict[int, int] = {}
    for _ in range(rounds):
        for n in sizes:
            r = run_child([sys.executable, __file__, "--child", str(n)], cwd=REPO)
            if r.returncode != 0:
                raise SystemExit(f"child {n} failed: {r.stderr[-400:]}")
            got = json.loads(r.stdout.strip().splitlines()[-1])
            samples[n] = got["samples"]
            walls[n].append(got["wall"])
            rss[n].append(r.maxrss)
    rows, per = [], {}
    for n in sizes:
        wall, peak = median(walls[n]), max(rss[n])
        per[n] = wall / samples[n]
        rows.append([f"{samples[n]:,}", fmt_s(wall), fmt_s(min(walls[n])), f"{per[n] * 1e9:.0f} ns", fmt_mib(peak),
                     f"{peak / samples[n]:.0f}"])
    print(table(["samples x 6", "mj.plan wall (median)", "min", "per sample", "child peak RSS (largest)",
                 "bytes / sample"], rows))
    print(f"\n({rounds} fresh child processes per size, interleaved.)")
    if len(sizes) > 1:
        lo, hi = min(sizes), max(sizes)
        flat = per[hi] / per[lo]
        print(f"\n- time per sample at {hi:.0e} / at {lo:.0e}: {flat:.2f} (target <= {TARGET_FLAT:g}: "
              f"{'met' if flat <= TARGET_FLAT else 'NOT met'})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--sizes", default="1e5,1e6,1e7")
    ap.add_argument("--rounds", type=int, default=5, help="fresh children per size (part scale)")
    ap.add_argument("--parts", default="small,scale")
    ap.add_argument("--child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child)
        return
    print("## The default method (quintic)\n")
    print("Command: `python bench/bench_quintic.py " + " ".join(sys.argv[1:]) + "`\n")
    print_machine()
    if "small" in args.parts:
        small(args.repeats)
    if "scale" in args.parts:
        scale([int(float(s)) for s in args.sizes.split(",") if s.strip()], args.rounds)


if __name__ == "__main__":
    main()
