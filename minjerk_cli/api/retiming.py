"""Choosing the knot times: least jerk at the same duration, or the shortest within the limits.

Orchestration only: the optimizer is :func:`minjerk_cli.core.retime.retime`,
the grid snapping :mod:`minjerk_cli.core.snap`, the baseline the duration fit
of the min-jerk shape (:func:`minjerk_cli.api.fit.min_jerk_fit`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from minjerk_cli.api.fit import min_jerk_fit
from minjerk_cli.core.bounded import bands
from minjerk_cli.core.limits_kept import KEEP_MARGIN
from minjerk_cli.core.limits_retime import shortest_time
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.core.retime import check_objective
from minjerk_cli.core.retime import retime as optimize
from minjerk_cli.core.retime_limits import _grid_ratio
from minjerk_cli.core.snap import end_step, snap_feasible, snap_to_grid
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.trajectory import RetimeInfo
from minjerk_cli.model.validate import number
from minjerk_cli.solvers.quintic import banded_knot_values
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["FREE_SHAPE_MAX_KNOTS", "SHAPES", "retime", "retime_with_info"]

#: Most knots for which ``"time"`` searches with the shape free unless told otherwise: that search makes
#: feasibility solves of the whole table for every duration it tries, so its cost grows as the square of
#: the knots, where the min-jerk shape's timing grows about linearly (docs/performance.md, section 9).
FREE_SHAPE_MAX_KNOTS = 16


def retime(knots: Knots, objective: str = "jerk", weight: float | None = None, *,
           check_period: float | None = None, shape: str | None = None) -> Knots:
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
    shape : {"free", "min-jerk"}, optional
        For ``"time"``: ``"free"`` gives the shortest times at which some trajectory keeps the limits for
        all t (:func:`~minjerk_cli.core.limits_retime.shortest_time`; plan them with the limits kept);
        ``"min-jerk"`` the shortest at which the min-jerk shape keeps them.  The default is ``"free"``
        up to :data:`FREE_SHAPE_MAX_KNOTS` knots and ``"min-jerk"`` beyond, with a note on the table.
        The other objectives keep the min-jerk shape.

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
    return retime_with_info(knots, objective, weight, check_period, shape)[0]


#: What ``shape=`` may say.
SHAPES = ("free", "min-jerk")


def retime_with_info(knots: Knots, objective: str, weight: float | None, check_period: float | None,
                     shape: str | None = None) -> tuple[Knots, RetimeInfo]:
    """:func:`retime`, and how the times were chosen (for the report)."""
    if shape is not None and shape not in SHAPES:
        raise InputError(f"shape: expected one of {', '.join(SHAPES)}, got {shape!r}", keyword="retime_shape")
    if shape == "free" and objective != "time":
        raise InputError(f"shape: 'free' is for retime='time' (the shortest duration); {objective!r} keeps the "
                         "min-jerk shape", keyword="retime_shape")
    shaped, info = _min_jerk_shaped(knots, objective, weight, check_period)
    if objective != "time" or shape == "min-jerk":
        return shaped, info
    if shape is None and knots.n_knots > FREE_SHAPE_MAX_KNOTS:
        note = (f"{knots.source}: retime: {knots.n_knots} knots are timed for the min-jerk shape; the search with "
                f"the shape free, whose cost grows as the square of the knots, is the default up to "
                f"{FREE_SHAPE_MAX_KNOTS} (shape='free', --retime-shape free, asks for it)")
        return replace(shaped, notes=shaped.notes + (note,)), info
    return _shape_free(knots, check_period, info)


def _shape_free(knots: Knots, check_period: float | None, shaped: RetimeInfo) -> tuple[Knots, RetimeInfo]:
    """The shortest knot times at which the limits can be kept, the shape free, beside the min-jerk shape's."""
    lim = knots.limits
    bounds = {"position_min": lim.position_min, "position_max": lim.position_max}
    bounds.update({q: getattr(lim, q) * (1.0 - KEEP_MARGIN) for q in ("velocity", "acceleration", "jerk")})
    lower = upper = None
    if knots.tolerance is not None and knots.n_knots > 2:
        raise InputError(f"{knots.source}: retime: the shortest times with the shape free are for exact knots; "
                         "with tolerance bands use shape='min-jerk' (--retime-shape min-jerk)", keyword="retime_shape")
    unit = end_step(knots.sample_period, [knots.sample_period] + ([] if check_period is None else [check_period]))
    try:
        found = shortest_time(knots.times, knots.values, bounds, lower, upper, sample_period=unit,
                              joints=knots.joints, starts=(shaped.times,))
    except (InputError, NumericalError) as exc:
        if str(exc).startswith(knots.source):
            raise
        raise type(exc)(f"{knots.source}: {exc}", keyword=exc.keyword or "retime") from None
    table = knots.with_times(np.array([seconds(t) for t in found.times]))
    cost = float(found.kept.cost.sum())
    info = replace(shaped, times=table.times, duration=table.duration, jerk_cost=cost, optimum_duration=found.duration,
                   optimum_jerk_cost=cost, iterations=int(found.evaluations), seconds=shaped.seconds + found.seconds,
                   shape="free", shaped_duration=shaped.duration, refine=int(found.refine))
    return table, info


