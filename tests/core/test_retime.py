"""Choosing knot times: jerk cost gradient, retime objectives, snap_to_grid.

The references here are independent of the module: the spline is built
with scipy's ``make_interp_spline``, the cost integrated by a fine
Gauss-Legendre rule and the limits checked by sampling the spline's
derivatives at 1 kHz.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_interp_spline

import minjerk_cli.core.retime as retime_module
from minjerk_cli.core.retime import RetimeOutcome, jerk_cost_gradient, retime
from minjerk_cli.core.retime_limits import _candidate_ratios
from minjerk_cli.core.retime_spline import _pieces
from minjerk_cli.core.snap import snap_to_grid
from minjerk_cli.errors import InputError

PUMA_VALUES = np.array([
    [10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
    [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
    [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20],
], dtype=float)
PUMA_TIMES = np.linspace(0.0, 35.0, 8)
VELOCITY = np.array([150.0, 150, 150, 300, 300, 300])
ACCELERATION = 2.0 * VELOCITY
JERK = 10.0 * VELOCITY
LIMITS = {"velocity": VELOCITY, "acceleration": ACCELERATION, "jerk": JERK}
#: Optimal knot times of the PUMA table at T = 35 s (an independent prototype).
PUMA_JERK_TIMES = np.array([0.0, 6.29, 9.17, 13.60, 18.15, 22.10, 29.14, 35.0])

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------
# independent references


def reference_spline(times, values):
    values = np.asarray(values, dtype=float).reshape(len(times), -1)
    zero = np.zeros(values.shape[1])
    return make_interp_spline(np.asarray(times, float), values, k=5,
                              bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))


def reference_cost(times, values, nodes: int = 12) -> float:
    """Summed 1/2 int jerk^2 by Gauss-Legendre with ``nodes`` per piece."""
    spline = reference_spline(times, values)
    x, w = np.polynomial.legendre.leggauss(nodes)
    a, b = np.asarray(times[:-1], float), np.asarray(times[1:], float)
    t = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * x[None, :]
    jerk = spline(t.ravel(), 3).reshape(t.shape + (-1,))
    return float(0.5 * np.einsum("i,g,igj->", 0.5 * (b - a), w, jerk**2))


def sampled_peaks(times, values, period: float = 1e-3) -> np.ndarray:
    """max |d^p theta / dt^p| per (p = 1, 2, 3, joint) on the grid k*period and at both ends."""
    spline = reference_spline(times, values)
    t = np.concatenate([np.arange(times[0], times[-1], period), [times[-1]]])
    return np.stack([np.max(np.abs(spline(t, p)), axis=0) for p in (1, 2, 3)])


def worst_sampled_ratio(times, values, period: float = 1e-3) -> float:
    peaks = sampled_peaks(times, values, period)
    limits = np.stack([VELOCITY, ACCELERATION, JERK])
    return float(np.max((peaks / limits) ** (1.0 / np.array([[1.0], [2.0], [3.0]]))))


def assert_meets_limits(times, values, period: float = 1e-3):
    peaks = sampled_peaks(times, values, period)
    limits = np.stack([VELOCITY, ACCELERATION, JERK])
    # 1e-12: the reference evaluates the spline in its own rounding
    excess = peaks / limits - 1.0
    assert np.all(excess <= 1e-12), f"limits broken by up to {np.max(excess):.3g} (relative)"


@st.composite
def tables(draw, max_knots: int = 9):
    n_knots = draw(st.integers(2, max_knots))
    n_joints = draw(st.integers(1, 6))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    spacing = rng.uniform(0.2, 5.0, n_knots - 1)  # unequal, ratio up to 25
    scale = draw(st.sampled_from([0.01, 1.0, 30.0]))
    times = np.concatenate([[0.0], np.cumsum(spacing)]) * scale
    values = rng.uniform(-180.0, 180.0, (n_knots, n_joints))
    return times, values


@pytest.fixture(scope="module")
def puma_time():
    return retime(PUMA_TIMES, PUMA_VALUES, "time", **LIMITS)


# ---------------------------------------------------------------------------
# jerk cost and its gradient


def test_docstring_examples_run():
    failures, tried = doctest.testmod(retime_module, raise_on_error=False)
    assert tried >= 10 and failures == 0


@SETTINGS
@given(tables())
def test_cost_matches_fine_quadrature(table):
    times, values = table
    cost, _ = jerk_cost_gradient(times, values)
    want = reference_cost(times, values)
    assert cost == pytest.approx(want, rel=1e-10)


@SETTINGS
@given(tables())
def test_gradient_matches_central_differences(table):
    times, values = table
    _, grad = jerk_cost_gradient(times, values)
    step = 1e-5 * np.min(np.diff(times))
    fd = np.empty_like(grad)
    for i in range(times.size):
        up, down = times.copy(), times.copy()
        up[i] += step
        down[i] -= step
        fd[i] = (reference_cost(up, values) - reference_cost(down, values)) / (2.0 * step)
    assert np.max(np.abs(grad - fd)) <= 1e-6 * np.max(np.abs(fd))


@SETTINGS
@given(tables())
def test_gradient_identities(table):
    """Shifting every time changes nothing; stretching by s scales the cost by s^-5."""
    times, values = table
    cost, grad = jerk_cost_gradient(times, values)
    scale = np.max(np.abs(grad)) * np.max(times)
    assert abs(np.sum(grad)) * np.max(times) <= 1e-9 * scale
    assert np.dot(times, grad) == pytest.approx(-5.0 * cost, rel=1e-9)


def test_end_gradient_is_half_squared_end_jerk():
    spline = reference_spline(PUMA_TIMES, PUMA_VALUES)
    _, grad = jerk_cost_gradient(PUMA_TIMES, PUMA_VALUES)
    assert grad[-1] == pytest.approx(-0.5 * np.sum(spline(PUMA_TIMES[-1:], 3) ** 2), rel=1e-10)
    assert grad[0] == pytest.approx(0.5 * np.sum(spline(PUMA_TIMES[:1], 3) ** 2), rel=1e-10)


@SETTINGS
@given(tables())
def test_peak_candidates_find_the_exact_extrema(table):
    """The per-piece extrema (roots of the next derivative) against dense sampling."""
    times, values = table
    d = np.diff(times)
    inv_limit = np.ones((3, values.shape[1]))
    candidates = _candidate_ratios(_pieces(times, values), d, inv_limit)
    spline = reference_spline(times, values)
    s = np.linspace(0.0, 1.0, 4001)
    t = (times[:-1, None] + d[:, None] * s[None, :]).ravel()
    for p, cand in zip((1, 2, 3), candidates, strict=True):
        exact = np.max(cand, axis=0) ** p  # back to |d^p theta| per joint
        dense = np.max(np.abs(spline(t, p)), axis=0)
        # 1e-9: both evaluations round differently, more so for a joint that
        # moves little against its offset
        assert np.all(exact >= dense * (1 - 1e-9))
        assert np.all(exact <= dense * (1 + 1e-6) + 1e-12 * np.max(dense))


# ---------------------------------------------------------------------------
# objective "jerk"


def test_puma_jerk_lowers_cost_at_fixed_duration():
    out = retime(PUMA_TIMES, PUMA_VALUES, "jerk")
    assert isinstance(out, RetimeOutcome)
    assert out.times[0] == 0.0 and out.times[-1] == 35.0 and out.duration == 35.0
    assert np.all(np.diff(out.times) > 0.0)
    assert out.baseline_times.tolist() == PUMA_TIMES.tolist()
    assert out.baseline_jerk_cost == pytest.approx(reference_cost(PUMA_TIMES, PUMA_VALUES), rel=1e-10)
    assert out.jerk_cost == pytest.approx(reference_cost(out.times, PUMA_VALUES), rel=1e-10)
    assert 1.0 - out.jerk_cost / out.baseline_jerk_cost >= 0.30
    np.testing.assert_allclose(out.times, PUMA_JERK_TIMES, atol=0.02)
    # stationary: the interior gradient vanishes
    _, grad = jerk_cost_gradient(out.times, PUMA_VALUES)
    assert np.max(np.abs(grad[1:-1])) <= 1e-6 * np.max(np.abs(grad))


def test_jerk_is_start_independent():
    want = retime(PUMA_TIMES, PUMA_VALUES, "jerk")
    warped = 35.0 * (PUMA_TIMES / 35.0) ** 1.6
    got = retime(warped, PUMA_VALUES, "jerk")
    assert got.jerk_cost == pytest.approx(want.jerk_cost, rel=1e-9)
    np.testing.assert_allclose(got.times, want.times, rtol=0, atol=1e-6 * 35.0)


def test_jerk_reports_limits_without_imposing_them():
    out = retime(PUMA_TIMES / 5.0, PUMA_VALUES, "jerk", **LIMITS)
    assert not out.feasible  # 7 s is shorter than the 10 s the uniform fit needs
    assert retime(PUMA_TIMES, PUMA_VALUES, "jerk", **LIMITS).feasible


def test_two_knots_have_nothing_to_choose():
    out = retime([0.0, 2.0], [[0.0, 1.0], [1.0, -1.0]], "jerk")
    assert out.times.tolist() == [0.0, 2.0] and out.iterations == 0
    fast = retime([0.0, 2.0], [0.0, 90.0], "time", velocity=[150.0])
    # rest to rest: the quintic's peak velocity is 15/8 * distance / T
    assert fast.duration == pytest.approx(15.0 / 8.0 * 90.0 / 150.0, rel=1e-12)


# ---------------------------------------------------------------------------
# objective "time"


def test_puma_time_is_much_shorter_than_uniform_scaling(puma_time):
    out = puma_time
    assert out.feasible and out.objective == "time"
    assert out.baseline_duration == pytest.approx(10.0, abs=0.01)
    np.testing.assert_allclose(out.baseline_times, PUMA_TIMES * out.baseline_duration / 35.0, rtol=1e-12)
    assert out.duration <= 0.65 * out.baseline_duration
    assert out.duration == pytest.approx(6.29, abs=0.01)
    assert out.jerk_cost == pytest.approx(reference_cost(out.times, PUMA_VALUES), rel=1e-10)


def test_puma_time_meets_limits_at_1khz(puma_time):
    assert_meets_limits(puma_time.times, PUMA_VALUES)
    assert_meets_limits(puma_time.baseline_times, PUMA_VALUES)
    # and is on them: a shorter duration would break one
    assert worst_sampled_ratio(puma_time.times, PUMA_VALUES) >= 1.0 - 1e-6
    assert worst_sampled_ratio(puma_time.baseline_times, PUMA_VALUES) >= 1.0 - 1e-6


def test_time_on_a_check_grid_meets_limits_there():
    out = retime(PUMA_TIMES, PUMA_VALUES, "time", check_period=0.004, **LIMITS)
    assert_meets_limits(out.times, PUMA_VALUES, period=0.004)
    assert worst_sampled_ratio(out.times, PUMA_VALUES, period=0.004) >= 1.0 - 1e-9


def test_time_is_deterministic_and_start_independent(puma_time):
    again = retime(PUMA_TIMES, PUMA_VALUES, "time", **LIMITS)
    assert again.times.tolist() == puma_time.times.tolist()
    rng = np.random.default_rng(7)
    for _ in range(3):
        spacing = rng.uniform(0.5, 2.0, 7)
        start = np.concatenate([[0.0], np.cumsum(spacing)]) * rng.uniform(0.2, 5.0)
        got = retime(start, PUMA_VALUES, "time", **LIMITS)
        assert got.duration == pytest.approx(puma_time.duration, rel=1e-6)
        np.testing.assert_allclose(got.times, puma_time.times, rtol=0, atol=1e-5 * puma_time.duration)


@pytest.mark.parametrize("walk", [False, True], ids=["uniform-values", "random-walk"])
def test_twenty_random_knots(walk):
    rng = np.random.default_rng(0)
    values = np.cumsum(rng.normal(0.0, 40.0, (20, 6)), axis=0) if walk else rng.uniform(-90.0, 90.0, (20, 6))
    times = np.linspace(0.0, 40.0, 20)
    out = retime(times, values, "time", **LIMITS)
    assert out.duration <= 0.80 * out.baseline_duration
    assert_meets_limits(out.times, values)
    assert_meets_limits(out.baseline_times, values)
    assert np.min(np.diff(out.times)) >= retime_module.MIN_DURATION_FRACTION * out.duration / 19 * (1 - 1e-9)


def test_only_some_limits_and_a_joint_that_stays_put():
    values = PUMA_VALUES.copy()
    values[:, 5] = 7.0
    out = retime(PUMA_TIMES, values, "time", velocity=[150, 150, 150, np.inf, np.inf, 1e-3])
    spline = reference_spline(out.times, values)
    t = np.linspace(0.0, out.duration, 20001)
    v = np.max(np.abs(spline(t, 1)), axis=0)
    assert np.all(v[:3] <= 150.0 * (1 + 1e-12)) and np.max(v[:3]) >= 150.0 * (1 - 1e-6)
    assert v[5] <= 1e-9  # rounding noise of a constant spline


# ---------------------------------------------------------------------------
# objective "time-jerk"


def test_time_jerk_weight_one_is_time(puma_time):
    out = retime(PUMA_TIMES, PUMA_VALUES, "time-jerk", weight=1.0, **LIMITS)
    assert out.duration == pytest.approx(puma_time.duration, rel=1e-6)
    assert_meets_limits(out.times, PUMA_VALUES)


def test_time_jerk_weight_zero_is_least_jerk_within_the_uniform_duration(puma_time):
    out = retime(PUMA_TIMES, PUMA_VALUES, "time-jerk", weight=0.0, **LIMITS)
    base = out.baseline_duration
    assert out.baseline_duration == pytest.approx(puma_time.baseline_duration, rel=1e-12)
    assert out.duration <= base * (1 + 1e-9)
    assert out.jerk_cost < out.baseline_jerk_cost
    assert_meets_limits(out.times, PUMA_VALUES)
    # the jerk optimum at T0 (limits not imposed) bounds it from below; on
    # PUMA it already meets the limits, so it is the answer
    free = retime(out.baseline_times, PUMA_VALUES, "jerk", **LIMITS)
    assert out.jerk_cost >= free.jerk_cost * (1 - 1e-9)
    assert free.feasible
    assert out.jerk_cost == pytest.approx(free.jerk_cost, rel=1e-6)
    np.testing.assert_allclose(out.times, free.times, atol=1e-4 * base)


@pytest.mark.slow
def test_time_jerk_trades_monotonically():
    runs = [retime(PUMA_TIMES, PUMA_VALUES, "time-jerk", weight=w, **LIMITS) for w in (0.0, 0.85, 0.95, 1.0)]
    durations = [r.duration for r in runs]
    costs = [r.jerk_cost for r in runs]
    assert all(a >= b * (1 - 1e-9) for a, b in zip(durations, durations[1:], strict=False))
    assert all(a <= b * (1 + 1e-9) for a, b in zip(costs, costs[1:], strict=False))
    assert durations[0] > 1.2 * durations[-1]  # a real trade-off, not four copies
    for r in runs:
        assert_meets_limits(r.times, PUMA_VALUES)


# ---------------------------------------------------------------------------
# errors


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"objective": "fast"}, r"objective: 'fast' is not one of 'jerk', 'time', 'time-jerk'"),
    ({"objective": "time-jerk", "weight": 1.5, **LIMITS}, r"weight: 1\.5 is outside \[0, 1\]"),
    ({"objective": "time-jerk", **LIMITS}, r"weight: objective 'time-jerk' needs a weight in \[0, 1\]"),
    ({"objective": "time", "weight": 0.5, **LIMITS}, r"weight: 0\.5 is only used by objective 'time-jerk'"),
    ({"objective": "time"}, r"velocity, acceleration, jerk: objective 'time' needs at least one finite limit"),
    ({"objective": "time-jerk", "weight": 0.5, "velocity": [np.inf] * 6},
     r"objective 'time-jerk' needs at least one finite limit"),
    ({"objective": "time", "velocity": [150.0, -1, 1, 1, 1, 1]}, r"velocity: limits must be > 0"),
    ({"objective": "time", "jerk": [1.0, 2.0]}, r"jerk: expected one limit per joint, shape \(6,\)"),
    ({"objective": "time", "check_period": 0.0, **LIMITS}, r"check_period: expected a sample period > 0"),
])
def test_bad_arguments_are_refused(kwargs, match):
    kwargs = dict(kwargs)
    objective = kwargs.pop("objective")
    with pytest.raises(InputError, match=match):
        retime(PUMA_TIMES, PUMA_VALUES, objective, **kwargs)


def test_bad_tables_are_refused():
    with pytest.raises(InputError, match=r"times: knot times must increase strictly, got times\[1\] = 1"):
        retime([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "jerk")
    with pytest.raises(InputError, match=r"values: expected shape \(3, J\)"):
        retime([0.0, 1.0, 2.0], np.zeros((4, 2)), "jerk")
    with pytest.raises(InputError, match=r"values: objective 'time' needs a joint that moves"):
        retime([0.0, 1.0, 2.0], np.ones((3, 2)), "time", velocity=[1.0, 1.0])
    with pytest.raises(InputError, match=r"times: expected a 1-D array of at least 2"):
        jerk_cost_gradient([0.0], [[1.0]])


# ---------------------------------------------------------------------------
# snap_to_grid


@st.composite
def grids(draw):
    h = draw(st.sampled_from([0.001, 0.01, 0.25, 1.0]))
    m = draw(st.integers(1, 5))
    n = draw(st.integers(1, 12))
    samples = draw(st.integers(m * n, m * n + 200))
    start = draw(st.integers(0, 50))
    interior = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=n - 1, max_size=n - 1)))
    times = (start + samples * np.array([0.0, *interior, 1.0])) * h
    times[0], times[-1] = start * h, (start + samples) * h
    return times, h, m


@SETTINGS
@given(grids())
def test_snap_to_grid_properties(case):
    times, h, m = case
    out = snap_to_grid(times, h, m)
    assert out.shape == times.shape
    assert out[0] == times[0] and out[-1] == times[-1]
    k = out / h
    np.testing.assert_allclose(k, np.rint(k), atol=1e-6)
    assert np.all(np.diff(np.rint(k)) >= m)
    again = snap_to_grid(out, h, m)
    np.testing.assert_allclose(again, out, rtol=0, atol=1e-9 * h)
    rounded = np.rint(times / h)
    if np.all(np.diff(rounded) >= m):
        # nothing crowded: plain rounding, each knot within half a sample
        assert np.all(np.abs(out - times) <= 0.5 * h * (1 + 1e-9))


def test_snap_to_grid_moves_a_crowded_run_together():
    out = snap_to_grid([0.0, 0.010, 0.0105, 0.011, 0.05], 0.001, 3)
    np.testing.assert_allclose(out, [0.0, 0.007, 0.010, 0.013, 0.05])


def test_snap_to_grid_refuses_what_cannot_fit():
    with pytest.raises(InputError, match=r"times\[-1\]: 0\.0505 s is not on the grid of h = 0\.001 s"):
        snap_to_grid([0.0, 0.02, 0.0505], 0.001)
    with pytest.raises(InputError, match=r"times: 4 knot intervals of at least 3 samples need 12 samples"):
        snap_to_grid([0.0, 0.002, 0.004, 0.006, 0.010], 0.001, 3)
    with pytest.raises(InputError, match=r"h: expected a sample period > 0 s"):
        snap_to_grid([0.0, 1.0], -0.1)
