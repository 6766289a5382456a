"""The scoring module: discrete cost, differences, continuous cost, knot errors."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PUMA, make_problem, ref_cost, ref_stencil
from scipy.integrate import simpson
from scipy.interpolate import make_interp_spline

from minjerk_cli import metrics
from minjerk_cli.config import defaults
from minjerk_cli.knots import load_knots
from minjerk_cli.problem import Problem
from minjerk_cli.solvers import exact

# ---------------------------------------------------------------------------
# discrete cost


@pytest.mark.parametrize("n, h", [(5, 0.5), (12, 0.01), (70, 0.5), (301, 0.003)])
def test_discrete_cost_is_the_documented_sum(n, h):
    rng = np.random.default_rng(n)
    samples = rng.uniform(-50, 50, (n + 1, 3))
    got = metrics.discrete_cost(samples, h)
    assert got.shape == (3,)
    np.testing.assert_allclose(got, ref_cost(samples, h), rtol=1e-12)


def test_discrete_cost_at_half_second_is_four_times_eq20():
    rng = np.random.default_rng(1)
    samples = rng.uniform(-50, 50, (71, 6))
    eq20 = np.sum(ref_stencil(samples) ** 2, axis=0)
    np.testing.assert_allclose(metrics.discrete_cost(samples, 0.5), 4.0 * eq20, rtol=1e-13)


def test_discrete_cost_scales_like_h_to_minus_five():
    rng = np.random.default_rng(2)
    samples = rng.uniform(-1, 1, (40, 2))
    np.testing.assert_allclose(metrics.discrete_cost(samples, 0.01), metrics.discrete_cost(samples, 0.5) * 50.0**5,
                               rtol=1e-12)


def test_discrete_cost_of_rest_is_zero_and_keeps_trailing_axes():
    assert not metrics.discrete_cost(np.full((30, 2), 3.0), 0.1).any()
    rng = np.random.default_rng(3)
    samples = rng.normal(size=(20, 2, 4))
    got = metrics.discrete_cost(samples, 0.2)
    assert got.shape == (2, 4)
    np.testing.assert_allclose(got[1, 3], ref_cost(samples[:, 1, 3], 0.2), rtol=1e-12)


# ---------------------------------------------------------------------------
# differences (Eq. 19)


def poly_samples(coef, n, h):
    """Samples of the polynomial sum c_k t^k and its first three derivatives at t = k h."""
    p = np.polynomial.Polynomial(coef)
    t = np.arange(n + 1) * h
    return t, [p.deriv(k)(t) if k else p(t) for k in range(4)], p


@pytest.mark.parametrize("h", [0.5, 0.01])
def test_differences_exact_for_low_order_polynomials(h):
    n = 40
    quadratic = [1.0, -2.0, 0.7]
    cubic = [1.0, -2.0, 0.7, 0.3]
    quartic = [1.0, -2.0, 0.7, 0.3, -0.05]
    inner1 = slice(1, n)  # velocity, acceleration: one neighbour each side
    inner2 = slice(2, n - 1)  # jerk: two neighbours each side

    _, d, _ = poly_samples(quadratic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["velocity"][inner1, 0], d[1][inner1], rtol=1e-9, atol=1e-9)

    _, d, p = poly_samples(cubic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["acceleration"][inner1, 0], d[2][inner1], rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(got["jerk"][inner2, 0], d[3][inner2], rtol=1e-9, atol=1e-5)
    # the central first difference is off by h^2 p'''/6 for a cubic (and only that)
    np.testing.assert_allclose(got["velocity"][inner1, 0], d[1][inner1] + h**2 * d[3][inner1] / 6.0,
                               rtol=1e-9, atol=1e-9)

    _, d, p = poly_samples(quartic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["jerk"][inner2, 0], d[3][inner2], rtol=1e-8, atol=1e-5)
    assert set(got) == {"velocity", "acceleration", "jerk"}
    assert all(v.shape == (n + 1, 1) for v in got.values())


def test_differences_use_the_rest_extension_at_the_ends():
    h = 0.5
    samples = np.array([0.0, 1.0, 4.0, 9.0, 16.0, 25.0])[:, None]
    got = metrics.differences(samples, h)
    # theta(-1) = theta(-2) = theta(0), theta(N+1) = theta(N+2) = theta(N)
    assert got["velocity"][0, 0] == pytest.approx((1.0 - 0.0) / (2 * h))
    assert got["velocity"][-1, 0] == pytest.approx((25.0 - 16.0) / (2 * h))
    assert got["acceleration"][0, 0] == pytest.approx((1.0 - 0.0 + 0.0) / h**2)
    assert got["jerk"][0, 0] == pytest.approx((-0.0 + 0.0 - 2.0 * 1.0 + 4.0) / (2 * h**3))
    assert got["jerk"][1, 0] == pytest.approx((-0.0 + 0.0 - 2.0 * 4.0 + 9.0) / (2 * h**3))


# ---------------------------------------------------------------------------
# continuous cost


class SplineRep:
    """A scipy BSpline as the library's Continuous protocol."""

    def __init__(self, spline, breakpoints):
        self.spline = spline
        self.breakpoints = np.asarray(breakpoints, dtype=float)

    def __call__(self, t, nu=0):
        return self.spline(np.asarray(t, dtype=float), nu)


