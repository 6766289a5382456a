"""The limits a sampled trajectory breaks: the worst sample of each, and every stretch beyond it.

A joint breaks a limit over one or more stretches of consecutive samples
(intervals); :func:`find_violations` gives one :class:`Violation` per joint,
quantity and side of the position range, with its worst sample (as the score
has always reported it) and all its intervals, each with its own start, end
and worst value.  Only the columns that break a limit are examined sample by
sample, so a trajectory within its limits costs nothing here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from minjerk_cli.model.score import MAX_INTERVALS, SCALING, Interval, Violation

if TYPE_CHECKING:
    from minjerk_cli.model.limits import JointLimits

__all__ = ["column_peaks", "find_violations", "intervals"]

_ORDER = ("position", *SCALING)


def column_peaks(values: np.ndarray, times: Any) -> tuple[np.ndarray, np.ndarray]:
    """Largest |value| per column and its (first) time, without an |values| temporary.

    Examples
    --------
    >>> import numpy as np
    >>> peak, when = column_peaks(np.array([[1.0, 2.0], [-3.0, 1.0]]), np.array([0.0, 0.5]))
    >>> peak.tolist(), when.tolist()
    ([3.0, 2.0], [0.5, 0.0])
    """
    hi = values.max(axis=0)
    lo = values.min(axis=0)
    neg = -lo > hi
    where = np.where(neg, np.argmin(values, axis=0), np.argmax(values, axis=0))
    return np.where(neg, -lo, hi), times[where]


def intervals(x: np.ndarray, times: Any, *, above: float | None = None, below: float | None = None,
              magnitude: float | None = None) -> tuple[list[Interval], int]:
    """The stretches of ``x`` beyond one bound, in time order, and how many there are.

    Parameters
    ----------
    x : ndarray, shape (N+1,)
        One column of samples or of a derivative.
    times : ndarray or indexable, shape (N+1,)
        Their times [s].
    above, below, magnitude : float
        Exactly one: the stretches where ``x > above``, ``x < below`` or
        ``|x| > magnitude``.

    Returns
    -------
    (list of Interval, int)
        At most :data:`MAX_INTERVALS` intervals (the first ones), and the count of all.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([0.0, 3.0, 1.0, -4.0, -5.0, 0.0])
    >>> found, count = intervals(x, np.arange(6) * 0.5, magnitude=2.0)
    >>> count, [(i.start, i.end, i.peak, i.time) for i in found]
    (2, [(0.5, 0.5, 3.0, 0.5), (1.5, 2.0, 5.0, 2.0)])
    """
    if magnitude is not None:
        value, mask = np.abs(x), np.abs(x) > magnitude
    elif above is not None:
        value, mask = x, x > above
    else:
        value, mask = -x, x < below
    edges = np.flatnonzero(np.diff(mask.view(np.int8), prepend=np.int8(0), append=np.int8(0)))
    starts, stops = edges[::2], edges[1::2]
    out = []
    for a, b in zip(starts[:MAX_INTERVALS].tolist(), stops[:MAX_INTERVALS].tolist(), strict=True):
        k = a + int(np.argmax(value[a:b]))
        peak = float(x[k]) if magnitude is None else float(value[k])
        out.append(Interval(float(times[a]), float(times[b - 1]), peak, float(times[k])))
    return out, int(starts.size)


def find_violations(times: Any, samples: np.ndarray, derivatives: dict[str, np.ndarray] | None,
                    limits: JointLimits | None, columns: tuple[str, ...], *,
                    peaks: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
                    extrema: tuple[np.ndarray, np.ndarray] | None = None,
                    derive: Callable[[np.ndarray], dict[str, np.ndarray]] | None = None) -> list[Violation]:
    """Every limit a trajectory breaks, with its intervals (limits per joint, repeated over a batch's columns).

    Parameters
    ----------
    times : ndarray or indexable, shape (N+1,)
        Sample times [s] (anything indexed by an int or an index array).
    samples : ndarray, shape (N+1, K)
    derivatives : dict of str -> ndarray (N+1, K), or None
        Velocity, acceleration and jerk; when None, ``derive`` makes them
        for the columns that break a derivative limit.
    limits : JointLimits or None
    columns : tuple of str, length K
        The joint name of every column.
    peaks : dict, optional
        Precomputed ``quantity -> (peak, time)`` per column (needed without ``derivatives``).
    extrema : (ndarray, ndarray), optional
        The samples' column maxima and minima, when already known.
    derive : callable, optional
        ``derive(cols)`` -> the derivatives of those columns, each (N+1, len(cols)).

    Returns
    -------
    list of Violation
        By column, then position (upper bound first), velocity, acceleration, jerk.

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.model.limits import JointLimits
    >>> t = np.arange(7) * 1.0
    >>> x = np.array([[0.0], [2.0], [0.0], [0.0], [3.0], [2.5], [0.0]])
    >>> inf = np.array([np.inf])
    >>> lim = JointLimits(-inf, np.array([1.0]), inf, inf, inf)
    >>> v = find_violations(t, x, {"velocity": 0 * x, "acceleration": 0 * x, "jerk": 0 * x}, lim, ("a",))
    >>> [(w.peak, w.time, w.interval_count) for w in v], [(i.start, i.end) for i in v[0].intervals]
    ([(3.0, 4.0, 2)], [(1.0, 1.0), (4.0, 5.0)])
    """
    if limits is None:
        return []
    k = samples.shape[1]
    reps = k // limits.velocity.size
    out: list[Violation] = []
    pmax, pmin = np.tile(limits.position_max, reps), np.tile(limits.position_min, reps)
    if np.isfinite(pmax).any() or np.isfinite(pmin).any():
        hi, lo = extrema if extrema is not None else (samples.max(axis=0), samples.min(axis=0))
        for c in np.flatnonzero(hi > pmax):
            found, count = intervals(samples[:, c], times, above=float(pmax[c]))
            t = times[int(np.argmax(samples[:, c]))]
            out.append(Violation(columns[c], "position", float(hi[c]), float(pmax[c]), float(t), int(c),
                                 tuple(found), count))
        for c in np.flatnonzero(lo < pmin):
            found, count = intervals(samples[:, c], times, below=float(pmin[c]))
            t = times[int(np.argmin(samples[:, c]))]
            out.append(Violation(columns[c], "position", float(lo[c]), float(pmin[c]), float(t), int(c),
                                 tuple(found), count))
    broken = {}
    for quantity in SCALING:
        bound = np.tile(getattr(limits, quantity), reps)
        if not np.isfinite(bound).any():
            continue
        peak, when = peaks[quantity] if peaks is not None else column_peaks(derivatives[quantity], times)
        cols = np.flatnonzero(peak > bound)
        if cols.size:
            broken[quantity] = (cols, peak, when, bound)
    if broken:
        out += _derivative_violations(times, derivatives, columns, broken, derive)
    out.sort(key=lambda v: (v.column, _ORDER.index(v.quantity)))
    return out


def _derivative_violations(times, derivatives, columns, broken, derive) -> list[Violation]:
    """The violations of the velocity, acceleration and jerk limits ``broken`` names (columns, peaks, bounds)."""
    if derivatives is None:  # made once, for the columns that need them
        need = np.unique(np.concatenate([cols for cols, _, _, _ in broken.values()]))
        made = derive(need)
        where = {int(c): i for i, c in enumerate(need)}

        def column(quantity, c):
            return made[quantity][:, where[c]]
    else:
        def column(quantity, c):
            return derivatives[quantity][:, c]
    out = []
    for quantity, (cols, peak, when, bound) in broken.items():
        for c in cols.tolist():
            found, count = intervals(column(quantity, c), times, magnitude=float(bound[c]))
            out.append(Violation(columns[c], quantity, float(peak[c]), float(bound[c]), float(when[c]), c,
                                 tuple(found), count))
    return out
