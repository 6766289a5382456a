"""The exact solver against independent computations built from the problem's definition."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS, make_problem, mp_reference, ref_cost, ref_fixed, ref_kkt, ref_stencil
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import make_interp_spline

from minjerk_cli.errors import InputError
from minjerk_cli.io.config import defaults
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.solvers import exact, get_solver


def solve(problem: Problem, method: str = "auto") -> np.ndarray:
    config = defaults()
    config["exact"]["method"] = method
    result = exact.solve(problem, config)
    assert result.solver == "exact"
    assert result.samples.shape == (problem.n + 1, problem.n_joints)
    assert np.isfinite(result.samples).all()
    return result.samples


def assert_constraints(samples, knot_index, values, tol=1e-9):
    index, fixed = ref_fixed(knot_index, values)
    scale = max(1.0, float(np.abs(values).max()))
    np.testing.assert_allclose(samples[index], fixed, rtol=0, atol=tol * scale)


def rel_error(a, b, values) -> float:
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(values).max())))


#: knot sample indices of small cases: no free sample (N = 5, M = 3 everywhere),
#: one free sample, the tightest spacings, unequal intervals, a long two-knot move
SMALL_CASES = [
    [0, 5],
    [0, 6],
    [0, 7],
    [0, 3, 6],
    [0, 3, 6, 9, 12],
    [0, 3, 7, 30, 33, 60],
    [0, 10, 20, 30, 40, 50, 60, 70],
    [0, 4, 40, 44, 47, 90],
    [0, 100, 103, 200],
    [0, 50, 100, 150, 200],
    [0, 200],
]


# ---------------------------------------------------------------------------
# constraints and the KKT solution


@pytest.mark.parametrize("index", SMALL_CASES, ids=lambda i: "-".join(map(str, i)))
def test_matches_dense_kkt_and_meets_constraints(index):
    rng = np.random.default_rng(len(index) * 1000 + index[-1])
    values = rng.uniform(-180, 180, (len(index), 3))
    p = make_problem(index, values)
    got = solve(p)
    assert_constraints(got, index, values)
    want = ref_kkt(index, values)
    assert rel_error(got, want, values) < 1e-9


@pytest.mark.parametrize("name", ["puma560.yaml", "unequal_spacing.yaml", "rest_to_rest.yaml", "arm7_1khz.yaml"])
def test_sample_tables_meet_every_constraint(name):
    table = load_knots(SAMPLE_KNOTS / name)
    p = Problem.from_knots(table)
    config = defaults()
    result = exact.solve(p, config)
    assert_constraints(result.samples, table.knot_index, table.values)
    # the residual before the fixed samples are snapped is reported, and small
    assert result.info["constraint_residual_max"] < 1e-9 * max(1.0, float(np.abs(table.values).max()))
    json.dumps(result.info)
    assert get_solver("exact").solve is exact.solve


def test_no_feasible_perturbation_lowers_the_cost():
    table = load_knots(SAMPLE_KNOTS / "unequal_spacing.yaml", sample_period=0.05)
    p = Problem.from_knots(table)
    theta = solve(p)
    base_ref = ref_cost(theta, p.h)
    base = discrete_cost(theta, p.h)
    np.testing.assert_allclose(base, base_ref, rtol=1e-12)
    s_theta = ref_stencil(theta)
    rng = np.random.default_rng(7)
    free = p.free_index
    for trial in range(40):
        delta = np.zeros_like(theta)
        scale = 10.0 ** rng.uniform(-6, 1)
        if trial % 2:  # smooth, low-frequency directions are the least curved ones
            k = rng.integers(1, 4)
            delta[free] = scale * np.sin(np.pi * k * free / p.n)[:, None] * rng.normal(size=theta.shape[1])
        else:
            delta[free] = scale * rng.normal(size=(free.size, theta.shape[1]))
        s_delta = ref_stencil(delta)
        for sign in (1.0, -1.0):
            # f(theta + d) - f(theta), without cancellation: 2 S(theta).S(d) + |S(d)|^2
            change = np.sum(2 * sign * s_theta * s_delta + s_delta**2, axis=0)
            first_order = np.abs(np.sum(2 * s_theta * s_delta, axis=0))
            second_order = np.sum(s_delta**2, axis=0)
            assert (change > 0).all(), (trial, sign, change)
            assert (first_order <= 1e-6 * second_order + 1e-9 * np.sqrt(second_order)).all()
        bigger = theta + delta * (1.0 / scale)
        assert (discrete_cost(bigger, p.h) >= base).all()


def test_linear_in_the_knot_values_and_reversible():
    index = [0, 7, 19, 25, 40]
    rng = np.random.default_rng(3)
    v1 = rng.uniform(-90, 90, (5, 1))
    v2 = rng.uniform(-90, 90, (5, 1))
    both = make_problem(index, np.hstack([v1, v2, 2.0 * v1 - 3.0 * v2]))
    got = solve(both)
    np.testing.assert_allclose(got[:, 2], 2.0 * got[:, 0] - 3.0 * got[:, 1], atol=1e-9)
    flat = solve(make_problem(index, np.full((5, 1), 42.0)))
    np.testing.assert_allclose(flat, 42.0, rtol=0, atol=1e-10)
    # time reversal: knots mirrored in time give the mirrored trajectory
    mirrored = solve(make_problem([40 - k for k in index[::-1]], v1[::-1]))
    np.testing.assert_allclose(mirrored[::-1, 0], got[:, 0], atol=1e-9)


# ---------------------------------------------------------------------------
# random tables


@st.composite
def knot_tables(draw):
    n_knots = draw(st.integers(2, 8))
    if n_knots == 2:
        gaps = [draw(st.integers(5, 60))]
    else:
        gaps = draw(st.lists(st.integers(3, 25), min_size=n_knots - 1, max_size=n_knots - 1))
    index = [0, *np.cumsum(gaps).tolist()]
    joints = draw(st.integers(1, 3))
    value = st.floats(-720.0, 720.0, allow_nan=False, allow_infinity=False)
    values = draw(st.lists(st.lists(value, min_size=joints, max_size=joints), min_size=n_knots, max_size=n_knots))
    h = draw(st.sampled_from([0.5, 0.1, 0.01, 0.002, 0.001]))
    return index, np.array(values), h


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(knot_tables())
def test_random_tables_match_kkt(case):
    index, values, h = case
    p = make_problem(index, values, h)
    np.testing.assert_array_equal(p.knot_index, index)
    got = solve(p)
    assert_constraints(got, index, values)
    assert rel_error(got, ref_kkt(index, values), values) < 1e-9


# ---------------------------------------------------------------------------
# fine grids: against a 40+ digit sample-basis solve


PUMA_PERIODS = (0.5, 0.05, 0.01, 0.001)


@pytest.fixture(scope="module")
def puma_exact():
    """h -> (table, exact samples), computed once per module."""
    cache = {}

    def get(h: float):
        if h not in cache:
            table = load_knots(PUMA, sample_period=h)
            cache[h] = (table, solve(Problem.from_knots(table)))
        return cache[h]

    return get


@pytest.fixture(scope="module")
def puma_reference():
    """h -> high-precision samples (mpmath banded LDL^T), computed once per module."""
    cache = {}

    def get(h: float):
        if h not in cache:
            table = load_knots(PUMA, sample_period=h)
            cache[h] = mp_reference(table.knot_index, table.values)
        return cache[h]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("h", PUMA_PERIODS)
def test_puma_matches_high_precision_reference(h, puma_exact, puma_reference):
    table, got = puma_exact(h)
    m = int(np.diff(table.knot_index)[0])
    assert m == round(0.5 * 10 / h)
    want = puma_reference(h)
    worst = np.abs(got - want).max(axis=0)
    assert (worst < 1e-6).all(), f"h = {h}: worst error per joint {worst} deg"


def test_high_precision_reference_matches_kkt():
    """The mpmath reference itself agrees with the dense KKT solve on small grids."""
    rng = np.random.default_rng(11)
    for index in ([0, 5], [0, 3, 6], [0, 4, 40, 44, 47, 90], [0, 100, 103, 200]):
        values = rng.uniform(-100, 100, (len(index), 2))
        assert rel_error(mp_reference(index, values), ref_kkt(index, values), values) < 1e-12


def quintic_spline(table):
    """The C^4 quintic interpolant with zero end velocity and acceleration (scipy, not the library)."""
    zero = np.zeros(table.n_joints)
    ends = [(1, zero), (2, zero)]
    return make_interp_spline(table.times, table.values, k=5, bc_type=(ends, ends))


def test_fine_grids_approach_the_quintic_spline(puma_exact):
    worst = {}
    for h in (0.05, 0.01, 0.001):
        table, samples = puma_exact(h)
        times = np.arange(samples.shape[0]) * h
        worst[h] = np.abs(samples - quintic_spline(table)(times)).max(axis=0)
    assert (worst[0.001] < 0.02).all(), worst[0.001]
    assert worst[0.001][2] == pytest.approx(0.009, abs=0.002)  # joint 3, the largest
    assert (worst[0.01] < worst[0.05]).all() and (worst[0.001] < worst[0.01]).all(), worst
    # the difference is first order in h
    ratio = worst[0.01] / worst[0.001]
    assert ((ratio > 7) & (ratio < 13)).all(), ratio


# ---------------------------------------------------------------------------
# exact.method


@pytest.mark.parametrize("index", [[0, 10, 20, 30, 40, 50, 60, 70], [0, 20, 40], [0, 3, 23, 26, 30], [0, 5], [0, 12]])
def test_banded_method_agrees_where_allowed(index):
    rng = np.random.default_rng(index[-1])
    values = rng.uniform(-200, 200, (len(index), 2))
    p = make_problem(index, values)
    auto = solve(p, "auto")
    np.testing.assert_allclose(solve(p, "piecewise"), auto, rtol=0, atol=1e-9 * np.abs(values).max())
    # every interval within M = 20 and no long even run: auto is the sample-basis solve
    np.testing.assert_array_equal(solve(p, "banded"), auto)


def span_error(a, b, values) -> float:
    return float(np.abs(a - b).max() / np.ptp(values, axis=0).max())


#: (knot sample indices, what auto must use): within M = 20 and held on both parities -> the sample
#: basis; M = 21, or an even run longer than BANDED_MAX_PARITY_GAP -> the piecewise factorization
RULE_CASES = [
    (np.arange(0, 400, 20), "banded"),
    (np.cumsum([0, 3, 20, 7, 20, 19, 4, 20]), "banded"),
    (np.arange(0, 60_001, 19), "banded"),  # odd M: knots alternate parity
    (np.array([0, 21, 40]), "piecewise"),
    (np.arange(0, 60_001, 20), "piecewise"),  # even M: the odd samples are held only at the ends
    (np.concatenate([np.arange(0, 30_001, 20), 30_019 + np.arange(0, 30_001, 20)]), "banded"),  # one odd M
]


@pytest.mark.slow
@pytest.mark.parametrize("index, chosen", RULE_CASES, ids=lambda c: f"{len(c)}-knots" if hasattr(c, "size") else c)
def test_auto_rule_is_the_accurate_choice(index, chosen):
    """The rule of docs/exact_solver.md, checked against both solves: auto is the one it names, and that one is
    the accurate one (the sample basis within 1e-10 of the span of the piecewise factorization)."""
    values = np.random.default_rng(index.size).uniform(-90, 90, (index.size, 2))
    p = make_problem(index, values, 0.001)
    assert exact.uses_sample_basis(p) == (chosen == "banded")
    auto = solve(p, "auto")
    piecewise = solve(p, "piecewise")
    if chosen == "piecewise":
        np.testing.assert_array_equal(auto, piecewise)
        return
    banded = solve(p, "banded")
    np.testing.assert_array_equal(auto, banded)
    assert span_error(banded, piecewise, values) < 1e-10


@pytest.mark.slow
def test_sample_basis_loses_accuracy_on_a_long_even_run():
    """Why the rule looks at parity: with every interval even, the sample-basis error grows with the run
    (the zig-zag on the odd samples is held only at the ends), while with odd intervals it does not."""
    errors = {}
    for m in (19, 20):
        index = np.arange(0, 200_001, m)
        values = np.random.default_rng(5).uniform(-90, 90, (index.size, 1))
        p = make_problem(index, values, 0.001)
        errors[m] = span_error(solve(p, "banded"), solve(p, "piecewise"), values)
    assert errors[19] < 1e-11 and errors[20] > 10 * errors[19], errors


def test_banded_method_agrees_on_puma(puma_exact):
    table, auto = puma_exact(0.5)
    np.testing.assert_allclose(solve(Problem.from_knots(table), "banded"), auto, rtol=0, atol=1e-8)


@pytest.mark.parametrize("index, m", [([0, 21], 21), ([0, 10, 31, 40], 21), ([0, 100, 200], 100)])
def test_banded_method_refused_beyond_m20(index, m):
    p = make_problem(index, np.arange(len(index), dtype=float))
    with pytest.raises(InputError, match=rf"exact\.method: 'banded' .* up to 20 samples .* M = {m};"):
        solve(p, "banded")


def test_banded_method_refused_on_fine_puma():
    p = Problem.from_knots(load_knots(PUMA, sample_period=0.05))
    with pytest.raises(InputError, match=r"exact\.method.*M = 100"):
        solve(p, "banded")
