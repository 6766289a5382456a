"""Inverse dynamics, the torque rate and the effort stretch, against Pinocchio and against their definitions.

Pinocchio (``pip install pin``) is the independent implementation: every
torque of every sample is compared to 1e-9 N m on the PUMA 560 of
``sample_knots/puma560_dynamics.urdf`` and on two arms of ``tests/data``
(a UR5-like arm in a tree of fixed links, and a gantry with prismatic,
continuous and slanted joints and a locked finger).  The tests that need no
Pinocchio check the recursion's own identities: ``tau`` affine in ``qdd``
with a symmetric positive-definite mass matrix, power balance, the torque
rate against differences in time.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pinocchio_reference import Reference

from minjerk_cli.core.dynamics import (
    CHUNK,
    gravity_torque,
    inverse_dynamics,
    torque_rate,
    torques_and_rates,
    uniform_stretch_for_effort,
)
from minjerk_cli.errors import InputError
from minjerk_cli.io.urdf_dynamics import read_robot_model
from minjerk_cli.model.robot import RobotModel
from minjerk_cli.splines.quintic import QuinticSpline

ROOT = Path(__file__).resolve().parents[2]
PUMA_URDF = ROOT / "sample_knots" / "puma560_dynamics.urdf"
UR5_URDF = ROOT / "tests" / "data" / "ur5_tree.urdf"
GANTRY_URDF = ROOT / "tests" / "data" / "gantry_mixed.urdf"
#: G^2 Jm of the PUMA's motors, as sample_knots/puma560_torque.yaml gives them.
PUMA_ARMATURE = [0.78403, 2.324815, 0.576873, 0.190791, 0.170706, 0.194065]
PUMA_KNOTS = np.radians([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
                         [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
                         [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]])
GANTRY_COLUMNS = ["pitch", "rail", "extend", "swivel"]  # not tree order; finger_joint left out (locked)
GANTRY_DYNAMICS = {"armature": [0.1, 0.2, 0.3, 0.4], "gravity": [1.0, 2.0, -9.0],
                   "payload": {"mass": 0.5, "com": [0.1, 0.0, 0.2]}}
TOL = 1e-9  # N m: the figure


def puma():
    return read_robot_model(PUMA_URDF, dynamics={"armature": PUMA_ARMATURE})


def ur5():
    return read_robot_model(UR5_URDF, dynamics={"payload": {"mass": 1.5, "com": [0.0, 0.02, 0.08]}})


def gantry():
    return read_robot_model(GANTRY_URDF, joints=GANTRY_COLUMNS, dynamics=GANTRY_DYNAMICS)


ROBOTS = {"puma": (puma, PUMA_URDF), "ur5_tree": (ur5, UR5_URDF), "gantry": (gantry, GANTRY_URDF)}


def random_states(robot: RobotModel, n: int, seed: int, scale: float = 2.0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.uniform(-scale, scale, (n, len(robot.joints))) for _ in range(4)]


def plan_samples(times: np.ndarray, knots: np.ndarray, period: float) -> list[np.ndarray]:
    """Position, velocity, acceleration and jerk of the minimum-jerk plan through ``knots``, every ``period``."""
    spline = QuinticSpline(times, knots)
    t = np.arange(0.0, times[-1] + 0.5 * period, period)
    return [spline(t, nu) for nu in range(4)]


# ---------------------------------------------------------------------------
# against Pinocchio


@pytest.mark.parametrize("name", list(ROBOTS))
def test_torques_equal_pinocchio_on_random_states(name):
    make, path = ROBOTS[name]
    robot = make()
    ref = Reference(robot, path)
    q, qd, qdd, _ = random_states(robot, 400, seed=1)
    assert np.abs(inverse_dynamics(robot, q, qd, qdd) - ref.rnea(q, qd, qdd)).max() < TOL


@pytest.mark.parametrize("name", list(ROBOTS))
def test_torque_rate_equals_pinocchio_derivatives(name):
    make, path = ROBOTS[name]
    robot = make()
    ref = Reference(robot, path)
    q, qd, qdd, qddd = random_states(robot, 200, seed=2)
    tau, rate = torques_and_rates(robot, q, qd, qdd, qddd)
    assert np.abs(tau - ref.rnea(q, qd, qdd)).max() < TOL
    assert np.abs(rate - ref.rate(q, qd, qdd, qddd)).max() < TOL


@pytest.mark.slow
def test_puma_torques_along_the_plan_equal_pinocchio_on_every_sample():
    """The PUMA knots stretched to 7 s, the minimum-jerk plan at 1 kHz: every sample, every joint."""
    robot = puma()
    ref = Reference(robot, PUMA_URDF)
    q, qd, qdd, _ = plan_samples(np.linspace(0.0, 7.0, 8), PUMA_KNOTS, 1e-3)
    assert q.shape[0] > CHUNK  # several chunks
    assert np.abs(inverse_dynamics(robot, q, qd, qdd) - ref.rnea(q, qd, qdd)).max() < TOL


def test_ur5_torques_along_a_plan_equal_pinocchio_on_every_sample():
    robot = ur5()
    ref = Reference(robot, UR5_URDF)
    knots = np.array([[0.0, -1.57, 1.2, -1.2, -1.57, 0.0], [1.2, -1.0, 0.5, -2.0, -1.0, 1.5],
                      [2.0, -2.2, 1.9, -0.5, 0.3, -2.0], [0.5, -1.2, 0.8, -1.6, -1.57, 0.5]])
    q, qd, qdd, _ = plan_samples(np.array([0.0, 1.2, 2.5, 4.0]), knots, 1e-3)
    assert np.abs(inverse_dynamics(robot, q, qd, qdd) - ref.rnea(q, qd, qdd)).max() < TOL


def test_gravity_torque_equals_pinocchio_and_the_published_puma_figure():
    robot = puma()
    ref = Reference(robot, PUMA_URDF)
    q = random_states(robot, 50, seed=3)[0]
    zero = np.zeros_like(q)
    assert np.abs(gravity_torque(robot, q) - ref.rnea(q, zero, zero)).max() < TOL
    # the Robotics Toolbox's p560.gravload(qz) for the same parameter set
    np.testing.assert_allclose(gravity_torque(robot, np.zeros(6)), [0, 37.4837, 0.2489, 0, 0, 0], atol=5e-5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=18, max_size=18))
def test_ur5_matches_pinocchio_for_any_state(numbers):
    robot = ur5()
    ref = Reference(robot, UR5_URDF)
    q, qd, qdd = (np.array(numbers[k:k + 6])[None] for k in (0, 6, 12))
    tau = inverse_dynamics(robot, q, qd, qdd)
    assert np.abs(tau - ref.rnea(q, qd, qdd)).max() < TOL * max(1.0, np.abs(tau).max() / 100)


# ---------------------------------------------------------------------------
# the recursion's own identities (no Pinocchio)


def mass_matrix(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """Columns ``tau(q, 0, e_i) - g(q)``: the joint-space inertia, one column per joint."""
    n = len(robot.joints)
    held = gravity_torque(robot, q)
    return np.column_stack([inverse_dynamics(robot, q, np.zeros(n), np.eye(n)[i]) - held for i in range(n)])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-np.pi, np.pi), min_size=6, max_size=6))
def test_the_mass_matrix_is_symmetric_positive_definite(angles):
    robot = ur5()
    m = mass_matrix(robot, np.array(angles))
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.linalg.eigvalsh(m).min() > 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=12, max_size=12))
def test_torques_are_affine_in_the_acceleration(numbers):
    robot = puma()
    q, qd = np.array(numbers[:6]), np.array(numbers[6:])
    a, b = np.linspace(-1, 1, 6), np.linspace(2, -0.5, 6)
    base = inverse_dynamics(robot, q, qd, np.zeros(6))
    both = inverse_dynamics(robot, q, qd, a + b) - base
    parts = inverse_dynamics(robot, q, qd, a) - base + inverse_dynamics(robot, q, qd, b) - base
    np.testing.assert_allclose(both, parts, atol=1e-10)


def test_power_balance_without_gravity():
    """``qd . tau = dE/dt`` with no gravity: the kinetic energy ``1/2 qd^T M qd`` changes by the work done."""
    robot = replace(gantry(), gravity=np.zeros(3))
    q, qd, qdd, qddd = random_states(robot, 1, seed=4)
    h = 1e-5

    def energy(s: float) -> float:
        qs, vs = q[0] + s * qd[0] + 0.5 * s**2 * qdd[0], qd[0] + s * qdd[0]
        return 0.5 * vs @ mass_matrix(robot, qs) @ vs

    power = qd[0] @ inverse_dynamics(robot, q[0], qd[0], qdd[0])
    assert power == pytest.approx((energy(h) - energy(-h)) / (2 * h), rel=1e-7)


def test_torque_rate_matches_differences_of_the_torque_in_time():
    """Along the 7 s PUMA plan: central differences of tau(t) agree with the analytic rate."""
    robot = puma()
    spline = QuinticSpline(np.linspace(0.0, 7.0, 8), PUMA_KNOTS)
    t, h = np.linspace(0.05, 6.95, 300), 1e-4

    def tau(times):
        return inverse_dynamics(robot, spline(times), spline(times, 1), spline(times, 2))

    differences = (tau(t + h) - tau(t - h)) / (2 * h)
    rate = torque_rate(robot, *(spline(t, nu) for nu in range(4)))
    assert np.abs(differences - rate).max() < 1e-6 * np.abs(rate).max()


def test_complex_step_of_the_torques_is_the_torque_rate():
    """The plain recursion carries complex numbers: a complex step in time is the tangent recursion's rate."""
    robot = gantry()
    q, qd, qdd, qddd = random_states(robot, 20, seed=5)
    step = 1e-30
    stepped = inverse_dynamics(robot, q + 1j * step * qd, qd + 1j * step * qdd, qdd + 1j * step * qddd)
    np.testing.assert_allclose(stepped.imag / step, torque_rate(robot, q, qd, qdd, qddd), rtol=1e-12, atol=1e-11)


