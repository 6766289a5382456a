"""The shortest duration on the h grid that meets the joint limits.

A limit is a position range and largest |velocity|, |acceleration| and
|jerk| per joint (``limits:`` in the knot file); violations are found by
:func:`minjerk_cli.metrics.violations`.  No printing, no CLI imports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import reduce

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.knots import Knots, seconds
from minjerk_cli.metrics import SCALING

#: Largest number of re-plans a duration fit may make.
MAX_FIT_PLANS = 60


def duration_step(knots: Knots) -> float:
    """The smallest change of T that keeps every knot (scaled with T) on the ``h`` grid [s]."""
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
    step = duration_step(knots)
    tried: list[dict] = []

    def duration(k: int) -> float:
        return seconds(k * step)  # 33 * 0.4 is 13.200000000000001

    cache: dict[int, tuple[object, list]] = {}

    def attempt(k: int):
        if k not in cache:
            if len(cache) >= MAX_FIT_PLANS:
                raise InputError(f"{knots.source}: fit_duration: no duration found after {MAX_FIT_PLANS} plans",
                                 keyword="fit_duration")
            try:
                table = knots.with_duration(duration(k))
            except InputError:  # too short for the grid (knots closer than 3 samples)
                cache[k] = (None, [{"quantity": "grid", "duration": duration(k)}])
                tried.append({"duration": duration(k), "violations": None})
                return cache[k]
            plan = make_plan(table)
            # with an output period the written trajectory must meet the limits too
            bad = plan.violations
            tried.append({"duration": duration(k), "violations": len(bad)})
            cache[k] = (plan, bad)
        return cache[k]

    k0 = max(1, int(round(knots.duration / step)))
    plan0, bad0 = attempt(k0)
    position = [v for v in bad0 if v.quantity == "position"]
    if position:
        v = position[0]
        raise InputError.at(knots.source, f"limits.{v.joint}.position",
                            f"the plan reaches {v.peak:g} beyond {v.limit:g} at t = {v.time:g} s; "
                            "a position limit cannot be met by changing the duration")
    def scale_needed(bad: list) -> float:
        """Duration factor the T^-k scaling predicts for a plan's violations (1 when none scale)."""
        out = 1.0
        for v in bad:
            if v.quantity in SCALING:
                out = max(out, (v.peak / v.limit) ** (1.0 / SCALING[v.quantity]))
        return out

    ratio = scale_needed(bad0) if bad0 else 0.0
    if not bad0:
        # already feasible: shrink by the margin of the tightest limit
        score = plan0.score
        lim = knots.limits
        for q, power in SCALING.items():
            bound = getattr(lim, q)
            ok = np.isfinite(bound)
            if ok.any():
                ratio = max(ratio, float(np.max((score.peak[q][ok] / bound[ok]) ** (1.0 / power))))
    estimate = knots.duration * ratio if ratio > 0 else knots.duration
    k = max(1, int(math.ceil(estimate / step - 1e-9)))
    while attempt(k)[1]:
        # re-estimate from the new plan rather than stepping one grid step at a time
        k = max(k + 1, int(math.ceil(k * scale_needed(attempt(k)[1]) - 1e-9)))
    while k > 1 and not attempt(k - 1)[1]:
        k -= 1
    if k > 1:
        attempt(k - 1)  # recorded: one step shorter breaks a limit
    return FitResult(duration=duration(k), plan=attempt(k)[0], estimate=estimate, tried=tried)
