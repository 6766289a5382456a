"""Waypoint states: the quintic meets a velocity or acceleration given at an interior knot, at least jerk.

The reference is an independent formulation: the power-basis coefficients of
every piece as unknowns, continuity of position, velocity and acceleration,
the given states and the knots as equality constraints, the exact jerk Gram
matrix of monomials, one dense KKT solve.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import minjerk_cli as mj
from minjerk_cli.splines.quintic import QuinticSpline

ROOT = Path(__file__).resolve().parents[2]
OFF_GRID_ROS = ROOT / "sample_knots" / "moveit_parameterized_ros.yaml"


def _monomial_jerk_gram(d: float) -> np.ndarray:
    """int_0^d (c^(3))^2 for c = sum a_r tau^r: the 6x6 Gram of the monomials' third derivatives."""
    gram = np.zeros((6, 6))
    for r in range(3, 6):
        for s in range(3, 6):
            cr = np.prod(np.arange(r - 2, r + 1))
            cs = np.prod(np.arange(s - 2, s + 1))
            p = r + s - 6
            gram[r, s] = cr * cs * d ** (p + 1) / (p + 1)
    return gram


def _row(d: float, order: int) -> np.ndarray:
    """The ``order``-th derivative of the monomials 1..tau^5 at tau = d."""
    row = np.zeros(6)
    for r in range(order, 6):
        row[r] = np.prod(np.arange(r - order + 1, r + 1)) * d ** (r - order)
    return row


def reference_kkt(times, values, velocity, acceleration):
    """Least 1/2 int jerk^2 over C2 piecewise quintics with the given states: the cost and the coefficients."""
    pieces = len(times) - 1
    n = 6 * pieces
    hess = np.zeros((n, n))
    rows, rhs = [], []

    def constrain(piece, at_end, order, value):
        row = np.zeros(n)
        row[6 * piece:6 * piece + 6] = _row(times[piece + 1] - times[piece] if at_end else 0.0, order)
        rows.append(row)
        rhs.append(value)

    for i in range(pieces):
        d = times[i + 1] - times[i]
        hess[6 * i:6 * i + 6, 6 * i:6 * i + 6] = _monomial_jerk_gram(d)
        constrain(i, False, 0, values[i])
        constrain(i, True, 0, values[i + 1])
    for k in range(1, pieces):  # C1, C2 across interior knots
        for order in (1, 2):
            row = np.zeros(n)
            row[6 * (k - 1):6 * k] = _row(times[k] - times[k - 1], order)
            row[6 * k:6 * k + 6] = -_row(0.0, order)
            rows.append(row)
            rhs.append(0.0)
    for k in range(len(times)):
        for order, table in ((1, velocity), (2, acceleration)):
            if not np.isnan(table[k]):
                piece, at_end = (k, False) if k < pieces else (pieces - 1, True)
                constrain(piece, at_end, order, table[k])
    a = np.array(rows)
    kkt = np.block([[hess, a.T], [a, np.zeros((a.shape[0], a.shape[0]))]])
    sol = np.linalg.lstsq(kkt, np.concatenate([np.zeros(n), rhs]), rcond=None)[0]
    coef = sol[:n]
    return 0.5 * coef @ hess @ coef, coef.reshape(pieces, 6)


def _jerk_cost(spline: QuinticSpline, times: np.ndarray) -> float:
    nodes, weights = np.polynomial.legendre.leggauss(6)
    total = 0.0
    for a, b in zip(times[:-1], times[1:], strict=True):
        t = (a + b) / 2 + (b - a) / 2 * nodes
        total += 0.5 * (b - a) / 2 * np.sum(weights * spline(t, 3)[:, 0] ** 2)
    return total


