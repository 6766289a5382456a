"""Choose the knot times of a minimum-jerk trajectory.

The knot values and their order are given; the times are free.  The
trajectory through them is the C4 quintic spline at rest at both ends (the
continuous minimum-jerk solution, see :mod:`minjerk_cli.splines.quintic`).

* :func:`jerk_cost_gradient` -- the summed jerk cost ``1/2 int theta'''^2 dt``
  and its exact gradient with respect to every knot time.
* :func:`retime` -- knot times that minimize the jerk cost at a fixed
  duration (``"jerk"``), the duration under velocity, acceleration and jerk
  limits (``"time"``), or a weighted mix of both (``"time-jerk"``).

This module checks the arguments and runs the steps; the spline and its cost
are :mod:`minjerk_cli.core.retime_spline`, its peaks against the limits
:mod:`minjerk_cli.core.retime_limits`, the optimizers
:mod:`minjerk_cli.core.retime_optimize`.  Putting the result on a sample grid
is :mod:`minjerk_cli.core.snap`'s work.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.retime_candidates import ExactLimits
from minjerk_cli.core.retime_limits import _exact_ratio, _fit_uniform, _grid_ratio
from minjerk_cli.core.retime_optimize import MIN_DURATION_FRACTION, _optimize_jerk, _optimize_limited
from minjerk_cli.core.retime_spline import _cost_and_gradient, _pieces, _times_from
from minjerk_cli.core.retime_sqp import _optimize_time
from minjerk_cli.errors import InputError, NumericalError

__all__ = [
    "check_objective",
    "MIN_DURATION_FRACTION",
    "OBJECTIVES",
    "RetimeOutcome",
    "jerk_cost_gradient",
    "retime",
]

#: The objectives :func:`retime` knows.
OBJECTIVES = ("jerk", "time", "time-jerk")


@dataclass(frozen=True, eq=False)
class RetimeOutcome:
    """What :func:`retime` chose, and what it is compared against.

    Attributes
    ----------
    objective : str
        ``"jerk"``, ``"time"`` or ``"time-jerk"``.
    times : ndarray, shape (L,)
        The chosen knot times [s]; ``times[0]`` is the given start.
    duration : float
        ``times[-1] - times[0]`` [s].
    jerk_cost : float
        Summed ``1/2 int theta'''^2 dt`` over joints [units^2/s^5] at ``times``.
    baseline_times : ndarray, shape (L,)
        What the result is compared with: the given times for ``"jerk"``;
        for ``"time"`` and ``"time-jerk"`` the given times scaled by one
        factor to the shortest duration that meets the limits.
    baseline_duration : float
        [s].
    baseline_jerk_cost : float
        [units^2/s^5].
    iterations : int
        Optimizer iterations (0 when there was nothing to optimize).
    seconds : float
        Wall time of the call [s].
    feasible : bool
        Whether ``times`` meet every limit given (checked on the
        ``check_period`` grid, or exactly when it is None); always True
        for ``"time"`` and ``"time-jerk"``, and when no limits are given.
    """

    objective: str
    times: np.ndarray
    duration: float
    jerk_cost: float
    baseline_times: np.ndarray
    baseline_duration: float
    baseline_jerk_cost: float
    iterations: int
    seconds: float
    feasible: bool


def jerk_cost_gradient(times, values) -> tuple[float, np.ndarray]:
    """Jerk cost of the quintic spline through the knots and its gradient in the knot times.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s], strictly increasing, ``L >= 2``.
    values : array_like, shape (L,) or (L, J)
        Knot values [units].

    Returns
    -------
    cost : float
        ``sum_j 1/2 int theta_j'''(t)^2 dt`` over ``[t_0, t_{L-1}]``
        [units^2/s^5], exact (Gauss-Legendre on each piece).
    grad : ndarray, shape (L,)
        ``d cost / d t_i`` with the values fixed [units^2/s^6].

    Notes
    -----
    With ``theta`` the C4 quintic at rest at both ends and the values held
    fixed:

    * interior knot: ``dJ/dt_i = sum_j theta'(t_i) (theta^(5)(t_i+) - theta^(5)(t_i-))``;
    * last knot: ``dJ/dt_{L-1} = -1/2 sum_j theta'''(t_{L-1}-)^2``;
    * first knot: ``dJ/dt_0 = +1/2 sum_j theta'''(t_0+)^2``.

    The gradient sums to zero (shifting every time changes nothing) and
    ``sum_i t_i grad_i = -5 cost`` (stretched by s, the cost scales as s^-5).

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.core.retime import jerk_cost_gradient
    >>> cost, grad = jerk_cost_gradient([0.0, 1.0], [[0.0], [1.0]])
    >>> round(cost, 6)  # the quintic 10t^3 - 15t^4 + 6t^5: 1/2 * 720
    360.0
    >>> np.round(grad, 6).tolist()  # +-1/2 * jerk(end)^2 = +-1/2 * 60^2; also -5 cost / T
    [1800.0, -1800.0]
    """
    times, values = _check_table(times, values)
    return _cost_and_gradient(_pieces(times, values), np.diff(times))


# ---------------------------------------------------------------------------
# validation


def _check_table(times, values) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise InputError(f"times: expected a 1-D array of at least 2 knot times, got shape {times.shape}")
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[0] != times.size or values.shape[1] == 0:
        raise InputError(f"values: expected shape ({times.size}, J) to match times, got {values.shape}")
    if not np.all(np.isfinite(times)):
        raise InputError(f"times: every knot time must be finite, got {times.tolist()}")
    if not np.all(np.isfinite(values)):
        raise InputError("values: every knot value must be finite (found NaN or inf)")
    gaps = np.diff(times)
    if not np.all(gaps > 0.0):
        k = int(np.argmax(~(gaps > 0.0)))
        raise InputError(f"times: knot times must increase strictly, got times[{k}] = {times[k]:g} "
                         f"and times[{k + 1}] = {times[k + 1]:g}")
    return times, values


def _check_baseline(baseline, request) -> np.ndarray | None:
    """The baseline's durations, checked against the table (None: none given)."""
    if baseline is None:
        return None
    base = np.asarray(baseline, dtype=float)
    if base.shape != request.times.shape or not np.all(np.isfinite(base)) or not np.all(np.diff(base) > 0.0):
        raise InputError(f"baseline: expected {request.times.size} increasing knot times, got {base.tolist()}")
    if base[0] != request.times[0]:
        raise InputError(f"baseline: must start at the first knot time {request.times[0]:g}, got {base[0]:g}")
    return np.diff(base)


