"""The quadratic program of a kept-limits plan: one quintic B-spline per joint, in sparse matrices.

The trajectory of one joint is a quintic B-spline ``theta(t) = sum_i c_i B_i(t)``
on breakpoints that split every knot interval into ``refine`` equal pieces,
clamped at both ends and C4 at every inner breakpoint (the continuity of the
plain quintic, which is therefore one of these splines).  Its ``p``-th
derivative is again a B-spline, of degree ``5 - p``, whose control points are
a sparse linear map ``M_p c`` of ``c`` (:func:`derivative_maps`).  A B-spline
lies in the convex hull of its control points on every piece, so bounds on
``M_p c`` bound ``theta^(p)(t)`` for every t, not only at samples.

Everything is built in scaled units (:class:`Scaling`): time measured from
the first knot in mean knot intervals, each joint's values from the middle of
its knot range in that range.  In those units the matrices are the same for
every joint and for every uniform stretch of the times, so
:class:`Structure` is built once and only the bounds (:func:`joint_rows`)
change.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DEGREE", "QUANTITIES", "JointRows", "Scaling", "Structure", "breakpoints", "clamped_knots",
           "joint_rows"]

#: Degree of the trajectory spline.
DEGREE = 5
#: The bounded quantities, in derivative order: position, velocity, acceleration, jerk.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")
# Gauss-Legendre nodes per piece for the Gram matrix of the quadratic jerk spline: exact for degree 4.
_GAUSS = 3


def breakpoints(times: np.ndarray, refine: int) -> np.ndarray:
    """The knot times with every interval split into ``refine`` equal pieces, shape ((L-1) refine + 1,).

    The knot times themselves are kept bit for bit.

    Examples
    --------
    >>> breakpoints(np.array([0.0, 1.0, 3.0]), 2).tolist()
    [0.0, 0.5, 1.0, 2.0, 3.0]
    """
    times = np.asarray(times, dtype=float)
    frac = np.arange(refine) / refine
    inner = times[:-1, None] + np.diff(times)[:, None] * frac[None, :]
    return np.concatenate([inner.ravel(), times[-1:]])


def clamped_knots(breaks: np.ndarray, degree: int = DEGREE) -> np.ndarray:
    """The B-spline knot vector: ``degree + 1`` copies of each end, the inner breakpoints once."""
    return np.concatenate([np.full(degree, breaks[0]), breaks, np.full(degree, breaks[-1])])


def derivative_maps(knots: np.ndarray, degree: int = DEGREE) -> list:
    """Sparse maps from the control points to those of derivatives 0..3, CSR, shapes (n - p, n).

    The derivative of a degree-k spline on knots ``t`` is a degree k-1 spline
    on ``t[1:-1]`` with control points ``k (c_{i+1} - c_i) / (t_{i+k+1} - t_{i+1})``.
    """
    import scipy.sparse as sp

    n = knots.size - degree - 1
    maps = [sp.identity(n, format="csr")]
    t, k = knots, degree
    for _ in range(3):
        m = maps[-1].shape[0]
        w = k / (t[k + 1: k + m] - t[1: m])
        step = sp.diags([-w, w], [0, 1], shape=(m - 1, m), format="csr")
        maps.append((step @ maps[-1]).tocsr())
        t, k = t[1:-1], k - 1
    return maps


@dataclass(frozen=True, eq=False)
class Scaling:
    """The affine change to scaled units: ``t = origin + period s``, ``theta_j = center_j + span_j x_j``.

    Attributes
    ----------
    origin, period : float
        [s]: the first knot time and the mean knot interval.
    center, span : ndarray, shape (J,)
        [units]: the middle and the width of each joint's knot values (span 1 when they are all equal).
    """

    origin: float
    period: float
    center: np.ndarray
    span: np.ndarray

    @classmethod
    def of(cls, times: np.ndarray, values: np.ndarray) -> Scaling:
        lo, hi = values.min(axis=0), values.max(axis=0)
        span = hi - lo
        span = np.where(span > 0, span, np.maximum(np.abs(hi), 1.0))
        period = float(times[-1] - times[0]) / (times.size - 1)
        return cls(float(times[0]), period, 0.5 * (lo + hi), span)

    def factor(self, order: int) -> np.ndarray:
        """Scaled ``d^p x / ds^p`` per user ``d^p theta / dt^p``, shape (J,): ``period^p / span``."""
        return self.period**order / self.span


@dataclass(frozen=True, eq=False)
class Structure:
    """The matrices shared by every joint at one set of (scaled) knot times and one refinement.

    Attributes
    ----------
    knots : ndarray
        The B-spline knot vector in scaled time.
    refine : int
        Pieces per knot interval.
    hessian : sparse CSC, shape (n, n)
        ``int x'''(s)^2 ds = c^T hessian c`` (exact).
    maps : list of sparse CSR
        ``maps[p] @ c``: the control points of the p-th derivative, p = 0..3.
    at_knots : sparse CSR, shape (L, n)
        ``x(s_i)`` at the knot times.
    ends : sparse CSR, shape (4, n)
        Velocity and acceleration at the start, then at the end.
    """

    knots: np.ndarray
    refine: int
    hessian: object
    maps: list
    at_knots: object
    ends: object

    @classmethod
    def build(cls, scaled_times: np.ndarray, refine: int) -> Structure:
        """The matrices for knots at ``scaled_times`` (increasing) with ``refine`` pieces per interval."""
        import scipy.sparse as sp
        from scipy.interpolate import BSpline

        breaks = breakpoints(scaled_times, refine)
        knots = clamped_knots(breaks)
        maps = derivative_maps(knots)
        # the jerk is a quadratic spline on knots[3:-3]; its Gram matrix by Gauss-Legendre, exact for degree 4
        nodes, weights = np.polynomial.legendre.leggauss(_GAUSS)
        half = 0.5 * np.diff(breaks)
        x = (0.5 * (breaks[:-1] + breaks[1:]))[:, None] + half[:, None] * nodes[None, :]
        w = (half[:, None] * weights[None, :]).ravel()
        basis = BSpline.design_matrix(x.ravel(), knots[3:-3], DEGREE - 3).tocsr()
        jerk = basis @ maps[3]
        hessian = (jerk.T @ sp.diags(w) @ jerk).tocsc()
        at_knots = BSpline.design_matrix(np.asarray(scaled_times, dtype=float), knots, DEGREE).tocsr()
        # clamped ends: a derivative's value at an end is its first or last control point
        ends = sp.vstack([maps[1][0], maps[2][0], maps[1][-1], maps[2][-1]]).tocsr()
        return cls(knots, refine, hessian, maps, at_knots, ends)

    @property
    def size(self) -> int:
        """Number of control points per joint."""
        return self.maps[0].shape[0]


@dataclass(frozen=True, eq=False)
class JointRows:
    """One joint's program in scaled units: min 1/2 x^T H x s.t. E x = e, lower <= C x <= upper.

    Attributes
    ----------
    eq, eq_rhs : sparse CSR, ndarray
        The equalities: exact knots and the end states.
    ineq, lower, upper : sparse CSR, ndarray, ndarray
        The inequalities: knot bands and the control-point bounds (quantities without a bound dropped),
        the rows of derivative p multiplied by ``(1 / refine)^p``.
    kinds : ndarray of int
        Per inequality row: -1 for a knot band, p = 0..3 for a bound on derivative p.
    index : ndarray of int
        Per inequality row: the knot (bands) or the control point of derivative p.
    """

    eq: object
    eq_rhs: np.ndarray
    ineq: object
    lower: np.ndarray
    upper: np.ndarray
    kinds: np.ndarray
    index: np.ndarray


def joint_rows(structure: Structure, knot_values: np.ndarray, ends: np.ndarray, bounds: list,
               band: tuple | None = None) -> JointRows:
    """The rows of one joint's program, all in scaled units.

    Parameters
    ----------
    structure : Structure
    knot_values : ndarray, shape (L,)
        Scaled knot values.
    ends : ndarray, shape (4,)
        Scaled start velocity, start acceleration, end velocity, end acceleration.
    bounds : list of 4 (lower, upper) pairs
        Scaled bounds on derivatives 0..3 (``inf`` for none).
    band : (lower, upper) of ndarray, shape (L-2,), optional
        Scaled tolerance band of the interior knots; exact knots when None.
    """
    import scipy.sparse as sp

    interior = structure.at_knots[1:-1]
    if band is None:
        eq = sp.vstack([structure.at_knots, structure.ends]).tocsr()
        rhs = np.concatenate([knot_values, ends])
        blocks, lows, highs, kinds, index = [], [], [], [], []
    else:
        eq = sp.vstack([structure.at_knots[[0, -1]], structure.ends]).tocsr()
        rhs = np.concatenate([knot_values[[0, -1]], ends])
        count = interior.shape[0]
        blocks, lows, highs = [interior], [np.asarray(band[0], float)], [np.asarray(band[1], float)]
        kinds, index = [np.full(count, -1)], [np.arange(1, count + 1)]
    # a derivative's control points grow like (pieces per unit)^order: rows and bounds scaled by the piece
    # length^order are O(1) whatever the refinement, which the solvers' equilibration needs
    piece = 1.0 / structure.refine
    for order, (lo, hi) in enumerate(bounds):
        if not (np.isfinite(lo) or np.isfinite(hi)):
            continue
        rows = structure.maps[order] * piece**order
        m = rows.shape[0]
        blocks.append(rows)
        lows.append(np.full(m, lo * piece**order))
        highs.append(np.full(m, hi * piece**order))
        kinds.append(np.full(m, order))
        index.append(np.arange(m))
    if blocks:
        ineq = sp.vstack(blocks).tocsr()
        lower, upper = np.concatenate(lows), np.concatenate(highs)
        kinds_arr, index_arr = np.concatenate(kinds), np.concatenate(index)
    else:
        ineq = sp.csr_matrix((0, structure.size))
        lower = upper = np.zeros(0)
        kinds_arr = index_arr = np.zeros(0, dtype=int)
    return JointRows(eq, rhs, ineq, lower, upper, kinds_arr, index_arr)
