"""The planning entry point: knots and options in, a :class:`~minjerk_cli.model.trajectory.Trajectory` out.

:func:`plan` validates every argument first, applies the host-resource
policy (a problem larger than this process may allocate is refused before
anything is allocated) and runs the method; the result's score is made when
it is first read (``traj.score``), so a caller that wants only the samples
does not pay for it.  Writing and
reporting a trajectory are the serializers' work (:mod:`minjerk_cli.output`).
No printing, no command-line imports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.api.fit import FitResult
from minjerk_cli.api.fit import fit_duration as fit
from minjerk_cli.api.fit_kept import fit_kept_duration, fit_step
from minjerk_cli.api.retiming import retime_with_info
from minjerk_cli.api.torques import effort_fit, torque_score
from minjerk_cli.core import metrics
from minjerk_cli.core.linalg import all_finite
from minjerk_cli.core.resample import output_times, resample
from minjerk_cli.core.snap import end_step, snap_nearest
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io import config as config_module
from minjerk_cli.model.grid import GRID_RTOL, seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.score import Score, Violation
from minjerk_cli.model.trajectory import FitInfo, SnapInfo, Trajectory
from minjerk_cli.model.validate import number
from minjerk_cli.resources import WORKING_ARRAYS, available_memory
from minjerk_cli.solvers import get_solver, methods_with, require

__all__ = ["DEFAULT_METHOD", "plan"]

#: The method a robot should get unless it asks for another: the continuous optimum.
DEFAULT_METHOD = "quintic"


#: Working memory below which no problem is refused [bytes]: less than the interpreter and numpy
#: already hold, so asking the system what is left (three files read) would cost more than the plan.
_ALWAYS_ROOM = 4 << 20


def _check_memory(knots: Knots, columns: int) -> None:
    """Refuse a problem this process cannot hold, before allocating it."""
    n_samples = int(knots.nearest_index[-1]) + 1
    need = n_samples * columns * 8 * WORKING_ARRAYS
    if need <= _ALWAYS_ROOM:
        return
    have = available_memory()
    if need > 0.8 * have:
        h_ok = knots.sample_period * need / (0.8 * have)
        single = columns == knots.n_joints
        remedy = (f"use h >= {h_ok:.3g} s (and resample to the controller rate if needed)" if single else
                  f"plan at most {max(1, int(0.8 * have // (n_samples * knots.n_joints * 8 * WORKING_ARRAYS))):,} "
                  "tables at once")
        raise NumericalError(
            f"{knots.source}: sample_period: h = {knots.sample_period:g} s gives {n_samples:,} samples x "
            f"{columns} {'joints' if single else 'columns'}, about {need / 2**30:.1f} GiB of working memory, "
            f"but this process can use {have / 2**30:.1f} GiB; {remedy}"
        )


def _batch_values(knots: Knots, values: Any) -> np.ndarray | None:
    """``values`` as (B, L, J), validated against the table."""
    if values is None:
        return None
    try:
        arr = np.asarray(values)
        if arr.dtype.kind not in "fiub":
            raise TypeError
    except (TypeError, ValueError):
        raise InputError(f"values: expected real numbers of shape (B, {knots.n_knots}, {knots.n_joints}), got "
                         f"{type(values).__name__}" + (f" of {np.asarray(values, dtype=object).dtype}"
                                                       if hasattr(values, "__len__") else ""),
                         keyword="values") from None
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != knots.values.shape:
        raise InputError(f"values: expected shape (B, {knots.n_knots}, {knots.n_joints}) (tables on the knots' "
                         f"times), got {arr.shape}", keyword="values")
    if arr.shape[0] < 1:
        raise InputError("values: an empty batch", keyword="values")
    _check_memory(knots, arr.shape[0] * knots.n_joints)  # before any check as large as the batch
    arr = arr.astype(float, copy=False)
    bad = ~np.isfinite(arr)
    if bad.any():
        b, i, j = np.argwhere(bad)[0]
        raise InputError(f"values[{b}][{i}][{j}]: expected a finite number, got {float(arr[b, i, j])!r}",
                         keyword="values")
    return arr


def _solve(knots: Knots, method: str, config: dict, values: np.ndarray | None,
           progress: Callable | None, knots_file: str | None) -> Trajectory:
    spec = get_solver(method)
    anywhere = spec.capabilities.continuous
    if not anywhere and not knots.on_grid:
        _refuse_off_grid(knots, method)
    problem = Problem.from_knots(knots, values, anywhere=anywhere)
    _check_memory(knots, problem.n_joints)
    result = spec(problem, config, progress=progress)
    if not all_finite(result.samples):
        raise NumericalError(f"{knots.source}: the {method} method produced non-finite samples "
                             "(values too large for double precision?)")
    torques = None
    if knots.robot is not None:
        if values is not None:
            raise InputError("values: a batch is planned without torques; plan the tables one at a time",
                             keyword="values")
        torques = torque_score(knots, problem.times, result.samples,
                               None if result.continuous is not None else _differences(result), result.continuous)
    return Trajectory(knots=knots, method=method, result=result, make_score=lambda: _score(result), known_derivatives=None,
                      config=config, knots_file=knots_file, batch=None if values is None else values.shape[0],
                      make_derivatives=lambda: _differences(result), continuous_methods=tuple(methods_with("continuous")),
                      torques=torques)


def _score(result) -> Score:
    """The plan's score, made when first read: a caller that wants only the samples does not pay for it."""
    with np.errstate(over="ignore", invalid="ignore"):
        # no derivative arrays are made here: a continuous form's peaks come from its pieces, and the
        # differences of a discrete result the score computes tile by tile itself, bit for bit as the
        # trajectory's derivatives will be when first asked for
        score = metrics.score(result)
    if not result.problem.knots.on_grid:
        score = _knot_errors_at_times(score, result)
    return score