def test_chunks_change_nothing():
    robot = ur5()
    q, qd, qdd, _ = random_states(robot, 2 * CHUNK + 17, seed=6)
    whole = inverse_dynamics(robot, q, qd, qdd)
    for lo, hi in ((0, 5), (CHUNK - 3, CHUNK + 4), (2 * CHUNK, 2 * CHUNK + 17)):
        np.testing.assert_array_equal(inverse_dynamics(robot, q[lo:hi], qd[lo:hi], qdd[lo:hi]), whole[lo:hi])


def test_columns_follow_the_requested_order():
    robot = ur5()
    order = [5, 0, 3, 1, 4, 2]
    shuffled = robot.with_columns([robot.names[k] for k in order])
    q, qd, qdd, _ = random_states(robot, 30, seed=7)
    np.testing.assert_array_equal(inverse_dynamics(shuffled, q[:, order], qd[:, order], qdd[:, order]),
                                  inverse_dynamics(robot, q, qd, qdd)[:, order])


def test_one_sample_and_bad_shapes():
    robot = puma()
    assert inverse_dynamics(robot, np.zeros(6), np.zeros(6), np.zeros(6)).shape == (6,)
    with pytest.raises(InputError, match=r"qd: expected shape \(N, 6\)"):
        inverse_dynamics(robot, np.zeros((3, 6)), np.zeros((3, 5)), np.zeros((3, 6)))
    with pytest.raises(InputError, match="qdd: has 2 samples, the others 3"):
        inverse_dynamics(robot, np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(InputError, match="q: expected numbers"):
        inverse_dynamics(robot, np.array([["a"] * 6]), np.zeros((1, 6)), np.zeros((1, 6)))


# ---------------------------------------------------------------------------
# the shortest uniform stretch under the effort limits


@pytest.mark.parametrize("duration", [35.0, 3.0])
def test_effort_stretch_touches_the_limit_at_1khz(duration):
    """The stretched plan resampled at 1 kHz peaks at |tau| / effort in [0.99, 1.001] (by Pinocchio)."""
    robot = puma()
    ref = Reference(robot, PUMA_URDF)
    spline = QuinticSpline(np.linspace(0.0, duration, 8), PUMA_KNOTS)
    t = np.linspace(0.0, duration, 20001)
    stretch = uniform_stretch_for_effort(robot, spline(t), spline(t, 1), spline(t, 2))
    lam = stretch.factor
    fast = np.arange(0.0, lam * duration, 1e-3)
    tau = ref.rnea(spline(fast / lam), spline(fast / lam, 1) / lam, spline(fast / lam, 2) / lam**2)
    ratio = np.abs(tau) / robot.effort_limits()
    assert 0.99 <= ratio.max() <= 1.001
    assert ratio[:, stretch.column].max() == ratio.max()
    assert lam * duration == pytest.approx(2.413, abs=1e-3)  # the same shape, so the same shortest duration


def test_effort_stretch_refuses_what_no_stretch_can_fix():
    robot = puma()
    q = np.zeros((3, 6))
    with pytest.raises(InputError, match="joint j2: holding sample 0 against gravity takes 37.48"):
        uniform_stretch_for_effort(robot, q, q, q, effort=np.full(6, 30.0))
    with pytest.raises(InputError, match="no joint has an effort limit"):
        uniform_stretch_for_effort(robot, q, q, q, effort=np.full(6, np.inf))
    still = uniform_stretch_for_effort(robot, q, q, q)
    assert still.factor == 0.0 and still.sample is None
