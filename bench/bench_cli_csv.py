#!/usr/bin/env python
"""Benchmark ``minjerk plan`` and ``minjerk check`` of 10^6 samples against bare polars processes.

The knot file: 1000 s at 1 kHz, a knot every second (1001 knots), 6 joints,
values uniform in [-90, 90] deg (seed 1), written to a temporary folder.

Each of ``--repeats`` rounds runs these child processes one after the other
(wall time from spawn to reap, peak RSS from ``os.wait4``):

* ``minjerk plan K --solver exact --no-plots -q --out DIR`` (writes DIR/trajectory.csv);
* ``minjerk plan K --no-plots -q --out DIR2``: the default method (quintic);
* bare write: ``python -c`` that imports numpy and polars, makes a random
  (10^6+1) x 7 float64 array and writes it with ``DataFrame.write_csv``;
* ``minjerk check DIR/trajectory.csv --knots K --max-knot-error 1``;
* bare read: ``python -c`` that imports numpy and polars and reads that
  trajectory.csv with ``polars.read_csv`` into a float64 array.

Ratios are medians of the per-round ratios.  ``--profile`` adds, once each:
``python -X importtime`` of both commands (summed per top-level package), the
stages of one plan and one check timed in a fresh child process, and a
cProfile of both (the package's functions by cumulative time).

Quick run:  python bench/bench_cli_csv.py --repeats 2
Full run:   python bench/bench_cli_csv.py --profile      (about two minutes)
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_mib, fmt_s, median, minjerk_exe, print_machine, run_child, table  # noqa: E402

table_md = table

TARGET_PLAN = 2.0
TARGET_CHECK = 2.5

BARE_WRITE = (
    "import sys, numpy as np, polars as pl\n"
    "n = int(sys.argv[2]); rng = np.random.default_rng(1)\n"
    "a = np.column_stack([np.arange(n) / 1000.0, rng.uniform(-90, 90, (n, 6))])\n"
    "pl.DataFrame([pl.Series(f'c{i}', a[:, i]) for i in range(7)]).write_csv(sys.argv[1])\n"
)
BARE_READ = (
    "import sys, numpy as np, polars as pl\n"
    "a = pl.read_csv(sys.argv[1], infer_schema=False).cast(pl.Float64).to_numpy()\n"
    "assert a.shape[1] == 7\n"
)


def write_knots(path: Path, seconds: int, seed: int = 1) -> None:
    import numpy as np

    rng = np.random.default_rng(seed)
    values = rng.uniform(-90.0, 90.0, size=(seconds + 1, 6))
    lines = ["name: bench 1 kHz", "units: deg", "joints: [j1, j2, j3, j4, j5, j6]", "sample_period: 0.001",
             f"duration: {float(seconds)!r}", "knots:"]
    lines += ["  - [" + ", ".join(f"{v:.6f}" for v in row) + "]" for row in values]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def importtime(cmd: list[str]) -> list[list[str]]:
    """Cumulative import time per top-level package of one run (``python -X importtime``)."""
    done = subprocess.run([sys.executable, "-X", "importtime", *cmd], capture_output=True, text=True)
    per = defaultdict(int)
    for line in done.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+)\s+\|\s+(\d+)\s+\|(\s*)(\S+)", line)
        if m and len(m.group(3)) <= 1:  # top level: cumulative time of the package
            per[m.group(4).split(".")[0]] += int(m.group(2))
    top = sorted(per.items(), key=lambda kv: -kv[1])[:8]
    return [[name, f"{us / 1e3:.0f} ms"] for name, us in top]


def stages(knots: str, outdir: str) -> None:
    """Time what ``minjerk plan`` and ``minjerk check`` do, stage by stage, in this fresh process."""
    import time

    rows = []

    def stage(name, fn):
        t = time.perf_counter()
        out = fn()
        rows.append([name, fmt_s(time.perf_counter() - t)])
        return out

    stage("import numpy", lambda: __import__("numpy"))
    stage("import polars", lambda: __import__("polars"))
    stage("import the CLI (typer app, minjerk_cli.cli)", lambda: __import__("minjerk_cli.cli"))
    stage("for comparison: import scipy.linalg (the exact solver no longer needs it)", lambda: __import__("scipy.linalg"))
    import minjerk_cli as mj
    from minjerk_cli.api import plan
    from minjerk_cli.api.assess import assess
    from minjerk_cli.core import metrics
    from minjerk_cli.io.config import load_config
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.io.trajectory_csv import read_trajectory_path
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.output.csv import write_trajectory
    from minjerk_cli.solvers import exact

    table = stage("load_knots (1001 knots, YAML)", lambda: load_knots(knots))
    traj = stage("mj.plan(table, 'exact') (all of the below)", lambda: plan(table, "exact"))
    config = load_config()
    result = stage("  Problem.from_knots + exact.solve", lambda: exact.solve(Problem.from_knots(table), config))
    stage("  metrics.score (the differences tile by tile, none kept)", lambda: metrics.score(result))
    stage("for comparison: metrics.differences (made only for --derivatives, ROS output or plots)",
          lambda: metrics.differences(result.samples, result.problem.h))
    stage("mj.write(traj, out, plots=False) (all of the below)", lambda: mj.write(traj, outdir, plots=False))
    stage("  mj.report(traj) (report.json content)", lambda: mj.report(traj))
    path = Path(outdir) / "bench_stage.csv"
    stage("  write_trajectory (CSV, polars)", lambda: write_trajectory(path, traj.times, traj.result.samples,
                                                                        table.joints))
    times, values, columns = stage("check: read_trajectory_path (CSV, polars)", lambda: read_trajectory_path(path))[:3]
    stage("check: assess (load_knots, Problem, score)",
          lambda: assess(times, values, columns, knots, str(path)))
    print(table_md(["stage (fresh process, in order)", "wall"], rows))


def profile(argv: list[str], limit: int = 14) -> str:
    """cProfile of one in-process CLI run (``minjerk_cli.cli`` app), top by cumulative time."""
    from minjerk_cli.cli import app

    prof = cProfile.Profile()
    prof.enable()
    try:
        app(argv, standalone_mode=False)
    except SystemExit:
        pass
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("cumulative").print_stats(r"minjerk_cli/(?!cli/)", limit)
    lines = [ln for ln in out.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(lines[start:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--seconds", type=int, default=1000, help="duration at 1 kHz, a knot every second")
    ap.add_argument("--profile", action="store_true", help="also -X importtime, stages and cProfile, once each")
    ap.add_argument("--no-hugepage", action="store_true",
                    help="also run plan and check with NUMPY_MADVISE_HUGEPAGE=0 (interleaved)")
    ap.add_argument("--stages", nargs=2, metavar=("KNOTS", "OUTDIR"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.stages:
        stages(*args.stages)
        return
    exe = minjerk_exe()
    rows_n = args.seconds * 1000 + 1
    print(f"## `minjerk plan` / `minjerk check` of {rows_n:,} x 6 vs bare polars processes\n")
    print("Command: `python bench/bench_cli_csv.py " + " ".join(sys.argv[1:]) + "`\n")
    print_machine()
    with tempfile.TemporaryDirectory(prefix="minjerk-bench-") as tmp:
        tmp = Path(tmp)
        knots = tmp / "knots.yaml"
        write_knots(knots, args.seconds)
        out = tmp / "out"
        traj = out / "trajectory.csv"
        cases = {
            "plan": [exe, "plan", str(knots), "--solver", "exact", "--no-plots", "-q", "--out", str(out)],
            "plan (default method)": [exe, "plan", str(knots), "--no-plots", "-q", "--out", str(tmp / "out_default")],
            "bare write": [sys.executable, "-c", BARE_WRITE, str(tmp / "bare.csv"), str(rows_n)],
            "check": [exe, "check", str(traj), "--knots", str(knots), "--max-knot-error", "1"],
            "bare read": [sys.executable, "-c", BARE_READ, str(traj)],
        }
        variants = {}
        if args.no_hugepage:
            # the same two commands with numpy's transparent-huge-page advice off (first-touch of growing
            # memory then takes 4 KiB faults instead of 2 MiB compactions)
            env = dict(os.environ, NUMPY_MADVISE_HUGEPAGE="0")
            variants = {"plan, NUMPY_MADVISE_HUGEPAGE=0": ("plan", env), "check, NUMPY_MADVISE_HUGEPAGE=0": ("check", env)}
        runs = {name: [] for name in [*cases, *variants]}
        for name, cmd in cases.items():  # warm-up: page cache, bytecode
            r = run_child(cmd, cwd=REPO)
            if r.returncode != 0:
                raise SystemExit(f"{name} failed (exit {r.returncode}): {r.stderr.strip()[-400:]}")
        for _ in range(args.repeats):
            for name, cmd in cases.items():
                r = run_child(cmd, cwd=REPO)
                if r.returncode != 0:
                    raise SystemExit(f"{name} failed (exit {r.returncode}): {r.stderr.strip()[-400:]}")
                runs[name].append(r)
            for name, (base, env) in variants.items():
                r = run_child(cases[base], cwd=REPO, env=env)
                if r.returncode != 0:
                    raise SystemExit(f"{name} failed (exit {r.returncode}): {r.stderr.strip()[-400:]}")
                runs[name].append(r)
        size = traj.stat().st_size

        def wall(name):
            return [r.wall for r in runs[name]]

        def ratio(a, b):
            return median([x / y for x, y in zip(wall(a), wall(b), strict=True)])

        def label(name):
            if name.startswith("bare"):
                return f"{name}: `python -c` (numpy + polars)"
            if name in variants:
                return f"same `minjerk {variants[name][0]}`, env NUMPY_MADVISE_HUGEPAGE=0"
            return f"`{' '.join(Path(c).name if i == 0 else c for i, c in enumerate(cases[name]))}`"

        rows = [[label(name), fmt_s(median(wall(name))), fmt_s(min(wall(name))),
                 fmt_s(median([r.cpu for r in runs[name]])), fmt_mib(max(r.maxrss for r in runs[name]))]
                for name in runs]
        rows = [[re.sub(re.escape(str(tmp)), "TMP", cell) for cell in row] for row in rows]
        print(table(["command", "wall median", "wall min", "CPU median", "peak RSS"], rows))
        print()
        rp, rc = ratio("plan", "bare write"), ratio("check", "bare read")
        rq = ratio("plan (default method)", "bare write")
        rss_q = max(r.maxrss for r in runs["plan (default method)"]) / max(r.maxrss for r in runs["bare write"])
        print(f"- {args.repeats} rounds, the four processes interleaved; trajectory.csv {size / 1e6:.1f} MB")
        print(f"- plan / bare write: {rp:.2f}x (target <= {TARGET_PLAN:g}x: {'met' if rp <= TARGET_PLAN else 'NOT met'})")
        print(f"- plan (default method, quintic) / bare write: {rq:.2f}x (target <= {TARGET_PLAN:g}x: "
              f"{'met' if rq <= TARGET_PLAN else 'NOT met'}); peak RSS {rss_q:.2f}x the bare write's "
              f"(target <= 2x: {'met' if rss_q <= 2 else 'NOT met'})")
        print(f"- check / bare read: {rc:.2f}x (target <= {TARGET_CHECK:g}x: {'met' if rc <= TARGET_CHECK else 'NOT met'})")
        for name, (base, _) in variants.items():
            other = "bare write" if base == "plan" else "bare read"
            print(f"- {name} / {other}: {ratio(name, other):.2f}x")
        if args.profile:
            run = run_child([sys.executable, __file__, "--stages", str(knots), str(tmp / "stages")], cwd=REPO)
            print("\n### Stages of one plan and one check (fresh process)\n")
            print(run.stdout if run.returncode == 0 else f"failed: {run.stderr[-600:]}")
            for name in ("plan", "check"):
                argv = cases[name][1:]
                print(f"\n### `minjerk {name}`: import time per package (`-X importtime`, one run)\n")
                print(table(["package", "cumulative import"], importtime(["-m", "minjerk_cli", *argv])))
                print(f"\n### `minjerk {name}`: cProfile, top by cumulative time (one in-process run)\n")
                print("```\n" + re.sub(re.escape(str(tmp)), "TMP", profile(argv)) + "\n```")


if __name__ == "__main__":
    main()
