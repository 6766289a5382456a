"""Minimum torque-change through the knots: the trajectory's form, the exactness of its parts, the issue's figures.

The issue's figures (PUMA knots at T = 7 s: >= 20 % less ``1/2 int |dtau/dt|^2``,
knots exact to 1e-9 deg, three starts within 1e-2 deg; at T = 35 s with the
default rho: starts within 1e-2 deg, no joint more than 45 deg off the
quintic) are the ``slow`` tests at the end; the torque-change cost is also
recomputed independently, from Pinocchio's torques of the sampled result.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from minjerk_cli.core import torque_change as tcm
from minjerk_cli.core.dynamics import torque_rate
from minjerk_cli.core.torque_change import DEFAULT_RHO, minimum_torque_change, torque_rate_cost
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io.urdf_dynamics import read_robot_model
from minjerk_cli.splines.quintic import QuinticSpline

ROOT = Path(__file__).resolve().parents[2]
PUMA_URDF = ROOT / "sample_knots" / "puma560_dynamics.urdf"
PUMA_ARMATURE = [0.78403, 2.324815, 0.576873, 0.190791, 0.170706, 0.194065]
PUMA_KNOTS = np.radians([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
                         [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
                         [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]])


@pytest.fixture(scope="module")
def robot():
    return read_robot_model(PUMA_URDF, dynamics={"armature": PUMA_ARMATURE})


def stretched(duration: float) -> np.ndarray:
    """The PUMA knot times stretched uniformly to ``duration``."""
    return np.linspace(0.0, duration, PUMA_KNOTS.shape[0])


@pytest.fixture(scope="module")
def small(robot):
    """Three knots over 2 s: quick to solve."""
    return minimum_torque_change(robot, np.array([0.0, 1.0, 2.0]), PUMA_KNOTS[:3], restarts=1)


def dense(times: np.ndarray, per_interval: int = 400) -> np.ndarray:
    """Every interval at ``per_interval`` steps."""
    return np.unique(np.concatenate([np.linspace(a, b, per_interval + 1) for a, b in zip(times[:-1], times[1:], strict=True)]))


def simpson(t: np.ndarray, f: np.ndarray) -> float:
    from scipy.integrate import simpson as rule

    return float(rule(f, x=t, axis=0).sum())


# ---------------------------------------------------------------------------
# the trajectory's form


def test_the_knots_are_met_and_the_ends_are_at_rest(small):
    times = small.breakpoints
    np.testing.assert_array_equal(small(times), PUMA_KNOTS[:3])
    assert np.abs(small.spline(times) - PUMA_KNOTS[:3]).max() < 1e-14
    for nu in (1, 2):
        assert np.abs(small(times[[0, -1]], nu)).max() < 1e-12


def test_it_is_twice_continuously_differentiable_at_the_knots(small):
    inner = small.breakpoints[1:-1]
    for nu in range(3):
        d = small.spline.derivative(nu) if nu else small.spline
        np.testing.assert_allclose(d(inner - 1e-12), d(inner + 1e-12), atol=1e-8 * 10**nu)
    np.testing.assert_allclose(small(inner, 1), small.knot_velocities[1:-1], atol=1e-12)
    np.testing.assert_allclose(small(inner, 2), small.knot_accelerations[1:-1], atol=1e-11)


def test_it_lowers_the_torque_change_and_reports_both_costs(small, robot):
    assert small.torque_rate_cost < small.quintic_torque_rate_cost
    assert small.objective <= small.quintic_torque_rate_cost + small.mu * small.quintic_jerk_cost
    assert small.mu == pytest.approx(DEFAULT_RHO * small.quintic_torque_rate_cost / small.quintic_jerk_cost)
    assert 0 < small.reduction < 1 and small.iterations > 0 and len(small.start_objectives) == 2
    assert min(small.start_objectives) == pytest.approx(small.objective, rel=1e-9)  # 20 nodes against 40
    rate_cost = jerk_cost = 0.0
    for a, b in zip(small.breakpoints[:-1], small.breakpoints[1:], strict=True):
        t = np.linspace(a, b, 401)
        t[-1] = np.nextafter(b, a)  # the jerk jumps at a knot: stay on this interval's side
        rate = torque_rate(robot, *(small(t, nu) for nu in range(4)))
        rate_cost += 0.5 * simpson(t, rate**2)
        jerk_cost += 0.5 * simpson(t, small(t, 3) ** 2)
    assert rate_cost == pytest.approx(small.torque_rate_cost, rel=1e-8)
    assert jerk_cost == pytest.approx(small.jerk_cost, rel=1e-8)


def test_the_torque_rate_cost_of_any_plan(small, robot):
    """The scoring function agrees with the solver's own figures, for the result and for the quintic."""
    assert torque_rate_cost(robot, small).sum() == pytest.approx(small.torque_rate_cost, rel=1e-9)
    quintic = QuinticSpline(small.breakpoints, PUMA_KNOTS[:3])
    assert torque_rate_cost(robot, quintic).sum() == pytest.approx(small.quintic_torque_rate_cost, rel=1e-9)


