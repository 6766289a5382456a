"""Exact extrema of a piecewise-polynomial trajectory: the certificate of its limits.

On each polynomial piece the largest |value| of a derivative is reached at an
end of the piece or where the next derivative vanishes, so the extrema of the
continuous trajectory come from the roots of the next derivative on every
piece (scipy ``PPoly.roots``: companion-matrix eigenvalues, real ones kept),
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

__all__ = ["ROUNDING_ALLOWANCE", "certificate", "piecewise_polynomial", "piece_extrema"]

#: Relative allowance, of the sum of the magnitudes of a piece's terms, added outwards to every extremum.
ROUNDING_ALLOWANCE = 1e-12

METHOD = ("largest |value| of the continuous trajectory: every piece's ends and the real roots of the next "
          f"derivative on it (scipy PPoly), rounded outwards by {ROUNDING_ALLOWANCE:g} of the sum of the "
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
    """Values ``sum c_m s^(deg-m)`` of polynomials (coefficients (deg+1, n), highest first) and the sum of |terms|."""
    value = np.zeros(s.shape)
    size = np.zeros(s.shape)
    mag = np.abs(s)
    for row in coef:
        value = value * s + row
        size = size * mag + np.abs(row)
    return value, size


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
    from scipy.interpolate import PPoly

    m = c.shape[1]
    width = np.diff(x)
    piece = np.concatenate([np.arange(m), np.arange(m)])
    s = np.concatenate([np.zeros(m), width])
    if c.shape[0] > 1:
        slope = c[:-1] * np.arange(c.shape[0] - 1, 0, -1)[:, None]
        roots = PPoly(slope, x).roots(discontinuity=False, extrapolate=False)
        roots = roots[np.isfinite(roots)]
        if roots.size:
            at = np.clip(np.searchsorted(x, roots, side="right") - 1, 0, m - 1)
            piece = np.concatenate([piece, at])
            s = np.concatenate([s, np.clip(roots - x[at], 0.0, width[at])])
    value, size = _horner(c[:, piece], s)
    allowance = ROUNDING_ALLOWANCE * size
    top, bottom = value + allowance, value - allowance
    i, j = int(np.argmax(top)), int(np.argmin(bottom))
    return float(top[i]), float(x[piece[i]] + s[i]), float(bottom[j]), float(x[piece[j]] + s[j])


def certificate(rep: Any) -> Certificate | None:
    """The exact extrema of a continuous form with a piecewise-polynomial ``spline``, or None without one.

    Parameters
    ----------
    rep : Continuous
        A method's continuous form; its ``spline`` attribute (a scipy
        ``BSpline`` or ``PPoly``, columns last) is examined.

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
    pp = piecewise_polynomial(getattr(rep, "spline", None))
    if pp is None:
        return None
    c = np.asarray(pp.c, dtype=float)
    c = c.reshape(c.shape[0], c.shape[1], -1)
    x = np.asarray(pp.x, dtype=float)
    k = c.shape[2]
    hi, hi_t, lo, lo_t = (np.empty(k) for _ in range(4))
    peak = {name: np.empty(k) for name, _ in DERIVATIVES}
    peak_time = {name: np.empty(k) for name, _ in DERIVATIVES}
    for j in range(k):
        hi[j], hi_t[j], lo[j], lo_t[j] = piece_extrema(c[:, :, j], x)
        for name, order in DERIVATIVES:
            deg = c.shape[0] - 1
            scale = np.array([math.perm(deg - m, order) for m in range(deg + 1 - order)], dtype=float)
            d = c[:deg + 1 - order, :, j] * scale[:, None]
            top, t_top, bottom, t_bottom = piece_extrema(d, x) if d.shape[0] else (0.0, 0.0, 0.0, 0.0)
            peak[name][j], peak_time[name][j] = (top, t_top) if top >= -bottom else (-bottom, t_bottom)
    return Certificate(position_min=lo, position_max=hi, position_min_time=lo_t, position_max_time=hi_t,
                       peak=peak, peak_time=peak_time, pieces=int(x.size - 1), method=METHOD)
