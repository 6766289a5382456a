#!/usr/bin/env python
"""Benchmark kept limits: the QP solvers, the fixed-times solve, and shortest time against ruckig and toppra.

Three tables (Markdown):

1. **solvers** -- ``keep_limits`` with each QP solver (and Clarabel on one
   block-diagonal QP of all joints) on the PUMA 560 table with its URDF
   position ranges and j3 <= 225 deg (8 knots x 6), and on 100 knots x 6
   (seeded random walk, position/velocity limits binding): wall time, knot
   error, largest certificate ratio, cost against Clarabel's.  Each solver
   runs in a child process under a timeout.
2. **fixed** -- the fixed-times ``keep_limits`` timings the issue targets.
3. **retime** -- on ``sample_knots/pick_place_limits.yaml`` and
   ``sample_knots/puma560_limits.yaml`` at h = 1 ms: today's min-jerk-shaped
   ``retime(..., "time")``, ruckig stop-and-go (at rest at every knot, each
   segment time-optimal with the same v/a/j limits, offline ``Ruckig(dofs)``
   + ``calculate``), toppra on the quintic's path (v/a only) and
   ``shortest_time`` (shape free): duration, jerk cost 1/2 int j^2 dt summed
   over joints, the largest jerk over its limit, runtime.

Needs the bench extra: ``pip install clarabel osqp proxsuite ruckig toppra``.

Quick run:  python bench/bench_limits.py
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_s, print_machine, table  # noqa: E402

SOLVERS = ("clarabel", "osqp", "proxsuite", "clarabel-block")
H = 1e-3


def load(name: str, sample_period: float | None = None):
    from minjerk_cli.io.knot_file import load_knots

    k = load_knots(REPO / "sample_knots" / name, sample_period=sample_period)
    lim = k.limits
    limits = None if lim is None else {
        "position_min": lim.position_min, "position_max": lim.position_max, "velocity": lim.velocity,
        "acceleration": lim.acceleration, "jerk": lim.jerk}
    return k, limits


def case(name: str):
    """(times, values, limits) of a solver case."""
    if name == "PUMA 8x6":
        k, _ = load("puma560.yaml")
        lo = np.degrees([-2.7925, -3.2, -1.0, -3.2, -3.2, -3.2])
        hi = np.degrees([2.7925, 3.2, 4.4, 3.2, 3.2, 3.2])
        hi[2] = 225.0  # the URDF's ranges (sample_knots/puma560.urdf), j3 as a real PUMA's
        return k.times, k.values, {"position_min": lo, "position_max": hi}
    rng = np.random.default_rng(1)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.8, 1.6, 99)])
    values = np.clip(np.cumsum(rng.normal(0.0, 25.0, (100, 6)), axis=0), -85.0, 85.0)
    return times, values, {"position_min": -90.0, "position_max": 90.0, "velocity": 70.0, "acceleration": 150.0,
                           "jerk": 800.0}


def block_solve(times, values, limits):
    """Clarabel on one block-diagonal QP of all joints (the alternative to a QP per joint)."""
    import clarabel
    import scipy.sparse as sp

    from minjerk_cli.core.limits_input import check_problem
    from minjerk_cli.core.limits_qp_build import Structure

    prob = check_problem(times, values, limits, None, None, None, None, None, 8)
    struct = Structure.build(prob.scaled_times, 8)
    rows = [prob.rows(struct, j) for j in range(prob.n_joints)]
    eq = sp.block_diag([r.eq for r in rows])
    ineq = sp.block_diag([r.ineq for r in rows])
    lower, upper = np.concatenate([r.lower for r in rows]), np.concatenate([r.upper for r in rows])
    hi, lo = np.isfinite(upper), np.isfinite(lower)
    a = sp.vstack([eq, ineq.tocsr()[hi], -ineq.tocsr()[lo]]).tocsc()
    b = np.concatenate([np.concatenate([r.eq_rhs for r in rows]), upper[hi], -lower[lo]])
    hess = sp.block_diag([struct.hessian] * prob.n_joints, format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    cones = [clarabel.ZeroConeT(eq.shape[0]), clarabel.NonnegativeConeT(a.shape[0] - eq.shape[0])]
    sol = clarabel.DefaultSolver(sp.triu(hess, format="csc"), np.zeros(hess.shape[0]), a, b, cones, settings).solve()
    x = np.asarray(sol.x).reshape(prob.n_joints, -1).T
    coef = prob.scaling.center + prob.scaling.span * x
    cost = 0.5 * np.einsum("ij,ij->j", x, struct.hessian @ x) * prob.scaling.span**2 / prob.scaling.period**5
    return struct, prob, coef, cost, str(sol.status)


def child_solver(solver: str, name: str) -> dict:
    from scipy.interpolate import BSpline

    from minjerk_cli.core.limits_certificate import certify
    from minjerk_cli.core.limits_qp import keep_limits
    from minjerk_cli.core.limits_qp_build import breakpoints, clamped_knots

    times, values, limits = case(name)
    keep_limits(times[:3], values[:3], {}, compare=False)  # warm-up: imports
    began = time.perf_counter()
    if solver == "clarabel-block":
        struct, prob, coef, cost, status = block_solve(times, values, limits)
        spline = BSpline(clamped_knots(breakpoints(times, 8)), coef, 5)
        ratio = float(certify(spline, prob.limits).ratio.max())
        polished = "no polish"
    else:
        out = keep_limits(times, values, limits, solver=solver, compare=False)
        spline, cost, ratio, status = out.spline, out.cost, float(out.certificate.ratio.max()), out.status
        polished = "polished" if all("not polished" not in s for s in status) else "not all polished"
    wall = time.perf_counter() - began
    return {"wall": wall, "knot_error": float(np.abs(spline(times) - values).max()), "ratio": ratio,
            "cost": float(np.sum(cost)), "status": polished, "raw": raw_knot_error(solver, times, values, limits)}


def raw_knot_error(solver: str, times, values, limits) -> float:
    """The largest knot error [units] of the solver's own answer, before the polish."""
    from minjerk_cli.core.limits_input import check_problem
    from minjerk_cli.core.limits_qp_build import Structure
    from minjerk_cli.core.limits_qp_solve import solve_qp

    if solver == "clarabel-block":
        return float("nan")
    prob = check_problem(times, values, limits, None, None, None, None, None, 8)
    struct = Structure.build(prob.scaled_times, 8)
    worst = 0.0
    for j in range(prob.n_joints):
        rows = prob.rows(struct, j)
        out = solve_qp(struct.hessian, rows, solver)
        if out.x is not None:
            gap = np.abs(struct.at_knots @ out.x - rows.eq_rhs[: times.size]).max() * prob.scaling.span[j]
            worst = max(worst, float(gap))
    return worst


