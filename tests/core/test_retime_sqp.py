"""The shortest knot times within the limits: the Hermite spline, its exact derivatives, the QP and the SQP.

References are independent of the modules: the spline is scipy's
``make_interp_spline``, derivatives are central differences, the quadratic
programs are checked by their optimality conditions, and the optimizer
against the durations the previous implementation (SLSQP with differenced
gradients) found on the benchmark tables.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from minjerk_cli.core.retime import retime
from minjerk_cli.core.retime_candidates import Candidates
from minjerk_cli.core.retime_hermite import HermiteSpline
from minjerk_cli.core.retime_limits import _exact_ratio
from minjerk_cli.core.retime_qp import BandedRows, solve_qp
from minjerk_cli.core.retime_sqp import GRADIENT_BAND, _optimize_time

VELOCITY = np.array([150.0, 150, 150, 300, 300, 300])
LIMITS = {"velocity": VELOCITY, "acceleration": 2 * VELOCITY, "jerk": 10 * VELOCITY}
INVERSE = np.stack([1.0 / LIMITS[q] for q in ("velocity", "acceleration", "jerk")])
PUMA = np.array([
    [10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
    [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
    [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20],
], dtype=float)
#: Durations found before the sparse optimizer, by SLSQP with all constraints and differenced Jacobians
#: (bench/bench_retime.py: the PUMA table over 35 s, and 20 knots uniform in [-90, 90] deg, seed 0).
PREVIOUS_TIME = {"puma": 6.290913986237731, "random": 24.24489669904576}
PREVIOUS_TIME_JERK = {"puma": 8.404881213763778, "random": 27.85228657535927}


def walk(n_knots: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.uniform(-40, 40, (n_knots, 6)), axis=0)


def reference_pieces(durations, values) -> np.ndarray:
    times = np.concatenate([[0.0], np.cumsum(durations)])
    zero = np.zeros(values.shape[1])
    spline = make_interp_spline(times, values, k=5, bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))
    derivs = np.stack([spline(times[:-1], m) for m in range(6)], axis=-1)
    return derivs / np.array([1.0, 1.0, 2.0, 6.0, 24.0, 120.0])


@pytest.mark.parametrize("n", [1, 2, 3, 8, 40])
def test_hermite_spline_is_scipys_c4_quintic(n):
    rng = np.random.default_rng(n)
    durations = rng.uniform(0.3, 3.0, n)
    values = rng.uniform(-90, 90, (n + 1, 3))
    got = HermiteSpline(durations, values).pieces
    want = reference_pieces(durations, values)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())


def test_state_sensitivity_and_its_adjoint_are_the_derivatives():
    rng = np.random.default_rng(1)
    n = 11
    durations = rng.uniform(0.5, 3.0, n)
    values = rng.uniform(-90, 90, (n + 1, 2))
    spline = HermiteSpline(durations, values)
    dv, da = spline.state_sensitivity()
    step = 1e-6
    for m in (0, 5, n - 1):
        up, down = durations.copy(), durations.copy()
        up[m] += step
        down[m] -= step
        hi, lo = HermiteSpline(up, values), HermiteSpline(down, values)
        np.testing.assert_allclose(dv[:, :, m], (hi.velocity - lo.velocity) / (2 * step), rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(da[:, :, m], (hi.acceleration - lo.acceleration) / (2 * step), rtol=1e-6,
                                   atol=1e-6)
    # the adjoint is the transpose of the forward map
    gv, ga, gh = rng.normal(size=(n + 1, 2)), rng.normal(size=(n + 1, 2)), rng.normal(size=n)
    want = gh + np.einsum("ij,ijm->m", gv, dv) + np.einsum("ij,ijm->m", ga, da)
    np.testing.assert_allclose(spline.pull_back(gv, ga, gh), want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    # along a set of directions it is the same map
    directions = rng.normal(size=(n, 3))
    dv3, da3 = spline.state_sensitivity(directions)
    np.testing.assert_allclose(dv3, dv @ directions, atol=1e-9 * np.abs(dv).max())


def test_candidate_gradients_match_central_differences():
    rng = np.random.default_rng(2)
    n = 9
    durations = rng.uniform(0.5, 2.0, n)
    values = walk(n + 1, 2)
    candidates = Candidates(HermiteSpline(durations, values), INVERSE)
    # the peaks: where a limit can bind (the gradient at a root holds the root's place fixed)
    index = np.flatnonzero(~candidates.repeat & (candidates.ratio > 0.3 * candidates.ratio.max()))
    spline = candidates.spline
    got = candidates.jacobian(index, spline.state_sensitivity())
    step = 1e-6
    for m in range(n):
        up, down = durations.copy(), durations.copy()
        up[m] *= 1 + step
        down[m] *= 1 - step
        diff = (Candidates(HermiteSpline(up, values), INVERSE).ratio[index]
                - Candidates(HermiteSpline(down, values), INVERSE).ratio[index]) / (2 * step * durations[m])
        np.testing.assert_allclose(got[:, m], diff, rtol=1e-5, atol=1e-7 * np.abs(got).max())
    # the candidates' largest ratio is the exact peak of the spline
    times = np.concatenate([[0.0], np.cumsum(durations)])
    assert candidates.ratio.max() == pytest.approx(_exact_ratio(durations, 0.0, values, INVERSE), rel=1e-12)
    assert np.all(np.diff(times) > 0)


def test_quadratic_program_meets_its_optimality_conditions():
    rng = np.random.default_rng(3)
    n, m = 30, 80
    a = rng.normal(size=(n, n))
    hess = a @ a.T / n + np.eye(n)
    g = rng.normal(size=n)
    # rows banded around a centre, as the limit constraints are
    half = 4
    centre = rng.integers(0, n, m)
    values = rng.normal(size=(m, 2 * half + 1))
    cols = centre[:, None] + np.arange(-half, half + 1)[None, :]
    values[(cols < 0) | (cols >= n)] = 0.0
    rows = BandedRows(values, centre, n)
    dense = rows.dense()
    upper = rng.uniform(0.0, 0.5, m)
    lo, hi = np.full(n, -0.3), np.full(n, 0.4)
    out = solve_qp(hess, g, rows, upper, lo, hi)
    p, z = out.p, out.z
    np.testing.assert_allclose(rows.times(p), dense @ p, atol=1e-12)
    np.testing.assert_allclose(rows.transpose_times(z), dense.T @ z, atol=1e-12)
    assert np.all(dense @ p <= upper + 1e-9) and np.all(p >= lo - 1e-9) and np.all(p <= hi + 1e-9)
    assert np.all(z >= -1e-12)
    # complementarity, and stationarity with the bounds' multipliers read off the residual
    assert np.max(z * (upper - dense @ p)) < 1e-8
    residual = hess @ p + g + dense.T @ z
    free = (p > lo + 1e-7) & (p < hi - 1e-7)
    np.testing.assert_allclose(residual[free], 0.0, atol=1e-7)
    assert np.all(residual[np.isclose(p, hi, atol=1e-7)] <= 1e-7)
    assert np.all(residual[np.isclose(p, lo, atol=1e-7)] >= -1e-7)


def bench_tables():
    rng = np.random.default_rng(0)
    return {"puma": (np.linspace(0.0, 35.0, 8), PUMA), "random": (np.linspace(0.0, 40.0, 20),
                                                                    rng.uniform(-90.0, 90.0, (20, 6)))}


@pytest.mark.parametrize("name", ["puma", "random"])
def test_shortest_times_are_the_previous_optimizers(name):
    """The same optimum as SLSQP with differenced gradients found, to 1e-9 in the duration (it was 1e-13)."""
    times, values = bench_tables()[name]
    fast = retime(times, values, "time", **LIMITS)
    assert fast.duration == pytest.approx(PREVIOUS_TIME[name], rel=1e-9)
    assert _exact_ratio(np.diff(fast.times), 0.0, values, INVERSE) <= 1.0 + 1e-12
    mixed = retime(times, values, "time-jerk", weight=0.9, **LIMITS)
    assert mixed.duration == pytest.approx(PREVIOUS_TIME_JERK[name], rel=1e-6)


@pytest.mark.slow
def test_shortest_times_are_a_local_optimum_beyond_the_gradient_band():
    """More knots than the gradients' band: no perturbation of the times, scaled back onto the limits, is shorter."""
    n_knots = 2 * GRADIENT_BAND + 20
    values = walk(n_knots, 4)
    inverse = np.stack([np.full(6, 1 / 120.0), np.full(6, 1 / 250.0), np.full(6, 1 / 1200.0)])
    start = np.full(n_knots - 1, 2.0)
    start *= _exact_ratio(start, 0.0, values, inverse)
    durations, iterations = _optimize_time(start, values, inverse)
    assert iterations < 40
    total = float(np.sum(durations)) * _exact_ratio(durations, 0.0, values, inverse)
    assert total < float(np.sum(start))
    rng = np.random.default_rng(5)
    for size in (1e-2, 1e-3):
        for _ in range(10):
            trial = durations * np.exp(size * rng.normal(size=durations.size))
            assert float(np.sum(trial)) * _exact_ratio(trial, 0.0, values, inverse) >= total * (1 - 1e-9)


def test_shortest_times_keep_the_limits_exactly():
    values = walk(30, 6)
    times = np.arange(30) * 2.0
    out = retime(times, values, "time", velocity=[120.0] * 6, acceleration=[250.0] * 6, jerk=[1200.0] * 6)
    inverse = np.stack([np.full(6, 1 / 120.0), np.full(6, 1 / 250.0), np.full(6, 1 / 1200.0)])
    ratio = _exact_ratio(np.diff(out.times), 0.0, values, inverse)
    assert 1.0 - 1e-9 <= ratio <= 1.0 and out.duration < out.baseline_duration
    assert math.isfinite(out.jerk_cost)
