"""The piecewise factorization of the discrete minimum-jerk problem.

On the extended sequence theta_{-1..N+1} (theta_{-1} = theta_0, theta_{N+1} =
theta_N) the stationarity condition at every free sample is the homogeneous
recurrence D^T D theta = 0, whose characteristic polynomial
(z - 1)^6 (z + 1)^2 has the roots 1 (six-fold) and -1 (two-fold).  So on
every knot interval the optimum is one *kernel piece*

    theta_m = p(x) + (-1)^{m'} (w0 + w1 x),   x = 2 m'/M - 1 in [-1, 1],

with ``p`` a quintic and m' the sample offset from the interval start, and the
pieces meet at an interior knot through the causal Green's function of the
recurrence, the kernel element vanishing at q = -3..3,

    g(q) = q^5 - 10 q^3 + 16.5 q + 7.5 q (-1)^q.

Across knot ``n`` the right piece equals the left piece plus ``mu g(q - n)``:
in sample-offset Taylor coefficients, orders 0, 2 and 4 and the zig-zag
offset are continuous, and the jumps of orders 1 and 3 and of the zig-zag
slope are 16.5, -10 and 7.5 times the jump of order 5.  The four rest
samples at each end give four more conditions per end.  That is a square
system of 8 (L - 1) unknowns, banded (11 sub- and super-diagonals), written
in the pieces' own scaled coordinates, so its conditioning does not depend on
M.  All columns (joints, batched tables) are right-hand sides of one LU
factorization.  The exact, tolerance and soft solvers all build on it.
"""

from __future__ import annotations

from math import comb

import numpy as np

from minjerk_cli.core.linalg import all_finite, block_columns, block_rows, lapack, ruiz_scale_blocks
from minjerk_cli.errors import NumericalError
from minjerk_cli.model.problem import Problem

__all__ = ["PiecewiseFactor", "check_constraints", "GREEN_AT_4", "CONSTRAINT_RTOL"]

#: Taylor coefficients (orders 1, 3, 5) and zig-zag slope of the Green's jump g(q).
GREEN_ORDER1 = 16.5
GREEN_ORDER3 = -10.0
GREEN_ZIGZAG = 7.5
#: g(4) = 4^5 - 10 4^3 + 16.5 4 + 7.5 4: the Green's function one sample beyond its zeros.
GREEN_AT_4 = 480.0
#: Half-bandwidths of the piecewise system (rows of a knot block reach one
#: interval to each side).
KL = KU = 11
#: A fixed sample further than this (relative to the knot scale) from its
#: value means the solve lost accuracy.
CONSTRAINT_RTOL = 1e-9
#: Samples per evaluation block on long intervals: bounds the basis (8 floats a sample)
#: and keeps each matrix product below OpenBLAS's threading threshold: split over
#: threads, the products of a long interval spend far longer faulting in fresh output
#: pages than computing.
EVAL_CHUNK = 1 << 14
#: Largest system (8 (L - 1) unknowns) factored dense instead of banded.
DENSE_MAX = 256


def _end_forms(m: np.ndarray):
    """Linear forms, over one piece's 8 unknowns, of its Taylor data at both ends.

    Parameters
    ----------
    m : ndarray of int, shape (I,)
        Samples per interval.

    Returns
    -------
    alpha, beta : ndarray, shape (I, 6, 8)
        Order-r Taylor coefficient in the sample offset q at the right end
        (``alpha``) and left end (``beta``) of the smooth part.
    zeta0, zeta1, eta0, eta1 : ndarray, shape (I, 8)
        Zig-zag written as (-1)^q (z0 + z1 q) around the right end
        (``zeta``) and left end (``eta``).
    """
    count = m.size
    step = 2.0 / m  # dx per sample
    alpha = np.zeros((count, 6, 8))
    beta = np.zeros((count, 6, 8))
    for r in range(6):
        scale = step**r
        for k in range(r, 6):
            alpha[:, r, k] = comb(k, r) * scale
            beta[:, r, k] = comb(k, r) * (-1.0) ** (k - r) * scale
    sign = np.where(m % 2 == 1, -1.0, 1.0)
    zeta0 = np.zeros((count, 8))
    zeta1 = np.zeros((count, 8))
    eta0 = np.zeros((count, 8))
    eta1 = np.zeros((count, 8))
    zeta0[:, 6] = sign
    zeta0[:, 7] = sign
    zeta1[:, 7] = sign * step
    eta0[:, 6] = 1.0
    eta0[:, 7] = -1.0
    eta1[:, 7] = step
    return alpha, beta, zeta0, zeta1, eta0, eta1


