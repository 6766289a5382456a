"""The minimum-jerk trigonometric spline and its solver."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from minjerk_cli import solvers
from minjerk_cli.core import metrics
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.io.config import defaults
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.splines.quintic import QuinticSpline
from minjerk_cli.splines.trig import DEFAULT_FOURTH, DEFAULT_TAU_END, TrigSpline, end_matrix_condition, segment_maps

PUMA = Path(__file__).resolve().parents[2] / "sample_knots" / "puma560.yaml"
#: Simon (1993) Table 2, "minimum jerk trigonometric" column (reference/simon1993.yaml).
TABLE2_TRIG = np.array([127.0, 44.0, 558.0, 765.0, 252.0, 38.0])
#: Every basis variant at a well-conditioned tau_end; the default first.
VARIANTS = [(DEFAULT_FOURTH, DEFAULT_TAU_END), ("cos4", 1.0), ("sin4", 0.5 * math.pi)]
RTOL = 1e-9

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def puma():
    return load_knots(PUMA)


@st.composite
def knot_tables(draw):
    """Random knot tables: 2..10 knots, unequal spacings (ratio up to 25), 1..4 joints."""
    n_knots = draw(st.integers(2, 10))
    n_joints = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    spacing = rng.uniform(0.2, 5.0, n_knots - 1)
    times = np.concatenate([[0.0], np.cumsum(spacing)]) * draw(st.sampled_from([0.01, 1.0, 30.0]))
    values = rng.uniform(-180.0, 180.0, (n_knots, n_joints))
    return times, values


def fine_cost(spline, pieces: int = 16, nodes: int = 40) -> np.ndarray:
    """``1/2 int jerk^2 dt`` by composite Gauss-Legendre, far finer than metrics uses."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    edges = np.asarray(spline.breakpoints)
    sub = np.concatenate([np.linspace(a, b, pieces + 1)[:-1] for a, b in zip(edges[:-1], edges[1:], strict=True)] + [edges[-1:]])
    half = 0.5 * np.diff(sub)
    t = (0.5 * (sub[:-1] + sub[1:]))[:, None] + half[:, None] * x[None, :]
    jerk = spline(t.ravel(), 3).reshape(t.shape + (-1,))
    return 0.5 * np.einsum("i,g,igj->j", half, w, jerk**2)


def derivative_scale(spline, nu: int) -> np.ndarray:
    """Largest |nu-th derivative| over a fine grid, per joint (the scale of relative checks)."""
    t = np.linspace(spline.breakpoints[0], spline.breakpoints[-1], 4001)
    return np.max(np.abs(spline(t, nu)), axis=0) + np.finfo(float).tiny


def assert_close(got, want, atol, what=""):
    """|got - want| <= atol elementwise (atol broadcast, e.g. one per joint)."""
    err = np.abs(np.asarray(got) - np.asarray(want))
    bad = err > atol
    assert not bad.any(), f"{what}: {bad.sum()} entries off, worst error/tolerance {np.max(err / atol):.3g}"


def check_through_knots(spline, times, values):
    scale = np.max(np.abs(values), axis=0)
    assert_close(spline(times), values, RTOL * scale, "knots")


def check_c3(spline, times):
    inner = np.arange(1, times.size - 1)
    for nu in range(4):
        left = spline.segment(inner - 1, times[inner], nu)
        right = spline.segment(inner, times[inner], nu)
        assert_close(left, right, RTOL * derivative_scale(spline, nu), f"C3, nu={nu}")
        if nu:
            # and they are the knot data the spline reports
            assert_close(right, spline.knot_derivatives[inner, nu - 1], RTOL * derivative_scale(spline, nu), "data")


def check_rest_at_ends(spline, times):
    last = times.size - 2
    for nu in (1, 2, 3):
        scale = derivative_scale(spline, nu)
        ends = np.concatenate([spline.segment(0, times[:1], nu), spline.segment(last, times[-1:], nu)])
        assert_close(ends, 0.0, RTOL * scale, f"ends, nu={nu}")
        assert_close(spline(times[[0, -1]], nu), 0.0, RTOL * scale, f"ends via __call__, nu={nu}")


# ---------------------------------------------------------------------------
# the end-condition matrix


def test_singular_choices_are_refused():
    for fourth, tau_end in [("cos4", 0.5 * math.pi), ("cos4", math.pi), ("sin4", 0.25 * math.pi),
                            (DEFAULT_FOURTH, 2 * math.pi), ("cos4", 2 * math.pi)]:
        assert end_matrix_condition(tau_end, fourth) > 1e12
        with pytest.raises(ValueError, match="singular"):
            TrigSpline(np.array([0.0, 1.0, 2.0]), np.zeros((3, 1)), tau_end=tau_end, fourth=fourth)