def _refuse_off_grid(knots: Knots, method: str) -> None:
    """The discrete methods need every knot on a sample: say which is not and what would do."""
    h = knots.sample_period
    ratio = knots.times / h
    off = np.abs(ratio - np.rint(ratio)) > GRID_RTOL * np.maximum(1.0, np.abs(ratio))
    anywhere = ", ".join(methods_with("continuous"))
    if not off.any():  # on the grid, but closer than the discrete problem allows
        try:
            _ = knots.knot_index  # raises the grid's own message
        except InputError as exc:
            raise InputError(f"{exc}; {anywhere} take any spacing", keyword="method") from None
    j = int(np.argmax(off))
    raise InputError(f"{knots.source}: times[{j}]: knot {j + 1} at t = {knots.times[j]:.9g} s is not on the h = {h:g} s "
                     f"grid (nearest samples {seconds(np.floor(ratio[j]) * h):g}, {seconds(np.ceil(ratio[j]) * h):g}); "
                     f"the {method} method needs knots on it (snap_times moves them; {anywhere} take any time)",
                     keyword="snap_times")


def _knot_errors_at_times(score, result):
    """Knot errors of a continuous form measured at the knot times themselves (off the sample grid)."""
    problem = result.problem
    errors = np.asarray(result.continuous(problem.knots.times, 0)) - problem.values
    return replace(score, knot_errors=errors, knot_error_rms=np.sqrt(np.mean(errors**2, axis=0)),
                   knot_error_max=np.max(np.abs(errors), axis=0))


def _differences(result) -> dict[str, np.ndarray]:
    """The trajectory's derivatives at its samples: the continuous form's, else Eq. (19)'s differences."""
    with np.errstate(over="ignore", invalid="ignore"):
        if result.continuous is not None:
            return metrics.continuous_derivatives(result.continuous, result.problem.times)
        return metrics.differences(result.samples, result.problem.h)


#: How many whole numbers of output periods either side of the duration are tried for a hint.
_HINT_SEARCH = 20000


def _check_output_period(knots: Knots, period: float) -> None:
    """Refuse an output period the duration is not a whole number of, suggesting durations that work."""
    try:
        output_times(0.0, knots.duration, period, "output_period")
    except InputError as exc:
        count = knots.duration / period if np.isfinite(period) and period > 0 else None
        if count is None or not np.isfinite(count):
            raise

        def works(k: int) -> bool:
            try:
                knots.with_duration(k * period)
                return True
            except InputError:
                return False

        base = int(np.floor(count))
        below = next((k for k in range(base, max(0, base - _HINT_SEARCH), -1) if k >= 1 and works(k)), None)
        above = next((k for k in range(base + 1, base + 1 + _HINT_SEARCH) if works(k)), None)
        found = [f"{float(f'{k * period:.12g}'):g} s" for k in (below, above) if k is not None]
        if not found:
            raise
        raise InputError(f"{knots.source}: output_period {period:g}: the duration {knots.duration:g} s is {count:.6g} periods, not a "
                         f"whole number; durations that keep the knots on the h = {knots.sample_period:g} s grid and "
                         f"are whole numbers of periods: {' or '.join(found)}", keyword="output_period") from exc


