"""The one scoring module every command uses.

All methods are scored the same way so comparisons are honest:

* **cost** [units^2/s^5]: the paper's metric, Eq. (20)'s stencil on the
  trajectory *sampled on the h grid*, ``1/2 sum_{i=1}^{N-1} (S_i/(2h^3))^2 h``.
  ``S_i`` is the sum of two consecutive third differences, so it is blind to
  an alternating ``(-1)^k`` component of the samples.
* **cost_controller** [units^2/s^5]: the jerk a controller executes when it
  steps through the samples, ``1/2 sum (Delta^3 theta_i / h^3)^2 h`` over
  every written sample with the rest extension at the ends (theta_k =
  theta_0 before the start and theta_N after the end, when the motion is at
  rest there), and **peak_jerk_controller** = ``max |Delta^3 theta_i| / h^3``.
  A zig-zag costs here what it costs the robot.
* **zigzag_max** [units]: the amplitude of the alternating component,
  ``max |Delta^6 theta| / 64`` (exact for a zig-zag of linearly varying
  amplitude, zero for any polynomial of degree <= 5).
* **cost_continuous**: for methods with a continuous form, the exact
  ``1/2 int theta'''^2 dt``.
* knot errors, end derivatives, peak |velocity|, |acceleration|, |jerk| (from
  the continuous form where there is one, otherwise from the differences of
  Eq. 19 on the rest-extended sequence), the position range and every
  violation of the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.problem import discrete_cost

if TYPE_CHECKING:
    from minjerk_cli.knots import JointLimits
    from minjerk_cli.problem import Problem
    from minjerk_cli.solvers.base import Continuous, Result

__all__ = [
    "DERIVATIVES", "Score", "Violation", "continuous_cost", "continuous_derivatives", "differences",
    "discrete_cost", "score", "score_samples", "violations",
]

#: Derivative names and orders used throughout (reports, CSV, limits).
DERIVATIVES = (("velocity", 1), ("acceleration", 2), ("jerk", 3))
#: The derivative quantities a limit can bound, with the power of 1/T they scale with.
SCALING = {"velocity": 1, "acceleration": 2, "jerk": 3}


def _third_differences(samples: np.ndarray, rest: bool) -> np.ndarray:
    """``Delta^3 theta_i`` over the samples, extended at rest by three samples at each end when ``rest``."""
    if rest:
        ext = np.concatenate([samples[:1], samples[:1], samples[:1], samples, samples[-1:], samples[-1:],
                              samples[-1:]], axis=0)
    else:
        ext = samples
    d3 = ext[3:] - ext[:-3]
    d3 += 3.0 * (ext[1:-2] - ext[2:-1])
    return d3


def differences(samples: np.ndarray, h: float) -> dict[str, np.ndarray]:
    """Central differences of Eq. (19) at every sample, with the rest extension.

    Returns
    -------
    dict
        ``velocity``, ``acceleration``, ``jerk``: each shape (N+1, K) [units/s^k].

    Examples
    --------
    >>> import numpy as np
    >>> d = differences(np.arange(6.0)[:, None] ** 2, 1.0)
    >>> d["acceleration"][2:4, 0].tolist()
    [2.0, 2.0]
    """
    ext = np.concatenate([samples[:1], samples[:1], samples, samples[-1:], samples[-1:]], axis=0)
    m = samples.shape[0]
    prev2, prev1, mid, next1, next2 = (ext[i:i + m] for i in range(5))
    velocity = next1 - prev1
    velocity *= 1.0 / (2.0 * h)
    acceleration = next1 + prev1
    acceleration -= 2.0 * mid
    acceleration *= 1.0 / h**2
    jerk = next2 - prev2
    jerk += 2.0 * (prev1 - next1)
    jerk *= 1.0 / (2.0 * h**3)
    return {"velocity": velocity, "acceleration": acceleration, "jerk": jerk}


def continuous_derivatives(rep: Continuous, times: np.ndarray) -> dict[str, np.ndarray]:
    """Velocity, acceleration and jerk of a continuous form at ``times``, each (len, K)."""
    return {name: np.asarray(rep(times, order)) for name, order in DERIVATIVES}


@dataclass(frozen=True)
class Violation:
    """One joint limit a trajectory breaks.

    Attributes
    ----------
    joint : str
    quantity : {"position", "velocity", "acceleration", "jerk"}
    peak : float
        The extreme value beyond the range (position) or the largest magnitude [units/s^k].
    limit : float
        The bound it crosses.
    time : float
        When [s].
    column : int
        Column of the trajectory (the joint, for one table).
    """

    joint: str
    quantity: str
    peak: float
    limit: float
    time: float
    column: int


def _peaks(values: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest |value| per column and its time, without an |values| temporary."""
    hi = values.max(axis=0)
    lo = values.min(axis=0)
    neg = -lo > hi
    where = np.where(neg, np.argmin(values, axis=0), np.argmax(values, axis=0))
    return np.where(neg, -lo, hi), times[where]


