"""Solving one joint's kept-limits program: the QP back ends and the active-set polish.

``min 1/2 x^T H x  s.t.  E x = e,  lower <= C x <= upper`` (:class:`JointRows`)
is handed to one of three sparse QP solvers:

* ``"clarabel"`` -- interior point (the default: fastest here, reliable
  infeasibility certificates; see ``docs/limits.md`` for the measurement);
* ``"osqp"`` -- first-order ADMM with its own polish;
* ``"proxsuite"`` -- proximal augmented Lagrangian (ProxQP, sparse backend).

Whatever the solver, :func:`polish` then takes the constraints it found
active, solves the equality-constrained KKT system of those exactly (sparse
LU with iterative refinement) and checks primal feasibility and the signs of
the multipliers, correcting the active set a few times if needed.  That
makes the knots exact to rounding (an interior-point answer meets them only
to its tolerance) and puts the saturated control points on their bounds.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.limits_qp_build import JointRows
from minjerk_cli.errors import InputError

__all__ = ["SOLVERS", "QPOutcome", "polish", "solve_qp"]

#: The QP solvers :func:`solve_qp` knows.
SOLVERS = ("clarabel", "osqp", "proxsuite")
# Stopping tolerance handed to every solver (scaled units, where the bounds are O(1)).
_TOL = 1e-9
# A constraint is taken as active when its multiplier exceeds this fraction of the largest one.
_DUAL_RTOL = 1e-7
# Primal feasibility accepted after the polish (scaled units).
_FEAS_TOL = 1e-11
# Active-set corrections the polish may make before it gives up.
_POLISH_ROUNDS = 12
_BIG = 1e20


@dataclass(frozen=True, eq=False)
class QPOutcome:
    """What a solver returned for one joint.

    Attributes
    ----------
    x : ndarray or None
        The control points (scaled); None when the program is infeasible or the solver failed.
    duals : ndarray
        Multiplier per inequality row: positive when the upper bound holds it, negative the lower.
    status : str
        The solver's own status word.
    infeasible : bool
        The solver certified that no point meets the constraints.
    iterations : int
    """

    x: np.ndarray | None
    duals: np.ndarray
    status: str
    infeasible: bool
    iterations: int


def solve_qp(hessian, rows: JointRows, solver: str = "clarabel", objective: bool = True) -> QPOutcome:
    """Solve one joint's program with ``solver``; ``objective=False`` asks only for a feasible point.

    Raises
    ------
    InputError
        For an unknown solver name.
    """
    if solver not in SOLVERS:
        raise InputError(f"solver: unknown QP solver {solver!r}; known: {', '.join(SOLVERS)}", keyword="solver")
    import scipy.sparse as sp

    h = hessian if objective else sp.csc_matrix(hessian.shape)
    try:
        return {"clarabel": _clarabel, "osqp": _osqp, "proxsuite": _proxsuite}[solver](h, rows)
    except ModuleNotFoundError as exc:
        if exc.name not in SOLVERS:
            raise
        raise InputError(f"limits_solver: {solver} is not installed; pip install {solver} (or use clarabel, "
                         "which minjerk installs)", keyword="limits_solver") from None


def _clarabel(h, rows: JointRows) -> QPOutcome:
    import clarabel
    import scipy.sparse as sp

    hi_ok, lo_ok = np.isfinite(rows.upper), np.isfinite(rows.lower)
    a = sp.vstack([rows.eq, rows.ineq[hi_ok], -rows.ineq[lo_ok]]).tocsc()
    b = np.concatenate([rows.eq_rhs, rows.upper[hi_ok], -rows.lower[lo_ok]])
    cones = [clarabel.ZeroConeT(rows.eq.shape[0])]
    if a.shape[0] > rows.eq.shape[0]:
        cones.append(clarabel.NonnegativeConeT(a.shape[0] - rows.eq.shape[0]))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = _TOL
    settings.max_iter = 200
    sol = clarabel.DefaultSolver(sp.triu(h, format="csc"), np.zeros(h.shape[0]), a, b, cones, settings).solve()
    status = str(sol.status).split(".")[-1]
    z = np.asarray(sol.z)[rows.eq.shape[0]:]
    duals = np.zeros(rows.upper.size)
    duals[hi_ok] += z[: int(hi_ok.sum())]
    duals[lo_ok] -= z[int(hi_ok.sum()):]
    solved = status in ("Solved", "AlmostSolved")
    infeasible = status in ("PrimalInfeasible", "AlmostPrimalInfeasible")
    return QPOutcome(np.asarray(sol.x) if solved else None, duals, status, infeasible, int(sol.iterations))


def _osqp(h, rows: JointRows) -> QPOutcome:
    import osqp
    import scipy.sparse as sp

    a = sp.vstack([rows.eq, rows.ineq]).tocsc()
    lower = np.concatenate([rows.eq_rhs, np.maximum(rows.lower, -_BIG)])
    upper = np.concatenate([rows.eq_rhs, np.minimum(rows.upper, _BIG)])
    prob = osqp.OSQP()
    prob.setup(sp.csc_matrix(sp.triu(h, format="csc")), np.zeros(h.shape[0]), sp.csc_matrix(a), lower, upper, verbose=False, eps_abs=_TOL,
               eps_rel=_TOL, max_iter=200000, polishing=True)
    res = prob.solve(raise_error=False)
    status = str(res.info.status)
    solved = status.startswith("solved")
    return QPOutcome(np.asarray(res.x) if solved else None, np.asarray(res.y)[rows.eq.shape[0]:], status,
                     "primal infeasible" in status, int(res.info.iter))


def _proxsuite(h, rows: JointRows) -> QPOutcome:
    import proxsuite

    res = proxsuite.proxqp.sparse.solve(
        h.tocsc(), np.zeros(h.shape[0]), rows.eq.tocsc(), rows.eq_rhs, rows.ineq.tocsc(),
        np.maximum(rows.lower, -_BIG), np.minimum(rows.upper, _BIG), eps_abs=_TOL, eps_rel=0.0,
        max_iter=100000)
    status = str(res.info.status).split(".")[-1]
    solved = status == "PROXQP_SOLVED"
    return QPOutcome(np.asarray(res.x) if solved else None, np.asarray(res.z), status,
                     status == "PROXQP_PRIMAL_INFEASIBLE", int(res.info.iter))


def _kkt_solve(hessian, a, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min 1/2 x^T H x s.t. a x = b: the point and its multipliers (H x + a^T lam = 0).

    A slightly regularized factorization (the active rows may be dependent)
    is used as the preconditioner of iterative refinement on the exact system.
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    n, m = hessian.shape[0], a.shape[0]
    norm = np.sqrt(np.asarray(a.multiply(a).sum(axis=1)).ravel())
    norm = np.where(norm > 0, norm, 1.0)
    a = sp.diags(1.0 / norm) @ a
    b = b / norm
    scale = float(np.abs(hessian.diagonal()).max()) or 1.0
    exact = sp.bmat([[hessian, a.T], [a, None]], format="csc")
    reg = sp.bmat([[hessian + 1e-13 * scale * sp.identity(n), a.T], [a, -1e-13 / scale * sp.identity(m)]],
                  format="csc")
    lu = splu(reg)
    rhs = np.concatenate([np.zeros(n), b])
    sol = lu.solve(rhs)
    for _ in range(8):
        residual = rhs - exact @ sol
        if np.abs(residual[n:]).max(initial=0.0) < 1e-15 and np.abs(residual[:n]).max() < 1e-15 * scale:
            break
        sol = sol + lu.solve(residual)
    return sol[:n], sol[n:] / norm


def polish(hessian, rows: JointRows, x: np.ndarray, duals: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The exact optimum on the active set a solver's answer suggests, or None when it cannot be found.

    Returns
    -------
    x : ndarray
        Control points meeting the equalities to rounding and every inequality to 1e-11 (scaled).
    side : ndarray of int
        Per inequality row: +1 held at its upper bound, -1 at its lower, 0 free.
    """
    import scipy.sparse as sp

    c = rows.ineq
    value = c @ x
    big = float(np.abs(duals).max(initial=0.0))
    slack_u, slack_l = rows.upper - value, value - rows.lower
    side = np.zeros(rows.upper.size, dtype=int)
    side[(duals > _DUAL_RTOL * big) & (big > 0) | (slack_u <= 10 * _TOL)] = 1
    side[(duals < -_DUAL_RTOL * big) & (big > 0) | (slack_l <= 10 * _TOL)] = -1
    for _ in range(_POLISH_ROUNDS):
        act = np.flatnonzero(side)
        a = sp.vstack([rows.eq, c[act]]).tocsr()
        b = np.concatenate([rows.eq_rhs, np.where(side[act] > 0, rows.upper[act], rows.lower[act])])
        xp, lam = _kkt_solve(hessian, a, b)
        if not (np.isfinite(xp).all() and np.isfinite(lam).all()):
            return None
        value = c @ xp
        over = np.flatnonzero((value - rows.upper > _FEAS_TOL) | (rows.lower - value > _FEAS_TOL))
        lam_in = lam[rows.eq.shape[0]:] * side[act]
        tol = 1e-9 * max(1.0, float(np.abs(lam_in).max(initial=0.0)))
        wrong = act[lam_in < -tol]
        if over.size == 0 and wrong.size == 0:
            return xp, side
        side[over] = np.where(value[over] > rows.upper[over], 1, -1)
        if wrong.size:
            # drop the most wrongly signed multiplier only: dropping all at once can cycle
            side[act[np.argmin(lam_in)]] = 0
    return None
