"""Exact extrema of a piecewise-polynomial trajectory: the certificate of its limits.

On each polynomial piece the largest |value| of a derivative is reached at an
end of the piece or where the next derivative vanishes, so the extrema of the
continuous trajectory come from the roots of the next derivative on every
piece (companion-matrix eigenvalues of all pieces at once, each real part
clipped into its piece a candidate),
never from samples however dense.  Each extremum is evaluated on its piece
(Horner, in the piece's local time) and rounded outwards by
:data:`ROUNDING_ALLOWANCE` of the sum of the magnitudes of the terms: what
the conversion to pieces, the root and the evaluation can have lost, so no
evaluation of the trajectory at any time in [0, T] gives a larger value.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from minjerk_cli.model.score import DERIVATIVES, Certificate

__all__ = ["ROUNDING_ALLOWANCE", "certificate", "derivative_extrema", "piecewise_polynomial", "piece_extrema"]

#: Relative allowance, of the sum of the magnitudes of a piece's terms, added outwards to every extremum.
ROUNDING_ALLOWANCE = 1e-12

METHOD = ("largest |value| of the continuous trajectory: every piece's ends and the real roots of the next "
          f"derivative on it (companion-matrix eigenvalues), rounded outwards by {ROUNDING_ALLOWANCE:g} of the sum of the "
          "magnitudes of the piece's terms")


def piecewise_polynomial(spline: Any):
    """A scipy ``PPoly`` (coefficients (k+1, m, K)) of a ``BSpline`` or ``PPoly``, or None for anything else.

    The pieces are the knot intervals of positive width; each piece's
    coefficients are the spline's derivatives at its left end (the right-hand
    limits at a knot), divided by the factorials.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.interpolate import make_interp_spline
    >>> pp = piecewise_polynomial(make_interp_spline([0.0, 1.0, 2.0, 3.0], np.eye(4)[:, :2], k=1))
    >>> pp.c.shape, pp.x.tolist(), pp.c[:, 0, 0].tolist()
    ((2, 3, 2), [0.0, 1.0, 2.0, 3.0], [-1.0, 1.0])
    """
    from scipy.interpolate import BSpline, PPoly

    if isinstance(spline, PPoly):
        return spline
    if not isinstance(spline, BSpline):
        return None
    k = int(spline.k)
    edges = np.unique(spline.t[k:spline.t.size - k])
    left = edges[:-1]
    c = np.stack([np.asarray(spline(left, nu)) / math.factorial(nu) for nu in range(k, -1, -1)])
    return PPoly(c.reshape(c.shape[:2] + (-1,)), edges)


def _horner(coef: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values ``sum c_m s^(deg-m)`` (coefficients (deg+1, ...), highest first, broadcast to ``s``) and the sum of |terms|."""
    value = np.zeros(s.shape)
    size = np.zeros(s.shape)
    mag = np.abs(s)
    for row in coef:
        value = value * s + row
        size = size * mag + np.abs(row)
    return value, size


#: A leading coefficient this small against the largest of a polynomial on its piece (in the piece's
#: unit variable) is dropped before its roots are taken: the root it adds lies far outside the piece.
_NEGLIGIBLE_LEAD = 1e-13