def violations(times: np.ndarray, samples: np.ndarray, derivatives: dict[str, np.ndarray],
               limits: JointLimits | None, columns: tuple[str, ...], *,
               peaks: dict[str, tuple[np.ndarray, np.ndarray]] | None = None) -> list[Violation]:
    """Every limit a trajectory breaks (limits per joint, repeated over a batch's columns).

    Parameters
    ----------
    times : ndarray, shape (N+1,)
    samples : ndarray, shape (N+1, K)
    derivatives : dict of str -> ndarray (N+1, K)
    limits : JointLimits or None
    columns : tuple of str, length K
        The joint name of every column.
    peaks : dict, optional
        Precomputed ``quantity -> (peak, time)`` per column.
    """
    if limits is None:
        return []
    k = samples.shape[1]
    reps = k // limits.velocity.size
    out: list[Violation] = []
    pmax, pmin = np.tile(limits.position_max, reps), np.tile(limits.position_min, reps)
    if np.isfinite(pmax).any() or np.isfinite(pmin).any():
        hi, lo = samples.max(axis=0), samples.min(axis=0)
        for c in np.flatnonzero(hi > pmax):
            t = times[int(np.argmax(samples[:, c]))]
            out.append(Violation(columns[c], "position", float(hi[c]), float(pmax[c]), float(t), int(c)))
        for c in np.flatnonzero(lo < pmin):
            t = times[int(np.argmin(samples[:, c]))]
            out.append(Violation(columns[c], "position", float(lo[c]), float(pmin[c]), float(t), int(c)))
    for quantity in SCALING:
        bound = np.tile(getattr(limits, quantity), reps)
        if not np.isfinite(bound).any():
            continue
        peak, when = peaks[quantity] if peaks is not None else _peaks(derivatives[quantity], times)
        for c in np.flatnonzero(peak > bound):
            out.append(Violation(columns[c], quantity, float(peak[c]), float(bound[c]), float(when[c]), int(c)))
    out.sort(key=lambda v: (v.column, ("position", *SCALING).index(v.quantity)))
    return out


@dataclass(eq=False)
class Score:
    """Per-column figures of one trajectory (arrays of shape (K,) unless noted).

    Attributes
    ----------
    cost : ndarray
        Eq. (20)'s discrete jerk cost on the h grid [units^2/s^5].
    cost_controller : ndarray
        The jerk cost a controller stepping through the samples executes [units^2/s^5].
    peak_jerk_controller : ndarray
        Largest ``|Delta^3 theta| / h^3`` [units/s^3].
    zigzag_max : ndarray
        Largest alternating component of the samples [units].
    cost_continuous : ndarray or None
        Exact continuous cost, for methods with a continuous form.
    knot_errors : ndarray, shape (L, K)
        Trajectory minus knot value at each knot [units].
    knot_error_rms, knot_error_max : ndarray
        RMS and max |error| over all knots.
    endpoint : dict of str -> ndarray, shape (2, K)
        Velocity, acceleration, jerk at t = 0 and t = T.
    peak : dict of str -> ndarray
        Largest |velocity|, |acceleration|, |jerk| over the samples.
    peak_time : dict of str -> ndarray
        Sample time of each peak [s].
    position_min, position_max : ndarray
        Range of the samples [units].
    span : ndarray
        Range of the knot values [units] (the scale of relative figures).
    derivatives_from : str
        ``"continuous"`` or ``"differences"``.
    violations : list of Violation
        Joint limits broken on the sample grid.
    """

    cost: np.ndarray
    cost_controller: np.ndarray
    peak_jerk_controller: np.ndarray
    zigzag_max: np.ndarray
    cost_continuous: np.ndarray | None
    knot_errors: np.ndarray
    knot_error_rms: np.ndarray
    knot_error_max: np.ndarray
    endpoint: dict[str, np.ndarray]
    peak: dict[str, np.ndarray]
    peak_time: dict[str, np.ndarray]
    position_min: np.ndarray
    position_max: np.ndarray
    span: np.ndarray
    derivatives_from: str
    violations: list[Violation] = field(default_factory=list)

    def take(self, columns: np.ndarray, names: tuple[str, ...] | None = None) -> Score:
        """The figures of some columns (one table of a batch), renumbered from 0."""
        columns = np.asarray(columns)
        first = int(columns[0])

        def pick(value):
            if isinstance(value, np.ndarray):
                return value[..., columns]
            if isinstance(value, dict):
                return {k: v[..., columns] for k, v in value.items()}
            return value

        kept = [v for v in self.violations if v.column in set(columns.tolist())]
        out = {f.name: pick(getattr(self, f.name)) for f in fields(self) if f.name != "violations"}
        return Score(**out, violations=[
            Violation(v.joint, v.quantity, v.peak, v.limit, v.time, v.column - first) for v in kept])

    def batched(self, batch: int) -> Score:
        """The figures with the column axis split into (B, J) and B first (a batch's view)."""

        def split(value):
            if isinstance(value, np.ndarray):
                shaped = value.reshape(value.shape[:-1] + (batch, -1))
                return np.moveaxis(shaped, -2, 0)
            if isinstance(value, dict):
                return {k: split(v) for k, v in value.items()}
            return value

        out = {f.name: split(getattr(self, f.name)) for f in fields(self) if f.name != "violations"}
        return Score(**out, violations=list(self.violations))


