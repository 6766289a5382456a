"""The shortest duration at which the limits can be kept, the shape free.

With a method that keeps the limits (the quintic), a duration is feasible
when some trajectory through the knots at the stretched times keeps every
limit for all t (:func:`~minjerk_cli.core.limits_qp.keep_limits` succeeds):
the shape may then saturate a limit over an interval instead of touching it
at one peak, so the duration is at most the min-jerk shape's.  For a motion
at rest at both ends feasibility is monotone in a uniform stretch (a
trajectory that keeps the limits keeps them slowed down), so the shortest
duration is found by bisection over whole numbers of grid steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from minjerk_cli.api.fit import FitResult, duration_step
from minjerk_cli.core.limits_certificate import certify
from minjerk_cli.core.limits_input import InfeasibleLimitsError
from minjerk_cli.core.limits_qp import feasible_stretch
from minjerk_cli.core.retime_limits import MAX_STRETCH
from minjerk_cli.core.snap import end_step
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["fit_kept_duration", "fit_step"]

#: How far below the given duration the search looks (the given times over this factor).
_SHRINK = 1e-6


def fit_step(knots: Knots, periods: list[float] | None = None) -> float:
    """The duration grid of a fit [s]: whole samples (and output periods), every knot on the grid if it was.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> fit_step(mj.Knots(times=[0, 0.3, 0.9], values=[[0.0], [1.0], [0.0]], sample_period=0.1))
    0.3
    """
    h = knots.sample_period
    step = end_step(h, [h, *(periods or [])])
    if knots.on_grid:  # keep every knot on the grid, as the discrete check of the written trajectory needs
        step = math.lcm(round(step / h), round(duration_step(knots) / h)) * h
    return seconds(step)


def _shape_stretch(knots: Knots, bounds: dict, start, end) -> float:
    """The uniform stretch that brings the min-jerk shape within its v/a/j limits (inf past a position limit).

    A stretch by s divides velocity by s, acceleration by s^2 and jerk by s^3; the shape-free optimum needs
    at most this.
    """
    spline = QuinticSpline(knots.times, knots.values, start, end)
    ratio = certify(spline.spline, bounds).ratio
    if (ratio[0] > 1.0 + 1e-12).any():
        return math.inf
    return float(max(ratio[1].max(), np.sqrt(ratio[2].max()), np.cbrt(ratio[3].max())))


def fit_kept_duration(knots: Knots, make_plan: Callable[[Knots], object],
                      periods: list[float] | None = None) -> FitResult:
    """The shortest duration on the grid (and every output grid) at which the plan keeps the limits.

    Parameters
    ----------
    knots : Knots
        With ``limits``; its knot times scale with the duration.
    make_plan : callable
        ``make_plan(knots) -> Trajectory`` keeping the limits; raises
        :class:`~minjerk_cli.core.limits_input.InfeasibleLimitsError` where it cannot.
    periods : list of float, optional
        Output periods the duration must also be a whole number of.

    Returns
    -------
    FitResult
        The duration [s], its plan, the stretch estimate and every duration tried.
    """
    step = fit_step(knots, periods)
    tried: list[dict] = []
    plans: dict[int, object] = {}

    def feasible(n: int) -> bool:
        if n in plans:
            return True
        try:
            plans[n] = make_plan(knots.with_duration(seconds(n * step), anywhere=True))
        except InfeasibleLimitsError as exc:
            tried.append({"duration": seconds(n * step), "feasible": False, "binding": f"{exc.joint} {exc.quantity}"})
            return False
        tried.append({"duration": seconds(n * step), "feasible": True})
        return True

    lim = knots.limits
    if lim is None or not any(getattr(lim, q) is not None and (getattr(lim, q) < float("inf")).any()
                              for q in ("velocity", "acceleration", "jerk")):
        raise InputError(f"{knots.source}: fit_duration: needs a velocity, acceleration or jerk limit (a position "
                         "limit cannot be met by changing the duration)", keyword="fit_duration")
    bounds = {name: getattr(lim, name) for name in ("position_min", "position_max", "velocity", "acceleration", "jerk")}
    start = None if knots.start.at_rest else (knots.start.velocity, knots.start.acceleration)
    end = None if knots.end.at_rest else (knots.end.velocity, knots.end.acceleration)
    shaped = _shape_stretch(knots, bounds, start, end)
    if shaped > 0 and not 1.0 / MAX_STRETCH <= shaped <= MAX_STRETCH:
        raise InputError(f"{knots.source}: limits: keeping them would take {shaped:.3g} times the knots' duration; "
                         "check the limits (their units are the knot table's)", keyword="limits")
    stretch = feasible_stretch(knots.times, knots.values, bounds, start, end, joints=knots.joints)
    if not math.isfinite(stretch):
        stretch = shaped  # beyond the bisection's range: the min-jerk shape's own stretch is feasible
    if not math.isfinite(stretch) or stretch <= 0:
        raise NumericalError(f"{knots.source}: fit_duration: no duration keeps the limits (a knot outside its "
                             "position range, or end states no slower motion can meet)", keyword="fit_duration")
    estimate = stretch * knots.duration
    hi = max(1, math.ceil(estimate / step - 1e-9))
    while not feasible(hi):
        hi *= 2
    if stretch > 1:  # the given duration is too short, and so is every shorter one
        lo = min(hi - 1, math.floor(knots.duration / step + 1e-9))
    else:  # the given times keep the limits: halve until a duration does not
        lo = hi // 2
        while lo > 0 and feasible(lo):
            hi, lo = lo, lo // 2
            if lo * step < _SHRINK * knots.duration:
                lo = 0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return FitResult(duration=seconds(hi * step), plan=plans[hi], estimate=seconds(estimate), tried=tried)