def _critical_points(slope: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Candidate interior extrema: the real parts of the roots of every piece's slope, inside the piece.

    ``slope`` (deg, n) are the coefficients of the n slopes (highest first),
    ``width`` (n,) their pieces' widths.  Returns the local times (deg - 1, n)
    of the candidates, a slot a slope of lower degree does not use at 0.
    Every eigenvalue of the companion matrix is kept, clipped into its piece:
    a candidate that is not an extremum only adds a value the polynomial
    takes, so an inexact or complex root costs nothing.
    """
    deg, n = slope.shape[0] - 1, slope.shape[1]
    local = np.zeros((max(deg, 0), n))
    if deg < 1 or n == 0:
        return local
    # in the unit variable u = s / width, so the size test compares like with like
    unit = slope * width[None, :] ** np.arange(deg, -1, -1)[:, None]
    big = np.abs(unit).max(axis=0)
    lead = np.zeros(n, dtype=np.int64)  # index of the first coefficient kept
    for m in range(deg):
        lead = np.where((lead == m) & (np.abs(unit[m]) <= _NEGLIGIBLE_LEAD * big), m + 1, lead)
    for m in range(deg):  # one batch per degree deg - m
        which = np.flatnonzero(lead == m)
        d = deg - m
        if which.size == 0:
            continue
        poly = unit[m:, which] / unit[m, which]  # monic, (d+1, w)
        if d > 2:
            comp = np.zeros((which.size, d, d))
            comp[:, 0, :] = -poly[1:].T
            comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
            roots = np.linalg.eigvals(comp).real
        else:
            roots = _small_roots(poly)  # (w, d)
        local[:d, which] = (np.clip(roots, 0.0, 1.0) * width[which, None]).T
    return local


def _small_roots(poly: np.ndarray) -> np.ndarray:
    """Roots of monic linear or quadratic polynomials (coefficients (d+1, w)), shape (w, d); the vertex for a complex pair."""
    if poly.shape[0] == 2:
        return -poly[1][:, None]
    b, c = poly[1], poly[2]
    disc = b * b - 4.0 * c
    root = np.sqrt(np.maximum(disc, 0.0))
    q = -0.5 * (b + np.where(b < 0.0, -root, root))  # no cancellation: the larger root first
    big = np.where(disc < 0.0, -0.5 * b, q)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where((disc < 0.0) | (q == 0.0), big, c / q)
    return np.stack([big, small], axis=1)


def _extrema(c: np.ndarray, x: np.ndarray, rounding: float = ROUNDING_ALLOWANCE) -> tuple[np.ndarray, ...]:
    """Per column ``(max, its time, min, its time)`` of piecewise polynomials ``c`` (deg+1, m, K), rounded outwards
    by ``rounding`` of the sum of the magnitudes of the terms."""
    deg1, m, k = c.shape
    width = np.diff(x)
    flat = c.reshape(deg1, m * k)
    wide = np.repeat(width, k)
    # candidate slots: every piece's start, its end, the roots of its slope
    s = np.concatenate([np.zeros((1, m * k)), wide[None, :]]
                       + ([_critical_points(flat[:-1] * np.arange(deg1 - 1, 0, -1)[:, None], wide)]
                          if deg1 > 1 else []))
    value, size = _horner(flat[:, None, :], s)
    allowance = rounding * size
    slots = s.shape[0]
    top = (value + allowance).reshape(slots * m, k)
    bottom = (value - allowance).reshape(slots * m, k)
    times = (x[:-1, None] + s.reshape(slots, m, k)).reshape(slots * m, k)
    cols = np.arange(k)
    i, j = np.argmax(top, axis=0), np.argmin(bottom, axis=0)  # the first of equals, slot-major
    return top[i, cols], times[i, cols], bottom[j, cols], times[j, cols]


def piece_extrema(c: np.ndarray, x: np.ndarray) -> tuple[float, float, float, float]:
    """``(max, its time, min, its time)`` of one piecewise polynomial over its pieces, rounded outwards.

    Parameters
    ----------
    c : ndarray, shape (deg+1, m)
        ``PPoly`` coefficients (highest power first) of the m pieces.
    x : ndarray, shape (m+1,)
        Breakpoints [s], increasing.

    Examples
    --------
    >>> import numpy as np
    >>> c = np.array([[-1.0], [2.0], [0.0]])   # -s^2 + 2 s on [0, 3]: the top at s = 1
    >>> hi, t_hi, lo, t_lo = piece_extrema(c, np.array([0.0, 3.0]))
    >>> round(hi, 9), t_hi, round(lo, 9), t_lo
    (1.0, 1.0, -3.0, 3.0)
    """
    hi, t_hi, lo, t_lo = _extrema(np.asarray(c, dtype=float)[:, :, None], np.asarray(x, dtype=float))
    return float(hi[0]), float(t_hi[0]), float(lo[0]), float(t_lo[0])


def _pieces(rep: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """``(c, x)`` of a continuous form: its own ``pieces`` when it has them, else its ``spline``'s."""
    pieces = getattr(rep, "pieces", None)
    if pieces is not None:
        return pieces
    pp = piecewise_polynomial(getattr(rep, "spline", None))
    return None if pp is None else (pp.c, pp.x)


def certificate(rep: Any) -> Certificate | None:
    """The exact extrema of a piecewise-polynomial continuous form, or None for any other.

    Parameters
    ----------
    rep : Continuous
        A method's continuous form: its ``pieces`` (``PPoly`` coefficients
        and breakpoints) when it has them, else its ``spline`` attribute (a
        scipy ``BSpline`` or ``PPoly``, columns last).

    Returns
    -------
    Certificate or None

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.splines.quintic import QuinticSpline
    >>> cert = certificate(QuinticSpline(np.array([0.0, 1.0]), np.array([[0.0], [1.0]])))
    >>> round(float(cert.peak["velocity"][0]), 9), round(float(cert.peak_time["velocity"][0]), 9)
    (1.875, 0.5)
    """
    pieces = _pieces(rep)
    if pieces is None:
        return None
    top, t_top, bottom, t_bottom = derivative_extrema(pieces[0], pieces[1])
    up = top >= -bottom
    peak_all, time_all = np.where(up, top, -bottom), np.where(up, t_top, t_bottom)
    peak = {name: peak_all[order] for name, order in DERIVATIVES}
    peak_time = {name: time_all[order] for name, order in DERIVATIVES}
    return Certificate(position_min=bottom[0], position_max=top[0], position_min_time=t_bottom[0],
                       position_max_time=t_top[0], peak=peak, peak_time=peak_time, pieces=int(np.size(pieces[1]) - 1),
                       method=METHOD)


def derivative_extrema(c: Any, x: Any, rounding: float = ROUNDING_ALLOWANCE) -> tuple[np.ndarray, ...]:
    """``(max, its time, min, its time)`` of the position and of derivatives 1 to 3, each shape (4, K).

    Parameters
    ----------
    c : array_like, shape (deg+1, m, K) or (deg+1, m)
        ``PPoly`` coefficients (highest power first) of m pieces per column.
    x : array_like, shape (m+1,)
        Breakpoints [s], increasing.
    rounding : float
        Relative allowance each extremum is rounded outwards by (0: the values as evaluated).

    Examples
    --------
    >>> import numpy as np
    >>> c = np.array([[-1.0], [2.0], [0.0]])   # -s^2 + 2 s on [0, 3]
    >>> top, t_top, bottom, t_bottom = derivative_extrema(c, np.array([0.0, 3.0]), rounding=0.0)
    >>> top[:, 0].tolist(), bottom[:, 0].tolist()   # position, velocity, acceleration, jerk
    ([1.0, 2.0, -2.0, 0.0], [-3.0, -4.0, -2.0, 0.0])
    """
    c = np.asarray(c, dtype=float)
    c = c.reshape(c.shape[0], c.shape[1], -1)
    x = np.asarray(x, dtype=float)
    deg, k = c.shape[0] - 1, c.shape[2]
    # the position and its derivatives side by side as columns of one table (leading zeros pad the
    # lower degrees), so all their extrema come from one batch of roots
    orders = [order for _, order in DERIVATIVES]
    table = np.zeros((deg + 1, c.shape[1], k * (1 + len(orders))))
    table[:, :, :k] = c
    for i, order in enumerate(orders, start=1):
        if order <= deg:
            scale = np.array([math.perm(deg - m, order) for m in range(deg + 1 - order)], dtype=float)
            table[order:, :, i * k:(i + 1) * k] = c[:deg + 1 - order] * scale[:, None, None]
    return tuple(a.reshape(1 + len(orders), k) for a in _extrema(table, x, rounding))
