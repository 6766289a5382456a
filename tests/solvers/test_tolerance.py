"""Knots with room to move: the tolerance, banded-quintic and soft solvers.

Each solver is checked against an independent computation built from the
definition of the discrete problem (conftest: the stencil S_i with the rest
extension, dense matrices, no library matrices):

* tolerance: min sum S_i^2 with the end and rest samples fixed and each
  interior knot sample in [phi - tol, phi + tol] -- a box-constrained QP,
  solved here by dense elimination of the free samples and enumeration of
  every active set (exact for the few knots of a small case), and by SLSQP
  in the sample basis;
* soft: min sum S_i^2 + (w/2) sum (theta_k - phi_k)^2 over the interior knots,
  end and rest samples hard: one dense linear solve over the free samples;
* banded quintic: random feasible knot values never beat the chosen ones.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from conftest import PUMA, make_table, ref_cost, ref_kkt, ref_stencil, ref_stencil_matrix
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from minjerk_cli.core import metrics
from minjerk_cli.core.piecewise import PiecewiseFactor
from minjerk_cli.core.quadrature import continuous_cost, continuous_gram
from minjerk_cli.errors import InputError
from minjerk_cli.io.config import defaults
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.solvers import get_solver
from minjerk_cli.splines.quintic import QuinticSpline

SLOW = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------
# helpers


def run(name: str, problem: Problem, **sections):
    config = defaults()
    for section, values in sections.items():
        config[section].update(values)
    return get_solver(name)(problem, config)


def banded(table, tol) -> Problem:
    """The problem of ``table`` with tolerance ``tol`` (scalar or (L, J)); the end knots stay exact."""
    band = np.broadcast_to(np.asarray(tol, dtype=float), table.values.shape).copy()
    band[0] = band[-1] = 0.0
    return Problem.from_knots(replace(table, tolerance=band))


def puma(h: float | None = None):
    return load_knots(PUMA, sample_period=h)


def knot_values(result) -> np.ndarray:
    return result.samples[result.problem.knot_index]


def assert_in_bands(result, tol_slack: float = 1e-9):
    """Every knot inside its band, the ends and the rest samples exact."""
    p = result.problem
    band = p.knots.tolerance
    x = knot_values(result)
    assert (np.abs(x - p.values) <= band + tol_slack).all(), np.max(np.abs(x - p.values) - band)
    if result.knot_targets is not None:  # the chosen values are in the band exactly, a zero band pins
        t = result.knot_targets
        assert (t >= p.values - band).all() and (t <= p.values + band).all()
        np.testing.assert_array_equal(t[band == 0], p.values[band == 0])
        np.testing.assert_array_equal(x, t)
    n = p.n
    scale = max(1.0, float(np.abs(p.values).max()))
    for k in (0, 1, 2):
        np.testing.assert_allclose(result.samples[k], p.values[0], rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(result.samples[n - k], p.values[-1], rtol=0, atol=1e-9 * scale)


def dense_reduction(knot_index, values):
    """From the definition: f(x) = sum S_i^2 = c + g.x + 1/2 x^T H x in the interior knot values x.

    The free samples are eliminated by a dense Schur complement of D^T D
    (conftest's stencil matrix); the end and rest samples hold the end values.
    Returns H (R, R), g (R, J), c (J,).
    """
    knot_index = [int(k) for k in knot_index]
    n = knot_index[-1]
    d = ref_stencil_matrix(n)
    a = d.T @ d
    ends = [0, 1, 2, n - 2, n - 1, n]
    inner = knot_index[1:-1]
    free = [k for k in range(n + 1) if k not in ends and k not in inner]
    e = np.concatenate([np.repeat(values[:1], 3, axis=0), np.repeat(values[-1:], 3, axis=0)])  # (6, J)

    def block(r, c):
        return a[np.ix_(r, c)]

    if free:
        solve_ff = np.linalg.solve(block(free, free), np.hstack([block(free, inner), block(free, ends)]))
        s_fk, s_fe = solve_ff[:, :len(inner)], solve_ff[:, len(inner):]
        skk = block(inner, inner) - block(inner, free) @ s_fk
        ske = block(inner, ends) - block(inner, free) @ s_fe
        see = block(ends, ends) - block(ends, free) @ s_fe
    else:
        skk, ske, see = block(inner, inner), block(inner, ends), block(ends, ends)
    hess = 2.0 * skk
    grad = 2.0 * ske @ e
    const = np.einsum("ej,ef,fj->j", e, see, e)
    return 0.5 * (hess + hess.T), grad, const


def box_qp_enumeration(hess, grad, lower, upper):
    """Exact minimizer of grad.x + 1/2 x^T hess x on a box, by trying every active set.

    For each variable: free, at its lower or at its upper bound (3^R sets);
    the equality-constrained minimizer of each set is solved, infeasible ones
    dropped, and the best feasible one kept (convex: it is the optimum).
    Returns x (R,) and the set (tuple of 0 free / 1 lower / 2 upper).
    """
    r = grad.size
    best = None
    for assign in itertools.product((0, 1, 2), repeat=r):
        if any(a and upper[i] - lower[i] <= 0 and a == 2 for i, a in enumerate(assign)):
            continue  # a pinned knot: "lower" covers it
        x = np.zeros(r)
        bound = [i for i in range(r) if assign[i]]
        for i in bound:
            x[i] = lower[i] if assign[i] == 1 else upper[i]
        free = [i for i in range(r) if not assign[i]]
        if any(upper[i] - lower[i] <= 0 for i in free):
            continue
        if free:
            rhs = -(grad[free] + hess[np.ix_(free, bound)] @ x[bound])
            x[free] = np.linalg.solve(hess[np.ix_(free, free)], rhs)
        slack = 1e-10 * (1.0 + np.abs(lower) + np.abs(upper))
        if np.any(x < lower - slack) or np.any(x > upper + slack):
            continue
        value = grad @ x + 0.5 * x @ hess @ x
        if best is None or value < best[0]:
            best = (value, x, assign)
    return best[1], best[2]


def reference_band_solution(knot_index, values, tol):
    """Knot values (L, J) and trajectory of the band problem, independently of the library."""
    hess, grad, _ = dense_reduction(knot_index, values)
    out = np.array(values, dtype=float)
    active = []
    for j in range(values.shape[1]):
        lower = values[1:-1, j] - tol[1:-1, j]
        upper = values[1:-1, j] + tol[1:-1, j]
        x, assign = box_qp_enumeration(hess, grad[:, j], lower, upper)
        out[1:-1, j] = x
        active.append(assign)
    return out, ref_kkt(knot_index, out), active


@st.composite
def banded_tables(draw, max_knots: int = 7):
    """Random knot tables with random per-knot, per-joint tolerances (some zero)."""
    n_knots = draw(st.integers(3, max_knots))
    gaps = draw(st.lists(st.integers(3, 9), min_size=n_knots - 1, max_size=n_knots - 1))
    index = np.concatenate([[0], np.cumsum(gaps)]).astype(int)
    joints = draw(st.integers(1, 2))
    value = st.floats(-100, 100, allow_nan=False, allow_infinity=False).map(lambda v: round(v, 3))
    values = np.array(draw(st.lists(st.lists(value, min_size=joints, max_size=joints),
                                    min_size=n_knots, max_size=n_knots)))
    band = st.one_of(st.just(0.0), st.floats(0.01, 20.0).map(lambda v: round(v, 3)))
    tol = np.array(draw(st.lists(st.lists(band, min_size=joints, max_size=joints),
                                 min_size=n_knots, max_size=n_knots)))
    tol[0] = tol[-1] = 0.0
    h = draw(st.sampled_from([0.01, 0.1, 0.5]))
    return index, values, tol, h


# ---------------------------------------------------------------------------
# the tolerance solver


@SLOW
@given(banded_tables())
@example((np.array([0, 3, 6]), np.array([[0.0], [1.0], [0.0]]), np.array([[0.0], [1.0], [0.0]]), 0.01))
def test_tolerance_matches_the_enumerated_qp(case):
    index, values, tol, h = case
    table = make_table(index, values, h)
    got = run("tolerance", banded(table, tol))
    want_knots, want_theta, active = reference_band_solution(index, values, tol)
    assert_in_bands(got)
    cost = discrete_cost(got.samples, h)
    want_cost = ref_cost(want_theta, h)
    scale = max(1.0, float(np.abs(values).max()))
    np.testing.assert_allclose(cost, want_cost, rtol=1e-6, atol=1e-9 * scale**2 / h**5)
    np.testing.assert_allclose(got.knot_targets, want_knots, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(got.samples, want_theta, rtol=0, atol=1e-6 * scale)
    # never above the exact solver (tol = 0 is feasible)
    exact_cost = discrete_cost(run("exact", Problem.from_knots(table)).samples, h)
    assert (cost <= exact_cost * (1 + 1e-12) + 1e-12).all()
    # knots_on_bound: exactly the knots at an edge of a band of positive width
    listed = {(e["joint"], e["knot"], e["side"]) for e in got.info["knots_on_bound"]}
    assert len(listed) == len(got.info["knots_on_bound"]) == got.info["knots_on_bound_count"]
    x = got.knot_targets
    expect = set()
    for j, name in enumerate(table.joints):
        for i in range(1, len(index) - 1):
            if tol[i, j] <= 0:
                continue
            off = x[i, j] - values[i, j]
            gap = tol[i, j] - abs(off)
            assert gap <= 1e-9 * scale or gap >= 1e-6 * tol[i, j], "a knot neither on nor clear of its edge"
            if gap <= 1e-9 * scale:
                expect.add((name, i + 1, "upper" if off > 0 else "lower"))
    assert listed == expect
    # and they are the reference's active set (a knot of zero width is pinned, not "on its bound"),
    # counting weakly active bounds: an unconstrained optimum that falls exactly on an edge
    # (e.g. knots 0, 1, 0 with tol 1: the flat trajectory) sits on it with a zero multiplier
    ref_active = set()
    for j, name in enumerate(table.joints):
        for i in range(1, len(index) - 1):
            if tol[i, j] <= 0:
                continue
            off = want_knots[i, j] - values[i, j]
            if active[j][i - 1]:
                ref_active.add((name, i + 1, "lower" if active[j][i - 1] == 1 else "upper"))
            elif tol[i, j] - abs(off) <= 1e-9 * scale:
                ref_active.add((name, i + 1, "upper" if off > 0 else "lower"))
    assert listed == ref_active
    for e in got.info["knots_on_bound"]:
        j, i = table.joints.index(e["joint"]), e["knot"] - 1
        assert e["time"] == pytest.approx(table.times[i])
        assert e["value"] == x[i, j]
        assert e["offset"] == pytest.approx(x[i, j] - values[i, j], abs=1e-12 * scale)
        assert abs(e["offset"]) == pytest.approx(tol[i, j], rel=1e-9)


@pytest.mark.slow
@SLOW
@given(banded_tables(), st.lists(st.floats(0.0, 4.0), min_size=3, max_size=6))
def test_tolerance_cost_does_not_increase_as_the_bands_grow(case, factors):
    index, values, tol, h = case
    table = make_table(index, values, h)
    # the tolerance solver works in the piecewise factorization: with no room it is that exact solve, bit for bit
    exact = run("exact", Problem.from_knots(table), exact={"method": "piecewise"})
    exact_cost = discrete_cost(exact.samples, h)
    previous = None
    for s in [0.0, *sorted(factors)]:
        got = run("tolerance", banded(table, s * tol))
        cost = discrete_cost(got.samples, h)
        assert_in_bands(got)
        assert (cost <= exact_cost * (1 + 1e-12) + 1e-12).all()
        if s == 0.0:  # no room: the exact solver's trajectory and cost
            np.testing.assert_array_equal(got.samples, exact.samples)
            np.testing.assert_array_equal(cost, exact_cost)
            assert got.info["knots_on_bound"] == []
        if previous is not None:
            assert (cost <= previous * (1 + 1e-10) + 1e-12).all(), (s, cost, previous)
        previous = cost


def test_tolerance_matches_slsqp_in_the_sample_basis():
    """The band problem over every sample (no elimination), by scipy's SLSQP."""
    from scipy.optimize import minimize

    index = [0, 6, 13, 17, 26]
    values = np.array([[0.0, 10.0], [40.0, -25.0], [15.0, 30.0], [55.0, 5.0], [20.0, -10.0]])
    tol = np.array([[0, 0], [6.0, 2.0], [10.0, 0.0], [3.0, 4.0], [0, 0]])
    h = 0.1
    n = index[-1]
    d = ref_stencil_matrix(n)
    got = run("tolerance", banded(make_table(index, values, h), tol))
    assert_in_bands(got)
    var = np.arange(3, n - 2)  # samples 3..N-3; the rest are fixed ends
    for j in range(2):
        theta0 = ref_kkt(index, values)[:, j]

        def full(v, j=j):
            theta = np.empty(n + 1)
            theta[:3], theta[n - 2:] = values[0, j], values[-1, j]
            theta[var] = v
            return theta

        def fun(v):
            s = d @ full(v)
            return float(s @ s)

        def jac(v):
            return (2.0 * d.T @ (d @ full(v)))[var]

        bounds = [(-np.inf, np.inf)] * var.size
        for i, k in enumerate(index[1:-1], start=1):
            bounds[k - 3] = (values[i, j] - tol[i, j], values[i, j] + tol[i, j])
        res = minimize(fun, theta0[var], jac=jac, method="SLSQP", bounds=bounds,
                       options={"ftol": 1e-15, "maxiter": 2000})
        assert res.success, res.message
        want = ref_cost(full(res.x)[:, None], h)[0]
        assert discrete_cost(got.samples[:, [j]], h)[0] == pytest.approx(want, rel=1e-6)
        assert discrete_cost(got.samples[:, [j]], h)[0] <= want * (1 + 1e-9)


def test_tolerance_info_reports_the_knots_on_their_bound():
    table = puma()
    got = run("tolerance", banded(table, 5.0))
    hits = got.info["knots_on_bound"]
    x = got.knot_targets
    on = np.isclose(np.abs(x - table.values), 5.0, rtol=0, atol=1e-9)
    on[0] = on[-1] = False
    assert got.info["knots_on_bound_count"] == len(hits) == int(on.sum()) > 0
    assert {(e["joint"], e["knot"]) for e in hits} == {(table.joints[j], i + 1) for i, j in np.argwhere(on)}
    for e in hits:
        assert e["side"] == ("upper" if e["offset"] > 0 else "lower")
    np.testing.assert_allclose(got.info["knot_offset_max"], np.max(np.abs(x - table.values), axis=0))


@pytest.mark.parametrize("solver", ["tolerance", "quintic"])
def test_knots_just_inside_or_on_their_edge(solver):
    """A knot 1e-4 of its band inside the edge is free, 1e-4 outside is on its bound; zero bands are pinned."""
    table = puma()
    loose = run(solver, banded(table, 1e4))  # wide bands: the unconstrained optimum
    assert loose.info["knots_on_bound"] == []
    free_off = loose.knot_targets - table.values
    tol = np.full(table.values.shape, 1e4)
    tol[2, 0] = abs(free_off[2, 0]) * (1 + 1e-4)  # j1 knot 3: feasible, stays free
    tol[4, 1] = abs(free_off[4, 1]) * (1 - 1e-4)  # j2 knot 5: cut, sits on its edge
    tol[3, 2] = 0.0                                # j3 knot 4: pinned
    got = run(solver, banded(table, tol))
    hits = {(e["joint"], e["knot"], e["side"]) for e in got.info["knots_on_bound"]}
    side = "upper" if free_off[4, 1] > 0 else "lower"
    assert hits == {("j2", 5, side)}
    x = got.knot_targets
    assert abs(x[4, 1] - table.values[4, 1]) == pytest.approx(tol[4, 1], rel=1e-12)
    assert x[3, 2] == table.values[3, 2]
    assert tol[2, 0] - abs(x[2, 0] - table.values[2, 0]) > 1e-5 * tol[2, 0]


def test_tolerance_without_bands_is_an_input_error():
    with pytest.raises(InputError, match="tolerance:"):
        run("tolerance", Problem.from_knots(puma()))


@pytest.mark.slow
def test_negative_tolerance_on_the_command_line_exits_2(minjerk, tmp_path):
    out = tmp_path / "out"
    r = minjerk(["plan", PUMA, "--solver", "tolerance", "--tolerance", "-1", "--no-plots", "--out", out], tmp_path)
    assert r.returncode == 2, r.stderr
    assert "--tolerance" in r.stderr and ">= 0" in r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_docs_puma_tolerance_5_lowers_every_joints_cost():
    """The docs quote PUMA at tol = 2, 5, 10 degrees: at 5 every joint is cheaper than exact."""
    table = puma()
    exact = discrete_cost(run("exact", Problem.from_knots(table)).samples, table.sample_period)
    costs = [discrete_cost(run("tolerance", banded(table, t)).samples, table.sample_period) for t in (2, 5, 10)]
    assert (costs[1] < exact).all()
    assert (costs[0] < exact).all() and (costs[2] < costs[1]).all() and (costs[1] < costs[0]).all()


def test_tolerance_stays_accurate_on_a_1khz_grid():
    """M = 5000 samples per knot interval: the band solution tends to the continuous (quintic) one.

    Before the fix the solver differenced samples for its Hessian (error
    growing like M^6) and failed with a traceback at h = 1 ms.
    """
    coarse, fine = puma(0.01), puma(0.001)
    quintic = run("quintic", banded(puma(), 5.0))
    q_cost = continuous_cost(quintic.continuous)
    for table, gap in ((coarse, 0.05), (fine, 0.005)):
        h = table.sample_period
        got = run("tolerance", banded(table, 5.0))
        assert_in_bands(got)
        cost = discrete_cost(got.samples, h)
        exact_cost = discrete_cost(run("exact", Problem.from_knots(table)).samples, h)
        assert (cost < exact_cost).all()
        # O(h) convergence of the knot values and the cost to the continuous problem's
        assert np.abs(got.knot_targets - quintic.knot_targets).max() < gap
        np.testing.assert_allclose(cost, q_cost, rtol=gap / 5)


# ---------------------------------------------------------------------------
# the reduced quadratic


def quadratic_value(const, grad, hess, y):
    return const + np.einsum("rj,rj->j", grad, y) + 0.5 * np.einsum("rj,rs,sj->j", y, hess, y)


def f_of(factor, fixed, rows, y):
    """sum S_i^2 of the exact solve with the fixed samples ``rows`` set to ``y``."""
    values = fixed.copy()
    values[rows] = y
    theta = factor.solve(values)
    return np.sum(ref_stencil(theta) ** 2, axis=0)


def test_knot_quadratic_identity_small():
    index = [0, 4, 9, 13, 20, 26]
    rng = np.random.default_rng(11)
    values = rng.uniform(-90, 90, (len(index), 3))
    table = make_table(index, values, 0.1)
    p = Problem.from_knots(table)
    factor = PiecewiseFactor(p)
    fixed = p.fixed_values.copy()
    hess, grad = factor.knot_quadratic(fixed)
    assert np.allclose(hess, hess.T)
    assert np.linalg.eigvalsh(hess).min() > 0
    # f(0) independently: the KKT solve with the interior knots at zero
    zero_knots = values.copy()
    zero_knots[1:-1] = 0.0
    const = np.sum(ref_stencil(ref_kkt(index, zero_knots)) ** 2, axis=0)
    for _ in range(5):
        y = rng.uniform(-120, 120, (len(index) - 2, 3))
        moved = values.copy()  # fully independent: the dense KKT solve at the new knot values
        moved[1:-1] = y
        want = np.sum(ref_stencil(ref_kkt(index, moved)) ** 2, axis=0)
        np.testing.assert_allclose(quadratic_value(const, grad, hess, y), want, rtol=1e-9)
    # and the definition's own reduction
    h_ref, g_ref, c_ref = dense_reduction(index, values)
    np.testing.assert_allclose(hess, h_ref, rtol=1e-8, atol=1e-10 * np.abs(h_ref).max())
    np.testing.assert_allclose(grad, g_ref, rtol=1e-8, atol=1e-10 * np.abs(g_ref).max())
    np.testing.assert_allclose(const, c_ref, rtol=1e-8)


def puma_identity_error(h: float) -> float:
    """Largest relative error of the knot quadratic against exact solves at random PUMA knot values."""
    table = puma(h)
    p = Problem.from_knots(table)
    factor = PiecewiseFactor(p)
    fixed = p.fixed_values.copy()
    rows = np.arange(3, fixed.shape[0] - 3)
    hess, grad = factor.knot_quadratic(fixed)
    scale = 8 * h**5  # sum S_i^2 = 8 h^5 x the discrete cost
    const = discrete_cost(factor.solve(_embed(fixed, rows, 0.0)), h) * scale
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(3):
        y = fixed[rows] + rng.uniform(-20, 20, (rows.size, table.n_joints))
        want = discrete_cost(factor.solve(_embed(fixed, rows, y)), h) * scale
        got = quadratic_value(const, grad, hess, y)
        worst = max(worst, float(np.max(np.abs(got - want) / want)))
    return worst


def _embed(fixed, rows, y):
    out = fixed.copy()
    out[rows] = y
    return out


@pytest.mark.parametrize("h", [0.01, 0.001])
def test_knot_quadratic_identity_puma(h):
    # from the piece jumps, not sample differences: as accurate at M = 5000 as at M = 10
    assert puma_identity_error(h) < 1e-9


def test_jump_quadratic_tends_to_the_continuous_gram():
    """H / (8 h^5) -> the quintic spline's Gram matrix of the interior knots, O(h)."""
    for h, rtol in ((0.01, 5e-3), (0.001, 5e-4)):
        table = puma(h)
        factor = PiecewiseFactor(Problem.from_knots(table))
        hess, _ = factor.knot_quadratic(Problem.from_knots(table).fixed_values)
        n = table.n_knots
        gram = continuous_gram(QuinticSpline(table.times, np.eye(n)))[1:-1, 1:-1]
        assert np.abs(hess / (8 * h**5) - gram).max() < rtol * np.abs(gram).max()
        assert np.linalg.eigvalsh(hess).min() > 0


# ---------------------------------------------------------------------------
# the banded quintic


def quintic_cost(times, values) -> np.ndarray:
    return continuous_cost(QuinticSpline(times, values))


def check_banded_quintic(table, tol, rng, trials: int = 12):
    p = banded(table, tol)
    got = run("quintic", p)
    plain = run("quintic", Problem.from_knots(table))
    assert got.knot_targets is not None
    x = got.knot_targets
    band = p.knots.tolerance
    assert (x >= table.values - band).all() and (x <= table.values + band).all()
    np.testing.assert_array_equal(x[band == 0], table.values[band == 0])
    np.testing.assert_allclose(got.samples[p.knot_index], x, rtol=0, atol=1e-9 * max(1, np.abs(x).max()))
    cost = continuous_cost(got.continuous)
    assert (cost <= continuous_cost(plain.continuous) * (1 + 1e-12) + 1e-12).all()
    np.testing.assert_allclose(cost, quintic_cost(table.times, x), rtol=1e-12)
    # no feasible knot values do better: random points of the box, near and far
    lower, upper = table.values - band, table.values + band
    for trial in range(trials):
        u = rng.uniform(lower, upper)
        step = 10.0 ** rng.uniform(-3, 0) if trial % 3 else 1.0
        moved = x + step * (u - x)
        moved[[0, -1]] = table.values[[0, -1]]
        assert (quintic_cost(table.times, moved) >= cost * (1 - 1e-10) - 1e-12).all(), (trial, step)
    return got


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(banded_tables())
def test_banded_quintic_random_tables(case):
    index, values, tol, h = case
    check_banded_quintic(make_table(index, values, h), tol, np.random.default_rng(index.sum()))


def test_banded_quintic_puma_5_degrees_beats_the_trig_spline():
    table = puma()
    got = check_banded_quintic(table, 5.0, np.random.default_rng(1), trials=30)
    trig = run("trig", Problem.from_knots(table))
    plain = run("quintic", Problem.from_knots(table))
    assert continuous_cost(got.continuous).sum() <= 0.8 * continuous_cost(trig.continuous).sum()
    assert continuous_cost(got.continuous).sum() < continuous_cost(plain.continuous).sum()
    assert got.info["knots_on_bound_count"] == len(got.info["knots_on_bound"]) > 0


@pytest.mark.slow
def test_banded_quintic_from_the_knot_file(minjerk, tmp_path):
    """``tolerance:`` in the file reaches --solver quintic through the CLI."""
    import json

    text = PUMA.read_text() + "tolerance: 5\n"
    knots = tmp_path / "puma_tol.yaml"
    knots.write_text(text)
    r = minjerk(["plan", knots, "--solver", "quintic", "--no-plots", "-q", "--out", tmp_path / "q"], tmp_path)
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "q" / "report.json").read_text())
    targets = np.array(report["knot_targets"])
    table = puma()
    assert (np.abs(targets - table.values) <= 5.0 + 1e-9).all()
    got = sum(j["cost_continuous"] for j in report["joints"])
    trig = continuous_cost(run("trig", Problem.from_knots(table)).continuous).sum()
    assert got <= 0.8 * trig
    np.testing.assert_allclose(got, quintic_cost(table.times, targets).sum(), rtol=1e-12)


