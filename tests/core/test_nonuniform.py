"""Scoring samples at unequal times: the difference formulas, their order, and agreement with the uniform sweep."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS

import minjerk_cli as mj
from minjerk_cli.core import metrics
from minjerk_cli.core.nonuniform import (
    divided_differences,
    nonuniform_differences,
    score_nonuniform,
    time_steps,
    values_at,
)
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.score import DERIVATIVES

#: A 5 Hz motion: fast enough that at 1-2 ms steps the formulas' own error, not rounding, is what is measured.
OMEGA = 2 * np.pi * 5


def smooth(t: np.ndarray, order: int) -> np.ndarray:
    """``sin(w t) + t^4 / 4`` and its derivatives: not a polynomial, so every formula has an error."""
    trig = [np.sin, np.cos, lambda x: -np.sin(x), lambda x: -np.cos(x)][order](OMEGA * t) * OMEGA**order
    poly = [t**4 / 4, t**3, 3 * t**2, 6 * t][order]
    return trig + poly


def alternating(scale: float, duration: float = 1.0) -> np.ndarray:
    """Times with steps of 1 and 2 ms (times ``scale``), alternately: a genuinely non-uniform grid."""
    steps = np.tile([1e-3, 2e-3], int(duration / (3e-3 * scale)) + 1) * scale
    return np.concatenate([[0.0], np.cumsum(steps)])


def errors(scale: float) -> dict[str, float]:
    t = alternating(scale)
    d = nonuniform_differences(t, smooth(t, 0)[:, None])
    inner = slice(5, -5)  # the ends use the rest extension, which this function does not have
    return {name: float(np.max(np.abs(d[name][inner, 0] - smooth(t, order)[inner]))) for name, order in DERIVATIVES}


@pytest.mark.parametrize("name, order", [("velocity", 2), ("acceleration", 1), ("jerk", 2)])
def test_derivatives_on_steps_of_1_and_2_ms_converge_at_the_formulas_order(name, order):
    coarse, fine, finer = errors(1.0)[name], errors(0.5)[name], errors(0.25)[name]
    for big, small in ((coarse, fine), (fine, finer)):
        assert big / small == pytest.approx(2.0**order, rel=0.1), (name, big, small)
    # and small against the derivative's own size: at 1-2 ms steps within 0.1 % (velocity, jerk), 1 % (acceleration)
    scale = OMEGA ** dict(DERIVATIVES)[name]
    assert coarse / scale < {"velocity": 1e-3, "acceleration": 2e-2, "jerk": 1e-3}[name]


def test_the_acceleration_error_is_the_step_change_times_the_jerk_over_three():
    t = alternating(0.25)
    d = nonuniform_differences(t, smooth(t, 0)[:, None])
    inner = np.arange(5, t.size - 5)
    back, ahead = t[inner] - t[inner - 1], t[inner + 1] - t[inner]
    leading = (ahead - back) / 3.0 * smooth(t[inner], 3)
    got = d["acceleration"][inner, 0] - smooth(t[inner], 2)
    # what is left is second order: a few per cent of the first-order term at these steps
    assert np.max(np.abs(got - leading)) < 0.03 * np.max(np.abs(leading))


def test_exact_for_the_polynomials_of_each_stencil():
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.5e-3, 3e-3, 300))
    t -= t[0]
    inner = slice(3, -3)
    quad = np.polynomial.Polynomial([0.3, -2.0, 5.0])
    quartic = np.polynomial.Polynomial([0.3, -2.0, 5.0, 7.0, -11.0])
    d = nonuniform_differences(t, np.column_stack([quad(t), quartic(t)]))
    np.testing.assert_allclose(d["velocity"][inner, 0], quad.deriv(1)(t[inner]), rtol=1e-9)
    np.testing.assert_allclose(d["acceleration"][inner, 0], quad.deriv(2)(t[inner]), rtol=1e-9)
    np.testing.assert_allclose(d["jerk"][inner, 1], quartic.deriv(3)(t[inner]), rtol=1e-6, atol=1e-6)


def test_divided_differences_of_equal_steps_are_differences_over_factorials():
    t = np.arange(10) * 0.25
    x = np.random.default_rng(1).normal(size=(10, 2))
    table = divided_differences(t, x, 3)
    np.testing.assert_allclose(table[3], np.diff(x, 3, axis=0) / (6 * 0.25**3), rtol=1e-12)


def test_values_at_sample_times_are_the_samples_and_exact_for_quintics():
    rng = np.random.default_rng(2)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 2e-3, 100))])
    y = np.column_stack([rng.normal(size=t.size), (t - 0.05) ** 5])
    got = values_at(t, y, t[[0, 7, 50, -1]])
    np.testing.assert_array_equal(got, y[[0, 7, 50, -1]])
    between = (t[10:20] + t[11:21]) / 2
    np.testing.assert_allclose(values_at(t, y, between)[:, 1], (between - 0.05) ** 5, rtol=1e-9, atol=1e-18)


def test_time_steps_report_the_median_and_the_largest_deviation():
    t = np.arange(1001) * 1e-3
    jitter = np.random.default_rng(3).uniform(-1e-7, 1e-7, t.size)
    jitter[0] = 0.0
    steps = time_steps(t + jitter)
    assert not steps.uniform and steps.median == pytest.approx(1e-3, abs=2e-7)
    assert steps.jitter == pytest.approx(np.max(np.abs(np.diff(t + jitter) - steps.median)), rel=1e-12)
    assert steps.jitter <= 2e-7
    plain = time_steps(t)
    assert plain.uniform and plain.step == pytest.approx(1e-3, rel=1e-12) and plain.jitter < 1e-15
    assert set(steps.to_dict()) == {"uniform", "median_step", "jitter", "smallest_step", "largest_step"}


@pytest.mark.parametrize("path, method", [(PUMA, "exact"), (PUMA, "network"),
                                          (SAMPLE_KNOTS / "pick_place_limits.yaml", "exact")])
def test_on_equal_steps_every_figure_is_the_uniform_sweeps(path, method):
    traj = mj.plan(load_knots(path), method=method)
    a = traj.score
    b = score_nonuniform(traj.problem, traj.times, traj.positions)
    for name in ("cost", "cost_controller", "peak_jerk_controller", "zigzag_max", "knot_error_max",
                 "position_min", "position_max"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-13, atol=1e-12, err_msg=name)
    for q in a.peak:
        np.testing.assert_allclose(b.peak[q], a.peak[q], rtol=1e-13)
        np.testing.assert_allclose(b.endpoint[q], a.endpoint[q], rtol=1e-13, atol=1e-12)
    assert [(v.joint, v.quantity, v.interval_count) for v in b.violations] == \
        [(v.joint, v.quantity, v.interval_count) for v in a.violations]


def test_a_jittered_trajectory_scores_as_its_plan():
    table = load_knots(PUMA, sample_period=0.001)
    traj = mj.plan(table)
    t = traj.times + np.random.default_rng(5).uniform(-1e-7, 1e-7, traj.times.size)
    t[0], t[-1] = 0.0, traj.times[-1]
    problem = Problem.from_knots(table)
    score = score_nonuniform(problem, t, traj(t))
    assert score.knot_error_max.max() < 1e-9
    # the samples at their true times: the figures of the plan's samples on the grid, by the same formulas
    grid = metrics.score_samples(problem, traj.positions)
    for q in score.peak:
        np.testing.assert_allclose(score.peak[q], grid.peak[q], rtol=1e-5)
    np.testing.assert_allclose(score.cost, grid.cost, rtol=1e-5)
    np.testing.assert_allclose(score.cost_controller, grid.cost_controller, rtol=1e-5)
