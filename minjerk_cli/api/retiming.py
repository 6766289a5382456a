"""Choosing the knot times: least jerk at the same duration, or the shortest within the limits.

Orchestration only: the optimizer is :func:`minjerk_cli.core.retime.retime`,
the grid snapping :mod:`minjerk_cli.core.snap`.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.core.retime import check_objective
from minjerk_cli.core.retime import retime as optimize
from minjerk_cli.core.snap import snap_feasible, snap_to_grid
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.trajectory import RetimeInfo
from minjerk_cli.model.validate import number
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["retime", "retime_with_info"]


def retime(knots: Knots, objective: str = "jerk", weight: float | None = None, *,
           check_period: float | None = None) -> Knots:
    """The same knots at chosen times: least jerk at the same duration, or the shortest within the limits.

    Parameters
    ----------
    knots : Knots
        The knot order and values are kept; for ``"time"`` and
        ``"time-jerk"`` its velocity, acceleration and jerk limits are used.
    objective : {"jerk", "time", "time-jerk"}
        ``"jerk"``: keep T, minimize the quintic's summed jerk cost over the
        interior times.  ``"time"``: the shortest duration at which every
        joint keeps its limits on the check grid.  ``"time-jerk"``: minimize
        ``weight T/T0 + (1 - weight) J/J0`` within the limits, normalised by
        the given times scaled onto the limits (T0, J0).
    weight : float in [0, 1], optional
        Only, and required, for ``"time-jerk"``.
    check_period : float, optional
        The grid the limits are met on (default the table's sample period).

    Returns
    -------
    Knots
        The same table at the new times, on the h grid.

    Raises
    ------
    InputError
        Unknown objective, a misplaced weight, missing limits, start or end states.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> k = mj.load_knots("sample_knots/puma560.yaml")
    >>> calm = mj.retime(k, "jerk")
    >>> calm.duration, bool(mj.plan(calm).score.cost_continuous.sum() < mj.plan(k).score.cost_continuous.sum())
    (35.0, True)
    """
    return retime_with_info(knots, objective, weight, check_period)[0]


def retime_with_info(knots: Knots, objective: str, weight: float | None, check_period: float | None
                     ) -> tuple[Knots, RetimeInfo]:
    """:func:`retime`, and how the times were chosen (for the report)."""
    weight = check_objective(objective, weight)
    if check_period is not None:
        check_period = number(check_period, knots.source, "check_period", positive=True, keyword="check_period")
    if not knots.at_rest:
        raise InputError(f"{knots.source}: retime: choosing knot times is for rest-to-rest motions; this table "
                         "has start or end states", keyword="retime")
    h = knots.sample_period
    lim = knots.limits
    limited = objective in ("time", "time-jerk")
    if limited and (lim is None or not (np.isfinite(lim.velocity).any() or np.isfinite(lim.acceleration).any()
                                        or np.isfinite(lim.jerk).any())):
        raise InputError.at(knots.source, "limits", f"retime {objective!r} needs velocity, acceleration or jerk "
                            "limits (in the knot file, a URDF or a joint_limits.yaml)", keyword="retime")
    limits = {} if lim is None else {"velocity": lim.velocity, "acceleration": lim.acceleration, "jerk": lim.jerk}
    # the limits are met on the controller's grid, and on the output grid when there is one
    try:
        outcome = optimize(knots.times, knots.values, objective, weight=weight, check_period=h, **limits)
    except (InputError, NumericalError) as exc:
        if str(exc).startswith(knots.source):
            raise
        raise type(exc)(f"{knots.source}: {exc}", keyword=exc.keyword or "retime") from None
    if objective == "jerk":
        times = snap_to_grid(outcome.times, h)
    else:
        times = snap_feasible(knots, outcome, [h] if check_period is None else [h, float(check_period)])
    table = knots.with_times(times)
    cost = float(continuous_cost(QuinticSpline(table.times, knots.values)).sum())
    info = RetimeInfo(objective=objective, weight=weight, times=table.times, duration=table.duration,
                      baseline_duration=float(outcome.baseline_duration), jerk_cost=cost,
                      baseline_jerk_cost=float(outcome.baseline_jerk_cost), optimum_duration=float(outcome.duration),
                      optimum_jerk_cost=float(outcome.jerk_cost), iterations=int(outcome.iterations),
                      seconds=float(outcome.seconds))
    return table, info