def solvers_table(timeout: float) -> str:
    rows = []
    for name in ("PUMA 8x6", "100x6"):
        ref = None
        for solver in SOLVERS:
            cmd = [sys.executable, __file__, "--child-solver", solver, "--case", name]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True)
                r = json.loads(done.stdout.strip().splitlines()[-1])
            except subprocess.TimeoutExpired:
                rows.append([name, solver, f"> {timeout:g} s", "-", "-", "-", "-", "timed out"])
                continue
            except subprocess.CalledProcessError as exc:
                rows.append([name, solver, "-", "-", "-", "-", "-", "failed: " + exc.stderr.strip().splitlines()[-1][:60]])
                continue
            ref = r["cost"] if solver == "clarabel" else ref
            rel = "-" if ref is None else f"{r['cost'] / ref - 1:+.1e}"
            rows.append([name, solver, fmt_s(r["wall"]), f"{r['raw']:.1e}", f"{r['knot_error']:.1e}",
                         f"{r['ratio']:.10f}", rel, r["status"]])
    return table(["case", "solver", "wall", "knot error before polish [deg]", "knot error [deg]", "max ratio",
                  "cost vs clarabel", "note"], rows, align="llrrrrrl")


def fixed_table() -> str:
    from minjerk_cli.core.limits_qp import keep_limits

    rows = []
    for name, target in (("PUMA 8x6", 0.5), ("100x6", 5.0)):
        times, values, limits = case(name)
        keep_limits(times, values, limits)  # warm-up
        walls = []
        for _ in range(3):
            began = time.perf_counter()
            out = keep_limits(times, values, limits)
            walls.append(time.perf_counter() - began)
        wall = sorted(walls)[1]
        gap = np.nanmax(out.gap)
        rise = out.cost.sum() / out.cost_quintic.sum() - 1
        knots = float(np.abs(out(times) - values).max())
        dense = "-"
        if name.startswith("PUMA"):
            from scipy.interpolate import BSpline

            t = np.arange(times[0], times[-1] + 5e-6, 1e-5)  # 10 us
            dense = f"{BSpline(out.spline.t, out.spline.c[:, 2], 5)(t).max():.6f} deg"
        rows.append([name, fmt_s(wall), f"< {target:g} s: {'yes' if wall < target else 'NO'}",
                     f"{100 * rise:.2f} %", f"{100 * gap:.3f} %", f"{out.certificate.ratio.max():.10f}",
                     f"{knots:.1e}", dense])
    return table(["case", "wall (r and 2r)", "target", "cost over quintic", "cost r over 2r", "max ratio",
                  "knot error", "j3 max at 10 us"], rows)


def jerk_stats(acc: np.ndarray, dt: float, jerk_limit: np.ndarray) -> tuple[float, float]:
    """(1/2 int j^2 dt summed over joints, largest |j| / limit) from accelerations sampled every dt."""
    jerk = np.diff(acc, axis=0) / dt
    return float(0.5 * np.sum(jerk**2) * dt), float(np.max(np.abs(jerk).max(axis=0) / jerk_limit))