def test_continuous_cost_of_a_quintic_spline_matches_quadrature():
    table = load_knots(PUMA)
    zero = np.zeros(table.n_joints)
    ends = [(1, zero), (2, zero)]
    spline = make_interp_spline(table.times, table.values, k=5, bc_type=(ends, ends))
    got = metrics.continuous_cost(SplineRep(spline, table.times))
    assert got.shape == (6,)
    # composite Simpson on a fine grid, per knot interval (jerk^2 is smooth inside each)
    want = np.zeros(6)
    for a, b in zip(table.times[:-1], table.times[1:], strict=True):
        t = np.linspace(a, b, 4001)
        want += 0.5 * simpson(spline(t, 3) ** 2, x=t, axis=0)
    np.testing.assert_allclose(got, want, rtol=1e-9)
    # the discrete cost of the fine-grid exact solution approaches it from below-ish: same scale
    fine = load_knots(PUMA, sample_period=0.01)
    samples = exact.solve(Problem.from_knots(fine), defaults()).samples
    np.testing.assert_allclose(metrics.discrete_cost(samples, 0.01), got, rtol=0.05)


def test_continuous_cost_of_a_cubic_is_analytic():
    # theta = t^3 on [0, 2]: jerk 6, cost 1/2 * 36 * 2 = 36; split at an interior breakpoint
    class Cubic:
        breakpoints = np.array([0.0, 0.7, 2.0])

        def __call__(self, t, nu=0):
            t = np.asarray(t, dtype=float)
            col = {0: t**3, 1: 3 * t**2, 2: 6 * t, 3: np.full_like(t, 6.0)}[nu]
            return np.stack([col, 2.0 * col], axis=-1)

    np.testing.assert_allclose(metrics.continuous_cost(Cubic()), [36.0, 144.0], rtol=1e-13)


# ---------------------------------------------------------------------------
# knot errors and the score


def test_knot_errors_rms_and_max():
    index = [0, 10, 20, 30, 40]
    values = np.array([[0.0, 5.0], [10.0, -5.0], [20.0, 5.0], [10.0, -5.0], [0.0, 5.0]])
    p = make_problem(index, values, h=0.05)
    samples = exact.solve(p, defaults()).samples.copy()
    offsets = np.array([[0.0, 0.0], [0.3, -1.2], [-0.4, 0.0], [0.1, 0.5], [0.0, 0.0]])
    samples[index] += offsets
    s = metrics.score_samples(p, samples)
    np.testing.assert_allclose(s.knot_errors, offsets, atol=1e-12)
    np.testing.assert_allclose(s.knot_error_rms, np.sqrt(np.mean(offsets**2, axis=0)), rtol=1e-12)
    np.testing.assert_allclose(s.knot_error_max, [0.4, 1.2], rtol=1e-12)
    np.testing.assert_allclose(s.cost, ref_cost(samples, 0.05), rtol=1e-12)
    assert s.cost_continuous is None and s.derivatives_from == "differences"
    np.testing.assert_array_equal(s.position_min, samples.min(axis=0))
    np.testing.assert_array_equal(s.position_max, samples.max(axis=0))


def test_score_of_the_exact_solution():
    table = load_knots(PUMA)
    p = Problem.from_knots(table)
    samples = exact.solve(p, defaults()).samples
    s = metrics.score_samples(p, samples)
    assert not s.knot_errors.any() and not s.knot_error_max.any() and not s.knot_error_rms.any()
    # theta_0 = theta_1 = theta_2 and the rest extension: every end derivative is zero
    for name in ("velocity", "acceleration", "jerk"):
        assert s.endpoint[name].shape == (2, 6)
        assert not s.endpoint[name].any(), name
    d = metrics.differences(samples, p.h)
    for name in ("velocity", "acceleration", "jerk"):
        np.testing.assert_array_equal(s.peak[name], np.abs(d[name]).max(axis=0))
        where = np.abs(d[name]).argmax(axis=0)
        np.testing.assert_array_equal(s.peak_time[name], where * p.h)
    from minjerk_cli.output.report import joint_entries

    entries = joint_entries(s, table.joints)
    assert [e["name"] for e in entries] == list(table.joints)
    assert entries[0]["cost"] == pytest.approx(float(ref_cost(samples[:, 0], p.h)), rel=1e-12)