# ---------------------------------------------------------------------------
# the soft solver

WEIGHTS = (0.01, 0.1, 1.0, 10.0, 100.0, 1e4)


def dense_soft(knot_index, values, w):
    """min sum S_i^2 + (w/2) sum_k (theta_{n_k} - phi_k)^2 over the interior knots k.

    theta_0..theta_2 = phi_1 and theta_{N-2}..theta_N = phi_L stay hard; the
    other samples are the unknowns, from the definition (dense).
    """
    knot_index = [int(k) for k in knot_index]
    n = knot_index[-1]
    d = ref_stencil_matrix(n)
    hard = np.array([0, 1, 2, n - 2, n - 1, n])
    hard_values = np.concatenate([np.repeat(values[:1], 3, axis=0), np.repeat(values[-1:], 3, axis=0)])
    free = np.setdiff1d(np.arange(n + 1), hard)
    knots = np.array(knot_index[1:-1], dtype=int)
    c = (free[None, :] == knots[:, None]).astype(float)
    d_free, d_hard = d[:, free], d[:, hard]
    lhs = 2.0 * d_free.T @ d_free + w * c.T @ c
    rhs = -2.0 * d_free.T @ (d_hard @ hard_values) + w * c.T @ values[1:-1]
    out = np.empty((n + 1, values.shape[1]))
    out[hard] = hard_values
    out[free] = np.linalg.solve(lhs, rhs)
    return out


