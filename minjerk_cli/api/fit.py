"""The shortest duration on the h grid that meets the joint limits.

A limit is a position range and largest |velocity|, |acceleration| and
|jerk| per joint (``limits:`` in the knot file); violations are found by
:func:`minjerk_cli.core.metrics.violations`.  No printing, no CLI imports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import reduce

import numpy as np

from minjerk_cli.core import metrics
from minjerk_cli.core.resample import output_times, resample
from minjerk_cli.core.retime_limits import MAX_STRETCH
from minjerk_cli.errors import InputError
from minjerk_cli.io.config import defaults
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.score import SCALING, Violation
from minjerk_cli.solvers import get_solver

__all__ = ["FitResult", "MAX_FIT_PLANS", "MIN_JERK_METHOD", "duration_step", "fit_duration", "min_jerk_fit"]

#: The method whose shape :func:`min_jerk_fit` stretches: the continuous minimum-jerk optimum.
MIN_JERK_METHOD = "quintic"

#: Largest number of re-plans a duration fit may make.
MAX_FIT_PLANS = 60


def duration_step(knots: Knots) -> float:
    """The smallest change of T that keeps every knot (scaled with T) on the ``h`` grid [s].

    Knots already off the grid (the splines take them anywhere) need only the end on it: one sample.
    """
    if not knots.on_grid:
        return knots.sample_period
    index = [int(i) for i in knots.knot_index]
    g = reduce(math.gcd, index[1:], index[-1])
    return (index[-1] // g) * knots.sample_period


@dataclass(eq=False)
class FitResult:
    """Outcome of :func:`fit_duration`."""

    duration: float
    plan: object
    estimate: float
    tried: list[dict]


def fit_duration(knots: Knots, make_plan: Callable[[Knots], object]) -> FitResult:
    """The shortest duration on the grid for which the plan meets every limit.

    Parameters
    ----------
    knots : Knots
        With ``limits``; its knot times scale with the duration.
    make_plan : callable
        ``make_plan(knots) -> Trajectory`` (the caller's method and config).

    Returns
    -------
    FitResult
        The duration [s], its plan (which meets every limit), the scaling
        estimate and every duration tried with its violation count.

    Notes
    -----
    A shape fixed in normalized time has v ~ 1/T, a ~ 1/T^2, j ~ 1/T^3, so
    the first guess is ``T * max (peak / limit)^(1/k)`` over joints and
    quantities.  The discrete optimum's shape changes a little with the
    number of samples, so the guess is re-planned (re-estimated while it
    still breaks a limit, then stepped down one grid step at a time) until it
    meets every limit and one step shorter does not.
    Position limits do not scale with T and are refused if violated.
    """
    if knots.limits is None or not knots.limits.any():
        raise InputError.at(knots.source, "limits", "fitting the duration needs joint limits", keyword="fit_duration")
    fitter = _Fitter(knots, make_plan)
    plan0, bad0 = fitter.attempt(max(1, int(round(knots.duration / fitter.step))))
    position = [v for v in bad0 if v.quantity == "position"]
    if position:
        v = position[0]
        raise InputError.at(knots.source, f"limits.{v.joint}.position",
                            f"the plan reaches {v.peak:g} beyond {v.limit:g} at t = {v.time:g} s; "
                            "a position limit cannot be met by changing the duration")
    ratio = _scale_needed(bad0) if bad0 else _margin(plan0, knots)
    if ratio > 0 and not 1.0 / MAX_STRETCH <= ratio <= MAX_STRETCH:
        raise InputError.at(knots.source, "limits", f"keeping them would take {ratio:.3g} times the knots' duration; "
                            "check the limits and their units against the knot values", keyword="fit_duration")
    estimate = knots.duration * ratio if ratio > 0 else knots.duration
    k = max(1, int(math.ceil(estimate / fitter.step - 1e-9)))
    while fitter.attempt(k)[1]:
        # re-estimate from the new plan rather than stepping one grid step at a time
        k = max(k + 1, int(math.ceil(k * _scale_needed(fitter.attempt(k)[1]) - 1e-9)))
    while k > 1 and not fitter.attempt(k - 1)[1]:
        k -= 1
    if k > 1:
        fitter.attempt(k - 1)  # recorded: one step shorter breaks a limit
    return FitResult(duration=fitter.duration(k), plan=fitter.attempt(k)[0], estimate=estimate, tried=fitter.tried)


class _Fitter:
    """The plans of a duration fit, by whole number of duration steps, each made once."""

    def __init__(self, knots: Knots, make_plan: Callable[[Knots], object]):
        self.knots, self.make_plan = knots, make_plan
        self.step = duration_step(knots)
        self.tried: list[dict] = []
        self.cache: dict[int, tuple[object, list]] = {}

    def duration(self, k: int) -> float:
        return seconds(k * self.step)  # 33 * 0.4 is 13.200000000000001

    def attempt(self, k: int) -> tuple[object, list]:
        """The plan at ``k`` steps and the limits it breaks (a grid too coarse for it breaks "grid")."""
        if k in self.cache:
            return self.cache[k]
        if len(self.cache) >= MAX_FIT_PLANS:
            raise InputError(f"{self.knots.source}: fit_duration: no duration found after {MAX_FIT_PLANS} plans",
                             keyword="fit_duration")
        try:
            table = self.knots.with_duration(self.duration(k), anywhere=not self.knots.on_grid)
        except InputError:  # too short for the grid (knots closer than 3 samples)
            self.cache[k] = (None, [Violation("-", "grid", math.nan, math.nan, self.duration(k), -1)])
            self.tried.append({"duration": self.duration(k), "violations": None})
            return self.cache[k]
        plan = self.make_plan(table)
        # with an output period the written trajectory must meet the limits too
        bad = plan.violations
        self.tried.append({"duration": self.duration(k), "violations": len(bad)})
        self.cache[k] = (plan, bad)
        return self.cache[k]


def _scale_needed(bad: list) -> float:
    """Duration factor the T^-k scaling predicts for a plan's violations (a grid too coarse: one more step)."""
    out = 1.0
    for v in bad:
        if v.quantity in SCALING and v.limit > 0 and np.isfinite(v.peak / v.limit):
            out = max(out, (v.peak / v.limit) ** (1.0 / SCALING[v.quantity]))
    return out


def _margin(plan, knots: Knots) -> float:
    """For a plan that keeps its limits: the duration factor that would make its tightest limit bind."""
    ratio = 0.0
    score, lim = plan.score, knots.limits
    for q, power in SCALING.items():
        bound = getattr(lim, q)
        ok = np.isfinite(bound)
        if ok.any():
            ratio = max(ratio, float(np.max((score.peak[q][ok] / bound[ok]) ** (1.0 / power))))
    return ratio


def min_jerk_fit(knots: Knots, output_period: float | None = None) -> FitResult:
    """:func:`fit_duration` of the min-jerk shape: the quintic with the limits reported, not kept.

    What ``minjerk plan FILE --fit-duration --limits report-only`` gives
    (with the default method; and ``output_period`` as ``--output-period``):
    the given knot times stretched by one factor, to the shortest duration on
    the grid at which the quintic through them breaks no limit.  This is the
    baseline :func:`minjerk_cli.api.retiming.retime` compares its times with.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> min_jerk_fit(mj.load_knots("sample_knots/pick_place_limits.yaml")).duration
    12.8
    """
    config = defaults()
    config["limits"]["mode"] = "report-only"
    return fit_duration(knots, lambda table: _MinJerkPlan(table, config, output_period))


class _MinJerkPlan:
    """What :func:`fit_duration` reads of a plan (violations, peaks), for the quintic as the planner makes it."""

    def __init__(self, table: Knots, config: dict, output_period: float | None):
        self.knots = table
        problem = Problem.from_knots(table, anywhere=True)
        result = get_solver(MIN_JERK_METHOD)(problem, config)
        derivatives = metrics.continuous_derivatives(result.continuous, problem.times)
        self.score = metrics.score(result, derivatives)
        self.violations = list(self.score.violations)
        if output_period is None:
            return
        try:
            output_times(0.0, table.duration, output_period, "output_period")
        except InputError:  # a duration the period does not divide: the fit moves on
            self.violations.append(Violation("-", "grid", float("nan"), output_period, table.duration, -1))
            return
        out = resample(problem.times, result.samples, output_period, result.continuous, MIN_JERK_METHOD,
                       option="output_period", rest=table.at_rest)
        self.violations += metrics.violations(out.times, out.samples, out.derivatives, table.limits, table.joints)