def test_default_end_matrix_is_well_conditioned():
    assert end_matrix_condition(DEFAULT_TAU_END, DEFAULT_FOURTH) < 1e3
    particular, null, free_map = segment_maps(DEFAULT_TAU_END, DEFAULT_FOURTH)
    assert particular.shape == (9, 8) and null.shape == (9,) and free_map.shape == (8,)


@pytest.mark.parametrize("fourth,tau_end", VARIANTS)
def test_segment_meets_its_end_data(fourth, tau_end):
    """One segment on [0, d] reproduces arbitrary end data (value and 3 time derivatives)."""
    rng = np.random.default_rng(3)
    d = 2.5
    times = np.array([0.0, d])
    values = rng.normal(size=(2, 2))
    derivs = rng.normal(size=(2, 3, 2))
    free = rng.normal(size=(1, 2)) if segment_maps(tau_end, fourth)[1] is not None else None
    s = TrigSpline.from_knot_data(times, values, derivs, free, tau_end=tau_end, fourth=fourth)
    for nu in range(4):
        got = s.segment(np.zeros(2, dtype=int), times, nu)
        want = values if nu == 0 else derivs[:, nu - 1]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------
# interpolation, continuity, rest at the ends


@pytest.mark.parametrize("fourth,tau_end", VARIANTS)
def test_puma_properties(puma, fourth, tau_end):
    s = TrigSpline(puma.times, puma.values, tau_end=tau_end, fourth=fourth)
    check_through_knots(s, puma.times, puma.values)
    check_c3(s, puma.times)
    check_rest_at_ends(s, puma.times)


def test_snap_is_not_continuous(puma):
    """The C3 check has teeth: the fourth derivative does jump at the knots."""
    s = TrigSpline(puma.times, puma.values)
    inner = np.arange(1, puma.n_knots - 1)
    jump = s.segment(inner - 1, puma.times[inner], 4) - s.segment(inner, puma.times[inner], 4)
    assert np.max(np.abs(jump)) > 1e-3 * np.max(derivative_scale(s, 4))


@pytest.mark.slow
@SETTINGS
@given(knot_tables())
def test_random_tables_properties(table):
    times, values = table
    s = TrigSpline(times, values)
    check_through_knots(s, times, values)
    check_c3(s, times)
    check_rest_at_ends(s, times)


def test_derivatives_are_consistent(puma):
    """``nu``-th derivative against central differences of the ``nu-1``-th."""
    s = TrigSpline(puma.times, puma.values)
    t = np.linspace(0.3, puma.duration - 0.3, 301)
    step = 1e-4
    for nu in range(1, 5):
        diff = (s(t + step, nu - 1) - s(t - step, nu - 1)) / (2 * step)
        assert_close(s(t, nu), diff, 1e-6 * derivative_scale(s, nu), f"nu={nu}")


def test_shapes_and_rest_extension(puma):
    s = TrigSpline(puma.times, puma.values)
    t = np.array([-1.0, 0.0, 3.3, 35.0, 40.0])
    for nu in range(5):
        out = s(t, nu)
        assert out.shape == (5, 6) and np.all(np.isfinite(out))
    np.testing.assert_allclose(s(t[[0]]), puma.values[:1])
    np.testing.assert_allclose(s(t[[-1]]), puma.values[-1:])
    assert np.all(s(t[[0, -1]], 2) == 0.0)
    assert s.knot_derivatives.shape == (8, 3, 6)
    assert np.all(s.knot_derivatives[[0, -1]] == 0.0)
    one = TrigSpline(puma.times, puma.values[:, 0])
    np.testing.assert_allclose(one(t, 1), s(t, 1)[:, 0], rtol=1e-12, atol=1e-9)


def test_many_knots_use_the_banded_solve():
    rng = np.random.default_rng(7)
    n_knots = 4000
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.05, n_knots - 1))])
    values = np.cumsum(rng.normal(size=(n_knots, 3)), axis=0)
    s = TrigSpline(times, values)
    check_through_knots(s, times, values)
    check_c3(s, times)
    check_rest_at_ends(s, times)


# ---------------------------------------------------------------------------
# optimality


def perturbed(s, times, values, d_derivs, d_free):
    derivs = s.knot_derivatives.copy()
    derivs[1:-1] += d_derivs
    free = s.free_coefficients + d_free if s.info["free_coefficients_per_segment"] else None
    return TrigSpline.from_knot_data(times, values, derivs, free, tau_end=s.tau_end, fourth=s.fourth)


