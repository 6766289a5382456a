"""The quintic's own pieces (banded solve, numpy Horner) against scipy's ``make_interp_spline``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from minjerk_cli.core.piecewise_eval import evaluate
from minjerk_cli.splines.quintic import QuinticSpline


def reference(times, values, start, end):
    return make_interp_spline(times, values, k=5, bc_type=([(1, start[0]), (2, start[1])], [(1, end[0]), (2, end[1])]))


@pytest.mark.parametrize("seed", range(8))
def test_random_tables_match_scipy(seed):
    """Within 1e-12 of the span for spacing within a factor 3, 1e-11 within a factor 60 (boundary states too)."""
    rng = np.random.default_rng(seed)
    n, k = int(rng.integers(2, 40)), int(rng.integers(1, 7))
    low, tol = (0.5, 1e-12) if seed < 4 else (0.05, 1e-11)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(low, 1.5 if seed < 4 else 3.0, n - 1))])  # off any grid
    values = rng.uniform(-90, 90, (n, k))
    rest = np.zeros(k)
    start = (rng.normal(size=k) * 10, rng.normal(size=k) * 10) if seed % 2 else (rest, rest)
    end = (rng.normal(size=k) * 10, rng.normal(size=k) * 10) if seed % 3 else (rest, rest)
    ours = QuinticSpline(times, values, start, end)
    ref = reference(times, values, start, end)
    t = np.union1d(np.linspace(0.0, times[-1], 4001), times)
    span = values.max(axis=0) - values.min(axis=0)
    assert np.all(np.abs(ours(t) - ref(t)) <= tol * span)
    for nu in range(1, 6):  # each derivative against its own size
        size = np.abs(ref(t, nu)).max(axis=0)
        assert np.all(np.abs(ours(t, nu) - ref(t, nu)) <= 10 * tol * size * nu), nu
    # the knots bit for bit, and the lazy BSpline handle is scipy's
    np.testing.assert_array_equal(ours(times), values)
    assert ours.spline.k == 5
    np.testing.assert_allclose(ours.spline(t), ours(t), rtol=0, atol=tol * span.max())


def test_the_runs_and_the_gathered_evaluations_agree_bit_for_bit():
    rng = np.random.default_rng(3)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 9))])
    s = QuinticSpline(times, rng.normal(size=(10, 6)))
    c, x = s.pieces
    t = np.linspace(-0.5, times[-1] + 0.5, 20001)  # sorted and dense: evaluated run by run
    shuffled = rng.permutation(t.size)
    for nu in (0, 1, 3, 5, 6):
        runs = evaluate(c, x, t, nu)
        gathered = evaluate(c, x, t[shuffled], nu)
        np.testing.assert_array_equal(runs[shuffled], gathered)


def test_a_scalar_time_and_an_empty_array():
    s = QuinticSpline(np.array([0.0, 1.0, 3.0]), np.array([[0.0, 1.0], [1.0, 2.0], [0.0, 0.0]]))
    assert s(0.5).shape == (2,)
    assert s(np.array([])).shape == (0, 2)
