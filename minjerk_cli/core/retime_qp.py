"""The quadratic programs of :mod:`minjerk_cli.core.retime_sqp`: a primal-dual interior-point solver.

``minimize g.p + 1/2 p.B.p  subject to  G p <= u,  lo <= p <= hi`` with ``B``
positive definite, by Mehrotra's predictor-corrector method.  Every
iteration solves one symmetric positive definite system of the size of
``p`` (``B + G^T D G`` plus the bounds' diagonal); the rows of ``G`` are
numerically banded (a knot time moves the spline only a few intervals
away), so ``G^T D G`` is formed band block by band block
(:meth:`BandedRows.gram`) at a cost linear in the rows.  An interior method,
because the peak candidates come in near-duplicates (two roots that are
about to merge, a knot and a root beside it), on which an active-set
method has to break ties.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.errors import NumericalError

# the private names are the interface of this module to minjerk_cli.core.retime_sqp
__all__ = ["BandedRows", "QPResult", "solve_qp"]

#: Step to the boundary kept by the interior iterates.
_STEP_BACK = 0.995
#: Pieces per block when forming ``G^T D G``.
_BLOCK = 64


class BandedRows:
    """Rows ``G`` of constraints whose entries sit in a band of columns around each row's centre.

    Parameters
    ----------
    values : ndarray, shape (m, 2 b + 1)
        ``values[r, i]`` is ``G[r, centre[r] - b + i]`` (zero outside the columns 0..n-1).
    centre : ndarray of int, shape (m,)
    n : int
        Columns.

    Notes
    -----
    Held as dense blocks of the rows whose centres fall in the same run of
    :data:`_BLOCK` columns, each over the columns its band reaches: every
    product is a few small matrix products, and ``G^T D G`` costs
    O(m b^2) rather than O(m n^2).
    """

    def __init__(self, values: np.ndarray, centre: np.ndarray, n: int):
        self.values, self.centre, self.n = values, centre, n
        self.half = (values.shape[1] - 1) // 2
        width = values.shape[1]
        order = np.argsort(centre, kind="stable")
        ordered = centre[order]
        self.blocks = []
        for lo in range(0, n, _BLOCK):
            rows = order[np.searchsorted(ordered, lo):np.searchsorted(ordered, lo + _BLOCK)]
            if rows.size == 0:
                continue
            # in padded columns (shifted by half) row r's band starts at centre[r]
            local = np.zeros((rows.size, min(_BLOCK, n - lo) + width - 1))
            offset = centre[rows] - lo
            local[np.arange(rows.size)[:, None], offset[:, None] + np.arange(width)[None, :]] = values[rows]
            # the padding holds zeros only: cut it off
            first, last = max(lo, self.half), min(lo + local.shape[1], n + self.half)
            self.blocks.append((rows, first - self.half, local[:, first - lo:last - lo]))

    def dense(self) -> np.ndarray:
        """``G`` as an (m, n) array."""
        out = np.zeros((self.centre.size, self.n))
        for rows, col, local in self.blocks:
            out[rows, col:col + local.shape[1]] = local
        return out

    def times(self, p: np.ndarray) -> np.ndarray:
        """``G p``."""
        out = np.empty(self.centre.size)
        for rows, col, local in self.blocks:
            out[rows] = local @ p[col:col + local.shape[1]]
        return out

    def transpose_times(self, y: np.ndarray) -> np.ndarray:
        """``G^T y``."""
        out = np.zeros(self.n)
        for rows, col, local in self.blocks:
            out[col:col + local.shape[1]] += y[rows] @ local
        return out

    def gram(self, weight: np.ndarray) -> np.ndarray:
        """``G^T diag(weight) G`` as a dense (n, n) array."""
        out = np.zeros((self.n, self.n))
        root = np.sqrt(weight)
        for rows, col, local in self.blocks:
            scaled = local * root[rows, None]
            span = slice(col, col + local.shape[1])
            out[span, span] += scaled.T @ scaled
        return out


@dataclass(frozen=True)
class QPResult:
    """The step, the multipliers of the rows of ``G`` and the iterations taken."""

    p: np.ndarray
    z: np.ndarray
    iterations: int


def solve_qp(hessian: np.ndarray, g: np.ndarray, rows: BandedRows, upper: np.ndarray, lo: np.ndarray,
             hi: np.ndarray, *, tol: float = 1e-13, max_iterations: int = 80) -> QPResult:
    """``min g.p + 1/2 p.B.p  s.t.  G p <= upper,  lo <= p <= hi`` (``lo < 0 < hi`` need not hold).

    Converged when the complementarity gap is below ``tol`` and the rows
    hold to ``tol``; the stationarity residual is only asked to 1e-8 of the
    gradient, all the normal equations allow once the multipliers of the
    active rows have grown.  After ``max_iterations`` the last iterate is
    returned (the caller searches along it); NumericalError if it is not
    finite.
    """
    n, m = g.size, upper.size
    p = np.clip(np.zeros(n), lo, hi)
    slack = [np.maximum(upper - rows.times(p), 1e-2), np.maximum(hi - p, 1e-2), np.maximum(p - lo, 1e-2)]
    dual = [np.ones(m), np.ones(n), np.ones(n)]
    count = m + 2 * n
    scale = 1.0 + float(np.abs(g).max())
    for iteration in range(max_iterations):
        residual = _residuals(hessian, g, rows, upper, lo, hi, p, slack, dual)
        mu = sum(float(s @ z) for s, z in zip(slack, dual, strict=True)) / count
        primal = max(float(np.abs(r).max(initial=0.0)) for r in residual[1:])
        if mu < tol and primal < tol and float(np.abs(residual[0]).max()) < 1e-8 * scale:
            return QPResult(p, dual[0], iteration)
        step = _Newton(hessian, rows, slack, dual, residual)
        affine = step.direction([s * z for s, z in zip(slack, dual, strict=True)])
        a_p, a_d = _max_steps(slack, dual, affine)
        mu_aff = sum(float((s + a_p * ds) @ (z + a_d * dz))
                     for s, z, ds, dz in zip(slack, dual, affine[1], affine[2], strict=True)) / count
        sigma = (mu_aff / mu) ** 3
        centred = step.direction([s * z + ds * dz - sigma * mu
                                  for s, z, ds, dz in zip(slack, dual, affine[1], affine[2], strict=True)])
        a_p, a_d = _max_steps(slack, dual, centred)
        a_p, a_d = _STEP_BACK * a_p, _STEP_BACK * a_d
        p = p + a_p * centred[0]
        slack = [s + a_p * ds for s, ds in zip(slack, centred[1], strict=True)]
        dual = [z + a_d * dz for z, dz in zip(dual, centred[2], strict=True)]
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(dual[0]))):
        raise NumericalError("retime: the step's quadratic program diverged")
    # not converged to the tolerance: the step is still a descent direction, which the line
    # search of the caller checks
    return QPResult(p, dual[0], max_iterations)


def _residuals(hessian, g, rows, upper, lo, hi, p, slack, dual):
    dual_res = hessian @ p + g + rows.transpose_times(dual[0]) + dual[1] - dual[2]
    return (dual_res, rows.times(p) + slack[0] - upper, p + slack[1] - hi, -p + slack[2] + lo)


class _Newton:
    """One factorization of the reduced Newton system, for the predictor and the corrector."""

    def __init__(self, hessian, rows, slack, dual, residual):
        self.rows, self.slack, self.dual, self.residual = rows, slack, dual, residual
        weight = [z / s for s, z in zip(slack, dual, strict=True)]
        matrix = hessian + rows.gram(weight[0])
        matrix[np.diag_indices_from(matrix)] += weight[1] + weight[2]
        matrix[np.diag_indices_from(matrix)] += 1e-14 * float(np.abs(np.diag(matrix)).max())
        from scipy.linalg import cho_factor

        try:
            self.factor = cho_factor(matrix, check_finite=False)
        except np.linalg.LinAlgError:
            raise NumericalError("retime: the step's quadratic program lost positive definiteness") from None

    def direction(self, target):
        """Newton direction (dp, [ds], [dz]) for complementarity products ``target``."""
        from scipy.linalg import cho_solve

        rd, rp, ru, rl = self.residual
        (s, su, sl), (z, zu, zl) = self.slack, self.dual
        rc, rcu, rcl = target
        rhs = -rd + self.rows.transpose_times((rc - z * rp) / s) + (rcu - zu * ru) / su - (rcl - zl * rl) / sl
        dp = cho_solve(self.factor, rhs, check_finite=False)
        ds = [-rp - self.rows.times(dp), -ru - dp, -rl + dp]
        dz = [-(c + zz * d) / ss for c, zz, d, ss in zip(target, self.dual, ds, self.slack, strict=True)]
        return dp, ds, dz


def _max_steps(slack, dual, direction) -> tuple[float, float]:
    """The longest primal and dual steps in [0, 1] that keep the slacks and duals non-negative."""
    def longest(values, changes):
        v, dv = np.concatenate(values), np.concatenate(changes)
        neg = dv < 0.0
        return min(1.0, float(np.min(-v[neg] / dv[neg]))) if neg.any() else 1.0

    return longest(slack, direction[1]), longest(dual, direction[2])