def _attach_output(traj: Trajectory, period: float, *, fitting: bool) -> None:
    """The trajectory on the grid ``0, p, ..., T`` and its limit violations."""
    table = traj.knots
    try:
        output_times(0.0, table.duration, period, "output_period")
    except InputError:
        if not fitting:
            raise
        # a duration the period does not divide: the fit moves on
        traj.output_violations = [Violation("-", "grid", float("nan"), period, table.duration, -1)]
        return
    out = resample(traj.times, traj.result.samples, period, traj.result.continuous, traj.method, option="output_period",
                   rest=table.at_rest)
    traj.output = out
    traj.output_violations = metrics.violations(out.times, out.samples, out.derivatives, table.limits,
                                                table.joints)


def plan(knots: Knots, method: str = DEFAULT_METHOD, *, values: Any = None, config: dict | str | Path | None = None,
         knot_tolerance: float | None = None, output_period: float | None = None, fit_duration: bool = False,
         retime: str | None = None, weight: float | None = None, progress: Callable[..., None] | None = None,
         knots_file: str | None = None, snap_times: bool = False, limits: str | None = None,
         retime_shape: str | None = None, **options: Any) -> Trajectory:
    """Plan a minimum-jerk trajectory through ``knots``.

    Parameters
    ----------
    knots : Knots
        From :class:`~minjerk_cli.Knots` or :func:`~minjerk_cli.load_knots`.
    method : str
        ``quintic`` (default: the continuous optimum), ``exact``, ``network``, ``trig``, ``tolerance``, ``soft``.
    values : array_like, shape (B, L, J), optional
        Many tables on the knots' times, in one factorization: ``positions`` (B, N+1, J), ``traj[b]``.
    config : dict, path or None
        A configuration (``configs/default.yaml`` schema) the options apply over.
    knot_tolerance : float, optional
        A +- band [units] on every interior knot (replaces the table's);
        only for methods that use bands.
    output_period : float, optional
        Also give the trajectory on the grid ``0, p, ..., T`` [s].
    fit_duration : bool
        Plan with the shortest duration on the h grid that meets the limits (one factor on every knot time).
    retime : {"jerk", "time", "time-jerk"}, optional
        Choose the knot times first (:func:`~minjerk_cli.api.retiming.retime`); ``weight`` is the time
        weight of ``"time-jerk"``; ``retime_shape`` ``"free"`` (the default where the limits are kept, up to
        :data:`~minjerk_cli.api.retiming.FREE_SHAPE_MAX_KNOTS` knots) or ``"min-jerk"`` for ``"time"``.
    progress : callable, optional
        Called by methods that report progress (the network) with keywords.
    knots_file : str, optional
        Recorded in the report.
    snap_times : bool
        Move every knot to its nearest sample first (``traj.snapped``).
    limits : {"keep", "report-only"}, optional
        Keep the table's joint limits for all t (default where the method can: the quintic), or plan and
        report violations; sets ``limits.mode`` of the config.
    **options
        Configuration keys as keywords: ``step=0.001``, ``restarts=3``,
        ``network_tolerance=1e-8``, ``exact_method="banded"`` (see
        :func:`minjerk_cli.io.config.option_names`).

    Returns
    -------
    Trajectory

    Raises
    ------
    InputError
        Bad arguments or options (one line naming them); a method that cannot honour the table.
    NumericalError
        Divergence, lost accuracy, too large a problem; limits no trajectory at these times can keep.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> knots = mj.load_knots("sample_knots/puma560.yaml")
    >>> traj = mj.plan(knots, method="exact")
    >>> traj.positions.shape, float(traj.score.knot_error_max.max()) < 1e-9
    ((71, 6), True)
    """
    cfg = _with_limits_mode(config_module.from_options(config, options), limits)
    knots = _checked_table(knots, method, knot_tolerance, cfg["limits"]["mode"])
    knots, snapped = _snapped(knots) if snap_times else (knots, None)
    batch = _batch_values(knots, values)
    output_period = _check_timing(knots, batch is not None, output_period, fit_duration, retime, weight)
    knots, retimed = _retimed(knots, method, cfg, retime, weight, output_period, retime_shape)
    if output_period is not None and not fit_duration:
        _check_output_period(knots, output_period)  # a bad period fails before planning

    def make(table: Knots) -> Trajectory:
        traj = _solve(table, method, cfg, batch, progress, knots_file)
        if output_period is not None:
            _attach_output(traj, output_period, fitting=fit_duration)
        return traj

    traj = _timed(knots, make, _keeps(knots, method, cfg), fit_duration, retimed is not None, output_period)
    traj.retimed, traj.snapped = retimed, snapped
    return traj


