"""Scoring and gating any trajectory CSV (ours or another planner's) against a knot table.

The core of ``minjerk report`` and ``minjerk check``: the same metrics as
``minjerk plan`` (:mod:`minjerk_cli.metrics`), on the CSV's own sample grid.
No printing, no CLI imports.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from minjerk_cli.core import metrics
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.model.trajectory import Trajectory

__all__ = ["assess", "check", "Criteria", "sample_period", "trajectory_columns"]

#: Relative tolerance on the CSV's time steps being equal.
STEP_RTOL = 1e-6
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


def sample_period(times: np.ndarray, source: str) -> float:
    """The CSV's uniform step [s]; refuses a grid that does not start at 0 or is not uniform."""
    if abs(times[0]) > 1e-9 * max(1.0, abs(times[-1])):
        raise InputError.at(source, "time", f"must start at 0, starts at {times[0]:g}")
    steps = np.diff(times)
    if not np.all(steps > 0):
        k = int(np.argmax(~(steps > 0)))
        raise InputError.at(source, "time", f"must increase: row {k + 3} has t = {times[k + 1]:g} s after "
                                            f"t = {times[k]:g} s")
    h = (times[-1] - times[0]) / (times.size - 1)
    if not (h > 0) or np.max(np.abs(steps - h)) > STEP_RTOL * h:
        k = int(np.argmax(np.abs(steps - h)))
        raise InputError.at(source, "time", f"needs a uniform sample grid; step {k + 1} is {steps[k]:g} s "
                                            f"but the mean step is {h:g} s")
    return float(h)


def assess(times: np.ndarray, values: np.ndarray, columns: tuple[str, ...], knots_path: str | Path,
           source: str, *, urdf: str | Path | None = None, joint_limits: str | Path | None = None) -> Trajectory:
    """Score a sampled trajectory against a knot file.

    Parameters
    ----------
    times : ndarray, shape (K,)
        Sample times [s], uniform from 0.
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

    Returns
    -------
    Trajectory
        As :func:`minjerk_cli.plan` returns it (method ``"csv"``), so the
        report has the same fields and figures.
    """
    h = sample_period(times, source)
    table = load_knots(knots_path, sample_period=h, default_duration=float(times[-1]), urdf=urdf,
                       joint_limits=joint_limits)
    if abs(table.duration - times[-1]) > 1e-9 * max(1.0, table.duration):
        raise InputError.at(source, "time", f"ends at {times[-1]:g} s but the knots of {knots_path} end at "
                                            f"{table.duration:g} s")
    missing = [j for j in table.joints if j not in columns]
    if missing:
        raise InputError.at(source, "header", f"no column for joint {missing[0]!r} of {knots_path} "
                                              f"(columns: {', '.join(columns)})")
    samples = np.ascontiguousarray(values[:, [columns.index(j) for j in table.joints]])
    problem = Problem.from_knots(table)
    result = Result(solver="csv", problem=problem, samples=samples,
                    diagnostics=Diagnostics(method="scored from a trajectory CSV; derivatives by Eq. (19) differences",
                                            details={"source": source}))
    with np.errstate(over="ignore", invalid="ignore"):
        score = metrics.score(result)
    return Trajectory(knots=table, method="csv", result=result, score=score, config={}, knots_file=str(knots_path))


@dataclass(frozen=True)
class Criteria:
    """What ``minjerk check`` requires; ``None`` skips a criterion."""

    max_knot_error: float | None = None
    max_cost: float | None = None
    limits: bool = False
    cost_kind: str = "controller"

    def any(self) -> bool:
        return self.max_knot_error is not None or self.max_cost is not None or self.limits


#: Which jerk cost ``--max-cost`` gates.
COST_KINDS = ("controller", "paper")


@dataclass(frozen=True)
class Failure:
    """One criterion a trajectory fails.

    Attributes
    ----------
    joint : str
    criterion : {"max_knot_error", "max_cost", "limits"}
    what : str
        The figure, in words with its value (``"knot error 0.7 deg at knot 3"``).
    bound : float or None
        The criterion's bound (None for a joint limit, which ``what`` names).
    """

    joint: str
    criterion: str
    what: str
    bound: float | None = None


def check(traj: Trajectory, criteria: Criteria) -> list[Failure]:
    """Every failed criterion (empty when all hold), naming the joint and the figure."""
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
                                                  f"{v.limit:g}"))
    return out