def _rest_rows(taylor: np.ndarray, z0: np.ndarray, z1: np.ndarray, half: float) -> np.ndarray:
    """The four rest conditions at a start, as rows over one piece (4, 8).

    For a piece written around the end sample as sum u_r q^r + (-1)^q (z0 + z1 q),
    the conditions theta(-1) = theta(0) = y0, theta(1) = y1, theta(2) = y2
    are equivalent to the rows returned here, whose right-hand sides are
    ``y0, -(y1 - y0)/4, -(y1 - y0) M/4, (y2 + y1 - 2 y0) M/2`` (see
    :meth:`PiecewiseFactor.rhs`).  ``half`` = M/2 scales the last two rows.
    """
    u = taylor
    return np.stack([
        u[0] + z0,
        z0 - 0.5 * (u[2] + u[4]),
        (z1 - (u[1] + u[3] + u[5])) * half,
        (4 * u[1] + 4 * u[2] + 10 * u[3] + 16 * u[4] + 34 * u[5]) * half,
    ])


def _system_blocks(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The piecewise system as blocks: start rows, end rows and one block row per interior knot.

    Returns
    -------
    start : ndarray, shape (4, 8)
        Rows 0..3 over the first piece's unknowns (columns 0..7).
    end : ndarray, shape (4, 8)
        The last four rows over the last piece's unknowns.
    knots : ndarray, shape (8, 16, L-2)
        ``knots[a, b, k]``: row ``4 + 8k + a``, column ``8k + b`` (the
        unknowns of the pieces on both sides of interior knot k).  The knot
        axis is last, so every operation on the blocks runs along it.
    """
    alpha, beta, zeta0, zeta1, eta0, eta1 = _end_forms(m)
    # start: the first piece, written around sample 0
    start = _rest_rows(beta[0], eta0[0], eta1[0], m[0] / 2.0)
    # end: mirror the last piece (q -> -q flips odd orders and the zig-zag slope)
    mirror = np.array([1, -1, 1, -1, 1, -1])[:, None] * alpha[-1]
    end = _rest_rows(mirror, zeta0[-1], -zeta1[-1], m[-1] / 2.0)
    # interior knots: value from both sides, then the Green's jump conditions
    count = m.size - 1
    knots = np.zeros((8, 16, count))
    if count:
        # (8, count) views: unknown, knot
        a = alpha[:-1].transpose(1, 2, 0)  # left piece's right end: order, unknown, knot
        b = beta[1:].transpose(1, 2, 0)  # right piece's left end
        z0l, z1l, e0r, e1r = zeta0[:-1].T, zeta1[:-1].T, eta0[1:].T, eta1[1:].T
        half = 0.25 * (m[:-1] + m[1:])  # mean M / 2
        left, right = knots[:, :8], knots[:, 8:]
        left[0] = a[0] + z0l
        left[2] = -a[4] * half ** 4
        left[3] = -(a[3] - GREEN_ORDER3 * a[5]) * half ** 3
        left[4] = -a[2] * half ** 2
        left[5] = -(a[1] - GREEN_ORDER1 * a[5]) * half
        left[6] = -z0l
        left[7] = -(z1l - GREEN_ZIGZAG * a[5]) * half
        right[1] = b[0] + e0r
        right[2] = b[4] * half ** 4
        right[3] = (b[3] - GREEN_ORDER3 * b[5]) * half ** 3
        right[4] = b[2] * half ** 2
        right[5] = (b[1] - GREEN_ORDER1 * b[5]) * half
        right[6] = e0r
        right[7] = (e1r - GREEN_ZIGZAG * b[5]) * half
    return start, end, knots


def _dense_matrix(start: np.ndarray, end: np.ndarray, knots: np.ndarray, size: int) -> np.ndarray:
    """The system as a dense (size, size) matrix."""
    out = np.zeros((size, size))
    out[:4, :8] = start
    out[size - 4:, size - 8:] = end
    for k in range(knots.shape[2]):
        out[4 + 8 * k:12 + 8 * k, 8 * k:8 * k + 16] = knots[:, :, k]
    return out


def _band_matrix(start: np.ndarray, end: np.ndarray, knots: np.ndarray, size: int) -> np.ndarray:
    """The system in the storage LAPACK's ``dgbtrf`` expects, in Fortran order (no copy on the way in).

    ``ab[KL + KU + i - j, j] = A[i, j]``: a knot block's entry (a, b) sits at
    row ``KL + KU + 4 + a - b`` of column ``8k + b``, one strided copy per entry.
    """
    ab = np.zeros((2 * KL + KU + 1, size), order="F")
    diag = KL + KU
    for a in range(4):
        ab[diag + a - np.arange(8), np.arange(8)] = start[a]
        ab[diag + 4 + a - np.arange(8), size - 8 + np.arange(8)] = end[a]
    count = knots.shape[2]
    columns = ab.T  # (size, rows), C order: column j of ab is a contiguous row here
    for a in range(8):
        for b in range(16):
            columns[b:b + 8 * count:8, diag + 4 + a - b] = knots[a, b]
    return ab


def _equal_band_matrix(m: int, pieces: int) -> np.ndarray:
    """:func:`_band_matrix` of ``pieces`` equal intervals of ``m`` samples (``pieces >= 3``), from one template.

    A piece's eight columns hold the right half of the knot block before it and the left half of
    the one after it, so every interior piece's columns are the same: those of the middle piece of
    a three-interval system, written with one broadcast copy.
    """
    small = _band_matrix(*_system_blocks(np.full(3, m)), 24).T  # (24, rows): piece p is rows 8p .. 8p+7
    columns = np.empty((8 * pieces, 2 * KL + KU + 1))
    by_piece = columns.reshape(pieces, 8, -1)
    by_piece[0] = small[:8]
    by_piece[1:-1] = small[8:16]
    by_piece[-1] = small[16:]
    return columns.T  # Fortran order, as dgbtrf takes it without a copy


class PiecewiseFactor:
    """LU factors of the piecewise system for one grid, reusable for any values.

    Parameters
    ----------
    problem : Problem
        Supplies the knot sample indices (the values are not used: any set of
        fixed-sample values can be solved with :meth:`solve`).
    """

    def __init__(self, problem: Problem):
        self.problem = problem
        self.knot_index = problem.knot_index
        self.m = problem.interval_samples.astype(np.int64)
        size = 8 * self.m.size
        # With equal intervals every knot block is the same and of one scale, so the system is
        # built from one template and not equilibrated (the scales Ruiz removes are powers of the
        # interval-length ratios).  Else the pieces' natural scales differ by those powers.
        equal = bool((self.m == self.m[0]).all())
        # A small system is solved dense (numpy.linalg.solve: dgesv, whose dtrsm covers all
        # right-hand sides at once, where banded dgbtrs goes column by column).  Partial
        # pivoting picks the same rows either way: outside the band there are only zeros.
        # numpy's LAPACK, not scipy's: scipy's dgetrs hands even a 56 x 6 solve to a second
        # OpenBLAS thread, and on a loaded machine waiting for it costs more than the solve.
        self.dense = size <= DENSE_MAX
        self.row_scale = self.col_scale = None
        if equal and not self.dense:
            ab = _equal_band_matrix(int(self.m[0]), self.m.size)
        else:
            start, end, knots = _system_blocks(self.m)
            if not equal:
                start, end, knots = self._equilibrated(start, end, knots, size)
            if self.dense:
                self._matrix = _dense_matrix(start, end, knots, size)
                return
            ab = _band_matrix(start, end, knots, size)
        self._lu, self._piv, info = lapack().dgbtrf(ab, KL, KU, overwrite_ab=1)
        if info != 0:
            raise NumericalError(
                f"the piecewise minimum-jerk system is singular (LAPACK dgbtrf info={info}); "
                "this should not happen for a valid knot table"
            )

    def _equilibrated(self, start: np.ndarray, end: np.ndarray, knots: np.ndarray, size: int) -> tuple:
        """The blocks Ruiz-scaled, the scales kept for the right-hand sides and the solution."""
        self.row_scale, self.col_scale = ruiz_scale_blocks(start, end, knots, size)
        rs, cs = self.row_scale, self.col_scale
        start = start * rs[:4, None] * cs[None, :8]
        end = end * rs[size - 4:, None] * cs[None, size - 8:]
        if knots.shape[2]:
            knots = knots * block_rows(rs)[:, None, :]
            knots *= block_columns(cs)[None, :, :]
        return start, end, knots

    # -- right-hand sides and solve ------------------------------------------
    def rhs(self, fixed: np.ndarray) -> np.ndarray:
        """Right-hand sides for fixed-sample values (order of ``problem.fixed_index``).

        Parameters
        ----------
        fixed : ndarray, shape (L+4, K)
            Values of samples ``0, 1, 2, n_2, ..., n_{L-1}, N-2, N-1, N``.

        Returns
        -------
        ndarray, shape (8 (L-1), K)
        """
        size = 8 * self.m.size
        out = np.zeros((size, fixed.shape[1]))
        y0, y1, y2 = fixed[0], fixed[1], fixed[2]
        yn, yn1, yn2 = fixed[-1], fixed[-2], fixed[-3]
        m0, m1 = self.m[0], self.m[-1]
        out[0] = y0
        out[1] = -(y1 - y0) / 4.0
        out[2] = -(y1 - y0) * m0 / 4.0
        out[3] = (y2 + y1 - 2.0 * y0) * m0 / 2.0
        out[size - 4] = yn
        out[size - 3] = -(yn1 - yn) / 4.0
        out[size - 2] = -(yn1 - yn) * m1 / 4.0
        out[size - 1] = (yn2 + yn1 - 2.0 * yn) * m1 / 2.0
        interior = fixed[3:-3]
        if interior.shape[0]:
            base = 4 + 8 * np.arange(interior.shape[0])
            out[base] = interior
            out[base + 1] = interior
        return out

    def coefficients(self, fixed: np.ndarray) -> np.ndarray:
        """Piece coefficients for fixed-sample values.

        Parameters
        ----------
        fixed : ndarray, shape (L+4, K)

        Returns
        -------
        ndarray, shape (L-1, 8, K)
            Per interval: quintic coefficients in x (orders 0..5), then the
            zig-zag offset and slope.
        """
        rhs = self.rhs(fixed)
        columns = rhs.shape[1]
        if self.dense and columns == 1:
            # one right-hand side would take dtrsv, whose rounding differs from the dtrsm a
            # batch takes: solve two, so a column comes out the same in any batch
            rhs = np.repeat(rhs, 2, axis=1)
        if self.row_scale is not None:
            rhs *= self.row_scale[:, None]
        if self.dense:
            try:
                x = np.linalg.solve(self._matrix, rhs)
            except np.linalg.LinAlgError:
                raise NumericalError("the piecewise minimum-jerk system is singular (LAPACK dgesv); this should "
                                     "not happen for a valid knot table") from None
        else:
            x, info = lapack().dgbtrs(self._lu, KL, KU, rhs, self._piv, overwrite_b=True)
            if info != 0:
                raise NumericalError(f"the piecewise back-substitution failed (LAPACK dgbtrs info={info})")
        x = x[:, :columns]
        if self.col_scale is not None:
            x *= self.col_scale[:, None]
        return x.reshape(self.m.size, 8, columns)

    # -- evaluation ----------------------------------------------------------
    def samples(self, coef: np.ndarray) -> np.ndarray:
        """Evaluate the pieces on the whole grid.

        Parameters
        ----------
        coef : ndarray, shape (L-1, 8, K)

        Returns
        -------
        ndarray, shape (N+1, K)
        """
        n = int(self.knot_index[-1])
        k = coef.shape[2]
        # One matrix product per table and interval, of the shape a single plan of that
        # table makes: BLAS picks its kernels (and their rounding) by shape, so a table's
        # rows come out bit for bit the same alone or in a batch of any size.
        width = self.problem.knots.n_joints
        if k % width:
            width = k
        tables = k // width

        def per_table(a: np.ndarray) -> np.ndarray:
            """(..., rows, K) as (tables, ..., rows, width), a view."""
            shaped = a.reshape(a.shape[:-1] + (tables, width))
            return np.moveaxis(shaped, -2, 0)

        out = np.empty((n + 1, k))
        lengths = np.unique(self.m)
        if lengths.size == 1 and lengths[0] <= EVAL_CHUNK:
            # equal spacing: the grid is an (I, M) block and one basis serves every interval
            length = int(lengths[0])
            np.matmul(_basis(np.arange(length), length), per_table(coef),
                      out=per_table(out[:n].reshape(self.m.size, length, k)))
        else:
            for length in lengths:
                which = np.flatnonzero(self.m == length)
                part = per_table(coef[which])
                # a long interval is evaluated in chunks so the basis stays small
                for lo in range(0, int(length), EVAL_CHUNK):
                    local = np.arange(lo, min(lo + EVAL_CHUNK, int(length)))
                    basis = _basis(local, int(length))
                    if which.size == 1:
                        start = int(self.knot_index[which[0]]) + lo
                        np.matmul(basis, part, out=per_table(out[start:start + local.size][None]))
                    else:
                        rows = self.knot_index[which][:, None] + local[None, :]
                        block = np.moveaxis(np.matmul(basis, part), 0, -2)  # (I, chunk, tables, width)
                        out[rows.ravel()] = block.reshape(-1, k)
        last = _basis(np.array([self.m[-1]]), int(self.m[-1]))
        np.matmul(last, per_table(coef[-1]), out=per_table(out[n:]))
        return out

    def solve(self, fixed: np.ndarray) -> np.ndarray:
        """Samples of the minimizer for fixed-sample values, shape (N+1, K)."""
        return self.samples(self.coefficients(fixed))

    def knot_quadratic(self, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The discrete objective as an exact quadratic in the interior knot values.

        With the end and rest samples held at ``fixed`` and the free samples
        at their minimizer, ``f = sum S_i^2`` is a quadratic in the interior
        knot values ``x``: ``f(x) = f(0) + grad^T x + 1/2 x^T hess x``.

        By the envelope theorem ``df/dtheta_n = 2 (D^T D theta)_n`` at knot
        sample n.  The right piece is the left piece plus ``mu g(q - n)``
        (both in the kernel of D^T D, and g vanishes at q = -3..3), so that
        is ``-2 g(4) mu`` with ``mu`` the jump of the order-5 Taylor
        coefficient in the sample offset: read straight from the piece
        coefficients, with no differencing of samples, so the quadratic is
        as accurate at M = 5000 as at M = 10.  Unit knot values are batched
        as right-hand sides: O(L^2) work, no sample-basis matrix.

        Parameters
        ----------
        fixed : ndarray, shape (L+4, J)
            Fixed-sample values (order of ``problem.fixed_index``); the
            interior knot rows are ignored.

        Returns
        -------
        hess : ndarray, shape (L-2, L-2)
            The same for every joint, symmetric positive definite.
        grad : ndarray, shape (L-2, J)
            Gradient at ``x = 0`` per joint.
        """
        rows = self.problem.interior_knot_rows
        scale = (2.0 / self.m.astype(float)) ** 5  # x^5 coefficient -> q^5 coefficient

        def gradient(values: np.ndarray) -> np.ndarray:
            c5 = self.coefficients(values)[:, 5, :] * scale[:, None]
            return -2.0 * GREEN_AT_4 * (c5[1:] - c5[:-1])

        base = np.array(fixed, dtype=float)
        base[rows] = 0.0
        unit = np.zeros((base.shape[0], rows.size))
        unit[rows, np.arange(rows.size)] = 1.0
        hess = gradient(unit)
        return 0.5 * (hess + hess.T), gradient(base)


def _basis(local: np.ndarray, length: int) -> np.ndarray:
    """Basis of a kernel piece at sample offsets ``local``: shape (len, 8).

    Powers by running products, not ``pow``: the cost per sample is the same
    for an interval of ten samples or ten million.  Built as the transpose
    of an (8, len) array, so every operation writes a contiguous row.
    """
    out = np.empty((8, local.size))
    x = out[1]
    np.multiply(local, 2.0 / length, out=x)
    x -= 1.0
    out[0] = 1.0
    for r in range(2, 6):
        np.multiply(out[r - 1], x, out=out[r])
    out[6] = 1.0 - 2.0 * (local & 1)
    np.multiply(out[6], x, out=out[7])
    return out.T


def check_constraints(problem: Problem, samples: np.ndarray, fixed: np.ndarray, what: str) -> float:
    """Largest deviation of the fixed samples, snapped afterwards; raise if it is large."""
    got = samples[problem.fixed_index]
    worst = float(np.max(np.abs(got - fixed))) if fixed.size else 0.0
    scale = max(1.0, float(np.max(np.abs(fixed))))
    if not all_finite(samples) or worst > CONSTRAINT_RTOL * scale:
        raise NumericalError(
            f"{what}: the solve missed a constrained sample by {worst:.3g} "
            f"(allowed {CONSTRAINT_RTOL * scale:.3g}); the result was discarded"
        )
    samples[problem.fixed_index] = fixed  # exact by definition; the residual is reported
    return worst