def ruckig_stop_and_go(values, limits) -> tuple[float, float, float, float]:
    import ruckig

    dofs = values.shape[1]
    began = time.perf_counter()
    total, accs = 0.0, []
    for i in range(values.shape[0] - 1):
        inp = ruckig.InputParameter(dofs)
        inp.current_position, inp.target_position = list(values[i]), list(values[i + 1])
        inp.max_velocity, inp.max_acceleration = list(limits["velocity"]), list(limits["acceleration"])
        inp.max_jerk = list(limits["jerk"])
        traj = ruckig.Trajectory(dofs)
        ruckig.Ruckig(dofs).calculate(inp, traj)
        total += traj.duration
        accs.append(np.array([traj.at_time(t)[2] for t in np.arange(0.0, traj.duration, 1e-4)]))
    wall = time.perf_counter() - began
    cost, over = jerk_stats(np.concatenate(accs), 1e-4, limits["jerk"])
    return total, cost, over, wall


def toppra_on_quintic(k, limits) -> tuple[float, float, float, float]:
    import toppra

    from minjerk_cli.splines.quintic import QuinticSpline

    spline = QuinticSpline(k.times, k.values)

    class Path(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, s, order=0):
            return spline.spline(np.asarray(s, dtype=float), order)

        @property
        def dof(self):
            return k.n_joints

        @property
        def path_interval(self):
            return np.array([k.times[0], k.times[-1]])

    vel = np.stack([-limits["velocity"], limits["velocity"]], axis=1)
    acc = np.stack([-limits["acceleration"], limits["acceleration"]], axis=1)
    began = time.perf_counter()
    algo = toppra.algorithm.TOPPRA([toppra.constraint.JointVelocityConstraint(vel),
                                    toppra.constraint.JointAccelerationConstraint(acc)], Path(),
                                   gridpoints=np.linspace(k.times[0], k.times[-1], 2001))
    traj = algo.compute_trajectory()
    wall = time.perf_counter() - began
    t = np.arange(0.0, traj.duration, H)
    cost, over = jerk_stats(traj(t, 2), H, limits["jerk"])
    return float(traj.duration), cost, over, wall


def retime_table() -> str:
    import minjerk_cli as mj
    from minjerk_cli.core.limits_retime import shortest_time
    from minjerk_cli.core.quadrature import continuous_cost
    from minjerk_cli.splines.quintic import QuinticSpline

    rows = []
    for name in ("pick_place_limits.yaml", "puma560_limits.yaml"):
        k, limits = load(name, H)
        began = time.perf_counter()
        today = mj.retime(k, "time", shape="min-jerk")
        wall_today = time.perf_counter() - began
        cost_today = float(continuous_cost(QuinticSpline(today.times, today.values)).sum())
        rows.append([name, "retime time (min-jerk shape)", f"{today.duration:.3f} s", f"{cost_today:.4g}", "<= 1",
                     fmt_s(wall_today)])
        d, c, over, w = ruckig_stop_and_go(k.values, limits)
        rows.append([name, "ruckig stop-and-go", f"{d:.3f} s", f"{c:.4g}", f"{over:.3f}", fmt_s(w)])
        d, c, over, w = toppra_on_quintic(k, limits)
        rows.append([name, "toppra on the quintic's path (v/a)", f"{d:.3f} s", f"{c:.4g}", f"{over:.1f}", fmt_s(w)])
        out = shortest_time(k.times, k.values, limits, sample_period=H)
        rows.append([name, "shortest_time (shape free)", f"{out.duration:.3f} s", f"{out.kept.cost.sum():.4g}",
                     f"{out.kept.certificate.ratio[3].max():.6f}", fmt_s(out.seconds)])
        rows.append([name, "  from (a) the given allocation", f"{out.from_given:.3f} s", "", "",
                     f"uniform {out.given_uniform:.3f} s"])
        rows.append([name, "  from (b) per-segment minimum times", f"{out.from_segments:.3f} s", "", "",
                     f"uniform {out.segments_uniform:.3f} s"])
    return table(["table", "method", "duration", "jerk cost [deg^2/s^5]", "max |j| / limit", "runtime"], rows,
                 align="llrrrr")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", default="all", choices=["all", "solvers", "fixed", "retime"])
    parser.add_argument("--timeout", type=float, default=60.0, help="per solver run [s]")
    parser.add_argument("--child-solver", help=argparse.SUPPRESS)
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child_solver:
        print(json.dumps(child_solver(args.child_solver, args.case)))
        return
    print("## kept-limits benchmark\n")
    print_machine()
    if args.section in ("all", "solvers"):
        print("### QP solvers (refine 8, one solve; knots exact after polish)\n")
        print(solvers_table(args.timeout) + "\n")
    if args.section in ("all", "fixed"):
        print("### fixed times, limits kept (clarabel, refine 8 and 16; median of 3)\n")
        print(fixed_table() + "\n")
    if args.section in ("all", "retime"):
        print("### shortest time at h = 1 ms\n")
        print(retime_table() + "\n")


if __name__ == "__main__":
    main()