def constraint_rms(result) -> np.ndarray:
    p = result.problem
    return np.sqrt(np.mean((result.samples[p.constraint_index] - p.constraint_values) ** 2, axis=0))


def test_soft_matches_the_dense_penalty_solve():
    index = [0, 5, 11, 14, 22]
    rng = np.random.default_rng(4)
    values = rng.uniform(-60, 60, (len(index), 2))
    table = make_table(index, values, 0.1)
    p = Problem.from_knots(table)
    for w in (1e-3, *WEIGHTS):
        got = run("soft", p, soft={"knot_weight": w})
        want = dense_soft(index, values, w)
        np.testing.assert_allclose(got.samples, want, rtol=0, atol=1e-8 * np.abs(values).max())
        np.testing.assert_allclose(discrete_cost(got.samples, 0.1), ref_cost(want, 0.1), rtol=1e-8)
        np.testing.assert_allclose(got.knot_targets, want[index], rtol=0, atol=1e-8 * np.abs(values).max())
        # the objective is minimal: the dense solution's penalty energy is the library's
        inner = np.array(index[1:-1])
        energy = np.sum(ref_stencil(got.samples) ** 2, axis=0) + 0.5 * w * np.sum(
            (got.samples[inner] - values[1:-1]) ** 2, axis=0)
        want_energy = np.sum(ref_stencil(want) ** 2, axis=0) + 0.5 * w * np.sum(
            (want[inner] - values[1:-1]) ** 2, axis=0)
        np.testing.assert_allclose(energy, want_energy, rtol=1e-9)