def test_a_joint_trajectory_with_interior_velocities_is_met_at_each_point():
    knots = mj.load_knots(OFF_GRID_ROS, sample_period=0.001)
    assert knots.states is not None and knots.states.count == 3
    traj = mj.plan(knots)
    inner = knots.times[1:-1]
    np.testing.assert_allclose(traj(inner, 1), knots.states.velocity[1:-1], atol=1e-9, rtol=0)
    np.testing.assert_allclose(traj(inner, 2), knots.states.acceleration[1:-1], atol=1e-9, rtol=0)
    np.testing.assert_allclose(traj(knots.times), knots.values, atol=1e-9, rtol=0)
    np.testing.assert_allclose(traj.spline(inner, 1), traj(inner, 1), atol=1e-9, rtol=0)


def test_the_cost_is_the_least_among_trajectories_with_those_states():
    knots = mj.load_knots(OFF_GRID_ROS, sample_period=0.001)
    traj = mj.plan(knots)
    for j in range(knots.n_joints):
        v = knots.states.velocity[:, j].copy()
        a = knots.states.acceleration[:, j].copy()
        v[[0, -1]] = a[[0, -1]] = 0.0
        cost, coef = reference_kkt(knots.times, knots.values[:, j], v, a)
        assert traj.score.cost_continuous[j] == pytest.approx(cost, rel=1e-9)
        t = knots.times[0] + np.array([0.3, 1.9, 4.2])
        piece = np.searchsorted(knots.times, t) - 1
        ref = np.array([np.polyval(coef[p][::-1], tt - knots.times[p]) for p, tt in zip(piece, t, strict=True)])
        np.testing.assert_allclose(traj(t)[:, j], ref, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 7), st.integers(0, 2**32 - 1), st.sampled_from(["velocity", "acceleration", "both"]))
def test_random_tables_match_the_dense_reference(n_knots, seed, which):
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 2.0, n_knots - 1))])
    values = rng.normal(size=n_knots)
    v = np.full(n_knots, np.nan)
    a = np.full(n_knots, np.nan)
    v[[0, -1]] = rng.normal(size=2)
    a[[0, -1]] = rng.normal(size=2)
    k = int(rng.integers(1, n_knots - 1))
    if which in ("velocity", "both"):
        v[k] = rng.normal()
    if which in ("acceleration", "both"):
        a[k] = rng.normal()
    spline = QuinticSpline(times, values[:, None], (v[[0]], a[[0]]), (v[[-1]], a[[-1]]),
                           velocity=v[:, None], acceleration=a[:, None])
    cost, _ = reference_kkt(times, values, v, a)
    assert _jerk_cost(spline, times) == pytest.approx(cost, rel=1e-7, abs=1e-9)
    if not np.isnan(v[k]):
        assert spline(times[[k]], 1)[0, 0] == pytest.approx(v[k], abs=1e-9)
    if not np.isnan(a[k]):
        assert spline(times[[k]], 2)[0, 0] == pytest.approx(a[k], abs=1e-9)


def test_free_derivatives_keep_the_natural_conditions():
    """A given velocity leaves jerk continuous at its knot; a given acceleration leaves snap continuous."""
    times = np.array([0.0, 1.0, 2.5, 4.0])
    values = np.array([[0.0], [1.0], [-1.0], [0.0]])
    eps = 1e-9
    for order, natural in ((1, 3), (2, 4)):
        state = np.full((4, 1), np.nan)
        state[1] = 0.7
        kwargs = {"velocity": state} if order == 1 else {"acceleration": state}
        s = QuinticSpline(times, values, **kwargs)
        left, right = s(np.array([1.0 - eps]), natural)[0, 0], s(np.array([1.0 + eps]), natural)[0, 0]
        assert left == pytest.approx(right, abs=1e-5)
        released = natural + 2 if order == 1 else natural - 1  # crackle jumps at a given velocity, jerk at an acceleration
        jump = s(np.array([1.0 - eps]), released)[0, 0] - s(np.array([1.0 + eps]), released)[0, 0]
        assert abs(jump) > 1e-3


