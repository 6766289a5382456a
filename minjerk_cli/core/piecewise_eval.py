"""Piecewise polynomials in scipy's ``PPoly`` layout, evaluated with numpy alone.

The coefficients are ``c[m, i, k]``: power ``deg - m`` of the local time
``tau = t - x[i]`` on piece ``i`` for column ``k`` (highest power first, as
:class:`scipy.interpolate.PPoly` stores them).  Evaluation is Horner's rule,
in blocks of :data:`EVAL_BLOCK` times, so the work arrays stay in the cache
and the only array the size of the answer is the answer itself.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["EVAL_BLOCK", "RUN_LENGTH", "derivative_coefficients", "evaluate"]

#: Values (times x columns) per evaluation block: the block's work arrays stay in the L2 cache.
EVAL_BLOCK = 1 << 14


def derivative_coefficients(c: np.ndarray, nu: int) -> np.ndarray:
    """Coefficients of the ``nu``-th derivative, shape (max(deg + 1 - nu, 1), m, K).

    Examples
    --------
    >>> import numpy as np
    >>> c = np.array([1.0, 2.0, 3.0]).reshape(3, 1, 1)   # tau^2 + 2 tau + 3
    >>> derivative_coefficients(c, 1)[:, 0, 0].tolist()
    [2.0, 2.0]
    """
    deg = c.shape[0] - 1
    if nu == 0:
        return c
    if nu > deg:
        return np.zeros((1,) + c.shape[1:])
    scale = np.array([math.perm(deg - m, nu) for m in range(deg + 1 - nu)], dtype=float)
    return c[:deg + 1 - nu] * scale.reshape((-1,) + (1,) * (c.ndim - 1))


def evaluate(c: np.ndarray, x: np.ndarray, t: np.ndarray, nu: int = 0) -> np.ndarray:
    """The ``nu``-th derivative of a piecewise polynomial at times ``t``, shape (len(t), K).

    Times outside ``[x[0], x[-1]]`` continue the end pieces (as scipy's
    splines extrapolate); at a breakpoint the piece to its right is used.

    Parameters
    ----------
    c : ndarray, shape (deg+1, m, K)
        ``PPoly`` coefficients.
    x : ndarray, shape (m+1,)
        Breakpoints, increasing.
    t : ndarray, shape (n,)
    nu : int

    Examples
    --------
    >>> import numpy as np
    >>> c = np.array([[1.0, -1.0], [0.0, 2.0], [0.0, 1.0]])[:, :, None]   # s^2, then 1 + 2 s - s^2
    >>> evaluate(c, np.array([0.0, 1.0, 2.0]), np.array([0.5, 1.0, 1.5]))[:, 0].tolist()
    [0.25, 1.0, 1.75]
    """
    d = derivative_coefficients(np.asarray(c, dtype=float), nu)
    t = np.asarray(t, dtype=float).ravel()
    n, k = t.size, d.shape[2]
    out = np.empty((n, k))
    if n == 0:
        return out
    rows = max(16, EVAL_BLOCK // max(1, k))
    x = np.asarray(x, dtype=float)
    if n >= RUN_LENGTH * d.shape[1] and bool(np.all(t[1:] >= t[:-1])):
        _by_runs(d, x, t, out, rows)
    else:
        _gathered(d, x, t, out, rows)
    return out


#: Times per piece, on average, from which sorted times are evaluated piece by piece (the piece's
#: coefficients broadcast) rather than gathered time by time.
RUN_LENGTH = 64


def _by_runs(d: np.ndarray, x: np.ndarray, t: np.ndarray, out: np.ndarray, rows: int) -> None:
    """Horner over sorted times, one run of times per piece, in blocks of ``rows``.

    Every operation runs over a contiguous block (the local times repeated
    per column, the coefficients tiled per time): numpy's loops over rows of
    a few columns with a broadcast factor are several times slower.
    """
    n, k = out.shape
    # the first time of every piece after the first: the same pieces searchsorted(x[1:-1], t, "right") gives
    bounds = np.searchsorted(t, x[1:-1], side="left").tolist()
    starts, stops = [0, *bounds], [*bounds, n]
    flat = out.reshape(-1)
    for i, (a, b) in enumerate(zip(starts, stops, strict=True)):
        if b <= a:
            continue
        tiles = np.tile(d[:, i], min(rows, b - a))  # (deg+1, block x K)
        for r0 in range(a, b, rows):
            r1 = min(b, r0 + rows)
            size = (r1 - r0) * k
            tau = np.repeat(t[r0:r1] - x[i], k)
            part = flat[r0 * k:r1 * k]
            part[...] = tiles[0, :size]
            for row in tiles[1:]:
                part *= tau
                part += row[:size]


#: Values (times x columns) up to which all coefficients are gathered at once (small arrays: fewer calls).
_SMALL = 4096


def _gathered(d: np.ndarray, x: np.ndarray, t: np.ndarray, out: np.ndarray, rows: int) -> None:
    """Horner over any times, each time's piece coefficients gathered, in blocks of ``rows``."""
    n, k = out.shape
    inner = np.ascontiguousarray(x[1:-1])
    if n * k <= _SMALL:
        piece = inner.searchsorted(t, side="right")
        tau = (t - x[piece])[:, None]
        gathered = d[:, piece]  # (deg+1, n, K): one gather
        out[...] = gathered[0]
        for row in gathered[1:]:
            out *= tau
            out += row
        return
    gathered = np.empty((min(rows, n), k))
    # the coefficient tables piece-major, so one gather reads a contiguous (K,) row per time
    table = [np.ascontiguousarray(row) for row in d]
    flat = out.reshape(-1)
    for r0 in range(0, n, rows):
        r1 = min(n, r0 + rows)
        tt = t[r0:r1]
        piece = inner.searchsorted(tt, side="right")
        tau = np.repeat(tt - x[piece], k)
        part = flat[r0 * k:r1 * k]
        buf = gathered[:r1 - r0]
        table[0].take(piece, axis=0, out=part.reshape(-1, k))
        for row in table[1:]:
            part *= tau
            row.take(piece, axis=0, out=buf)
            part += buf.reshape(-1)
