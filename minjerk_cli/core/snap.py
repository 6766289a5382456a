"""Knot times put on the sample grid: rounded, spaced, and stretched until the limits hold.

The knot-time optimizer (:mod:`minjerk_cli.core.retime`) works in continuous
time; the discrete problem and the written samples need the knots on the
``h`` grid (and the end on every output grid), at least three samples apart.
:func:`snap_to_grid` rounds; :func:`snap_feasible` rounds and stretches the end
until the snapped shape keeps every limit, as ``minjerk check`` measures them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from minjerk_cli.core.metrics import differences
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.grid import MIN_KNOT_SPACING, MIN_TWO_KNOT_SAMPLES, check_spacing, grid_times
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.score import DERIVATIVES
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["end_step", "snap_feasible", "snap_nearest", "snap_to_grid"]

#: Stretch-and-snap rounds allowed to bring grid-snapped retimed knots back within the limits.
_SNAP_ROUNDS = 20


def end_step(h: float, periods: list[float]) -> float:
    """The smallest duration step that is a whole number of every period (the h grid and an output grid).

    Examples
    --------
    >>> end_step(0.001, [0.001, 0.004])
    0.004
    """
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


def snap_feasible(knots: Knots, outcome: Any, periods: list[float]) -> np.ndarray:
    """Optimized times put on the grids, stretched until the snapped shape keeps every limit.

    The end goes up to a whole number of every grid (only ever slower), the
    interior is rounded to samples at least three apart, and while the result
    breaks a limit (by the spline's derivatives or the differences of its
    samples, what ``minjerk check`` measures) the end is stretched by the
    ratio, at least one step, and snapped again.
    """
    h = knots.sample_period
    step = end_step(h, periods)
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
    lim = knots.limits
    spline = QuinticSpline(times, knots.values)
    grid = np.arange(int(round(times[-1] / period)) + 1) * period
    diff = differences(spline(grid), period)
    worst = 0.0
    for name, order in DERIVATIVES:
        bound = getattr(lim, name)
        ok = np.isfinite(bound)
        if not ok.any():
            continue
        peak = np.maximum(np.abs(spline(grid, order)).max(axis=0), np.abs(diff[name]).max(axis=0))
        worst = max(worst, float(np.max((peak[ok] / bound[ok]) ** (1.0 / order))))
    return worst


def snap_to_grid(times, h: float, min_samples: int = 3) -> np.ndarray:
    """Knot times moved onto the sample grid ``k h``, at least ``min_samples`` samples apart.

    Maps continuous knot times (e.g. from :func:`retime`) onto the samples the
    grid solvers place knots on; the end times stay as given and must lie on it.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s], increasing.
    h : float
        Sample period [s], > 0.
    min_samples : int, default 3
        Fewest samples from one knot to the next (index gap).

    Returns
    -------
    ndarray, shape (L,)
        ``times[0]``, interior ``k_i h`` with integer ``k_i`` and
        ``k_{i+1} - k_i >= min_samples``, ``times[-1]``.

    Raises
    ------
    InputError
        If an end time is off the grid, or the duration holds fewer than
        ``min_samples (L - 1)`` samples.

    Notes
    -----
    When plain rounding keeps the gaps it is the answer.  Otherwise the gap
    condition on ``k_i`` is monotonicity of ``k_i - min_samples i``: the
    times are projected (least squares, pool-adjacent-violators) onto that
    set and then rounded, which keeps it; only knots in a crowded run move
    beyond rounding, together.

    Snapping changes each interval by up to a sample or so, so times that
    just met the limits may not afterwards.  For a :func:`retime` result,
    stretch it first (``times * ceil(T / h) h / T`` puts the end on the grid
    and only slows it down), snap, and check the limits again.

    Examples
    --------
    >>> from minjerk_cli.core.snap import snap_to_grid
    >>> snap_to_grid([0.0, 0.0123, 0.0139, 0.05], 0.001).tolist()
    [0.0, 0.012, 0.015, 0.05]
    >>> snap_to_grid([0.0, 0.001, 0.002, 0.05], 0.001).tolist()
    [0.0, 0.003, 0.006, 0.05]
    """
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size < 2 or not np.all(np.isfinite(times)):
        raise InputError(f"times: expected a 1-D array of at least 2 finite knot times, got {times!r}")
    if np.any(np.diff(times) < 0.0):
        raise InputError(f"times: knot times must increase, got {times.tolist()}")
    h = float(h)
    if not (math.isfinite(h) and h > 0.0):
        raise InputError(f"h: expected a sample period > 0 s, got {h!r}")
    if isinstance(min_samples, bool) or int(min_samples) != min_samples or min_samples < 1:
        raise InputError(f"min_samples: expected an integer >= 1, got {min_samples!r}")
    m = int(min_samples)
    u = times / h
    ends = np.rint(u[[0, -1]])
    for i, name in ((0, "times[0]"), (1, "times[-1]")):
        if abs(u[[0, -1]][i] - ends[i]) > 1e-9 * max(1.0, abs(ends[i])):
            raise InputError(f"{name}: {times[[0, -1]][i]:g} s is not on the grid of h = {h:g} s "
                             f"({u[[0, -1]][i]:.6g} samples); use a multiple of h")
    n = times.size - 1
    if ends[1] - ends[0] < m * n:
        raise InputError(f"times: {n} knot intervals of at least {m} samples need {m * n} samples, "
                         f"but [{times[0]:g}, {times[-1]:g}] s holds {int(ends[1] - ends[0])} at h = {h:g} s")
    k = np.rint(u)
    k[[0, -1]] = ends
    if not np.all(np.diff(k) >= m):
        steps = m * np.arange(n + 1)
        w = _isotonic(u[1:-1] - steps[1:-1])
        w = np.clip(w, ends[0], ends[1] - m * n)
        k[1:-1] = np.rint(w) + steps[1:-1]
    out = k * h
    out[[0, -1]] = times[[0, -1]]
    return out


def snap_nearest(knots: Knots) -> tuple[Knots, np.ndarray]:
    """Every knot moved to its nearest sample, for the discrete methods; and how far each moved.

    Unlike :func:`snap_to_grid` nothing moves further than half a sample:
    knots that would come closer than the discrete problem allows are
    refused, naming them.

    Returns
    -------
    knots : Knots
        On the grid (:attr:`Knots.on_grid`).
    shifts : ndarray, shape (L,)
        New time minus old [s].

    Raises
    ------
    InputError
        When two knots would be fewer than three samples apart (five for a two-knot table).

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> k = mj.Knots(times=[0, 1.2333333, 2.0], values=[[0.0], [1.0], [0.0]], sample_period=0.001)
    >>> snapped, shifts = snap_nearest(k)
    >>> float(snapped.times[1]), round(float(shifts[1]) * 1e6, 1)
    (1.233, -333.3)
    """
    h = knots.sample_period
    index = knots.nearest_index
    times = grid_times(index, h)
    try:
        check_spacing(index, times, h, knots.source, "times")
    except InputError as exc:
        raise InputError(f"{exc} (after moving each knot to its nearest sample); use a smaller sample_period or a "
                         "method with a continuous form, which takes knots anywhere", keyword="snap_times") from None
    return knots.with_times(times), times - knots.times


def _isotonic(y: np.ndarray) -> np.ndarray:
    """Least-squares non-decreasing fit (pool adjacent violators)."""
    means: list[float] = []
    counts: list[int] = []
    for value in y:
        means.append(float(value))
        counts.append(1)
        while len(means) > 1 and means[-2] > means[-1]:
            c = counts[-2] + counts[-1]
            means[-2] = (means[-2] * counts[-2] + means[-1] * counts[-1]) / c
            counts[-2] = c
            means.pop()
            counts.pop()
    return np.repeat(means, counts) if means else np.zeros(0)