def test_without_states_the_spline_is_scipys():
    times = np.array([0.0, 1.0, 2.0, 3.5])
    values = np.array([[0.0], [2.0], [1.0], [0.0]])
    free = np.full((4, 1), np.nan)
    plain = QuinticSpline(times, values)
    forced = QuinticSpline(times, values, velocity=free)
    t = np.linspace(0, 3.5, 71)
    np.testing.assert_array_equal(plain(t), forced(t))  # all-NaN states: the same scipy spline


@pytest.mark.parametrize("states, pattern", [
    ({1: {"velocity": [0.0]}}, r"states\.1: expected the number of an interior knot, 2\.\.2"),
    ({3: {"velocity": [0.0]}}, r"states\.3: expected the number of an interior knot"),
    ({"2": {"velocity": [0.0]}}, r"states\.'2': expected the number of an interior knot"),
    ({2: {"jerk": [0.0]}}, r"states\.2: expected a mapping with velocity and/or acceleration"),
    ({2: {"velocity": [0.0, 1.0]}}, r"states\.2\.velocity: has 2 values but the table has 1 joints"),
    ({2: {"velocity": [float("inf")]}}, r"states\.2\.velocity\[0\]: expected a finite number"),
    ([0.5], r"states: expected a mapping from interior knot numbers \(2\.\.2\)"),
])
def test_bad_states_are_refused_with_one_line(states, pattern):
    with pytest.raises(mj.InputError, match=pattern):
        mj.Knots(times=[0, 1, 2], values=[[0.0], [1.0], [0.0]], sample_period=0.01, states=states)


def test_states_in_a_knot_file_are_required_so_a_method_that_cannot_meet_them_refuses(tmp_path):
    path = tmp_path / "k.yaml"
    path.write_text("joints: [a, b]\nsample_period: 0.01\ntimes: [0, 1, 2]\nknots: [[0, 0], [1, 2], [0, 0]]\n"
                    "states:\n  2: {velocity: [0.5, -0.5]}\n")
    knots = mj.load_knots(path)
    np.testing.assert_allclose(mj.plan(knots)(1.0, 1), [0.5, -0.5], atol=1e-12)
    with pytest.raises(mj.InputError, match=r"states: the exact method does not meet velocities or accelerations "
                                            r"given at interior knots; methods that do: quintic"):
        mj.plan(knots, method="exact")


def test_states_a_reader_kept_by_default_are_dropped_with_a_note_by_a_method_that_cannot_meet_them():
    knots = mj.load_knots(OFF_GRID_ROS, sample_period=0.001)
    traj = mj.plan(knots, method="exact", snap_times=True)
    assert traj.knots.states is None
    assert any("not used: the exact method cannot meet them" in n for n in traj.knots.notes)
    with pytest.raises(mj.InputError, match=r"states: the exact method does not meet"):
        mj.plan(mj.load_knots(OFF_GRID_ROS, sample_period=0.001, waypoint_states="keep"), method="exact",
                snap_times=True)


def test_waypoint_states_ignore_says_so_and_partial_points_are_ignored_by_default(tmp_path):
    ignored = mj.load_knots(OFF_GRID_ROS, sample_period=0.001, waypoint_states="ignore")
    assert ignored.states is None
    assert ignored.notes and "are not used, as asked" in ignored.notes[0]
    text = OFF_GRID_ROS.read_text().splitlines()
    # drop the velocities and accelerations of the third point only
    third = [i for i, line in enumerate(text) if line.startswith("- positions")][2]
    partial = tmp_path / "partial.yaml"
    partial.write_text("\n".join(line for i, line in enumerate(text) if i not in (third + 1, third + 2)) + "\n")
    knots = mj.load_knots(partial, sample_period=0.001)
    assert knots.states is None
    assert "since not every interior point gives them" in knots.notes[0]
    kept = mj.load_knots(partial, sample_period=0.001, waypoint_states="keep")
    assert kept.states.count == 2
    with pytest.raises(mj.InputError, match=r"waypoint_states: expected one of keep, ignore, got 'sometimes'"):
        mj.load_knots(partial, sample_period=0.001, waypoint_states="sometimes")
