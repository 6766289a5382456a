"""The planning entry point: knots and options in, a :class:`Trajectory` out.

:func:`plan` validates every argument first, applies the host-resource
policy (a problem larger than this process may allocate is refused before
anything is allocated), runs the method and scores the result.  A
:class:`Trajectory` is typed data; its report, CSV, ROS YAML and plots are
serializers of it (:meth:`Trajectory.report`, :meth:`Trajectory.write`).
No printing, no command-line imports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli import config as config_module
from minjerk_cli import metrics
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.knots import Knots
from minjerk_cli.problem import Problem
from minjerk_cli.resources import WORKING_ARRAYS, available_memory
from minjerk_cli.solvers import get_solver, methods_with
from minjerk_cli.solvers.base import Diagnostics, Result

__all__ = ["plan", "retime", "Trajectory", "FitInfo", "RetimeInfo", "DEFAULT_METHOD"]

#: The method a robot should get unless it asks for another: the continuous optimum.
DEFAULT_METHOD = "quintic"


@dataclass(frozen=True)
class FitInfo:
    """How a duration was fitted to the joint limits (``fit_duration=True``).

    Attributes
    ----------
    duration, original_duration, estimate : float
        [s]: the duration planned, the table's own and the first scaling estimate.
    tried : list of dict
        Every duration tried and its number of violations.
    """

    duration: float
    original_duration: float
    estimate: float
    tried: list


@dataclass(frozen=True)
class RetimeInfo:
    """How the knot times were chosen (``retime=...``).

    Attributes
    ----------
    objective : {"jerk", "time", "time-jerk"}
    weight : float or None
        The time weight of ``"time-jerk"``.
    times : ndarray, shape (L,)
        The knot times planned [s] (on the h grid).
    duration, baseline_duration : float
        [s]: planned, and the baseline's (the given times for ``"jerk"``, the
        given times scaled onto the limits for ``"time"`` and ``"time-jerk"``).
    jerk_cost, baseline_jerk_cost : float
        The quintic's summed jerk cost 1/2 int jerk^2 dt over joints [units^2/s^5].
    optimum_duration, optimum_jerk_cost : float
        The optimizer's continuous result before the times were put on the
        h grid (the difference is the cost of snapping).
    iterations : int
    seconds : float
        Wall time of the optimization [s].
    """

    objective: str
    weight: float | None
    times: np.ndarray
    duration: float
    baseline_duration: float
    jerk_cost: float
    baseline_jerk_cost: float
    optimum_duration: float
    optimum_jerk_cost: float
    iterations: int
    seconds: float


@dataclass(eq=False)
class Trajectory:
    """A planned trajectory: samples, continuous form, score and diagnostics.

    Built by :func:`plan`; not meant to be constructed by hand.

    Attributes
    ----------
    knots : Knots
        The table that was planned (after any duration fit).
    method : str
    result : Result
        The solver's output (samples on the h grid, continuous form, traces).
    score : metrics.Score
        Per-joint figures (cost, controller cost, knot errors, peaks, violations).
    derivatives : dict of str -> ndarray (N+1, K)
        Velocity, acceleration and jerk at the samples [units/s^k]: from
        the continuous form where there is one, else the differences of
        Eq. (19), computed on first use (the score does not need them).
    config : dict
        The validated configuration the method ran with.
    output : Resampled or None
        The trajectory on the output grid (``output_period``).
    output_violations : list of Violation
        Limits broken on the output grid.
    fit : FitInfo or None
    retimed : RetimeInfo or None
    knots_file : str or None
    batch : int or None
        B for a batch of tables planned together, None for one table.
    known_derivatives : dict or None
        The derivatives when they were made with the trajectory (a
        continuous form's, or after the first use of ``derivatives``).
    """

    knots: Knots
    method: str
    result: Result
    score: metrics.Score
    config: dict
    output: Any = None
    output_violations: list = field(default_factory=list)
    fit: FitInfo | None = None
    knots_file: str | None = None
    batch: int | None = None
    retimed: RetimeInfo | None = None
    #: The derivatives when known at construction (a continuous form's); else made by :attr:`derivatives`.
    known_derivatives: dict[str, np.ndarray] | None = field(default=None, repr=False)

    # -- the data ---------------------------------------------------------
    @property
    def derivatives(self) -> dict[str, np.ndarray]:
        """Velocity, acceleration and jerk at the samples, shape (N+1, K) each [units/s^k]."""
        if self.known_derivatives is None:
            with np.errstate(over="ignore", invalid="ignore"):
                self.known_derivatives = metrics.differences(self.result.samples, self.result.problem.h)
        return self.known_derivatives

    @property
    def problem(self) -> Problem:
        """The discrete problem (grid, knots, constraints)."""
        return self.result.problem

    @property
    def times(self) -> np.ndarray:
        """Sample times ``k h``, shape (N+1,) [s]."""
        return self.result.problem.times

    @property
    def positions(self) -> np.ndarray:
        """Samples [units]: shape (N+1, J), or (B, N+1, J) for a batch."""
        return self._shaped(self.result.samples)

    @property
    def diagnostics(self) -> Diagnostics:
        """What the method says about its run (converged, network time, restarts, ...)."""
        return self.result.diagnostics

    @property
    def converged(self) -> bool:
        """False only when an iterative method stopped short."""
        return self.result.diagnostics.converged is not False

    @property
    def violations(self) -> list:
        """Every limit broken, on the h grid and on the output grid."""
        return list(self.score.violations) + list(self.output_violations)

    def _shaped(self, columns: np.ndarray) -> np.ndarray:
        if self.batch is None:
            return columns
        shaped = columns.reshape(columns.shape[0], self.batch, -1)
        return np.moveaxis(shaped, 1, 0)

    def __call__(self, t: Any, derivative: int = 0) -> np.ndarray:
        """Evaluate the continuous form at times ``t`` [s]: shape (len(t), J) [units/s^derivative].

        Raises
        ------
        InputError
            For a method without a continuous form (naming those that have
            one), or a derivative order outside 0..5.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01)
        >>> round(float(mj.plan(k)([0.5])[0, 0]), 12)
        0.5
        """
        rep = self.result.continuous
        if rep is None:
            raise InputError(f"the {self.method} method has no continuous form; methods with one: "
                             f"{', '.join(methods_with('continuous'))} (or resample its samples)")
        if isinstance(derivative, bool) or not isinstance(derivative, (int, np.integer)) or not 0 <= derivative <= 5:
            raise InputError(f"derivative: expected 0 (position) to 5, got {derivative!r}")
        times = np.atleast_1d(np.asarray(t, dtype=float))
        if times.ndim != 1 or not np.isfinite(times).all():
            raise InputError("t: expected finite times [s] (a number or a 1-D array)")
        return self._shaped(np.asarray(rep(times, int(derivative))))

    # -- batches ----------------------------------------------------------
    def __len__(self) -> int:
        if self.batch is None:
            raise TypeError("a single trajectory has no length; positions has one row per sample")
        return self.batch

    def __getitem__(self, b: int) -> Trajectory:
        """Table ``b`` of a batch, as a trajectory of its own."""
        if self.batch is None:
            raise TypeError("only a batch (values of shape (B, L, J)) can be indexed")
        b = int(b)
        if not -self.batch <= b < self.batch:
            raise IndexError(f"table {b} of a batch of {self.batch}")
        b %= self.batch
        j = self.knots.n_joints
        cols = np.arange(b * j, (b + 1) * j)
        values = self.result.problem.values[:, cols]
        problem = Problem.from_knots(replace(self.knots, values=values))
        rep = self.result.continuous
        continuous = None if rep is None else _Columns(rep, cols)
        result = Result(solver=self.result.solver, problem=problem, samples=self.result.samples[:, cols],
                        diagnostics=self.result.diagnostics.take(cols, self.result.samples.shape[1]),
                        continuous=continuous,
                        knot_targets=None if self.result.knot_targets is None else self.result.knot_targets[:, cols])
        known = self.known_derivatives
        return Trajectory(knots=problem.knots, method=self.method, result=result, score=self.score.take(cols),
                          config=self.config, knots_file=self.knots_file,
                          known_derivatives=None if known is None else {k: v[:, cols] for k, v in known.items()})

    @property
    def batch_score(self) -> metrics.Score:
        """For a batch: the score with every per-joint array shaped (B, J) (knot errors (B, L, J))."""
        if self.batch is None:
            return self.score
        return self.score.batched(self.batch)

    # -- serializers --------------------------------------------------------
    def written(self, derivatives: bool = True) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray] | None]:
        """Times, samples and derivatives that are written (the output grid when there is one).

        With ``derivatives=False`` the third item is None, and derivatives
        that were not made yet are not made.
        """
        if self.output is not None:
            return self.output.times, self.output.samples, self.output.derivatives if derivatives else None
        return self.times, self.result.samples, self.derivatives if derivatives else None

    def report(self) -> dict:
        """The JSON report (what ``report.json`` holds), built from the typed objects.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> r = mj.plan(mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01)).report()
        >>> r["solver"], r["samples"], r["joints"][0]["name"]
        ('quintic', 101, 'j1')
        """
        from minjerk_cli.output.report import build_report

        self._single("report()")
        return build_report(self)

    def write(self, outdir: str | Path, *, plots: bool = True, ros: bool = False, derivatives: bool = False,
              ros_scale: float | None = None) -> list[Path]:
        """Write the folder ``minjerk plan`` writes: trajectory.csv, report.json, plots, ...

        Parameters
        ----------
        outdir : str or Path
            The output folder; its previous complete set is replaced as a unit.
        plots : bool
            Also write the PNGs.
        ros : bool
            Also write ``trajectory.ros.yaml`` (trajectory_msgs/JointTrajectory, SI units).
        derivatives : bool
            Add velocity, acceleration and jerk columns to the CSV.
        ros_scale : float, optional
            Factor from the table's units to SI for units other than deg, rad, mm, m.

        Returns
        -------
        list of Path
            The files written.
        """
        from minjerk_cli.output.writer import write_plan

        self._single("write()")
        return write_plan(self, Path(outdir), plots=plots, ros=ros, derivatives=derivatives, ros_scale=ros_scale)

    def _single(self, what: str) -> None:
        if self.batch is not None:
            raise InputError(f"{what}: a batch of {self.batch} tables has no single report; "
                             "index it first, e.g. traj[0]." + what)


class _Columns:
    """Some columns of a continuous form (one table of a batch)."""

    def __init__(self, rep: Any, cols: np.ndarray):
        self.rep = rep
        self.cols = cols
        self.breakpoints = rep.breakpoints

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        return np.asarray(self.rep(t, nu))[:, self.cols]


# ---------------------------------------------------------------------------
# the entry point


def _check_memory(knots: Knots, columns: int) -> None:
    """Refuse a problem this process cannot hold, before allocating it."""
    n_samples = int(knots.knot_index[-1]) + 1
    need = n_samples * columns * 8 * WORKING_ARRAYS
    have = available_memory()
    if need > 0.8 * have:
        h_ok = knots.sample_period * need / (0.8 * have)
        raise NumericalError(
            f"{knots.source}: sample_period: h = {knots.sample_period:g} s gives {n_samples:,} samples x "
            f"{columns} {'joints' if columns == knots.n_joints else 'columns'}, about {need / 2**30:.1f} GiB of working memory, but this process can use "
            f"{have / 2**30:.1f} GiB; use h >= {h_ok:.3g} s (and resample to the controller rate if needed)"
        )


def _batch_values(knots: Knots, values: Any) -> np.ndarray | None:
    """``values`` as (B, L, J), validated against the table."""
    if values is None:
        return None
    try:
        arr = np.asarray(values)
        if arr.dtype.kind not in "fiub":
            raise TypeError
        arr = arr.astype(float, copy=False)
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
    bad = ~np.isfinite(arr)
    if bad.any():
        b, i, j = np.argwhere(bad)[0]
        raise InputError(f"values[{b}][{i}][{j}]: expected a finite number, got {float(arr[b, i, j])!r}",
                         keyword="values")
    return arr


def _solve(knots: Knots, method: str, config: dict, values: np.ndarray | None,
           progress: Callable | None, knots_file: str | None) -> Trajectory:
    spec = get_solver(method)
    problem = Problem.from_knots(knots, values)
    _check_memory(knots, problem.n_joints)
    result = spec(problem, config, progress=progress)
    if not np.isfinite(result.samples).all():
        raise NumericalError(f"{knots.source}: the {method} method produced non-finite samples "
                             "(values too large for double precision?)")
    with np.errstate(over="ignore", invalid="ignore"):
        # a continuous form's derivatives are what the score's peaks come from; the differences
        # of a discrete result the score computes tile by tile itself, bit for bit as the
        # trajectory's derivatives will be when first asked for
        derivatives = (metrics.continuous_derivatives(result.continuous, problem.times)
                       if result.continuous is not None else None)
        score = metrics.score(result, derivatives)
    return Trajectory(knots=knots, method=method, result=result, score=score, known_derivatives=derivatives,
                      config=config, knots_file=knots_file, batch=None if values is None else values.shape[0])


#: How many whole numbers of output periods either side of the duration are tried for a hint.
_HINT_SEARCH = 20000


def _check_output_period(knots: Knots, period: float) -> None:
    """Refuse an output period the duration is not a whole number of, suggesting durations that work."""
    from minjerk_cli.resample import output_times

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
    from minjerk_cli.resample import output_times, resample

    table = traj.knots
    try:
        output_times(0.0, table.duration, period)
    except InputError:
        if not fitting:
            raise
        # a duration the period does not divide: the fit moves on
        traj.output_violations = [metrics.Violation("-", "grid", float("nan"), period, table.duration, -1)]
        return
    out = resample(traj.times, traj.result.samples, period, traj.result.continuous, traj.method,
                   rest=table.at_rest)
    traj.output = out
    traj.output_violations = metrics.violations(out.times, out.samples, out.derivatives, table.limits,
                                                table.joints)


def plan(
    knots: Knots,
    method: str = DEFAULT_METHOD,
    *,
    values: Any = None,
    config: dict | str | Path | None = None,
    knot_tolerance: float | None = None,
    output_period: float | None = None,
    fit_duration: bool = False,
    retime: str | None = None,
    weight: float | None = None,
    progress: Callable[..., None] | None = None,
    knots_file: str | None = None,
    **options: Any,
) -> Trajectory:
    """Plan a minimum-jerk trajectory through ``knots``.

    Parameters
    ----------
    knots : Knots
        From :class:`~minjerk_cli.Knots` or :func:`~minjerk_cli.load_knots`.
    method : str
        ``quintic`` (default: the continuous optimum), ``exact`` (the paper's
        discrete problem), ``network`` (the paper's method), ``trig``,
        ``tolerance`` or ``soft``.
    values : array_like, shape (B, L, J), optional
        Many tables on the knots' times, planned in one factorization;
        ``positions`` is then (B, N+1, J) and ``traj[b]`` is table b.
    config : dict, path or None
        A configuration (``configs/default.yaml`` schema) the options apply over.
    knot_tolerance : float, optional
        A +- band [units] on every interior knot (replaces the table's);
        only for methods that use bands.
    output_period : float, optional
        Also give the trajectory on the grid ``0, p, ..., T`` [s].
    fit_duration : bool
        Plan with the shortest duration on the h grid that meets the limits
        (one factor on every knot time).
    retime : {"jerk", "time", "time-jerk"}, optional
        Choose the knot times first (see :func:`retime`); ``weight`` is the
        time weight of ``"time-jerk"``.
    progress : callable, optional
        Called by methods that report progress (the network) with keywords.
    knots_file : str, optional
        Recorded in the report.
    **options
        Configuration keys as keywords: ``step=0.001``, ``restarts=3``,
        ``network_tolerance=1e-8``, ``exact_method="banded"`` (see
        :func:`minjerk_cli.config.option_names`).

    Returns
    -------
    Trajectory

    Raises
    ------
    InputError
        Bad arguments or options (one line naming them); a method that
        cannot honour the table (bands, boundary states).
    NumericalError
        Numerical trouble: divergence, lost accuracy, a problem larger than
        this process may allocate.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> knots = mj.load_knots("sample_knots/puma560.yaml")
    >>> traj = mj.plan(knots, method="exact")
    >>> traj.positions.shape, float(traj.score.knot_error_max.max()) < 1e-9
    ((71, 6), True)
    """
    if not isinstance(knots, Knots):
        raise InputError(f"knots: expected mj.Knots (from mj.Knots(...) or mj.load_knots(path)), "
                         f"got {type(knots).__name__}", keyword="knots")
    spec = get_solver(method)
    cfg = config_module.from_options(config, options)
    caps = spec.capabilities
    if knot_tolerance is not None:
        if not caps.tolerance_bands:
            raise InputError(f"knot_tolerance: the {method} method does not use tolerance bands; methods that do: "
                             f"{', '.join(methods_with('tolerance_bands'))}", keyword="knot_tolerance")
        knots = knots.with_tolerance(knot_tolerance)
    if not knots.at_rest and not caps.boundary_states:
        raise InputError(f"{knots.source}: start/end: the {method} method plans only rest-to-rest motions; "
                         f"methods that honour start and end states: {', '.join(methods_with('boundary_states'))}",
                         keyword="method")
    batch = _batch_values(knots, values)
    if batch is not None and (fit_duration or output_period is not None or retime is not None):
        raise InputError("values: a batch is planned as given; fit_duration, retime and output_period take one "
                         "table", keyword="values")
    if retime is not None and fit_duration:
        raise InputError("retime: choosing the knot times already sets the duration; drop fit_duration",
                         keyword="retime")
    retimed = None
    if retime is not None:
        knots, retimed = _retime(knots, retime, weight, output_period)
    elif weight is not None:
        raise InputError(f"weight: only for retime='time-jerk', got weight = {weight!r} without it", keyword="weight")
    if output_period is not None:
        from minjerk_cli.knots import _number

        output_period = _number(output_period, knots.source, "output_period", positive=True, keyword="output_period")
    if weight is not None:
        from minjerk_cli.knots import _number

        weight = _number(weight, knots.source, "weight", keyword="weight")
    if output_period is not None and not fit_duration:
        _check_output_period(knots, output_period)  # a bad period fails before planning

    def make(table: Knots) -> Trajectory:
        traj = _solve(table, method, cfg, batch, progress, knots_file)
        if output_period is not None:
            _attach_output(traj, output_period, fitting=fit_duration)
        return traj

    if not fit_duration:
        traj = make(knots)
        traj.retimed = retimed
        return traj
    from minjerk_cli.limits import fit_duration as fit

    found = fit(knots, make)
    traj = found.plan
    traj.fit = FitInfo(duration=found.duration, original_duration=knots.duration, estimate=found.estimate,
                       tried=found.tried)
    return traj


# ---------------------------------------------------------------------------
# choosing the knot times

#: Stretch-and-snap rounds allowed to bring grid-snapped retimed knots back within the limits.
_SNAP_ROUNDS = 20


def _end_step(h: float, periods: list[float]) -> float:
    """The smallest duration step that is a whole number of every period (the h grid and an output grid)."""
    step = h
    for p in periods[1:]:
        ratio = p / h
        # a period that is a whole number of samples (0.01 at h = 0.001) or divides one (0.0005)
        for k in range(1, 1001):
            if abs(k * ratio - round(k * ratio)) <= 1e-9 * max(1.0, k * ratio):
                step = max(step, round(k * ratio) * h)
                break
        else:
            raise InputError(f"output_period {p:g}: no duration of a whole number of both {p:g} s and the sample "
                             f"period {h:g} s within 1000 periods; use an output period that is a multiple of h",
                             keyword="output_period")
    return step


def _snap_feasible(knots: Knots, outcome: Any, periods: list[float]) -> np.ndarray:
    """Optimized times put on the grids, stretched until the snapped shape keeps every limit.

    The end goes up to a whole number of every grid (only ever slower), the
    interior is rounded to samples at least three apart, and while the result
    breaks a limit (by the spline's derivatives or the differences of its
    samples, what ``minjerk check`` measures) the end is stretched by the
    ratio, at least one step, and snapped again.
    """
    from minjerk_cli.core.retime import snap_to_grid
    from minjerk_cli.knots import MIN_KNOT_SPACING, MIN_TWO_KNOT_SAMPLES

    h = knots.sample_period
    step = _end_step(h, periods)
    gaps = MIN_TWO_KNOT_SAMPLES if knots.n_knots == 2 else MIN_KNOT_SPACING * (knots.n_knots - 1)
    # limits generous enough for a motion shorter than the grid allows: the shortest grid duration
    shortest = np.ceil(gaps * h / step - 1e-9) * step
    end = max(shortest, np.ceil(outcome.duration / step - 1e-9) * step)
    for _ in range(_SNAP_ROUNDS):
        times = snap_to_grid(outcome.times * (end / outcome.duration), h)
        ratio = max(_limit_ratio(knots, times, p) for p in periods)
        if ratio <= 1.0:
            return times
        end = max(end + step, np.ceil(end * ratio / step - 1e-9) * step)
    raise NumericalError(f"{knots.source}: retime: the knot times snapped to h = {h:g} s still break a limit "
                         f"after {_SNAP_ROUNDS} stretches; use a smaller sample period")


def _limit_ratio(knots: Knots, times: np.ndarray, period: float) -> float:
    """Worst (peak / limit)^(1/p) over joints and orders on the grid ``0, period, ..., T``.

    Both the quintic's derivatives and the differences of its samples (what
    ``minjerk check`` measures on a CSV) must stay within the limits.
    """
    from minjerk_cli.splines.quintic import QuinticSpline

    lim = knots.limits
    spline = QuinticSpline(times, knots.values)
    grid = np.arange(int(round(times[-1] / period)) + 1) * period
    diff = metrics.differences(spline(grid), period)
    worst = 0.0
    for name, order in metrics.DERIVATIVES:
        bound = getattr(lim, name)
        ok = np.isfinite(bound)
        if not ok.any():
            continue
        peak = np.maximum(np.abs(spline(grid, order)).max(axis=0), np.abs(diff[name]).max(axis=0))
        worst = max(worst, float(np.max((peak[ok] / bound[ok]) ** (1.0 / order))))
    return worst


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
    return _retime(knots, objective, weight, check_period)[0]


def _retime(knots: Knots, objective: str, weight: float | None, check_period: float | None
            ) -> tuple[Knots, RetimeInfo]:
    from minjerk_cli.core.quadrature import continuous_cost
    from minjerk_cli.core.retime import check_objective, snap_to_grid
    from minjerk_cli.core.retime import retime as optimize
    from minjerk_cli.splines.quintic import QuinticSpline

    weight = check_objective(objective, weight)
    if check_period is not None:
        from minjerk_cli.knots import _number

        check_period = _number(check_period, knots.source, "output_period", positive=True, keyword="output_period")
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
    outcome = optimize(knots.times, knots.values, objective, weight=weight, check_period=h, **limits)
    if objective == "jerk":
        times = snap_to_grid(outcome.times, h)
    else:
        times = _snap_feasible(knots, outcome, [h] if check_period is None else [h, float(check_period)])
    table = knots.with_times(times)
    cost = float(continuous_cost(QuinticSpline(table.times, knots.values)).sum())
    info = RetimeInfo(objective=objective, weight=weight, times=table.times, duration=table.duration,
                      baseline_duration=float(outcome.baseline_duration), jerk_cost=cost,
                      baseline_jerk_cost=float(outcome.baseline_jerk_cost), optimum_duration=float(outcome.duration),
                      optimum_jerk_cost=float(outcome.jerk_cost), iterations=int(outcome.iterations),
                      seconds=float(outcome.seconds))
    return table, info
