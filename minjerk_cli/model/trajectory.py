"""A planned trajectory as data: its samples, continuous form, score and how it was timed.

:func:`minjerk_cli.api.planner` builds a :class:`Trajectory`; the serializers in
:mod:`minjerk_cli.output` (CSV, ROS, the JSON report, plots) read it.  It does
not write or report itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.model.score import Score
from minjerk_cli.model.torques import TorqueScore
from minjerk_cli.resources import available_memory

__all__ = ["FitInfo", "RetimeInfo", "SnapInfo", "Trajectory"]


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
class SnapInfo:
    """How knots off the sample grid were moved onto it (``snap_times=True``).

    Attributes
    ----------
    shifts : ndarray, shape (L,)
        New knot time minus the given one [s], each at most half a sample.
    """

    shifts: np.ndarray

    @property
    def largest(self) -> tuple[float, int]:
        """The largest |shift| [s] and its knot (1-based)."""
        j = int(np.argmax(np.abs(self.shifts)))
        return float(abs(self.shifts[j])), j + 1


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
    shape : {"min-jerk", "free"}
        ``"free"``: the times are the shortest at which some trajectory keeps
        the limits for all t (the plan then keeps them, the shape free);
        ``"min-jerk"``: the shortest at which the min-jerk shape keeps them.
    shaped_duration : float or None
        With ``shape="free"``: the min-jerk shape's own shortest duration [s], for comparison.
    refine : int or None
        With ``shape="free"``: pieces per knot interval the times were found feasible at (the plan uses them).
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
    shape: str = "min-jerk"
    shaped_duration: float | None = None
    refine: int | None = None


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
    score : Score
        Per-joint figures (cost, controller cost, knot errors, peaks, violations),
        computed on first use when the trajectory was built with ``make_score``.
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
    snapped : SnapInfo or None
        How the knots were moved onto the grid (``snap_times=True``).
    torques : TorqueScore or None
        The joint torques at the samples, their peaks against the effort
        limits and the torque-change cost, when the table has a dynamics model.
    knots_file : str or None
    batch : int or None
        B for a batch of tables planned together, None for one table.
    known_derivatives : dict or None
        The derivatives when they were made with the trajectory (a
        continuous form's, or after the first use of ``derivatives``).
    make_derivatives : callable or None
        Makes the derivatives on first use (the differences of Eq. 19, which
        the planner supplies).
    continuous_methods : tuple of str
        The methods that have a continuous form, named when ``traj(t)`` is
        asked of one that has none.
    known_score : Score or None
        The score when it was made with the trajectory (or after the first use of ``score``).
    make_score : callable or None
        Makes the score on first use (a plan's peaks and costs are paid for only when read).
    """

    knots: Knots
    method: str
    result: Result
    config: dict
    output: Any = None
    output_violations: list = field(default_factory=list)
    fit: FitInfo | None = None
    knots_file: str | None = None
    batch: int | None = None
    retimed: RetimeInfo | None = None
    snapped: SnapInfo | None = None
    torques: TorqueScore | None = None
    #: The derivatives when known at construction (a continuous form's); else made by :attr:`derivatives`.
    known_derivatives: dict[str, np.ndarray] | None = field(default=None, repr=False)
    make_derivatives: Callable[[], dict[str, np.ndarray]] | None = field(default=None, repr=False)
    continuous_methods: tuple[str, ...] = ()
    #: The score when known at construction; else made by :attr:`score` on first use.
    known_score: Score | None = field(default=None, repr=False)
    make_score: Callable[[], Score] | None = field(default=None, repr=False)

    # -- the data ---------------------------------------------------------
    @property
    def score(self) -> Score:
        """Per-joint figures: cost, controller cost, knot errors, peaks, violations (made on first use)."""
        if self.known_score is None:
            if self.make_score is None:
                raise InputError("score: this trajectory was built without a score; plan it with mj.plan")
            self.known_score = self.make_score()
        return self.known_score

    @property
    def derivatives(self) -> dict[str, np.ndarray]:
        """Velocity, acceleration and jerk at the samples, shape (N+1, K) each [units/s^k]."""
        if self.known_derivatives is None:
            if self.make_derivatives is None:
                raise InputError("derivatives: this trajectory was built without a way to make them; "
                                 "plan it with mj.plan")
            self.known_derivatives = self.make_derivatives()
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

    def __call__(self, t: Any, derivative: int = 0, extrapolate: bool | str = False) -> np.ndarray:
        """Evaluate the continuous form at times ``t`` [s], like a scipy spline.

        Parameters
        ----------
        t : float or array_like, shape (M,)
        derivative : int, 0 to 5
        extrapolate : bool or "raise"
            Outside [0, T]: ``False`` (default) holds the end state (the end
            position, and at a rest end zero velocity and acceleration),
            ``True`` continues the end polynomials, ``"raise"`` refuses.

        Returns
        -------
        ndarray
            Shape (J,) for a scalar ``t``, (M, J) for an array (a batch adds
            a leading B) [units/s^derivative].

        Raises
        ------
        InputError
            For a method without a continuous form (naming those that have
            one), a derivative order outside 0..5, or a time outside [0, T]
            with ``extrapolate="raise"``.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01)
        >>> traj = mj.plan(k)
        >>> traj(0.5).round(12).tolist(), traj([0.5, 3.0]).round(12).tolist(), traj(3.0, 1).tolist()
        ([0.5], [[0.5], [1.0]], [0.0])
        """
        rep = self.result.continuous
        if rep is None:
            raise InputError(f"the {self.method} method has no continuous form; methods with one: "
                             f"{', '.join(self.continuous_methods) or '(none)'} (or resample its samples)")
        if isinstance(derivative, bool) or not isinstance(derivative, (int, np.integer)) or not 0 <= derivative <= 5:
            raise InputError(f"derivative: expected 0 (position) to 5, got {derivative!r}")
        if extrapolate not in (True, False, "raise"):
            raise InputError(f"extrapolate: expected True, False or 'raise', got {extrapolate!r}")
        times = self._times_argument(t)
        values = np.asarray(rep(self._inside(times, extrapolate), int(derivative)))
        if extrapolate is False and derivative > 0:
            values = self._held(times, values)
        out = self._shaped(values)
        return out[..., 0, :] if np.ndim(t) == 0 else out

    def _inside(self, times: np.ndarray, extrapolate: bool | str) -> np.ndarray:
        end = self.knots.duration
        outside = (times < 0.0) | (times > end)
        if not outside.any() or extrapolate is True:
            return times
        if extrapolate == "raise":
            first = float(times[np.argmax(outside)])
            raise InputError(f"t: {first:g} s is outside the trajectory's [0, {end:g}] s", keyword="t")
        return np.clip(times, 0.0, end)

    def _held(self, times: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Derivatives beyond an end: zero where that end is at rest, its own state held otherwise."""
        before, after = times < 0.0, times > self.knots.duration
        if self.knots.start.at_rest:
            values[before] = 0.0
        if self.knots.end.at_rest:
            values[after] = 0.0
        return values

    @property
    def spline(self) -> Any:
        """The continuous form as a scipy ``BSpline`` (quintic): ``.derivative()``, ``.integrate()``, roots.

        Raises
        ------
        InputError
            For a method whose continuous form is not a piecewise polynomial.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> traj = mj.plan(mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01))
        >>> float(traj.spline(0.5)[0]), traj.spline.k
        (0.5, 5)
        """
        rep = self.result.continuous
        bspline = getattr(rep, "spline", None)
        if bspline is None:
            raise InputError(f"the {self.method} method has no piecewise-polynomial form; "
                             "evaluate it with traj(t)")
        return bspline

    def _times_argument(self, t: Any) -> np.ndarray:
        """``t`` as a 1-D float array, refused before anything the size of the answer is allocated."""
        try:
            raw = np.asarray(t)
        except (TypeError, ValueError):
            raise InputError(f"t: expected finite times [s] (a number or a 1-D array), got {type(t).__name__}",
                             keyword="t") from None
        if raw.dtype.kind not in "fiub" or raw.ndim > 1:
            raise InputError(f"t: expected finite real times [s] (a number or a 1-D array), got "
                             f"{raw.ndim}-d {raw.dtype}", keyword="t")
        need = raw.size * self.result.samples.shape[1] * 8 * 4  # the answer and the spline's work arrays
        if need > 0.8 * available_memory():
            raise NumericalError(f"t: {raw.size:,} times need about {need / 2**30:.1f} GiB; evaluate them in "
                                 "chunks", keyword="t")
        times = np.atleast_1d(raw.astype(float))
        if not np.isfinite(times).all():
            raise InputError("t: expected finite times [s] (a number or a 1-D array)", keyword="t")
        return times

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
        problem = Problem.from_knots(replace(self.knots, values=values), anywhere=self.method in self.continuous_methods)
        rep = self.result.continuous
        continuous = None if rep is None else _Columns(rep, cols)
        result = Result(solver=self.result.solver, problem=problem, samples=self.result.samples[:, cols],
                        diagnostics=self.result.diagnostics.take(cols, self.result.samples.shape[1]),
                        continuous=continuous,
                        knot_targets=None if self.result.knot_targets is None else self.result.knot_targets[:, cols])
        known = self.known_derivatives
        return Trajectory(knots=problem.knots, method=self.method, result=result, make_score=lambda: self.score.take(cols),
                          config=self.config, knots_file=self.knots_file,
                          known_derivatives=None if known is None else {k: v[:, cols] for k, v in known.items()},
                          make_derivatives=lambda: {k: v[:, cols] for k, v in self.derivatives.items()},
                          continuous_methods=self.continuous_methods)

    @property
    def batch_score(self) -> Score:
        """For a batch: the score with every per-joint array shaped (B, J) (knot errors (B, L, J))."""
        if self.batch is None:
            return self.score
        return self.score.batched(self.batch)

    # -- what is written -----------------------------------------------------
    def written(self, derivatives: bool = True) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray] | None]:
        """Times, samples and derivatives that are written (the output grid when there is one).

        With ``derivatives=False`` the third item is None, and derivatives
        that were not made yet are not made.
        """
        if self.output is not None:
            return self.output.times, self.output.samples, self.output.derivatives if derivatives else None
        return self.times, self.result.samples, self.derivatives if derivatives else None


class _Columns:
    """Some columns of a continuous form (one table of a batch)."""

    def __init__(self, rep: Any, cols: np.ndarray):
        self.rep = rep
        self.cols = cols
        self.breakpoints = rep.breakpoints

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        return np.asarray(self.rep(t, nu))[:, self.cols]

    @property
    def spline(self) -> Any:
        whole = getattr(self.rep, "spline", None)
        return None if whole is None else type(whole)(whole.t, whole.c[..., self.cols], whole.k)
