"""Scoring and gating any trajectory CSV (ours or another planner's) against a knot table.

The core of ``minjerk report`` and ``minjerk check``: the same metrics as
``minjerk plan`` (:mod:`minjerk_cli.core.metrics`), on the CSV's own sample
grid.  A CSV whose time steps are equal (within :data:`STEP_RTOL`) is scored
on that uniform grid exactly as a plan is; one with jitter or uneven steps is
scored at its own times (:mod:`minjerk_cli.core.nonuniform`), with the jitter
in the report.  Only times that do not increase are refused.  With a
dynamics model (a URDF with link inertias) the CSV's torques are computed
from the same derivative estimates as its peaks and limits
(:func:`minjerk_cli.api.torques.torque_score`), so ``check`` can gate them
against the effort limits.  No printing, no CLI imports.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from minjerk_cli.api.torques import torque_score
from minjerk_cli.core import metrics
from minjerk_cli.core.nonuniform import (
    STEP_RTOL,
    TimeSteps,
    nonuniform_differences,
    score_nonuniform,
    time_steps,
    values_at,
)
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.problem import Problem, clean_times
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.model.score import Interval, Violation
from minjerk_cli.model.torques import TorqueScore
from minjerk_cli.model.trajectory import Trajectory

__all__ = ["MIN_STEP_FRACTION", "STEP_RTOL", "TIMESTAMPS", "assess", "check", "check_timestamps", "Criteria", "intervals_text", "nominal_grid",
           "nominal_times", "sample_period", "time_grid", "trajectory_columns"]

#: How far the first and the last time of a CSV with unequal steps may be from 0 and from the
#: knots' end, in median steps: timestamp jitter, not another time base.
END_SLACK = 0.01
#: The smallest step, as a fraction of the median, of a CSV taken at its times as written.
MIN_STEP_FRACTION = 1e-3
#: How :func:`assess` may take the times of a CSV with unequal steps.
TIMESTAMPS = ("as-written", "nominal")
#: Intervals a ``check`` line names before it says how many more the report lists.
CHECK_INTERVALS = 10
DERIVATIVE_SUFFIXES = tuple(f"_{name}" for name, _ in metrics.DERIVATIVES)


def trajectory_columns(columns: tuple[str, ...]) -> list[int]:
    """Indices of the position columns of a trajectory CSV.

    ``plan --derivatives`` writes ``<joint>_velocity``, ``_acceleration`` and
    ``_jerk`` after the joints; those are dropped only when every other
    column has all three (our layout), so a joint that merely ends in
    ``_velocity`` is kept.
    """
    names = set(columns)
    derived = {f"{c}{s}" for c in columns for s in DERIVATIVE_SUFFIXES}
    base = [c for c in columns if c not in derived or not any(c == f"{b}{s}" for b in names
                                                                 for s in DERIVATIVE_SUFFIXES)]
    full = all(f"{b}{s}" in names for b in base for s in DERIVATIVE_SUFFIXES)
    if not full:
        return list(range(len(columns)))
    return [columns.index(b) for b in base]


def time_grid(times: np.ndarray, source: str, as_written: bool = True) -> TimeSteps:
    """The CSV's time steps: uniform, or the median step and the jitter; refuses times that do not increase.

    The times must also start at 0 (within :data:`END_SLACK` of the median
    step when the steps are unequal).  Taken ``as_written``, no two may be
    closer than :data:`MIN_STEP_FRACTION` of the median step: the
    derivatives between such samples are the noise of their values over
    the tiny step.

    Examples
    --------
    >>> import numpy as np
    >>> g = time_grid(np.array([0.0, 0.001, 0.0020001, 0.003]), "t.csv")
    >>> g.uniform, g.step, round(g.jitter, 12)
    (False, 0.001, 1e-07)
    >>> time_grid(np.array([0.0, 0.5, 0.5]), "t.csv")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: t.csv: time: must increase: row 4 has t = 0.5 s after t = 0.5 s
    """
    steps = np.diff(times)
    if not np.all(steps > 0):
        k = int(np.argmax(~(steps > 0)))
        raise InputError.at(source, "time", f"must increase: row {k + 3} has t = {times[k + 1]:.12g} s after "
                                            f"t = {times[k]:.12g} s")
    grid = time_steps(times)
    slack = 1e-9 * max(1.0, abs(times[-1]))
    if not grid.uniform:
        slack = max(slack, END_SLACK * grid.median)
        if as_written and grid.smallest < MIN_STEP_FRACTION * grid.median:
            k = int(np.argmin(steps))
            # the derivatives between such samples are their values' noise over the tiny step
            raise InputError.at(source, "time", f"rows {k + 2} and {k + 3} (t = {times[k]:.12g} s and "
                                                f"{times[k + 1]:.12g} s) are {steps[k]:.3g} s apart, "
                                                f"{steps[k] / grid.median:.2g} of the median step: drop one, or take "
                                                "the samples as evenly spaced (timestamps 'nominal')",
                                keyword="timestamps")
    if abs(times[0]) > slack:
        raise InputError.at(source, "time", f"must start at 0, starts at {times[0]:g}")
    return grid


def sample_period(times: np.ndarray, source: str) -> float:
    """The CSV's step [s]: the uniform step, or the median of unequal ones (see :func:`time_grid`).

    Examples
    --------
    >>> import numpy as np
    >>> sample_period(np.array([0.0, 0.001, 0.003, 0.004]), "t.csv")
    0.001
    """
    return time_grid(times, source).step


def assess(times: np.ndarray, values: np.ndarray, columns: tuple[str, ...], knots_path: str | Path,
           source: str, *, urdf: str | Path | None = None, joint_limits: str | Path | None = None,
           timestamps: str = "as-written") -> Trajectory:
    """Score a sampled trajectory against a knot file.

    Parameters
    ----------
    times : ndarray, shape (K,)
        Sample times [s], increasing from 0: equal steps, or unequal (jitter,
        uneven logging).
    values : ndarray, shape (K, C)
        The CSV's columns (positions, and possibly derivative columns).
    columns : tuple of str, length C
        Their names; every joint of the knot file must be one of them.
    knots_path : path
        The knot table; its knots are placed on the CSV's grid.
    source : str
        Name of the CSV, for messages.
    urdf, joint_limits : path, optional
        Robot descriptions to take joint limits from (see :func:`minjerk_cli.knots.with_robot_limits`).
    timestamps : {"as-written", "nominal"}
        For unequal steps: the samples were taken at the times written
        (scored at those times), or they are evenly spaced and the times
        carry clock noise (scored on the even grid of the mean step, which
        must end within :data:`END_SLACK` of a step of the last time).

    Returns
    -------
    Trajectory
        As :func:`minjerk_cli.plan` returns it (method ``"csv"``), so the
        report has the same fields and figures; its diagnostics hold the
        ``time_grid`` (:meth:`TimeSteps.to_dict` and how the times were taken).
    """
    check_timestamps(timestamps)
    grid = time_grid(times, source, as_written=timestamps == "as-written")
    entry = {**grid.to_dict(), "timestamps": timestamps}
    if grid.uniform:
        return _assess_uniform(values, columns, knots_path, source, grid.step, float(times[-1]), entry,
                               urdf=urdf, joint_limits=joint_limits)
    if timestamps == "as-written":
        return _assess_unequal(times, values, columns, knots_path, source, grid, entry, urdf=urdf,
                               joint_limits=joint_limits)
    h, end = nominal_grid(times, source, "score")
    return _assess_uniform(values, columns, knots_path, source, h, end, entry, urdf=urdf, joint_limits=joint_limits)


def check_timestamps(timestamps: str) -> None:
    """Refuse a ``timestamps`` that is not one of :data:`TIMESTAMPS`."""
    if timestamps not in TIMESTAMPS:
        raise InputError(f"timestamps: expected one of {', '.join(TIMESTAMPS)}, got {timestamps!r}",
                         keyword="timestamps")


def nominal_grid(times: np.ndarray, source: str, what: str = "use") -> tuple[float, float]:
    """The even grid samples with clock noise in their times were taken on: its step and end [s].

    The step is the mean step at 6 significant digits (without the clock's noise); the grid must end
    within :data:`END_SLACK` of a step of the last time, else an InputError (``what`` the samples'
    use, for its message: "score", "resample").

    Examples
    --------
    >>> import numpy as np
    >>> nominal_grid(np.array([0.0, 0.0010000001, 0.0019999998, 0.003]), "t.csv")
    (0.001, 0.003)
    """
    h = float(f"{(times[-1] - times[0]) / (times.size - 1):.6g}")
    end = seconds((times.size - 1) * h)
    if abs(end - times[-1]) > END_SLACK * h:
        raise InputError.at(source, "time", f"{times.size} evenly spaced samples at h = {h:g} s end at {end:g} s, "
                                            f"but the last time is {times[-1]:.12g} s; {what} them at the times "
                                            "as written (timestamps 'as-written')",
                            keyword="timestamps")
    return h, end


def nominal_times(times: np.ndarray, source: str, what: str = "use") -> np.ndarray:
    """``times`` as the even grid of :func:`nominal_grid` when their steps are unequal, else as they are.

    Examples
    --------
    >>> import numpy as np
    >>> nominal_times(np.array([0.0, 0.00101, 0.00199, 0.003]), "t.csv").tolist()
    [0.0, 0.001, 0.002, 0.003]
    """
    if time_grid(times, source, as_written=False).uniform:
        return times
    h, end = nominal_grid(times, source, what)
    return clean_times(np.arange(times.size, dtype=np.float64) * h, end, overwrite=True)


def _assess_uniform(values: np.ndarray, columns: tuple[str, ...], knots_path, source: str, h: float, end: float,
                    entry: dict, **described) -> Trajectory:
    """:func:`assess` on the grid ``0, h, ..., end``: the Eq. (19) sweep, as a plan is scored."""
    table = load_knots(knots_path, sample_period=h, default_duration=end, **described)
    if abs(table.duration - end) > 1e-9 * max(1.0, table.duration):
        raise InputError.at(source, "time", f"ends at {end:g} s but the knots of {knots_path} end at "
                                            f"{table.duration:g} s")
    samples = _joint_samples(values, columns, table, knots_path, source)
    anywhere = not table.on_grid  # knots between samples (another planner's times): errors interpolated
    problem = Problem.from_knots(table, anywhere=anywhere)
    result = Result(solver="csv", problem=problem, samples=samples,
                    diagnostics=Diagnostics(method="scored from a trajectory CSV; derivatives by Eq. (19) differences",
                                            details={"source": source, "time_grid": entry}))
    with np.errstate(over="ignore", invalid="ignore"):
        score = metrics.score(result)
        if anywhere:
            errors = values_at(problem.times, samples, table.times) - problem.values
            score = replace(score, knot_errors=errors, knot_error_rms=np.sqrt(np.mean(errors**2, axis=0)),
                            knot_error_max=np.max(np.abs(errors), axis=0))
    torques = _torques(table, problem.times, samples, lambda: metrics.differences(samples, h))
    return Trajectory(knots=table, method="csv", result=result, known_score=score, config={}, knots_file=str(knots_path),
                      torques=torques)


def _torques(table: Knots, times: np.ndarray, samples: np.ndarray, derivatives) -> TorqueScore | None:
    """The torques at the samples when the table has a dynamics model, from ``derivatives()`` (the limits' estimates)."""
    if table.robot is None:
        return None
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return torque_score(table, times, samples, derivatives())


def _joint_samples(values: np.ndarray, columns: tuple[str, ...], table: Knots, knots_path, source: str) -> np.ndarray:
    """The CSV's columns of the table's joints, in its order; refuses a joint without a column."""
    missing = [j for j in table.joints if j not in columns]
    if missing:
        raise InputError.at(source, "header", f"no column for joint {missing[0]!r} of {knots_path} "
                                              f"(columns: {', '.join(columns)})")
    return np.ascontiguousarray(values[:, [columns.index(j) for j in table.joints]])


def _unequal_knots(knots_path, grid: TimeSteps, end: float, **described) -> Knots:
    """The knot table for a CSV with unequal steps: on the grid of its median step, else of the file's own period."""
    h = float(f"{grid.median:.6g}")  # the nominal rate, without the jitter
    try:
        return load_knots(knots_path, sample_period=h, default_duration=seconds(round(end / h) * h), **described)
    except InputError as first:
        try:  # knots off the median step's grid may be on the period the knot file gives
            return load_knots(knots_path, default_duration=seconds(round(end / h) * h), **described)
        except InputError:
            raise first from None


def _assess_unequal(times: np.ndarray, values: np.ndarray, columns: tuple[str, ...], knots_path, source: str,
                    grid: TimeSteps, entry: dict, **described) -> Trajectory:
    """:func:`assess` of a CSV with unequal steps: figures at the samples' own times."""
    table = _unequal_knots(knots_path, grid, float(times[-1]), **described)
    if abs(table.duration - times[-1]) > END_SLACK * grid.median:
        raise InputError.at(source, "time", f"ends at {times[-1]:.12g} s but the knots of {knots_path} end at "
                                            f"{table.duration:g} s")
    samples = _joint_samples(values, columns, table, knots_path, source)
    after = np.clip(np.searchsorted(times, table.times), 1, times.size - 1)
    nearest = np.where(times[after] - table.times < table.times - times[after - 1], after, after - 1)
    nearest[0], nearest[-1] = 0, times.size - 1
    problem = Problem(knots=table, knot_index=nearest.astype(np.int64), columns=table.values,
                      sample_times=np.array(times, dtype=float))
    method = ("scored from a trajectory CSV with unequal time steps at its own times; derivatives by the "
              "difference formulas of the actual steps (Eq. 19's stencils)")
    result = Result(solver="csv", problem=problem, samples=samples,
                    diagnostics=Diagnostics(method=method, details={"source": source, "time_grid": entry}))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        score = score_nonuniform(problem, times, samples)
    torques = _torques(table, problem.times, samples, lambda: nonuniform_differences(problem.times, samples))
    return Trajectory(knots=table, method="csv", result=result, known_score=score, config={}, knots_file=str(knots_path),
                      torques=torques)


@dataclass(frozen=True)
class Criteria:
    """What ``minjerk check`` requires; ``None`` skips a criterion."""

    max_knot_error: float | None = None
    max_cost: float | None = None
    limits: bool = False
    cost_kind: str = "controller"
    #: |torque| within the effort limits (needs the table's dynamics model).
    effort: bool = False

    def any(self) -> bool:
        return self.max_knot_error is not None or self.max_cost is not None or self.limits or self.effort


#: Which jerk cost ``--max-cost`` gates.
COST_KINDS = ("controller", "paper")


@dataclass(frozen=True)
class Failure:
    """One criterion a trajectory fails.

    Attributes
    ----------
    joint : str
    criterion : {"max_knot_error", "max_cost", "limits", "effort"}
    what : str
        The figure, in words with its value (``"knot error 0.7 deg at knot 3"``).
    bound : float or None
        The criterion's bound (None for a joint or effort limit, which ``what`` names).
    """

    joint: str
    criterion: str
    what: str
    bound: float | None = None


def check(traj: Trajectory, criteria: Criteria, *, urdf: str | Path | None = None) -> list[Failure]:
    """Every failed criterion (empty when all hold), naming the joint and the figure.

    Parameters
    ----------
    traj : Trajectory
        From :func:`assess`.
    criteria : Criteria
    urdf : path, optional
        The robot description ``traj`` was assessed with, named when
        ``criteria.effort`` finds no dynamics model (a URDF without inertias).

    Raises
    ------
    InputError
        Limits asked for a table without any, or effort without a dynamics
        model or without any effort limit.
    NumericalError
        A figure that overflows double precision.
    """
    effort = _effort_failures(traj, urdf) if criteria.effort else []
    score = traj.score
    table = traj.knots
    units = table.units or "units"
    cost = score.cost_controller if criteria.cost_kind == "controller" else score.cost
    for name, figure in (("knot error", score.knot_error_max), ("jerk cost", cost)):
        bad = np.flatnonzero(~np.isfinite(figure))
        if bad.size:
            raise NumericalError(f"{traj.result.diagnostics.details.get('source', table.source)}: the {name} of joint "
                                 f"{table.joints[int(bad[0])]} overflows double precision; the check cannot be "
                                 "decided (rescale the units)")
    label = "controller jerk cost" if criteria.cost_kind == "controller" else "jerk cost (Eq. 20)"
    out = []
    for j, name in enumerate(table.joints):
        if criteria.max_knot_error is not None and score.knot_error_max[j] > criteria.max_knot_error:
            k = int(np.argmax(np.abs(score.knot_errors[:, j])))
            out.append(Failure(name, "max_knot_error", f"knot error {score.knot_error_max[j]:.6g} {units} at knot {k + 1}",
                               criteria.max_knot_error))
        if criteria.max_cost is not None and cost[j] > criteria.max_cost:
            out.append(Failure(name, "max_cost", f"{label} {cost[j]:.6g} {units}^2/s^5", criteria.max_cost))
    if criteria.limits:
        if table.limits is None or not table.limits.any():
            raise InputError.at(table.source, "limits", "checking limits needs joint limits; the knot file sets none")
        for v in score.violations:
            out.append(Failure(v.joint, "limits", f"{v.quantity} {v.peak:.6g} at t = {v.time:g} s breaks the limit "
                                                  f"{v.limit:g}{intervals_text(v)}"))
    return out + effort


def _no_dynamics(table: Knots, urdf: str | Path | None) -> InputError:
    """Effort asked of a table without a dynamics model: which URDF lacks the inertias, or that none was given."""
    named = [str(urdf)] if urdf is not None else sorted(
        {str(s) for joint in (table.limit_sources or {}).values() for s in joint.values()
         if str(s).lower().endswith(".urdf")})
    why = (f"{named[0]} has no <inertial> elements: the inertials are missing" if named else
           "give a URDF with link inertias as urdf (or urdf: in the knot file)")
    return InputError(f"{table.source}: urdf: checking effort needs the arm's dynamics; {why}", keyword="urdf")


def _effort_failures(traj: Trajectory, urdf: str | Path | None) -> list[Failure]:
    """One failure per joint whose |torque| exceeds its effort limit, with every interval over it."""
    table, tq = traj.knots, traj.torques
    if tq is None or table.robot is None:
        raise _no_dynamics(table, urdf)
    robot = table.robot
    if not np.isfinite(tq.effort).any():
        raise InputError.at(robot.source, "effort", "checking effort needs effort limits; no joint of the "
                                                    "robot has <limit effort=...>", keyword="urdf")
    bad = np.flatnonzero(~np.isfinite(tq.torques).all(axis=0))
    if bad.size:
        raise NumericalError(f"{traj.result.diagnostics.details.get('source', table.source)}: the torque of joint "
                             f"{table.joints[int(bad[0])]} overflows double precision; the check cannot be decided")
    out = []
    for j, name in enumerate(table.joints):
        found = [v for v in tq.violations if v.joint == name]
        if not found:
            continue
        worst = max(found, key=lambda v: v.peak)
        unit = "N" if robot.kinds[robot.columns[j]] == "prismatic" else "N m"
        spans = Violation(name, "effort", worst.peak, worst.limit, worst.time, j,
                          tuple(Interval(v.start, v.end, v.peak, v.time) for v in found), len(found))
        out.append(Failure(name, "effort", f"|torque| {worst.peak:.6g} {unit} at t = {worst.time:g} s breaks the "
                                           f"effort limit {worst.limit:g} {unit}{intervals_text(spans)}"))
    return out


def intervals_text(v: Violation) -> str:
    """Where a violation is beyond its limit, for a ``check`` line: ``" over 0.5 to 1.5 s"`` or a list.

    Examples
    --------
    >>> from minjerk_cli.model.score import Interval, Violation
    >>> one = Interval(0.5, 1.5, 86.6, 1.0)
    >>> intervals_text(Violation("base", "velocity", 86.6, 60.0, 1.0, 0, (one,), 1))
    ' over 0.5 to 1.5 s'
    >>> intervals_text(Violation("base", "velocity", 86.6, 60.0, 1.0, 0, (one, Interval(2.3, 3.3, 75.2, 2.8)), 2))
    ' in 2 intervals: 0.5 to 1.5 s (peak 86.6), 2.3 to 3.3 s (peak 75.2)'
    """
    if not v.intervals:
        return ""
    if v.interval_count == 1:
        return f" over {v.intervals[0].start:g} to {v.intervals[0].end:g} s"
    shown = ", ".join(f"{i.start:g} to {i.end:g} s (peak {i.peak:.6g})" for i in v.intervals[:CHECK_INTERVALS])
    more = v.interval_count - min(len(v.intervals), CHECK_INTERVALS)
    return f" in {v.interval_count} intervals: {shown}" + (f" and {more} more (the report lists them)" if more else "")
