"""Box-bounded convex quadratics and the knot tolerance bands they serve.

The tolerance solver (discrete problem) and the quintic (continuous problem)
both reduce a tolerance band to ``min grad^T x + 1/2 x^T H x`` over boxes on
the interior knot values, with one Hessian for every column.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.problem import Problem

__all__ = ["bounded_quadratic", "bands", "on_bound", "BoundKnot", "BOUND_RTOL"]

#: A knot within this fraction of its band (or 1e-12 of the value scale) is "on its bound".
BOUND_RTOL = 1e-7


def bounded_quadratic(hess: np.ndarray, grad: np.ndarray, lower: np.ndarray, upper: np.ndarray
                      ) -> tuple[np.ndarray, list[str]]:
    """Minimize ``grad_j^T x + 1/2 x^T hess x`` over ``lower_j <= x <= upper_j`` for every column j.

    Parameters
    ----------
    hess : ndarray, shape (R, R)
        Symmetric positive definite, shared by every column.
    grad : ndarray, shape (R, J)
    lower, upper : ndarray, shape (R, J)
        Bounds (equal bounds pin a variable).

    Returns
    -------
    x : ndarray, shape (R, J)
    status : list of str, length J
        The solver's message per column.

    Notes
    -----
    With ``hess = R^T R`` (Cholesky, after a Jacobi scaling that removes the
    units of the variables) the objective is ``1/2 |R x - b|^2 + const``
    with ``R^T b = -grad``, the form BVLS solves exactly.  The columns (the
    joints) have different bounds, so each is one small active-set solve;
    there are J of them, each over only R = L - 2 variables.
    """
    from scipy.linalg import cho_factor, cho_solve, solve_triangular
    from scipy.optimize import lsq_linear

    r = hess.shape[0]
    out = np.zeros(grad.shape)
    if r == 0:
        return out, ["no interior knots"] * grad.shape[1]
    d = 1.0 / np.sqrt(np.diag(hess))
    scaled = hess * d[:, None] * d[None, :]
    try:
        chol, lower_flag = cho_factor(scaled, lower=False)
    except np.linalg.LinAlgError:
        raise NumericalError("the knot-value Hessian is not positive definite; the band problem is degenerate") from None
    rmat = np.triu(chol)
    status = []
    for j in range(grad.shape[1]):
        g = grad[:, j] * d
        lo, hi = lower[:, j] / d, upper[:, j] / d
        pinned = hi - lo <= 0
        if pinned.all():
            out[:, j] = lower[:, j]
            status.append("every knot pinned (zero band)")
            continue
        b = -solve_triangular(rmat, g, trans="T")
        if pinned.any():
            # lsq_linear needs lb < ub: fix pinned variables and solve for the rest
            free = ~pinned
            y = np.where(pinned, lo, 0.0)
            b_free = b - rmat[:, pinned] @ y[pinned]
            res = lsq_linear(rmat[:, free], b_free, bounds=(lo[free], hi[free]), method="bvls", tol=1e-14,
                             lsmr_tol=None, max_iter=None)
            y[free] = res.x
        else:
            unconstrained = cho_solve((chol, lower_flag), -g)
            if np.all(unconstrained >= lo) and np.all(unconstrained <= hi):
                out[:, j] = unconstrained * d
                status.append("interior optimum (no knot on its bound)")
                continue
            res = lsq_linear(rmat, b, bounds=(lo, hi), method="bvls", tol=1e-14, max_iter=None)
            y = res.x
        if res.status < 0 or not np.isfinite(res.x).all():
            raise NumericalError(f"the bounded least-squares solve failed for column {j}: {res.message}")
        out[:, j] = np.clip(y * d, lower[:, j], upper[:, j])  # in the caller's units: pinned and bound knots exact
        status.append(str(res.message))
    return out, status


def bands(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper knot values of the interior knots, shape (L-2, J) each.

    Raises
    ------
    InputError
        When the knot table has no ``tolerance``.
    """
    tol = problem.tolerance
    if tol is None:
        knots = problem.knots
        raise InputError.at(knots.source, "tolerance",
                            "this method needs knot tolerance bands: add `tolerance:` to the knot file "
                            "(one number, one per joint, or one per knot and joint)")
    values = problem.values[1:-1]
    return values - tol[1:-1], values + tol[1:-1]


@dataclass(frozen=True)
class BoundKnot:
    """An interior knot that sits on an edge of its tolerance band.

    Attributes
    ----------
    column : int
        Column of the problem (the joint, for a single table).
    knot : int
        Knot number, 1-based (the first interior knot is 2).
    time : float
        [s].
    side : {"lower", "upper"}
    value, offset : float
        Where the knot ended and how far that is from its nominal value [units].
    """

    column: int
    knot: int
    time: float
    side: str
    value: float
    offset: float


def on_bound(problem: Problem, x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[BoundKnot]:
    """The interior knots sitting on a band edge, sorted by column and knot."""
    knots = problem.knots
    values = problem.values
    width = upper - lower
    slack = BOUND_RTOL * np.maximum(width, 1e-5 * max(1.0, float(np.max(np.abs(values)))))
    out = []
    for side, edge in (("lower", lower), ("upper", upper)):
        hit = (np.abs(x - edge) <= slack) & (width > 0)
        for i, j in np.argwhere(hit):
            out.append(BoundKnot(column=int(j), knot=int(i + 2), time=float(knots.times[i + 1]), side=side,
                                 value=float(x[i, j]), offset=float(x[i, j] - values[i + 1, j])))
    out.sort(key=lambda e: (e.column, e.knot))
    return out