def score_samples(
    problem: Problem,
    samples: np.ndarray,
    continuous: Continuous | None = None,
    derivatives: dict[str, np.ndarray] | None = None,
    *,
    targets: np.ndarray | None = None,
) -> Score:
    """Score a sampled trajectory against the problem's knots and limits.

    Parameters
    ----------
    problem : Problem
    samples : ndarray, shape (N+1, K)
    continuous : Continuous, optional
        When given, derivatives and ``cost_continuous`` come from it.
    derivatives : dict, optional
        Precomputed output of :func:`differences` or
        :func:`continuous_derivatives` (to share with CSV writing).
    targets : ndarray, shape (L, K), optional
        Knot values to measure the errors against (default the problem's).

    Examples
    --------
    >>> import numpy as np, minjerk_cli as mj
    >>> from minjerk_cli.problem import Problem
    >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.001)
    >>> s = score_samples(Problem.from_knots(k), mj.plan(k, method="quintic").positions)
    >>> bool(s.knot_error_max[0] < 1e-12), bool(abs(s.cost_controller[0] / 360 - 1) < 0.01)
    (True, True)
    """
    h = problem.h
    times = problem.times
    if derivatives is None:
        derivatives = continuous_derivatives(continuous, times) if continuous is not None else differences(samples, h)
    values = problem.values if targets is None else targets
    errors = samples[problem.knot_index] - values
    if continuous is not None:
        ends = np.array([0.0, float(times[-1])])
        endpoint = {name: np.asarray(continuous(ends, order)) for name, order in DERIVATIVES}
    else:
        endpoint = {name: derivatives[name][[0, -1]] for name, _ in DERIVATIVES}
    peaks = {name: _peaks(derivatives[name], times) for name, _ in DERIVATIVES}
    d3 = _third_differences(samples, rest=problem.knots.at_rest)
    with np.errstate(over="ignore"):
        scale = 1.0 / h**3
        cost_controller = 0.5 * h * scale**2 * np.einsum("ik,ik->k", d3, d3)
        d6 = d3[3:] - d3[:-3]
        d6 += 3.0 * (d3[1:-2] - d3[2:-1])
        zigzag = _peaks(d6, np.zeros(d6.shape[0]))[0] / 64.0 if d6.shape[0] else np.zeros(samples.shape[1])
        peak_ctrl = _peaks(d3, np.zeros(d3.shape[0]))[0] * scale
        cost = discrete_cost(samples, h)
    return Score(
        cost=cost,
        cost_controller=cost_controller,
        peak_jerk_controller=peak_ctrl,
        zigzag_max=zigzag,
        cost_continuous=continuous_cost(continuous) if continuous is not None else None,
        knot_errors=errors,
        knot_error_rms=np.sqrt(np.mean(errors**2, axis=0)),
        knot_error_max=np.max(np.abs(errors), axis=0),
        endpoint=endpoint,
        peak={k: v[0] for k, v in peaks.items()},
        peak_time={k: v[1] for k, v in peaks.items()},
        position_min=samples.min(axis=0),
        position_max=samples.max(axis=0),
        span=problem.values.max(axis=0) - problem.values.min(axis=0),
        derivatives_from="continuous" if continuous is not None else "differences",
        violations=violations(times, samples, derivatives, problem.knots.limits, problem.column_names, peaks=peaks),
    )


def score(result: Result, derivatives: dict[str, np.ndarray] | None = None) -> Score:
    """Score a solver result (see :func:`score_samples`)."""
    return score_samples(result.problem, result.samples, result.continuous, derivatives)
