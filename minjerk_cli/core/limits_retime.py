"""Shortest time with the shape free: knot times for which a trajectory keeping every limit exists.

:func:`shortest_time` chooses the segment durations; the feasibility test
of a set of times is :mod:`minjerk_cli.core.limits_qp` (does any quintic
B-spline through the knots keep position, velocity, acceleration and jerk
within their limits for all t?), so the shape may saturate a limit over an
interval instead of touching it at one peak as the min-jerk shape does
(:mod:`minjerk_cli.core.retime`).

The problem is not convex in the durations.  It is searched from two starts:

(a) the given allocation, stretched uniformly to the shortest feasible
    (feasibility is monotone in a uniform stretch: bisection);
(b) the per-segment minimum times -- each segment alone, at rest at both
    ends, made as short as the limits allow -- stretched the same way;

and from each, coordinate sweeps shrink one duration at a time as far as
feasibility allows (a galloping search, then bisection), until a sweep gains
less than ``rtol``.  The better of the two is kept; both are reported.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace

import numpy as np

from minjerk_cli.core.limits_input import LimitProblem, check_problem
from minjerk_cli.core.limits_qp import KeptLimits, joint_feasible, keep_limits
from minjerk_cli.core.limits_qp_build import Scaling, Structure
from minjerk_cli.errors import InputError, NumericalError

__all__ = ["RETIME_REFINE", "ShortestTime", "shortest_time"]

#: Pieces per knot interval of the feasibility test: fine enough that the conservative convex-hull bounds
#: cost little time (jerk-limited phases last ~ a / j, and a piece should be a fraction of that).
RETIME_REFINE = 16
# The largest factor a duration may shrink or grow by in one bracketing step.
_GALLOP = 2.0


@dataclass(frozen=True, eq=False)
class ShortestTime:
    """The shortest knot times found, and what each start reached.

    Attributes
    ----------
    times : ndarray, shape (L,)
        The knot times [s] (``times[0]`` is the given start; on the ``sample_period`` grid when given).
    duration : float
        ``times[-1] - times[0]`` [s].
    kept : KeptLimits
        The least-jerk trajectory that keeps the limits at ``times`` (at the test's refinement).
    from_given, from_segments : float
        Duration reached from start (a), the given allocation (or, when the caller gives ``starts``, the
        first of them instead), and from start (b), the per-segment minimum times [s].
    given_uniform, segments_uniform : float
        The same starts after their uniform stretch alone, before the sweeps [s].
    refine : int
    evaluations : int
        Feasibility solves (one per joint tested).
    sweeps : int
        Coordinate sweeps made, both starts together.
    seconds : float
    """

    times: np.ndarray
    duration: float
    kept: KeptLimits
    from_given: float
    from_segments: float
    given_uniform: float
    segments_uniform: float
    refine: int
    evaluations: int
    sweeps: int
    seconds: float


class _Test:
    """Feasibility of a set of segment durations (all joints), counting the solves."""

    def __init__(self, prob: LimitProblem, refine: int, solver: str, unit: float | None):
        self.prob, self.refine, self.solver, self.unit = prob, refine, solver, unit
        self.evaluations = 0
        self.order = list(range(prob.n_joints))

    def times(self, durations: np.ndarray) -> np.ndarray:
        if self.unit is None:
            return self.prob.times[0] + np.concatenate([[0.0], np.cumsum(durations)])
        counts = np.concatenate([[0], np.cumsum(np.rint(durations).astype(np.int64))])
        return self.prob.times[0] + counts * self.unit

    def __call__(self, durations: np.ndarray) -> bool:
        times = self.times(durations)
        prob = replace(self.prob, times=times, scaling=Scaling.of(times, self.prob.values))
        struct = Structure.build(prob.scaled_times, self.refine)
        for j in list(self.order):
            self.evaluations += 1
            if not joint_feasible(prob, struct, j, 1.0, self.solver):
                # the joint that failed last is the likeliest to fail next: test it first
                self.order.remove(j)
                self.order.insert(0, j)
                return False
        return True


def shortest_time(times, values, limits, start=None, end=None, *, refine: int = RETIME_REFINE,
                  sample_period: float | None = None, solver: str = "clarabel", rtol: float = 1e-3,
                  max_sweeps: int = 12, joints=None, starts=()) -> ShortestTime:
    """Knot times of least duration at which the limits can be kept, the shape free.

    Parameters
    ----------
    times : array_like, shape (L,)
        The given knot times [s]: start (a) and the start time.
    values : array_like, shape (L, J)
    limits : JointLimits or mapping
        As for :func:`~minjerk_cli.core.limits_qp.keep_limits`; at least one velocity, acceleration or jerk
        limit.
    start, end : (velocity, acceleration), optional
        End states (at rest by default).
    refine : int
        Pieces per knot interval of the feasibility test (default 16).
    sample_period : float, optional
        Keep every duration a whole number of this period [s] (the controller's grid).
    solver : str
    rtol : float
        Relative accuracy of each search (and the gain below which the sweeps stop).
    max_sweeps : int
        Coordinate sweeps per start at most.
    joints : sequence of str, optional
    starts : sequence of array_like, optional
        Further knot times (L,) to start from, e.g. the min-jerk shape's shortest: the result is never
        slower than a uniform stretch of any start.

    Returns
    -------
    ShortestTime

    Raises
    ------
    InputError
        Bad arguments, or no velocity, acceleration or jerk limit (the time would go to zero).
    InfeasibleLimitsError
        A knot outside the position range, or an end state no duration can meet.

    Examples
    --------
    >>> import numpy as np
    >>> out = shortest_time(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]),
    ...                     {"velocity": 1.0, "acceleration": 4.0, "jerk": 40.0}, refine=16)
    >>> 1.0 < out.duration < 1.875, bool(out.kept.certificate.kept())
    (True, True)
    """
    began = _time.perf_counter()
    prob = check_problem(times, values, limits, start, end, None, None, joints, refine)
    if not any(prob.limited(j, p) for j in range(prob.n_joints) for p in (1, 2, 3)):
        raise InputError("limits: the shortest time needs a velocity, acceleration or jerk limit", keyword="limits")
    prob.check_knots_in_range()
    unit = None
    if sample_period is not None:
        unit = float(sample_period)
        if not (np.isfinite(unit) and unit > 0):
            raise InputError(f"sample_period: must be positive, got {sample_period!r}", keyword="sample_period")
    test = _Test(prob, refine, solver, unit)
    lower = _lower_bounds(prob, unit)
    given = np.diff(prob.times) if unit is None else np.maximum(np.rint(np.diff(prob.times) / unit), 1.0)
    segments = _segment_minimum(prob, refine, solver, unit, lower)
    extra = [np.diff(np.asarray(t, dtype=float)) if unit is None else
             np.maximum(np.rint(np.diff(np.asarray(t, dtype=float)) / unit), 1.0) for t in starts]
    results, sweeps = [], 0
    # a start the caller found (the min-jerk shape's optimum) stands in for the given times it improved on
    for first in (extra[0], segments, *extra[1:]) if extra else (given, segments):
        d = _uniform(test, first, unit, rtol)
        uniform = float(d.sum())
        d, made = _sweeps(test, d, lower, unit, rtol, max_sweeps)
        sweeps += made
        results.append((float(d.sum()), uniform, d))
    best = min(results, key=lambda r: r[0])[2]
    out_times, kept = _final(prob, test, best, unit, refine, solver, rtol)
    scale = 1.0 if unit is None else unit
    return ShortestTime(out_times, float(out_times[-1] - out_times[0]), kept, results[0][0] * scale,
                        results[1][0] * scale, results[0][1] * scale, results[1][1] * scale, refine,
                        test.evaluations, sweeps, _time.perf_counter() - began)


#: Stretches of (1 + rtol) the final solve may take when the solver turns down times its test accepted.
_FINAL_TRIES = 6


def _final(prob: LimitProblem, test: _Test, best: np.ndarray, unit: float | None, refine: int, solver: str,
           rtol: float) -> tuple[np.ndarray, KeptLimits]:
    """The kept-limits trajectory at the best durations, slowed by a hair where the solver's verdict wavers.

    At the feasibility boundary an interior-point solver may call the same program feasible once and
    infeasible the next (the tolerance of its certificates); a stretch by the search's own accuracy
    takes the times back inside.
    """
    durations = np.asarray(best, dtype=float)
    for attempt in range(_FINAL_TRIES):
        out_times = test.times(durations)
        try:
            return out_times, keep_limits(out_times, prob.values, prob.limits, prob.start_state, prob.end_state,
                                          refine=refine, solver=solver, compare=False, joints=prob.joint_names)
        except NumericalError:
            if attempt == _FINAL_TRIES - 1:
                raise
            durations = durations * (1.0 + rtol)
            if unit is not None:
                durations = np.ceil(durations - 1e-9)
    raise AssertionError("unreachable")


def _lower_bounds(prob: LimitProblem, unit: float | None) -> np.ndarray:
    """No segment can be shorter than its largest joint move over that joint's velocity limit."""
    step = np.abs(np.diff(prob.values, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.nan_to_num(step / prob.limits["velocity"][None, :], nan=0.0).max(axis=1)
    floor = 1e-6 * float(prob.times[-1] - prob.times[0])
    need = np.maximum(need, floor)
    return need if unit is None else np.maximum(np.floor(need / unit), 1.0)


def _segment_minimum(prob: LimitProblem, refine: int, solver: str, unit: float | None,
                     lower: np.ndarray) -> np.ndarray:
    """Each segment's shortest duration alone, at rest at its ends (the table's own end states at the ends)."""
    count = prob.times.size - 1
    out = np.zeros(count)
    rest = np.zeros((2, prob.n_joints))
    for i in range(count):
        first = prob.start if i == 0 else rest
        last = prob.end if i == count - 1 else rest
        sub = replace(prob, times=np.array([0.0, 1.0]), values=prob.values[i: i + 2], start=first, end=last,
                      scaling=Scaling.of(np.array([0.0, 1.0]), prob.values[i: i + 2]))
        test = _Test(sub, refine, solver, unit)
        out[i] = _smallest(test, lambda d, i=0: np.array([d]), float(lower[i]),
                           max(2.0 * float(lower[i]), float(np.diff(prob.times)[i]) / (unit or 1.0)),
                           unit, 1e-2)
    return out


def _smallest(test: _Test, build, lo: float, hi: float, unit: float | None, rtol: float) -> float:
    """The smallest feasible ``x`` with ``test(build(x))``, ``lo`` < x, searched from ``hi`` (grown if needed)."""
    grow = 0
    while not test(build(hi)):
        lo, hi = hi, _GALLOP * hi
        grow += 1
        if grow > 30:
            raise NumericalError("limits: no duration keeps the limits (an end state beyond them?)",
                                 keyword="limits")
    return _bisect(test, build, lo, hi, unit, rtol)


def _bisect(test: _Test, build, lo: float, hi: float, unit: float | None, rtol: float) -> float:
    """Bisection between an infeasible (or unknown lower bound) ``lo`` and a feasible ``hi``."""
    while True:
        if unit is None:
            if hi - lo <= rtol * hi:
                return hi
            mid = 0.5 * (lo + hi)
        else:
            if hi - lo <= max(1.0, np.floor(rtol * hi)):
                return hi
            mid = float(np.floor(0.5 * (lo + hi)))
        if test(build(mid)):
            hi = mid
        else:
            lo = mid


def _uniform(test: _Test, durations: np.ndarray, unit: float | None, rtol: float) -> np.ndarray:
    """``durations`` uniformly stretched (or shrunk) to the shortest feasible, on the grid when there is one."""
    def build(scale: float) -> np.ndarray:
        d = durations * scale
        return d if unit is None else np.maximum(np.ceil(d - 1e-9), 1.0)

    scale = 1.0
    if test(build(scale)):
        lo = 0.5
        while test(build(lo)) and lo > 1e-6:
            scale, lo = lo, 0.5 * lo
        best = _bisect(test, build, lo, scale, None, rtol)
    else:
        best = _smallest(test, build, 1.0, _GALLOP, None, rtol)
    return build(best)


def _sweeps(test: _Test, d: np.ndarray, lower: np.ndarray, unit: float | None, rtol: float,
            max_sweeps: int) -> tuple[np.ndarray, int]:
    """Shrink one duration at a time, longest first, while a sweep gains at least ``rtol``."""
    d = d.astype(float).copy()
    for sweep in range(1, max_sweeps + 1):
        before = float(d.sum())
        for i in np.argsort(-d):
            d[i] = _shrink(test, d, int(i), float(lower[i]), unit, rtol)
        if before - float(d.sum()) <= rtol * before:
            return d, sweep
    return d, max_sweeps


def _shrink(test: _Test, d: np.ndarray, i: int, floor: float, unit: float | None, rtol: float) -> float:
    """The shortest feasible duration of segment ``i`` with the others held, from its feasible ``d[i]``."""
    def build(x: float) -> np.ndarray:
        trial = d.copy()
        trial[i] = x
        return trial

    hi = float(d[i])
    step = max(rtol * hi, 1.0) if unit is not None else rtol * hi
    while True:
        trial = max(hi - step, floor)
        if unit is not None:
            trial = float(np.floor(trial))
        if trial >= hi or not test(build(trial)):
            lo = trial
            break
        hi = trial
        if hi <= floor:
            return hi
        step *= _GALLOP
    return _bisect(test, build, lo, hi, unit, rtol)