def test_the_start_is_the_minimum_jerk_quintic(robot):
    times = stretched(7.0)
    quintic = QuinticSpline(times, PUMA_KNOTS)
    lay = tcm._layout(times, PUMA_KNOTS, np.zeros((2, 2, 6)), 20)
    x0 = np.stack((quintic(times, 1)[1:-1] * lay.scale, quintic(times, 2)[1:-1] * lay.scale**2), axis=1).ravel()
    nodes = np.concatenate([a + (b - a) * lay_nodes() for a, b in zip(times[:-1], times[1:], strict=True)])
    for nu, states in enumerate(tcm._states(lay, x0)):
        np.testing.assert_allclose(states, quintic(nodes, nu), atol=1e-9 * 10**nu)


def lay_nodes() -> np.ndarray:
    s, _ = np.polynomial.legendre.leggauss(20)
    return 0.5 * (s + 1.0)


def test_the_jacobian_is_exact(robot):
    times = stretched(7.0)[:5]
    lay = tcm._layout(times, PUMA_KNOTS[:5], np.zeros((2, 2, 6)), 8)
    x = np.random.default_rng(0).normal(size=3 * 2 * 6)
    jac = tcm._jacobian(robot, lay, 0.3, x)
    h = 1e-6
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        column = (tcm._residual(robot, lay, 0.3, x + e) - tcm._residual(robot, lay, 0.3, x - e)) / (2 * h)
        np.testing.assert_allclose(jac[:, k], column, rtol=1e-6, atol=1e-6 * np.abs(jac).max())


@pytest.mark.parametrize("duration", [7.0, 35.0])
def test_the_torque_rate_quadrature_has_converged(robot, duration):
    """20 Gauss nodes per interval (the start) agree with 40 and 80 to 1e-9 on the PUMA's quintic."""
    times = stretched(duration)
    quintic = QuinticSpline(times, PUMA_KNOTS)
    costs = []
    for nodes in (20, 40, 80):
        lay = tcm._layout(times, PUMA_KNOTS, np.zeros((2, 2, 6)), nodes)
        x0 = np.stack((quintic(times, 1)[1:-1] * lay.scale, quintic(times, 2)[1:-1] * lay.scale**2), axis=1)
        costs.append(tcm._costs(robot, lay, x0.ravel()))
    for rate, jerk in costs[1:]:
        assert rate == pytest.approx(costs[0][0], rel=1e-9) and jerk == pytest.approx(costs[0][1], rel=1e-12)


def test_given_end_states_are_kept(robot):
    times = np.array([0.0, 0.8, 1.6])
    start = (np.full(6, 0.2), np.full(6, -0.1))
    end = (np.linspace(-0.3, 0.3, 6), np.zeros(6))
    tc = minimum_torque_change(robot, times, PUMA_KNOTS[:3], start=start, end=end)
    np.testing.assert_allclose(tc(times[[0]], 1)[0], start[0], atol=1e-12)
    np.testing.assert_allclose(tc(times[[0]], 2)[0], start[1], atol=1e-12)
    np.testing.assert_allclose(tc(times[[-1]], 1)[0], end[0], atol=1e-11)


def test_two_knots_leave_nothing_to_choose(robot):
    tc = minimum_torque_change(robot, np.array([0.0, 2.0]), PUMA_KNOTS[:2], restarts=2)
    assert tc.torque_rate_cost == tc.quintic_torque_rate_cost and tc.iterations == 0 and tc.spread == 0.0


def test_rho_zero_is_allowed_when_asked_for(robot):
    tc = minimum_torque_change(robot, np.array([0.0, 1.0, 2.0]), PUMA_KNOTS[:3], rho=0.0)
    assert tc.mu == 0.0 and tc.objective == tc.torque_rate_cost