def _min_jerk_shaped(knots: Knots, objective: str, weight: float | None, check_period: float | None
                     ) -> tuple[Knots, RetimeInfo]:
    """The knot times for the min-jerk shape (the quintic through the knots), and how they were chosen."""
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
    # the baseline is what --fit-duration gives the min-jerk shape on the same grids
    baseline = _fitted_baseline(knots, check_period) if limited else None
    try:
        # the limits are met on the controller's grid, and on the output grid when there is one
        outcome = optimize(knots.times, knots.values, objective, weight=weight, check_period=h,
                           baseline=None if baseline is None else baseline.times, **limits)
    except (InputError, NumericalError) as exc:
        if str(exc).startswith(knots.source):
            raise
        raise type(exc)(f"{knots.source}: {exc}", keyword=exc.keyword or "retime") from None
    if objective == "jerk":
        times = snap_to_grid(outcome.times, h)
    else:
        times = _on_the_grids(knots, outcome, [h] if check_period is None else [h, float(check_period)], baseline)
    table = knots.with_times(times)
    cost = float(continuous_cost(QuinticSpline(table.times, knots.values)).sum())
    base_duration = float(outcome.baseline_duration) if baseline is None else baseline.duration
    info = RetimeInfo(objective=objective, weight=weight, times=table.times, duration=table.duration,
                      baseline_duration=base_duration, jerk_cost=cost,
                      baseline_jerk_cost=float(outcome.baseline_jerk_cost), optimum_duration=float(outcome.duration),
                      optimum_jerk_cost=float(outcome.jerk_cost), iterations=int(outcome.iterations),
                      seconds=float(outcome.seconds))
    return table, info


def _fitted_baseline(knots: Knots, check_period: float | None) -> Knots | None:
    """The table at the duration ``--fit-duration --limits report-only`` gives (None where that fit fails).

    A fit refused (a position limit no duration meets, a table off the
    grid) leaves the optimizer's own baseline: the given times scaled onto
    the limits, off the grid.
    """
    try:
        return min_jerk_fit(knots, check_period).plan.knots
    except (InputError, NumericalError):
        return None


def _on_the_grids(knots: Knots, outcome, periods: list[float], baseline: Knots | None) -> np.ndarray:
    """The optimum on the sample grids and within the limits, the bands' trajectory too; never past the baseline."""
    times = snap_feasible(knots, outcome, periods)
    if knots.tolerance is not None and knots.n_knots > 2:
        times = _within_limits_in_bands(knots, outcome, times, periods)
    if baseline is not None and times[-1] - times[0] >= baseline.duration:
        # the fit of the uniform stretch is on the grid and meets the limits: no longer than it
        return np.asarray(baseline.times, dtype=float)
    return times


#: Stretches allowed to bring the trajectory planned in the tolerance bands within the limits.
_BAND_ROUNDS = 20


def _within_limits_in_bands(knots: Knots, outcome, times: np.ndarray, periods: list[float]) -> np.ndarray:
    """Times, stretched until the quintic with its knots chosen in the bands meets the limits.

    With tolerance bands the plan is not the spline through the knot values
    the times were chosen for: each interior knot moves inside its band to
    lower the jerk (the quintic and tolerance methods), and the peaks move
    with it.  Its limits are checked at the snapped times; while it breaks
    one, the optimum is stretched by the ratio and snapped again.
    """
    inverse = _inverse_limits(knots)
    lower, upper = bands(Problem.from_knots(knots, anywhere=True))
    for _ in range(_BAND_ROUNDS):
        values, _status = banded_knot_values(times, knots.values, lower, upper)
        ratio = max(_grid_ratio(np.diff(times), float(times[0]), values, inverse, p) for p in periods)
        if ratio <= 1.0:
            return times
        stretched = replace(outcome, times=outcome.times[0] + (outcome.times - outcome.times[0]) * ratio,
                            duration=outcome.duration * ratio)
        times = snap_feasible(knots, stretched, periods)
        outcome = stretched
    raise NumericalError(f"{knots.source}: retime: the trajectory in the tolerance bands still breaks a limit "
                         f"after {_BAND_ROUNDS} stretches", keyword="retime")


def _inverse_limits(knots: Knots) -> np.ndarray:
    """1/limit per order (velocity, acceleration, jerk) and joint, 0 where there is none (3, J)."""
    lim = knots.limits
    out = np.zeros((3, knots.n_joints))
    for row, name in enumerate(("velocity", "acceleration", "jerk")):
        bound = np.asarray(getattr(lim, name), dtype=float)
        out[row] = np.where(np.isfinite(bound), 1.0 / bound, 0.0)
    return out