def _retimed(knots: Knots, method: str, cfg: dict, retime: str | None, weight: float | None,
             output_period: float | None, shape: str | None) -> tuple[Knots, Any]:
    """The table at the chosen knot times, and how they were chosen (None without ``retime``).

    With the shape free the times are feasible at the retime's pieces per interval, so the plan uses
    a multiple of them (feasibility at r pieces carries to 2r, not to r/2).
    """
    if retime is None:
        if shape is not None:
            raise InputError("retime_shape: only with retime='time'", keyword="retime_shape")
        return knots, None
    if knots.states is not None:
        raise InputError(f"{knots.source}: retime: choosing knot times is for knots without waypoint states (the "
                         "states would not be met at new times); plan with waypoint_states='ignore' or without "
                         "retime", keyword="retime")
    if shape is None:  # the shape-free search plans exact knots: with bands the min-jerk timing
        free = retime == "time" and _keeps(knots, method, cfg) and knots.tolerance is None
        shape = None if free else "min-jerk"  # None: free where the table is small enough (retime_with_info)
    elif shape == "free" and not _keeps(knots, method, cfg):
        raise InputError(f"retime_shape: 'free' times are planned with the limits kept, which the {method} method "
                         f"{'does not do' if cfg['limits']['mode'] != 'report-only' else 'is not asked to do'}",
                         keyword="retime_shape")
    table, info = retime_with_info(knots, retime, weight, output_period, shape)
    if info.refine:
        cfg["limits"]["refine"] = info.refine * -(-int(cfg["limits"]["refine"]) // info.refine)
    return table, info


def _timed(knots: Knots, make: Callable[[Knots], Trajectory], keeps: bool, fit_duration: bool, retimed: bool,
           output_period: float | None) -> Trajectory:
    """The plan at the duration asked for: fitted, or retimed and then within the effort limits."""
    if fit_duration:
        return _fitted(knots, make, keeps, output_period)
    traj = make(knots)
    if retimed and _has_efforts(knots):  # the knot times for the kinematic limits, then a uniform stretch
        # knot times chosen freely rarely stay on the grid under a uniform stretch: only the end need be
        step = end_step(knots.sample_period, [knots.sample_period, *([] if output_period is None else [output_period])])
        traj = effort_fit(traj, make, step, floor=traj.knots.duration)
    return traj


def _has_efforts(knots: Knots) -> bool:
    """True when the table's dynamics model has an effort limit on some joint."""
    return knots.robot is not None and bool(np.isfinite(knots.robot.effort_limits()).any())


def _keeps(knots: Knots, method: str, cfg: dict) -> bool:
    """True when the plan keeps the table's limits (rather than reporting them)."""
    return (get_solver(method).capabilities.keeps_limits and cfg["limits"]["mode"] != "report-only"
            and knots.limits is not None and knots.limits.any() and knots.states is None)


def _fitted(knots: Knots, make: Callable[[Knots], Trajectory], keeps: bool = False,
            output_period: float | None = None) -> Trajectory:
    """The plan at the shortest duration that meets the limits, with how it was found.

    Where the plan keeps the limits, the shape is free (:func:`fit_kept_duration`); else the min-jerk shape
    is stretched until it meets them.
    """
    periods = None if output_period is None else [output_period]
    effort = _has_efforts(knots)
    lim = knots.limits
    rates = lim is not None and any(np.isfinite(getattr(lim, q)).any() for q in ("velocity", "acceleration", "jerk"))
    alone = effort and not rates
    if alone:  # the efforts alone set the duration
        first = make(knots)
        found = FitResult(duration=knots.duration, plan=first, estimate=knots.duration, tried=[])
    elif keeps:
        found = fit_kept_duration(knots, make, periods)
    else:
        found = fit(knots, make)
    if effort:
        plan = effort_fit(found.plan, make, fit_step(knots, periods), floor=0.0 if alone else found.duration)
        found = FitResult(duration=plan.knots.duration, plan=plan, estimate=found.estimate, tried=found.tried)
    traj = found.plan
    traj.fit = FitInfo(duration=found.duration, original_duration=knots.duration, estimate=found.estimate,
                       tried=found.tried)
    return traj


def _snapped(knots: Knots) -> tuple[Knots, SnapInfo]:
    table, shifts = snap_nearest(knots)
    return table, SnapInfo(shifts)


#: What ``limits=`` may say.
LIMITS_MODES = ("keep", "report-only")


def _with_limits_mode(cfg: dict, limits: str | None) -> dict:
    if limits is None:
        return cfg
    if limits not in LIMITS_MODES:
        raise InputError(f"limits: expected one of {', '.join(LIMITS_MODES)}, got {limits!r}", keyword="limits")
    cfg["limits"]["mode"] = limits
    return cfg


def _checked_table(knots: Knots, method: str, knot_tolerance: float | None, mode: str = "auto") -> Knots:
    """The table with its band, refused where the method cannot honour it."""
    if not isinstance(knots, Knots):
        raise InputError(f"knots: expected mj.Knots (from mj.Knots(...) or mj.load_knots(path)), "
                         f"got {type(knots).__name__}", keyword="knots")
    get_solver(method)
    if knot_tolerance is not None:
        require(method, "tolerance_bands")
        knots = knots.with_tolerance(knot_tolerance)
    if not knots.at_rest:
        require(method, "boundary_states", f"{knots.source}: start/end")
    if knots.states is not None and not get_solver(method).capabilities.waypoint_states:
        if knots.states.required:
            require(method, "waypoint_states", f"{knots.source}: states")
        why = (f"{knots.source}: the interior points' velocities/accelerations are not used: the {method} method "
               f"cannot meet them ({', '.join(methods_with('waypoint_states'))} can)")
        knots = replace(knots, states=None, notes=knots.notes + (why,))
    caps = get_solver(method).capabilities
    if knots.tolerance is not None and not caps.tolerance_bands and knot_tolerance is None:
        knots = replace(knots, notes=knots.notes + (f"{knots.source}: tolerance: the {method} method does not use "
                                                    "tolerance bands; it meets the knots exactly",))
    if knots.limits is not None and knots.limits.any() and caps.keeps_limits and knots.states is not None \
            and mode == "auto":
        knots = replace(knots, notes=knots.notes + (
            "the limits are checked, not kept: keeping them with waypoint states is not supported (plan with "
            "waypoint_states='ignore' to keep them)",))
    if knots.limits is not None and knots.limits.any() and not caps.keeps_limits:
        if mode == "keep":
            require(method, "keeps_limits")
        elif mode == "auto":
            knots = replace(knots, notes=knots.notes + (
                f"the limits are checked, not kept: the {method} method plans, then reports them "
                f"({', '.join(methods_with('keeps_limits'))} keeps them)",))
    return knots


def _check_timing(knots: Knots, batch: bool, output_period: Any, fit_duration: bool, retime: str | None,
                  weight: Any) -> float | None:
    """Refuse timing options that do not go together; the output period, validated."""
    if batch and (fit_duration or output_period is not None or retime is not None):
        raise InputError("values: a batch is planned as given; fit_duration, retime and output_period take one "
                         "table", keyword="values")
    if retime is not None and fit_duration:
        raise InputError("retime: choosing the knot times already sets the duration; drop fit_duration",
                         keyword="retime")
    if retime is None and weight is not None:
        raise InputError(f"weight: only for retime='time-jerk', got weight = {weight!r} without it", keyword="weight")
    if output_period is None:
        return None
    return number(output_period, knots.source, "output_period", positive=True, keyword="output_period")