@pytest.mark.parametrize("fourth,tau_end", VARIANTS)
def test_random_perturbations_never_lower_the_cost(puma, fourth, tau_end):
    times, values = puma.times, puma.values
    s = TrigSpline(times, values, tau_end=tau_end, fourth=fourth)
    best = fine_cost(s)
    rng = np.random.default_rng(11)
    scale = np.abs(s.knot_derivatives[1:-1]).mean(axis=0, keepdims=True)  # (1, 3, J)
    free_scale = np.abs(s.free_coefficients).mean(axis=0, keepdims=True) + 1e-3
    for size in (1e-3, 1e-1, 1.0):
        for _ in range(10):
            d_derivs = size * scale * rng.normal(size=s.knot_derivatives[1:-1].shape)
            d_free = size * free_scale * rng.normal(size=s.free_coefficients.shape)
            for sign in (1.0, -1.0):
                cost = fine_cost(perturbed(s, times, values, sign * d_derivs, sign * d_free))
                assert np.all(cost >= best * (1 - 1e-12)), (size, cost / best - 1)


@pytest.mark.parametrize("fourth,tau_end", VARIANTS)
def test_no_coordinate_step_lowers_the_cost(puma, fourth, tau_end):
    """Along every unknown the fine-quadrature cost is stationary at the solution.

    The cost is quadratic in the unknowns, so central differences give the
    exact slope g and curvature c along each; the best step along it would
    lower the cost by g^2 / (2 c), which must be negligible.
    """
    times, values = puma.times, puma.values
    s = TrigSpline(times, values, tau_end=tau_end, fourth=fourth)
    best = fine_cost(s)
    n_inner = puma.n_knots - 2
    unknowns = [("deriv", i, m) for i in range(n_inner) for m in range(3)]
    if s.info["free_coefficients_per_segment"]:
        unknowns += [("free", i, 0) for i in range(puma.n_knots - 1)]
    for kind, i, m in unknowns:
        d_derivs = np.zeros((n_inner, 3, puma.n_joints))
        d_free = np.zeros((puma.n_knots - 1, puma.n_joints))
        if kind == "deriv":
            step = 1e-2 * (np.abs(s.knot_derivatives[1 + i, m]) + 1.0)
            d_derivs[i, m] = step
        else:
            step = 1e-2 * (np.abs(s.free_coefficients[i]) + 1.0)
            d_free[i] = step
        up = fine_cost(perturbed(s, times, values, d_derivs, d_free))
        down = fine_cost(perturbed(s, times, values, -d_derivs, -d_free))
        slope, curvature = (up - down) / 2, up - 2 * best + down
        assert np.all(curvature > 0)
        assert np.all(slope**2 / (2 * curvature) <= 1e-9 * best), (kind, i, m)


@SETTINGS
@given(knot_tables())
def test_never_below_the_continuous_optimum(table):
    times, values = table
    trig = continuous_cost(TrigSpline(times, values))
    quintic = continuous_cost(QuinticSpline(times, values))
    assert np.all(trig >= quintic * (1 - 1e-9))


# ---------------------------------------------------------------------------
# the paper and the metrics


def test_puma_matches_table2(puma):
    cost = continuous_cost(TrigSpline(puma.times, puma.values))
    np.testing.assert_allclose(cost, TABLE2_TRIG, rtol=0.15)


@pytest.mark.parametrize("fourth,tau_end", VARIANTS)
def test_metrics_quadrature_is_exact_enough(puma, fourth, tau_end):
    """metrics.continuous_cost (20-point Gauss per interval) to 1e-12 relative."""
    s = TrigSpline(puma.times, puma.values, tau_end=tau_end, fourth=fourth)
    fine = fine_cost(s)
    np.testing.assert_allclose(continuous_cost(s), fine, rtol=1e-12)
    # and the closed-form Gram integral agrees with both
    np.testing.assert_allclose(s.jerk_cost(), fine, rtol=1e-10)


@SETTINGS
@given(knot_tables())
def test_metrics_quadrature_on_random_tables(table):
    times, values = table
    s = TrigSpline(times, values)
    np.testing.assert_allclose(continuous_cost(s), fine_cost(s, pieces=8), rtol=1e-12)


# ---------------------------------------------------------------------------
# the solver


def test_solver_plugs_in(puma):
    problem = Problem.from_knots(puma)
    result = solvers.get_solver("trig")(problem, defaults())
    assert result.solver == "trig"
    assert result.samples.shape == (problem.n + 1, problem.n_joints)
    assert isinstance(result.continuous, TrigSpline)
    np.testing.assert_array_equal(result.samples, result.continuous(problem.times))
    np.testing.assert_array_equal(result.samples, TrigSpline(puma.times, puma.values)(problem.times))
    info = json.loads(json.dumps(result.info))
    assert info["tau_end"] == pytest.approx(DEFAULT_TAU_END) and len(info["basis"]) == 9
    score = metrics.score(result)
    assert np.max(score.knot_error_max) < 1e-9 * np.max(np.abs(puma.values))
    for name in ("velocity", "acceleration", "jerk"):
        assert np.max(np.abs(score.endpoint[name])) < 1e-9 * np.max(derivative_scale(result.continuous, 1))