def _check_limits(name: str, limit, n_joints: int) -> np.ndarray:
    """1/limit per joint (0 where there is no limit)."""
    if limit is None:
        return np.zeros(n_joints)
    arr = np.asarray(limit, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_joints, float(arr))
    if arr.shape != (n_joints,):
        raise InputError(f"{name}: expected one limit per joint, shape ({n_joints},), got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise InputError(f"{name}: limits must be > 0 (inf for no limit), got {arr.tolist()}")
    return 1.0 / arr


# ---------------------------------------------------------------------------
# the public entry point


def check_objective(objective: str, weight: float | None) -> float | None:
    """The objective and its weight, checked: the weight only, and always, for ``"time-jerk"``, in [0, 1].

    Examples
    --------
    >>> check_objective("time-jerk", 0.25)
    0.25
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective: {objective!r} is not one of {', '.join(map(repr, OBJECTIVES))}",
                         keyword="retime")
    if objective == "time-jerk":
        if weight is None:
            raise InputError("weight: objective 'time-jerk' needs a weight in [0, 1] (1 = time only, 0 = jerk only)",
                             keyword="weight")
        try:
            weight = float(weight)
        except (TypeError, ValueError):
            raise InputError(f"weight: expected a number in [0, 1], got {weight!r}", keyword="weight") from None
        if not 0.0 <= weight <= 1.0:
            raise InputError(f"weight: {weight!r} is outside [0, 1] (1 = time only, 0 = jerk only)", keyword="weight")
    elif weight is not None:
        raise InputError(f"weight: {weight!r} is only used by objective 'time-jerk', not {objective!r}; leave it out",
                         keyword="weight")
    return weight


def retime(times, values, objective: str, *, weight: float | None = None, velocity=None, acceleration=None,
           jerk=None, check_period: float | None = None, baseline=None) -> RetimeOutcome:
    """Knot times for the minimum-jerk trajectory through the given knot values.

    Parameters
    ----------
    times : array_like, shape (L,)
        Given knot times [s], strictly increasing: the start of the
        optimizers and, for ``"jerk"``, the baseline (and the duration kept).
    values : array_like, shape (L,) or (L, J)
        Knot values [units], visited in this order.
    objective : {"jerk", "time", "time-jerk"}
        * ``"jerk"``: keep the duration, choose the interior times that
          minimize the summed jerk cost.  Limits, if given, are checked
          (``feasible``), not imposed.
        * ``"time"``: the shortest duration at which every joint stays
          within its limits.
        * ``"time-jerk"``: minimize ``weight T/T0 + (1 - weight) J/J0``
          within the limits and no longer than ``T0``, where ``T0`` and
          ``J0`` are the duration and jerk cost of the given times scaled
          by one factor onto the limits.  ``weight = 1`` is ``"time"``;
          ``weight = 0`` is the least jerk that meets the limits in ``T0``
          (without that cap the jerk cost, ~T^-5, would push T to infinity).
    weight : float in [0, 1], optional
        Only, and required, for ``"time-jerk"``.
    velocity, acceleration, jerk : array_like, shape (J,), optional
        Largest |first|, |second|, |third| derivative per joint
        [units/s, units/s^2, units/s^3]; ``inf`` is no limit, None none at
        all.  ``"time"`` and ``"time-jerk"`` need at least one.
    check_period : float, optional
        Sample period [s] of the grid on which the limits are checked and
        met (samples at multiples of it, plus both ends).  None checks the
        exact extrema of each spline piece, which meets the limits on every
        grid.
    baseline : array_like, shape (L,), optional
        ``"time"``, ``"time-jerk"``: baseline knot times from ``times[0]``
        that meet the limits (a caller's duration fit), for the given times
        scaled onto the limits.

    Returns
    -------
    RetimeOutcome

    Raises
    ------
    InputError
        An unknown objective, a misplaced weight, missing limits, a bad table.
    NumericalError
        When the optimizer diverges.

    Notes
    -----
    A fixed shape stretched by ``s`` divides ``r_p = (peak_p / limit_p)^(1/p)``
    by ``s``.  The constraints are ``r <= 1`` for every joint and order at
    every knot and interior extremum of every piece (the roots of the next
    derivative): ``"time"`` by sequential quadratic programming with exact,
    banded gradients (:mod:`minjerk_cli.core.retime_sqp`, linear in the
    knots per iteration), ``"time-jerk"`` by SLSQP; the result is scaled by
    one factor onto the limits of the check, and the baseline returned if
    it is better.  ``"jerk"`` runs L-BFGS with the exact gradient.  No interval
    is shorter than ``MIN_DURATION_FRACTION`` of the mean.

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.core.retime import retime
    >>> values = [[0.0], [10.0], [10.5], [30.0]]
    >>> out = retime([0, 1, 2, 3], values, "jerk")
    >>> bool(out.jerk_cost < out.baseline_jerk_cost), out.duration
    (True, 3.0)
    >>> fast = retime([0, 1, 2, 3], values, "time", velocity=[20.0], acceleration=[40.0])
    >>> bool(fast.duration < fast.baseline_duration), fast.feasible
    (True, True)
    """
    started = _time.perf_counter()
    weight = check_objective(objective, weight)
    request = _Request.checked(times, values, velocity, acceleration, jerk, check_period)
    if objective == "jerk":
        return _least_jerk(request, started)
    return _within_limits(request, objective, weight, started, _check_baseline(baseline, request))


# ---------------------------------------------------------------------------
# the steps of retime


@dataclass(frozen=True, eq=False)
class _Request:
    """The checked arguments of one :func:`retime` call, and the measures its steps take of durations."""

    times: np.ndarray
    values: np.ndarray
    inv_limit: np.ndarray  # (3, J): 1/limit, 0 where there is none or the joint stays put
    check_period: float | None

    @classmethod
    def checked(cls, times, values, velocity, acceleration, jerk, check_period) -> _Request:
        """The table, the check period and the limits of :func:`retime`, checked in that order."""
        times, values = _check_table(times, values)
        if check_period is not None:
            check_period = float(check_period)
            if not (math.isfinite(check_period) and check_period > 0.0):
                raise InputError(f"check_period: expected a sample period > 0 s or None, got {check_period!r}")
        n_joints = values.shape[1]
        inv_limit = np.stack([_check_limits(name, lim, n_joints)
                              for name, lim in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk))])
        # a joint that stays put has nothing to limit (only rounding noise, which
        # a tiny limit would blow up)
        inv_limit = np.where(cls._moving(values)[None, :], inv_limit, 0.0)
        return cls(times, values, inv_limit, check_period)

    @staticmethod
    def _moving(values: np.ndarray) -> np.ndarray:
        return np.ptp(values, axis=0) > 0.0

    @property
    def t0(self) -> float:
        return float(self.times[0])

    @property
    def given(self) -> np.ndarray:
        return np.diff(self.times)

    @property
    def limited(self) -> bool:
        return bool(np.any(self.inv_limit > 0.0))

    def exact_ratio(self, durations: np.ndarray) -> float:
        return _exact_ratio(durations, self.t0, self.values, self.inv_limit)

    def ratio(self, durations: np.ndarray) -> float:
        """The worst ratio on the check grid, or exactly when there is none."""
        if self.check_period is None:
            return self.exact_ratio(durations)
        return _grid_ratio(durations, self.t0, self.values, self.inv_limit, self.check_period)

    def fit(self, durations: np.ndarray, *, grow_only: bool = False) -> np.ndarray:
        """:func:`_fit_uniform` on the check grid, falling back to the exact check (feasible on every grid)."""
        return _fit_uniform(durations, self.ratio, grow_only=grow_only, fallback=self.exact_fit)

    def exact_fit(self, durations: np.ndarray) -> np.ndarray:
        return _fit_uniform(durations, self.exact_ratio)

    def cost(self, durations: np.ndarray) -> float:
        return _cost_and_gradient(_pieces(_times_from(self.t0, durations), self.values), durations)[0]

    def require_limits(self, objective: str) -> None:
        """Refuse ``"time"`` and ``"time-jerk"`` without a finite limit on a joint that moves."""
        if self.limited:
            return
        if not np.any(self._moving(self.values)):
            raise InputError(f"values: objective {objective!r} needs a joint that moves; every joint stays put")
        raise InputError(f"velocity, acceleration, jerk: objective {objective!r} needs at least one finite limit "
                         "on a joint that moves, got none")


def _least_jerk(request: _Request, started: float) -> RetimeOutcome:
    """``"jerk"``: the interior times of least jerk cost at the given duration, the limits checked, not imposed."""
    given = request.given
    if given.size > 1:
        best, iterations = _optimize_jerk(request.t0, given, request.values)
    else:
        best, iterations = given, 0
    if not request.cost(best) <= request.cost(given):  # the optimizer never returns worse than its start, but be sure
        best = given
    # the exact peaks bound those on any grid: the grid is only sampled when they break a limit
    feasible = (not request.limited) or request.exact_ratio(best) <= 1.0 or request.ratio(best) <= 1.0
    chosen = _times_from(request.t0, best)
    chosen[-1] = request.times[-1]  # the duration is kept: exactly, not up to a cumsum's rounding
    return _outcome("jerk", request.values, chosen, request.times, iterations, started, feasible)


def _within_limits(request: _Request, objective: str, weight: float | None, started: float,
                   baseline: np.ndarray | None = None) -> RetimeOutcome:
    """``"time"`` and ``"time-jerk"``: the optimum within the limits, or the baseline when that is better."""
    request.require_limits(objective)
    given, t0 = request.given, request.t0
    if baseline is None:
        baseline = request.fit(given)
    base_cost = request.cost(baseline)
    if given.size == 1:
        # one interval: the uniform scaling is the only choice
        base_times = _times_from(t0, baseline)
        return _outcome(objective, request.values, base_times, base_times, 0, started, True)
    best, iterations = _optimize_within_limits(request, objective, weight, baseline, base_cost)
    if _worse_than(objective, weight, best, request.cost(best), baseline, base_cost):
        best = baseline  # a local optimum worse than the uniform fit: keep the fit
    return _outcome(objective, request.values, _times_from(t0, best), _times_from(t0, baseline), iterations,
                    started, True)


def _optimize_within_limits(request: _Request, objective: str, weight: float | None, baseline: np.ndarray,
                            base_cost: float) -> tuple[np.ndarray, int]:
    """From the exactly feasible uniform fit, the optimum put back onto the limits of the check.

    ``"time"``: :func:`minjerk_cli.core.retime_sqp._optimize_time`; ``"time-jerk"``: SLSQP.
    """
    start = request.exact_fit(request.given)  # a feasible start
    if objective == "time":
        found, iterations = _optimize_time(start, request.values, request.inv_limit)
        return request.fit(found), iterations
    model = ExactLimits(request.values, request.inv_limit)
    cap = float(np.sum(baseline))
    found, iterations = _optimize_limited(request.t0, start, request.values, model, weight=weight, cap=cap,
                                          norm_t=cap, norm_j=base_cost)
    # repair only: the optimum need not touch a limit (small weights sit on the cap)
    return request.fit(found, grow_only=True), iterations


def _worse_than(objective: str, weight: float | None, best: np.ndarray, cost: float, baseline: np.ndarray,
                base_cost: float) -> bool:
    """Whether ``best`` scores worse on the objective than the uniform fit ``baseline``."""
    if objective == "time":
        return bool(np.sum(best) > np.sum(baseline))
    norm_t, norm_j = float(np.sum(baseline)), base_cost
    return bool(weight * np.sum(best) / norm_t + (1 - weight) * cost / norm_j
                > weight * np.sum(baseline) / norm_t + (1 - weight))


def _outcome(objective, values, times, base, iterations, started, feasible):
    times = np.array(times, dtype=float)
    base = np.array(base, dtype=float)
    t0 = float(times[0])
    cost = _cost_and_gradient(_pieces(times, values), np.diff(times))[0]
    base_cost = _cost_and_gradient(_pieces(base, values), np.diff(base))[0]
    if not (np.all(np.isfinite(times)) and math.isfinite(cost) and math.isfinite(base_cost)):
        raise NumericalError(f"retime {objective}: non-finite result (times {times.tolist()}, jerk cost {cost!r})")
    times.flags.writeable = False
    base.flags.writeable = False
    return RetimeOutcome(
        objective=objective, times=times, duration=float(times[-1] - t0), jerk_cost=float(cost),
        baseline_times=base, baseline_duration=float(base[-1] - t0), baseline_jerk_cost=float(base_cost),
        iterations=int(iterations), seconds=_time.perf_counter() - started, feasible=bool(feasible),
    )
