"""Scoring samples at their own times: a trajectory CSV whose time steps are not all equal.

Logged trajectories carry timestamp jitter (1e-7 s at 1 kHz is normal), and
some are sampled unevenly on purpose.  Their figures are those of
:mod:`minjerk_cli.core.metrics`, with each difference formula replaced by the
one that is exact for the same polynomials on the actual times: Newton's
divided differences, computed as a cascade of first differences like the
uniform sweep.

* velocity and acceleration at ``t_i`` from the samples ``i-1, i, i+1`` (the
  points of Eq. 19): ``f[i-1,i] + f[i-1,i,i+1] (t_i - t_{i-1})`` and
  ``2 f[i-1,i,i+1]``; second order, and first order for the acceleration
  where the step changes abruptly (its error is ``(h_+ - h_-) / 3`` times the jerk);
* jerk at ``t_i`` from the samples ``i-2 .. i+2``: the third derivative at
  ``t_i`` of the quartic through them, second order;
* the controller's jerk ``6 f[i..i+3]``, weighted by ``(t_{i+3} - t_i) / 3``;
  the zig-zag amplitude ``6! f[i..i+6] ((t_{i+6} - t_i) / 6)^6 / 64``; the
  cost of Eq. (20) with the weights ``(t_{i+1} - t_{i-1}) / 2``;
* the knot errors from the quintic through the six samples nearest each knot
  time (the sample itself when one is at the knot time).

On equal steps every formula is the uniform one, and the rest extension at
the ends continues the first and the last step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from minjerk_cli.core.violations import column_peaks, find_violations
from minjerk_cli.model.score import Score

if TYPE_CHECKING:
    from minjerk_cli.model.problem import Problem

__all__ = ["STEP_RTOL", "TimeSteps", "divided_differences", "nonuniform_differences", "score_nonuniform",
           "time_steps", "values_at"]

#: Relative tolerance on the time steps being equal (a uniform grid, scored by the Eq. 19 sweep).
STEP_RTOL = 1e-6
#: Samples the knot errors interpolate between (a quintic).
INTERPOLATION_POINTS = 6


@dataclass(frozen=True)
class TimeSteps:
    """The time steps of a sampled trajectory.

    Attributes
    ----------
    uniform : bool
        Every step within :data:`STEP_RTOL` of the mean step.
    step : float
        The mean step when uniform (the grid's ``h``), else the median step [s].
    median : float
        The median step [s].
    jitter : float
        The largest deviation of a step from the median step [s].
    smallest, largest : float
        The extreme steps [s].
    """

    uniform: bool
    step: float
    median: float
    jitter: float
    smallest: float
    largest: float

    def to_dict(self) -> dict:
        """JSON-ready (the report's ``time_grid``)."""
        return {"uniform": self.uniform, "median_step": self.median, "jitter": self.jitter,
                "smallest_step": self.smallest, "largest_step": self.largest}


def time_steps(times: np.ndarray) -> TimeSteps:
    """The steps of increasing ``times`` (at least two).

    Examples
    --------
    >>> import numpy as np
    >>> s = time_steps(np.array([0.0, 0.001, 0.0020001, 0.003]))
    >>> s.uniform, s.median, round(s.jitter, 12)
    (False, 0.001, 1e-07)
    """
    steps = np.diff(times)
    h = float((times[-1] - times[0]) / (times.size - 1))
    median = float(np.median(steps))
    uniform = bool(h > 0 and np.max(np.abs(steps - h)) <= STEP_RTOL * h)
    return TimeSteps(uniform=uniform, step=h if uniform else median, median=median,
                     jitter=float(np.max(np.abs(steps - median))), smallest=float(steps.min()),
                     largest=float(steps.max()))


def _extended(times: np.ndarray, samples: np.ndarray, ghosts: int) -> tuple[np.ndarray, np.ndarray]:
    """Times and samples with ``ghosts`` rest samples at each end, continuing the first and the last step."""
    if not ghosts:
        return times, samples
    k = np.arange(1, ghosts + 1, dtype=float)
    t = np.concatenate([times[0] - (times[1] - times[0]) * k[::-1], times, times[-1] + (times[-1] - times[-2]) * k])
    x = np.concatenate([np.repeat(samples[:1], ghosts, axis=0), samples, np.repeat(samples[-1:], ghosts, axis=0)])
    return t, x


def divided_differences(times: np.ndarray, samples: np.ndarray, order: int) -> list[np.ndarray]:
    """Newton's divided differences ``f[i..i+k]`` for k = 0 .. order, each shape (M-k, K).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.array([0.0, 1.0, 3.0, 4.0])
    >>> float(divided_differences(t, (t ** 3)[:, None], 3)[3][0, 0])   # the leading coefficient
    1.0
    """
    table = [np.asarray(samples, dtype=float)]
    for k in range(1, order + 1):
        prev = table[-1]
        span = (times[k:] - times[:-k])[:, None]
        table.append((prev[1:] - prev[:-1]) / span)
    return table


def nonuniform_differences(times: np.ndarray, samples: np.ndarray) -> dict[str, np.ndarray]:
    """Velocity, acceleration and jerk at every sample by the difference formulas of the actual steps.

    The stencils of Eq. (19) (samples ``i-1..i+1`` for the velocity and the
    acceleration, ``i-2..i+2`` for the jerk) with the weights that are exact
    on those times, and the rest extension at the ends.

    Parameters
    ----------
    times : ndarray, shape (N+1,)
        Increasing sample times [s].
    samples : ndarray, shape (N+1, K)

    Returns
    -------
    dict
        ``velocity``, ``acceleration``, ``jerk``: each (N+1, K) [units/s^k].

    Examples
    --------
    >>> import numpy as np
    >>> t = np.array([0.0, 0.1, 0.3, 0.4, 0.6, 0.7, 0.9])
    >>> d = nonuniform_differences(t, (t ** 2)[:, None])
    >>> np.round(d["velocity"][2:5, 0], 12).tolist(), np.round(d["acceleration"][2:5, 0], 12).tolist()
    ([0.6, 0.8, 1.2], [2.0, 2.0, 2.0])
    """
    t, x = _extended(np.asarray(times, dtype=float), samples, 2)
    _, d1, d2, d3, d4 = divided_differences(t, x, 4)
    n1 = samples.shape[0]
    e = np.arange(2, n1 + 2)  # the samples' rows in the extended table
    back = (t[e] - t[e - 1])[:, None]
    velocity = d1[e - 1] + d2[e - 1] * back
    acceleration = 2.0 * d2[e - 1]
    lever = ((t[e] - t[e - 2]) + (t[e] - t[e - 1]) - (t[e + 1] - t[e]))[:, None]
    jerk = 6.0 * d3[e - 2] + 6.0 * d4[e - 2] * lever
    return {"velocity": velocity, "acceleration": acceleration, "jerk": jerk}


def values_at(times: np.ndarray, samples: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The samples interpolated at times ``at`` (L,) by the quintic through the six nearest, shape (L, K).

    A time that is a sample time gives that sample exactly.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.7])
    >>> y = np.column_stack([t ** 5, t])
    >>> np.round(values_at(t, y, np.array([0.2, 0.3])), 12).tolist()
    [[0.00032, 0.2], [0.00243, 0.3]]
    """
    n = times.size
    m = min(INTERPOLATION_POINTS, n)
    at = np.asarray(at, dtype=float)
    start = np.clip(np.searchsorted(times, at) - m // 2, 0, n - m)
    index = start[:, None] + np.arange(m)
    nodes = times[index]
    out = np.zeros((at.size, samples.shape[1]))
    for k in range(m):
        weight = np.ones(at.size)
        for j in range(m):
            if j != k:
                weight *= (at - nodes[:, j]) / (nodes[:, k] - nodes[:, j])
        out += weight[:, None] * samples[index[:, k]]
    return out


def _absmax(values: np.ndarray, k: int) -> np.ndarray:
    return np.abs(values).max(axis=0) if values.shape[0] else np.zeros(k)


def score_nonuniform(problem: Problem, times: np.ndarray, samples: np.ndarray) -> Score:
    """Score samples at their own (increasing, unequal) times against a problem's knots and limits.

    Parameters
    ----------
    problem : Problem
        The knot table, its limits and the rest flag; its grid is not used.
    times : ndarray, shape (M,)
        The sample times [s].
    samples : ndarray, shape (M, K)

    Returns
    -------
    Score
        The figures of :func:`minjerk_cli.core.metrics.score_samples`, by the
        formulas of this module (``derivatives_from`` is ``"differences"``).

    Examples
    --------
    >>> import numpy as np, minjerk_cli as mj
    >>> from minjerk_cli.model.problem import Problem
    >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.001)
    >>> t = np.sort(np.concatenate([np.linspace(0, 1, 801), np.linspace(0.3, 0.7, 400)[1:-1] + 1e-4]))
    >>> s = score_nonuniform(Problem.from_knots(k), t, mj.plan(k)(t))
    >>> float(s.knot_error_max[0]) < 1e-12, round(float(s.peak["velocity"][0]), 4)
    (True, 1.875)
    """
    times = np.asarray(times, dtype=float)
    samples = np.asarray(samples, dtype=float)
    k = samples.shape[1]
    rest = problem.knots.at_rest
    derivatives = nonuniform_differences(times, samples)
    errors = values_at(times, samples, problem.knots.times) - problem.values
    jerk = derivatives["jerk"]
    # Eq. (20): jerk at the inner samples, each weighted by the half-span of its neighbours
    weight = (times[2:] - times[:-2]) / 2.0
    cost = 0.5 * np.einsum("i,ik->k", weight, jerk[1:-1] ** 2)
    t3, x3 = _extended(times, samples, 3 if rest else 0)
    table = divided_differences(t3, x3, 6)
    ctrl = 6.0 * table[3]
    cost_controller = 0.5 * np.einsum("i,ik->k", (t3[3:] - t3[:-3]) / 3.0, ctrl ** 2)
    zig = math.factorial(6) * table[6] * (((t3[6:] - t3[:-6]) / 6.0) ** 6)[:, None] / 64.0
    peaks = {name: column_peaks(values, times) for name, values in derivatives.items()}
    pos_hi, pos_lo = samples.max(axis=0), samples.min(axis=0)
    return Score(
        cost=cost,
        cost_controller=cost_controller,
        peak_jerk_controller=_absmax(ctrl, k),
        zigzag_max=_absmax(zig, k),
        cost_continuous=None,
        knot_errors=errors,
        knot_error_rms=np.sqrt(np.mean(errors**2, axis=0)),
        knot_error_max=np.max(np.abs(errors), axis=0),
        endpoint={name: values[[0, -1]] for name, values in derivatives.items()},
        peak={name: v[0] for name, v in peaks.items()},
        peak_time={name: v[1] for name, v in peaks.items()},
        position_min=pos_lo,
        position_max=pos_hi,
        span=problem.values.max(axis=0) - problem.values.min(axis=0),
        derivatives_from="differences",
        violations=find_violations(times, samples, derivatives, problem.knots.limits, problem.column_names,
                                   peaks=peaks, extrema=(pos_hi, pos_lo)),
    )