def soft_sweep(p: Problem, weights=WEIGHTS):
    out = []
    for w in weights:
        r = run("soft", p, soft={"knot_weight": w})
        out.append((r, metrics.score(r)))
    return out


def test_soft_puma_trades_knot_error_for_jerk():
    table = puma()
    p = Problem.from_knots(table)
    exact = run("exact", p).samples
    sweep = soft_sweep(p, (*WEIGHTS, 1e6, 1e8))
    rms = np.array([s.knot_error_rms for _, s in sweep])
    cost = np.array([s.cost for _, s in sweep])
    dist = np.array([np.abs(r.samples - exact).max() for r, _ in sweep])
    assert (np.diff(rms, axis=0) < 0).all(), rms
    assert (np.diff(cost, axis=0) > 0).all(), cost
    assert (np.diff(dist) < 0).all(), dist
    assert (np.diff(np.array([constraint_rms(r) for r, _ in sweep]), axis=0) < 0).all()
    # as w grows the soft solution becomes the exact one
    assert dist[-1] < 1e-5 * np.abs(table.values).max()
    np.testing.assert_allclose(cost[-1], discrete_cost(exact, table.sample_period), rtol=1e-7)
    assert rms[0].min() > 1.0  # at w = 0.01 the knots really are soft
    assert (cost[0] < 0.5 * discrete_cost(exact, table.sample_period)).all()


