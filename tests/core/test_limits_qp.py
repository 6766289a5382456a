"""Kept limits at fixed times: the B-spline QP, its certificate, its infeasibility message.

The references are independent of the modules under test: a dense KKT solve
whose basis, Hessian and constraints come from scipy's ``BSpline`` evaluated
on the identity (not from the sparse maps of ``limits_qp_build``); the plain
quintic from ``make_interp_spline``; the for-all-t guarantee checked by dense
evaluation of the returned spline; a second QP solver (OSQP) as a cross-check.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline, make_interp_spline

from minjerk_cli.core.limits_input import InfeasibleLimitsError, check_problem
from minjerk_cli.core.limits_qp import feasible_stretch, keep_limits
from minjerk_cli.core.limits_qp_build import Structure, breakpoints, clamped_knots, joint_rows
from minjerk_cli.core.limits_qp_solve import polish, solve_qp
from minjerk_cli.errors import InputError, NumericalError

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NONE = (-np.inf, np.inf)


def quintic(times, values):
    values = np.asarray(values, float).reshape(len(times), -1)
    zero = np.zeros(values.shape[1])
    return make_interp_spline(np.asarray(times, float), values, k=5, bc_type=([(1, zero), (2, zero)],) * 2)


def dense(times, period=1e-3):
    return np.concatenate([np.arange(times[0], times[-1], period), [times[-1]]])


def assert_within(spline, times, limits, period=1e-3, rtol=1e-9):
    """Dense evaluation of every derivative against its limit (the for-all-t guarantee, sampled finely)."""
    t = dense(times, period)
    pos = spline(t)
    assert np.all(pos <= np.asarray(limits.get("position_max", np.inf)) + rtol * np.ptp(pos, axis=0) + 1e-12)
    assert np.all(pos >= np.asarray(limits.get("position_min", -np.inf)) - rtol * np.ptp(pos, axis=0) - 1e-12)
    for p, key in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        lim = np.asarray(limits.get(key, np.inf), float)
        assert np.all(np.abs(spline(t, p)) <= lim * (1 + rtol)), key


def dense_kkt(times, values, refine):
    """min 1/2 int x'''^2 s.t. knots and rest ends, in the refined basis, by a dense KKT solve."""
    knots = clamped_knots(breakpoints(np.asarray(times, float), refine))
    n = knots.size - 6
    basis = BSpline(knots, np.eye(n), 5)
    nodes, weights = np.polynomial.legendre.leggauss(6)
    edges = np.unique(knots)
    a, b = edges[:-1], edges[1:]
    x = (0.5 * (a + b))[:, None] + 0.5 * (b - a)[:, None] * nodes
    w = (0.5 * (b - a))[:, None] * weights
    jerk = basis(x.ravel(), 3)
    hess = jerk.T @ (w.ravel()[:, None] * jerk)
    ends = np.vstack([basis(times[0], 1), basis(times[0], 2), basis(times[-1], 1), basis(times[-1], 2)])
    eq = np.vstack([basis(np.asarray(times, float)), ends])
    rhs = np.concatenate([values, np.zeros(4)])
    kkt = np.block([[hess, eq.T], [eq, np.zeros((eq.shape[0], eq.shape[0]))]])
    sol = np.linalg.lstsq(kkt, np.concatenate([np.zeros(n), rhs]), rcond=None)[0]
    return knots, sol[:n], hess


def puma_limits():
    """The PUMA 560 URDF's position ranges in degrees, with j3's upper end at 225 deg (a real PUMA's)."""
    root = ET.parse(SAMPLE_KNOTS / "puma560.urdf").getroot()
    lims = [j.find("limit") for j in root.iter("joint") if j.get("type") == "revolute"]
    lo = np.degrees([float(x.get("lower")) for x in lims])
    hi = np.degrees([float(x.get("upper")) for x in lims])
    hi[2] = 225.0
    return {"position_min": lo, "position_max": hi}


def puma():
    from minjerk_cli.io.knot_file import load_knots

    k = load_knots(PUMA)
    return k.times, k.values


# ---------------------------------------------------------------------------
# the equality-only program is the plain quintic


@pytest.mark.parametrize("refine", [1, 3, 8])
def test_equality_only_program_is_the_quintic(refine):
    times = np.array([0.0, 1.0, 2.5, 3.0, 5.0])
    values = np.array([0.0, 2.0, -1.0, 0.5, 1.0])
    knots, ref, hess = dense_kkt(times, values, refine)
    struct = Structure.build(times, refine)  # scaled == user time here (origin 0, any period works the same)
    assert np.allclose(struct.hessian.toarray(), hess, rtol=1e-9, atol=1e-9 * np.abs(hess).max())
    rows = joint_rows(struct, values, np.zeros(4), [NONE] * 4)
    out = solve_qp(struct.hessian, rows)
    x, _ = polish(struct.hessian, rows, out.x, out.duals)
    t = dense(times)
    span = np.ptp(values)
    want = quintic(times, values)(t)[:, 0]
    assert np.max(np.abs(BSpline(knots, ref, 5)(t) - want)) <= 1e-9 * span
    assert np.max(np.abs(BSpline(struct.knots, x, 5)(t) - want)) <= 1e-9 * span


def test_a_sample_whose_quintic_keeps_its_limits_gets_the_quintic():
    times, values = puma()
    loose = {"position_min": -360.0, "position_max": 360.0, "velocity": 100.0}
    out = keep_limits(times, values, loose)
    assert out.method == "quintic" and out.refine == 0
    t = dense(times, 1e-2)
    assert np.max(np.abs(out(t) - quintic(times, values)(t))) <= 1e-9 * np.ptp(values)


def test_joints_the_quintic_serves_keep_it_when_another_needs_the_program():
    times, values = puma()
    out = keep_limits(times, values, puma_limits())
    assert out.method == "qp" and out.status[0] == "quintic keeps the limits" and "polished" in out.status[2]
    t = dense(times, 1e-2)
    ref = quintic(times, values)(t)
    span = np.ptp(values, axis=0)
    assert np.all(np.max(np.abs(out(t) - ref), axis=0)[[0, 1, 3, 4, 5]] <= 1e-9 * span[[0, 1, 3, 4, 5]])


# ---------------------------------------------------------------------------
# the done-when figures of the PUMA with its ranges


@pytest.mark.slow
def test_puma_with_j3_at_most_225_deg_keeps_it_for_all_t():
    times, values = puma()
    quintic_max = quintic(times, values)(dense(times, 1e-4))[:, 2].max()
    assert quintic_max > 226.6  # the overshoot this fixes
    out = keep_limits(times, values, puma_limits())
    assert np.max(np.abs(out(times) - values)) <= 1e-9
    t = np.arange(0.0, 35.0 + 5e-6, 1e-5)  # 10 us
    j3 = BSpline(out.spline.t, out.spline.c[:, 2], 5)(t)
    assert j3.max() <= 225.0
    assert out.certificate.position_max[2] <= 225.0
    assert abs(out.certificate.position_max[2] - j3.max()) < 1e-9
    assert out.cost.sum() < 1.05 * out.cost_quintic.sum()
    assert out.cost_fine[2] <= out.cost[2] * (1 + 1e-9)
    assert any(a.joint == 2 and a.quantity == "position" and a.side == "upper" for a in out.active)


# ---------------------------------------------------------------------------
# the certificate against dense evaluation


def test_certificate_equals_the_dense_extremes():
    times, values = puma()
    out = keep_limits(times, values, {**puma_limits(), "velocity": 40.0, "jerk": 30.0}, compare=False)
    t = dense(times, 1e-4)
    for p in (1, 2, 3):
        sampled = np.max(np.abs(out(t, p)), axis=0)
        assert np.all(sampled <= out.certificate.peak[p] * (1 + 1e-12))
        assert np.allclose(sampled, out.certificate.peak[p], rtol=1e-4)
    assert np.allclose(out(t).max(axis=0), out.certificate.position_max, atol=1e-6)
    assert out.certificate.kept()


# ---------------------------------------------------------------------------
# random tables: the guarantee, the knots, the second solver


@st.composite
def tables(draw):
    count = draw(st.integers(3, 6))
    gaps = draw(st.lists(st.floats(0.5, 2.0), min_size=count - 1, max_size=count - 1))
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    values = np.array(draw(st.lists(st.floats(-10, 10), min_size=count, max_size=count)))
    fractions = draw(st.tuples(*[st.floats(0.6, 1.5)] * 4))
    return times, values, fractions


def limits_from(times, values, fractions):
    """Limits at given fractions of the plain quintic's sampled peaks (some bind, some do not)."""
    s = quintic(times, values)
    t = dense(times, 1e-3)
    peaks = [np.max(np.abs(s(t, p))) for p in range(4)]
    top = max(values.max() + 0.1, values.max() + (s(t).max() - values.max()) * fractions[0])
    return {"position_max": top, "velocity": max(peaks[1] * fractions[1], 1e-3),
            "acceleration": max(peaks[2] * fractions[2], 1e-3), "jerk": max(peaks[3] * fractions[3], 1e-3)}


@pytest.mark.slow
@SETTINGS
@given(tables())
def test_random_tables_keep_their_limits_or_say_which_stretch_does(table):
    times, values, fractions = table
    limits = limits_from(times, values, fractions)
    try:
        out = keep_limits(times, values, limits, compare=False)
    except InfeasibleLimitsError as err:
        assert np.isfinite(err.stretch) and err.stretch > 1
        out = keep_limits(times * err.stretch, values, limits, compare=False)
        times = times * err.stretch
    assert np.max(np.abs(out(times)[:, 0] - values)) <= 1e-9 * max(np.ptp(values), 1.0)
    assert_within(out.spline, times, limits, period=1e-3)
    assert out.certificate.kept()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_second_solver_finds_the_same_optimum(seed):
    rng = np.random.default_rng(seed)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, 5)])
    values = rng.uniform(-10, 10, (6, 2))
    limits = {"velocity": 12.0, "acceleration": 40.0, "position_max": values.max(axis=0) + 0.5}
    try:
        a = keep_limits(times, values, limits, compare=False)
    except InfeasibleLimitsError as err:
        times = times * err.stretch * 1.05
        a = keep_limits(times, values, limits, compare=False)
    b = keep_limits(times, values, limits, compare=False, solver="osqp")
    t = dense(times, 1e-2)
    assert np.allclose(a.cost, b.cost, rtol=1e-7)
    assert np.max(np.abs(a(t) - b(t))) <= 1e-7 * np.ptp(values)


# ---------------------------------------------------------------------------
# bands, refinement


def test_bands_are_kept_and_lower_the_cost():
    times, values = puma()
    lower, upper = values[1:-1] - 2.0, values[1:-1] + 2.0
    exact = keep_limits(times, values, puma_limits(), compare=False)
    banded = keep_limits(times, values, puma_limits(), lower=lower, upper=upper, compare=False)
    inner = banded(times)[1:-1]
    assert np.all(inner >= lower - 1e-9) and np.all(inner <= upper + 1e-9)
    assert np.allclose(banded(times)[[0, -1]], values[[0, -1]], atol=1e-9)
    assert banded.cost.sum() < exact.cost.sum()
    assert banded.certificate.kept()


def test_finer_refinement_costs_less():
    times, values = puma()
    out = keep_limits(times, values, puma_limits(), refine=4)
    assert np.all(out.cost_fine <= out.cost * (1 + 1e-9))
    assert out.gap[2] > 0


# ---------------------------------------------------------------------------
# too-short times, bad input


def test_too_short_times_name_joint_quantity_and_a_tight_stretch():
    times = np.array([0.0, 1.0, 2.0, 3.0])
    values = np.array([[0.0, 0.0], [10.0, 1.0], [-5.0, 2.0], [0.0, 0.0]])
    limits = {"velocity": [100.0, 1.5], "acceleration": [1000.0, 10.0]}
    with pytest.raises(InfeasibleLimitsError, match=r"joint elbow's (velocity|acceleration) limit.*at least") as info:
        keep_limits(times, values, limits, joints=["base", "elbow"])
    err = info.value
    assert isinstance(err, NumericalError) and err.joint == "elbow" and "\n" not in str(err)
    keep_limits(times * err.stretch, values, limits, compare=False)
    with pytest.raises(InfeasibleLimitsError):
        keep_limits(times * 0.99 * err.stretch, values, limits, compare=False)
    assert feasible_stretch(times, values, limits) == pytest.approx(err.stretch, rel=2e-3)


def test_the_binding_quantity_is_the_one_that_binds():
    times, values = np.array([0.0, 1.0]), np.array([[0.0], [1.0]])
    with pytest.raises(InfeasibleLimitsError, match="jerk") as info:
        keep_limits(times, values, {"velocity": 100.0, "acceleration": 100.0, "jerk": 5.0})
    assert info.value.quantity == "jerk"


def test_a_knot_outside_the_range_no_stretch_helps():
    times, values = np.array([0.0, 1.0, 2.0]), np.array([[0.0], [5.0], [0.0]])
    with pytest.raises(InfeasibleLimitsError, match=r"joint j1: a knot at 5 lies outside .*no stretch") as info:
        keep_limits(times, values, {"position_max": 4.0})
    assert info.value.stretch == np.inf
    assert feasible_stretch(times, values, {"position_max": 4.0}) == np.inf


def test_times_already_long_enough_need_no_stretch():
    assert feasible_stretch(np.array([0.0, 10.0]), np.array([[0.0], [1.0]]), {"velocity": 1.0}) == 1.0


@pytest.mark.parametrize("kwargs, match", [
    ({"times": [0.0, 0.0]}, "times: expected at least two finite, strictly increasing"),
    ({"values": [[0.0], [1.0], [2.0]]}, "values: expected 2 rows"),
    ({"limits": {"velocity": -1.0}}, r"limits.velocity: joint j1: must be positive, got -1"),
    ({"limits": {"speed": 1.0}}, "limits: unknown key 'speed'"),
    ({"limits": {"position_min": 2.0, "position_max": 1.0}}, "min must be below max"),
    ({"limits": {"velocity": [1.0, 2.0]}}, r"limits.velocity: expected shape \(1,\)"),
    ({"refine": 0}, r"refine: expected an integer in \[1, 4096\]"),
    ({"start": (1.0,)}, r"start: expected \(velocity, acceleration\)"),
])
def test_bad_input_is_one_named_line(kwargs, match):
    args = {"times": [0.0, 1.0], "values": [[0.0], [1.0]], "limits": {"velocity": 5.0}, **kwargs}
    with pytest.raises(InputError, match=match):
        keep_limits(**args)


def test_bands_need_both_sides_and_order():
    times, values = np.array([0.0, 1.0, 2.0]), np.array([[0.0], [1.0], [0.0]])
    with pytest.raises(InputError, match="give both tolerance bands"):
        keep_limits(times, values, {}, lower=[[0.9]])
    with pytest.raises(InputError, match=r"knot 2, joint j1: band \[1.1, 0.9\]"):
        keep_limits(times, values, {}, lower=[[1.1]], upper=[[0.9]])


def test_unknown_solver():
    times, values = np.array([0.0, 1.0, 2.0, 3.0]), np.array([[0.0], [1.0], [1.0], [0.0]])
    with pytest.raises(InputError, match="solver: unknown QP solver 'cvx'"):
        keep_limits(times, values, {"position_max": 1.0}, solver="cvx")


def test_end_states_are_met():
    times, values = np.array([0.0, 1.0, 2.0]), np.array([[0.0], [1.0], [3.0]])
    start, end = (np.array([0.5]), np.array([-1.0])), (np.array([1.0]), np.array([0.0]))
    out = keep_limits(times, values, {"velocity": 2.2}, start, end, compare=False)
    assert out.method == "qp"
    got = [out(np.array([0.0]), 1)[0, 0], out(np.array([0.0]), 2)[0, 0], out(np.array([2.0]), 1)[0, 0],
           out(np.array([2.0]), 2)[0, 0]]
    assert np.allclose(got, [0.5, -1.0, 1.0, 0.0], atol=1e-9)
    assert out.certificate.peak[1, 0] <= 2.2


def test_check_problem_scales_values_and_times():
    prob = check_problem([1.0, 3.0, 5.0], [[0.0], [4.0], [2.0]], {}, None, None, None, None, None, 2)
    assert prob.scaling.origin == 1.0 and prob.scaling.period == 2.0
    assert prob.scaling.center.tolist() == [2.0] and prob.scaling.span.tolist() == [4.0]
    assert prob.scaled_times.tolist() == [0.0, 1.0, 2.0]