@pytest.mark.parametrize("change, message", [
    (dict(rho=-0.1), "rho: the jerk weight must be a finite number >= 0"),
    (dict(rho=float("nan")), "rho: the jerk weight"),
    (dict(times=np.array([0.0, 1.0, 1.0])), "times: expected at least 2 finite, increasing knot times"),
    (dict(values=PUMA_KNOTS[:3, :5]), r"values: expected finite knots of shape \(3, 6\)"),
    (dict(start=(np.zeros(6),)), "start: expected \\(velocity, acceleration\\)"),
    (dict(end=(np.zeros(6), np.full(6, np.inf))), "end: velocity and acceleration must be finite"),
    (dict(restarts=-1), "restarts: expected a whole number >= 0"),
    (dict(restarts=1.5), "restarts: expected a whole number >= 0"),
    (dict(nodes=2), "nodes: expected a whole number >= 4"),
    (dict(perturbation=-1.0), "perturbation: expected a finite number >= 0"),
])
def test_bad_arguments_are_refused_naming_them(robot, change, message):
    args = dict(times=np.array([0.0, 1.0, 2.0]), values=PUMA_KNOTS[:3]) | change
    with pytest.raises(InputError, match=message):
        minimum_torque_change(robot, **args)


def test_no_convergence_is_a_numerical_error(robot):
    with pytest.raises(NumericalError, match="torque change: no convergence in 2 evaluations"):
        minimum_torque_change(robot, stretched(7.0), PUMA_KNOTS, max_iterations=2)


# ---------------------------------------------------------------------------
# the figures


@pytest.mark.slow
def test_puma_at_7_s_lowers_the_torque_change_by_a_fifth_with_one_minimum(robot):
    times = stretched(7.0)
    tc = minimum_torque_change(robot, times, PUMA_KNOTS, restarts=2)
    assert tc.reduction >= 0.20
    assert np.degrees(np.abs(tc(times) - PUMA_KNOTS).max()) < 1e-9
    assert np.degrees(np.abs(tc.spline(times) - PUMA_KNOTS).max()) < 1e-9
    assert len(tc.start_objectives) == 3 and np.degrees(tc.spread) < 1e-2


@pytest.mark.slow
def test_puma_at_35_s_with_the_default_weight_is_unique_and_near_the_quintic(robot):
    tc = minimum_torque_change(robot, stretched(35.0), PUMA_KNOTS, restarts=2)
    assert tc.rho == DEFAULT_RHO
    assert np.degrees(tc.spread) < 1e-2
    assert np.degrees(tc.deviation).max() < 45.0
    t = dense(tc.breakpoints, 200)
    quintic = QuinticSpline(tc.breakpoints, PUMA_KNOTS)
    assert np.degrees(np.abs(tc(t) - quintic(t)).max()) < 45.0


@pytest.mark.slow
def test_the_torque_change_recomputed_by_pinocchio_from_the_samples(robot):
    """Sample the 7 s result at 1 kHz, take Pinocchio's torques, differentiate them in time: the same cost."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(PUMA_URDF))
    model.armature[:] = PUMA_ARMATURE
    data = model.createData()
    tc = minimum_torque_change(robot, stretched(7.0), PUMA_KNOTS)
    quintic = QuinticSpline(tc.breakpoints, PUMA_KNOTS)

    def cost(trajectory) -> float:
        # interval by interval: the jerk, so dtau/dt, jumps at the knots, and differences must not straddle them
        total = 0.0
        for a, b in zip(tc.breakpoints[:-1], tc.breakpoints[1:], strict=True):
            t = np.linspace(a, b, 1001)
            q, qd, qdd = (trajectory(t, nu) for nu in range(3))
            tau = np.array([pin.rnea(model, data, x, v, w) for x, v, w in zip(q, qd, qdd, strict=True)])
            rate = np.gradient(tau, t, axis=0, edge_order=2)
            total += 0.5 * np.trapezoid(np.sum(rate**2, axis=1), t)
        return total

    assert cost(tc) == pytest.approx(tc.torque_rate_cost, rel=1e-5)
    assert cost(quintic) == pytest.approx(tc.quintic_torque_rate_cost, rel=1e-5)
    assert 1 - cost(tc) / cost(quintic) >= 0.20