def test_soft_keeps_the_rest_samples_exact():
    """Only the knots are soft: the arm still starts and stops at rest at the end knots."""
    p = Problem.from_knots(make_table([0, 3, 7], [-5.0, -1.0, 1.0], 0.1))
    sweep = soft_sweep(p, (0.01, 0.1, 1.0, 10.0))
    rms = np.array([s.knot_error_rms[0] for _, s in sweep])
    assert (np.diff(rms) < 0).all(), rms
    for (r, _), w in zip(sweep, (0.01, 0.1, 1.0, 10.0), strict=True):
        ends = r.samples[[0, 1, 2, -3, -2, -1], 0]
        np.testing.assert_array_equal(ends, [-5.0, -5.0, -5.0, 1.0, 1.0, 1.0])
        np.testing.assert_allclose(r.samples, dense_soft([0, 3, 7], np.array([[-5.0], [-1.0], [1.0]]), w),
                                   rtol=0, atol=1e-9)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(banded_tables(max_knots=8))
def test_soft_random_tables_are_monotone_in_the_weight(case):
    """Penalty theory: the jerk rises and the knot errors fall as w grows."""
    index, values, _, h = case
    p = Problem.from_knots(make_table(index, values, h))
    sweep = soft_sweep(p)
    cost = np.array([s.cost for _, s in sweep])
    resid = np.array([s.knot_error_rms for _, s in sweep])
    scale = max(1.0, float(np.abs(values).max()))
    assert (np.diff(cost, axis=0) >= -1e-9 * np.abs(cost[1:]) - 1e-12 * scale**2 / h**5).all(), cost
    assert (np.diff(resid, axis=0) <= 1e-9 * scale).all(), resid
    exact = run("exact", p).samples
    assert (cost <= discrete_cost(exact, h) * (1 + 1e-9) + 1e-12).all()
    dist = [np.abs(r.samples - exact).max() for r, _ in sweep]
    assert dist[-1] <= dist[0] + 1e-9 * scale
    # the knot errors vanish as w grows
    assert sweep[-1][1].knot_error_max.max() <= max(1e-9 * scale, sweep[0][1].knot_error_max.max())
