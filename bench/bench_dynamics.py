#!/usr/bin/env python
"""Benchmark the dynamics core: inverse dynamics, the torque rate, minimum torque-change, the effort stretch.

1. ``inverse_dynamics`` and ``torques_and_rates`` on ``--samples`` samples x 6
   joints (target: 10^5 x 6 RNEA under 1 s), beside a Python loop of
   Pinocchio's ``rnea`` / ``computeRNEADerivatives`` over the same samples,
   the two alternating round by round (median of ``--repeats``), with the
   largest difference between them.  The PUMA 560 of
   ``sample_knots/puma560_dynamics.urdf`` along its minimum-jerk plan over 7 s,
   and the UR5-like arm of ``tests/data/ur5_tree.urdf`` at random states.
2. ``minimum_torque_change`` on the PUMA knots (``sample_knots/puma560.yaml``,
   degrees -> rad, knot times stretched uniformly to T), three starts
   (``restarts=2``): T = 7 s and 35 s at the default rho = 0.01, 35 s at
   rho = 0.002, and with ``--rho-zero`` the ill-posed rho = 0 (slow).
3. ``uniform_stretch_for_effort`` on the PUMA's 35 s minimum-jerk plan, and the
   stretched plan's largest |tau| / effort resampled at 1 kHz.

Quick run:  python bench/bench_dynamics.py --samples 2e4 --repeats 2 --no-torque-change
Full run:   python bench/bench_dynamics.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_s, median, print_machine, table  # noqa: E402

PUMA_URDF = REPO / "sample_knots" / "puma560_dynamics.urdf"
UR5_URDF = REPO / "tests" / "data" / "ur5_tree.urdf"
PUMA_ARMATURE = [0.78403, 2.324815, 0.576873, 0.190791, 0.170706, 0.194065]
TARGET_RNEA = 1.0  # s for 10^5 x 6


def puma_knots():
    import numpy as np
    import yaml

    doc = yaml.safe_load((REPO / "sample_knots" / "puma560.yaml").read_text())
    return np.radians(np.array(doc["knots"], dtype=float))


def pinocchio_model(path: Path, armature=None):
    try:
        import pinocchio as pin
    except ImportError:
        return None
    model = pin.buildModelFromUrdf(str(path))
    if armature is not None:
        model.armature[:] = armature
    return pin, model, model.createData()


def states(robot_name: str, n: int):
    """(q, qd, qdd, qddd) samples: the PUMA along its 7 s plan, the UR5 at random."""
    import numpy as np

    from minjerk_cli.splines.quintic import QuinticSpline

    if robot_name == "PUMA 560":
        knots = puma_knots()
        spline = QuinticSpline(np.linspace(0.0, 7.0, knots.shape[0]), knots)
        t = np.linspace(0.0, 7.0, n)
        return [spline(t, nu) for nu in range(4)]
    rng = np.random.default_rng(0)
    return [rng.uniform(-lim, lim, (n, 6)) for lim in (np.pi, 2.0, 5.0, 20.0)]


def time_dynamics(args) -> list[list]:
    import numpy as np

    from minjerk_cli.core.dynamics import inverse_dynamics, torques_and_rates
    from minjerk_cli.io.urdf_dynamics import read_robot_model

    n = int(float(args.samples))
    rows = []
    for name, path, armature in (("PUMA 560", PUMA_URDF, PUMA_ARMATURE), ("UR5 tree", UR5_URDF, None)):
        robot = read_robot_model(path, dynamics={"armature": armature} if armature else None)
        ref = pinocchio_model(path, armature)
        q, qd, qdd, qddd = states(name, n)
        inverse_dynamics(robot, q[:100], qd[:100], qdd[:100])  # warm-up
        ours, theirs, ours_rate, theirs_rate = [], [], [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            tau = inverse_dynamics(robot, q, qd, qdd)
            ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            _, rate = torques_and_rates(robot, q, qd, qdd, qddd)
            ours_rate.append(time.perf_counter() - t0)
            if ref is not None:
                pin, model, data = ref
                t0 = time.perf_counter()
                tau_pin = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
                theirs.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                rate_pin = []
                for a, b, c, d in zip(q, qd, qdd, qddd, strict=True):
                    dq, dv, da = pin.computeRNEADerivatives(model, data, a, b, c)
                    rate_pin.append(dq @ b + dv @ c + da @ d)
                theirs_rate.append(time.perf_counter() - t0)
        diff = "-" if ref is None else f"{np.abs(tau - tau_pin).max():.1e}"
        diff_rate = "-" if ref is None else f"{np.abs(rate - np.array(rate_pin)).max():.1e}"
        pin_t = median(theirs) if theirs else float("nan")
        pin_r = median(theirs_rate) if theirs_rate else float("nan")
        rows.append([name, "torques (RNEA)", f"{n:,} x 6", fmt_s(median(ours)), fmt_s(pin_t),
                     f"{pin_t / median(ours):.2f}x" if theirs else "-", diff])
        rows.append([name, "torque rate", f"{n:,} x 6", fmt_s(median(ours_rate)), fmt_s(pin_r),
                     f"{pin_r / median(ours_rate):.2f}x" if theirs else "-", diff_rate])
    return rows


def time_torque_change(args) -> list[list]:
    import numpy as np

    from minjerk_cli.core import torque_change as tcm
    from minjerk_cli.io.urdf_dynamics import read_robot_model

    robot = read_robot_model(PUMA_URDF, dynamics={"armature": PUMA_ARMATURE})
    knots = puma_knots()
    cases = [(7.0, 0.01), (35.0, 0.01), (35.0, 0.002)] + ([(35.0, 0.0), (7.0, 0.0)] if args.rho_zero else [])
    rows = []
    for duration, rho in cases:
        times = np.linspace(0.0, duration, knots.shape[0])
        t0 = time.perf_counter()
        tc = tcm.minimum_torque_change(robot, times, knots, rho=rho, restarts=2, perturbation=args.perturbation,
                                       seed=args.seed)
        elapsed = time.perf_counter() - t0
        # the Gauss-Newton Hessian's conditioning at the solution: how flat the minimum is
        lay = tcm._layout(times, knots, np.zeros((2, 2, 6)), tc.nodes)
        x = np.stack((tc.knot_velocities[1:-1] * lay.scale, tc.knot_accelerations[1:-1] * lay.scale**2), 1).ravel()
        jac = tcm._jacobian(robot, lay, tc.mu, x)
        eig = np.linalg.eigvalsh(jac.T @ jac)
        worst = int(np.argmax(tc.deviation))
        knot_error = np.degrees(np.abs(tc(times) - knots).max())
        rows.append([f"{duration:g} s", f"{rho:g}", f"{100 * tc.reduction:.1f} %",
                     f"{tc.jerk_cost / tc.quintic_jerk_cost:.2f}", f"{np.degrees(tc.spread):.1e}°",
                     f"{np.degrees(tc.deviation[worst]):.1f}° (j{worst + 1})", f"{knot_error:.0e}°",
                     f"{eig[-1] / eig[0]:.1e}", str(tc.iterations), fmt_s(elapsed)])
    return rows


def time_effort_stretch() -> list[list]:
    import numpy as np

    from minjerk_cli.core.dynamics import inverse_dynamics, uniform_stretch_for_effort
    from minjerk_cli.io.urdf_dynamics import read_robot_model
    from minjerk_cli.splines.quintic import QuinticSpline

    robot = read_robot_model(PUMA_URDF, dynamics={"armature": PUMA_ARMATURE})
    knots = puma_knots()
    spline = QuinticSpline(np.linspace(0.0, 35.0, knots.shape[0]), knots)
    t = np.linspace(0.0, 35.0, 35001)
    t0 = time.perf_counter()
    stretch = uniform_stretch_for_effort(robot, spline(t), spline(t, 1), spline(t, 2))
    elapsed = time.perf_counter() - t0
    lam = stretch.factor
    fast = np.arange(0.0, lam * 35.0, 1e-3)
    q, qd, qdd = spline(fast / lam), spline(fast / lam, 1) / lam, spline(fast / lam, 2) / lam**2
    ratio = (np.abs(inverse_dynamics(robot, q, qd, qdd)) / robot.effort_limits()).max()
    ref = pinocchio_model(PUMA_URDF, PUMA_ARMATURE)
    ratio_pin = "-"
    if ref is not None:
        pin, model, data = ref
        tau = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
        ratio_pin = f"{(np.abs(tau) / robot.effort_limits()).max():.5f}"
    return [["PUMA 560, 35 s plan", f"{lam:.5f}", f"{lam * 35.0:.3f} s", f"j{stretch.column + 1}",
             f"{ratio:.5f}", ratio_pin, fmt_s(elapsed)]]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", default="1e5", help="samples per robot for section 1 (default 1e5)")
    ap.add_argument("--repeats", type=int, default=5, help="rounds of section 1 (default 5)")
    ap.add_argument("--sections", default="1,2,3", help="which sections to run (default 1,2,3)")
    ap.add_argument("--no-torque-change", action="store_true", help="skip section 2")
    ap.add_argument("--perturbation", type=float, default=0.5,
                    help="size of the random start perturbations in section 2 (default 0.5, the library's)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the perturbations (default 0)")
    ap.add_argument("--rho-zero", action="store_true", help="add the ill-posed rho = 0 cases to section 2 (slow)")
    args = ap.parse_args()
    sections = {int(k) for k in args.sections.split(",")} - ({2} if args.no_torque_change else set())
    print_machine()
    if 1 in sections:
        print("## 1. Inverse dynamics and the torque rate, beside a loop of Pinocchio's\n")
        print(table(["robot", "what", "samples", "minjerk", "Pinocchio loop", "Pinocchio / minjerk",
                     "largest difference [N m, N m/s]"], time_dynamics(args)))
    if 2 in sections:
        print(f"\n## 2. Minimum torque-change, PUMA knots, three starts (perturbation {args.perturbation:g})\n")
        print(table(["T", "rho", "torque change removed", "jerk cost / quintic's", "spread of starts",
                     "largest deviation from the quintic", "knot error", "Gauss-Newton condition", "iterations",
                     "solve"],
                    time_torque_change(args)))
    if 3 not in sections:
        return
    print("\n## 3. Shortest uniform stretch under the effort limits\n")
    print(table(["plan", "lambda", "new duration", "binding joint", "peak tau/effort at 1 kHz",
                 "the same, by Pinocchio", "time"], time_effort_stretch()))


if __name__ == "__main__":
    main()
