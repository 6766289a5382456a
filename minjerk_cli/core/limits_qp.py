"""Limits kept, not only checked: the least-jerk trajectory through the knots within the joint limits.

:func:`keep_limits` finds, per joint, the trajectory of least
``1/2 int theta'''(t)^2 dt`` through the knots (exactly, or within their
tolerance bands) with the given end states, subject to
``position_min <= theta <= position_max``, ``|theta'| <= velocity``,
``|theta''| <= acceleration`` and ``|theta'''| <= jerk`` for every t.

The trajectory is a quintic B-spline whose breakpoints split each knot
interval into ``refine`` pieces (:mod:`minjerk_cli.core.limits_qp_build`); the
bounds are put on the control points of each derivative, which by the
convex-hull property bounds the derivative everywhere.  That is conservative,
and the refinement makes it tight: the result reports its cost at ``refine``
and at ``2 refine`` pieces.  The quadratic program is sparse and solved joint
by joint (the joints share nothing at fixed times) by
:mod:`minjerk_cli.core.limits_qp_solve`.  When the plain quintic spline
already keeps the limits it is returned as it is.

:func:`feasible_stretch` is the smallest uniform stretch of the knot times
at which the limits can be kept (bisection: a trajectory that keeps them at
some times keeps them, slowed down, at every longer uniform stretch).

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.limits_certificate import Certificate, certify
from minjerk_cli.core.limits_input import InfeasibleLimitsError, LimitProblem, check_problem
from minjerk_cli.core.limits_qp_build import DEGREE, QUANTITIES, Structure, breakpoints, clamped_knots
from minjerk_cli.core.limits_qp_solve import polish, solve_qp
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.errors import NumericalError
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["DEFAULT_REFINE", "ActiveBound", "InfeasibleLimitsError", "KeptLimits", "feasible_stretch",
           "joint_feasible", "keep_limits"]

#: Pieces per knot interval unless told otherwise.
DEFAULT_REFINE = 8
#: Relative width of the bisection bracket of :func:`feasible_stretch`.
STRETCH_RTOL = 1e-3
#: The largest stretch :func:`feasible_stretch` tries before it says none helps.
MAX_STRETCH = 1024.0


@dataclass(frozen=True)
class ActiveBound:
    """A constraint the kept-limits optimum holds on its bound.

    Attributes
    ----------
    joint : int
    quantity : str
        ``position``, ``velocity``, ``acceleration``, ``jerk``, or ``band`` (a knot on its tolerance band).
    side : {"lower", "upper"}
    time : float
        Where [s]: the Greville abscissa of the control point (near which the curve touches the bound),
        or the knot time of a band.
    """

    joint: int
    quantity: str
    side: str
    time: float


@dataclass(frozen=True, eq=False)
class KeptLimits:
    """The kept-limits trajectory and its certificate.

    Attributes
    ----------
    spline : scipy.interpolate.BSpline
        The trajectory: ``spline(t, nu)`` has shape (len(t), J) [units/s^nu]; ``spline.derivative()``.
    method : {"quintic", "qp"}
        ``"quintic"``: the plain quintic already kept every limit and is returned as it is.
    certificate : Certificate
        The exact extremes of the continuous result against the limits.
    cost : ndarray, shape (J,)
        ``1/2 int theta'''^2 dt`` of the result [units^2/s^5].
    cost_quintic : ndarray, shape (J,)
        The same for the plain quintic through the (nominal) knots: the cost without limits.
    cost_fine : ndarray or None, shape (J,)
        The optimum at ``2 refine`` pieces (``None`` when not computed).  The continuous optimum (without
        the convex-hull conservatism) lies between ``cost_quintic`` and ``cost_fine <= cost``.
    refine : int
        Pieces per knot interval of ``spline`` (0 for the plain quintic).
    active : tuple of ActiveBound
    status : tuple of str
        Per joint: ``"quintic keeps the limits"`` or the QP solver's status (and whether it was polished).
    solver : str
    seconds : float
        Wall time of the call [s].
    """

    spline: object
    method: str
    certificate: Certificate
    cost: np.ndarray
    cost_quintic: np.ndarray
    cost_fine: np.ndarray | None
    refine: int
    active: tuple
    status: tuple
    solver: str
    seconds: float

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """The ``nu``-th derivative at ``t`` [s], shape (len(t), J)."""
        return self.spline(np.asarray(t, dtype=float), nu)

    @property
    def gap(self) -> np.ndarray | None:
        """Per joint, ``cost / cost_fine - 1``: what halving the pieces costs (None when not computed)."""
        if self.cost_fine is None:
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.cost_fine > 0, self.cost / self.cost_fine - 1.0, 0.0)


def keep_limits(times, values, limits, start=None, end=None, lower=None, upper=None, *,
                refine: int = DEFAULT_REFINE, solver: str = "clarabel", compare: bool = True,
                joints=None) -> KeptLimits:
    """The least-jerk trajectory through the knots that keeps every limit for all t.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s], increasing.
    values : array_like, shape (L, J)
        Knot values [units].
    limits : JointLimits or mapping
        ``position_min``, ``position_max``, ``velocity``, ``acceleration``, ``jerk``: one number per joint
        (or one for all); None or inf for none.  A missing key is no limit.
    start, end : (velocity, acceleration), optional
        Each shape (J,) [units/s, units/s^2]; at rest by default.
    lower, upper : array_like, shape (L-2, J), optional
        Tolerance band of the interior knots [units]; exact knots when omitted.
    refine : int
        Pieces per knot interval (default 8).
    solver : {"clarabel", "osqp", "proxsuite"}
    compare : bool
        Also solve at ``2 refine`` pieces to report ``cost_fine`` (only when the QP is needed).
    joints : sequence of str, optional
        Joint names for messages (default ``j1 .. jJ``).

    Returns
    -------
    KeptLimits

    Raises
    ------
    InputError
        Malformed times, values, limits, end states or bands.
    InfeasibleLimitsError
        A :class:`~minjerk_cli.errors.NumericalError`: no trajectory at these times keeps the limits; the
        message names the binding joint and quantity and the smallest feasible uniform stretch.

    Examples
    --------
    >>> import numpy as np
    >>> t, y = np.array([0.0, 1.0, 2.0]), np.array([[0.0], [1.0], [0.0]])
    >>> free = keep_limits(t, y, {"velocity": 10.0})
    >>> free.method, round(float(free.certificate.peak[1, 0]), 3)
    ('quintic', 1.733)
    >>> t, y = np.array([0.0, 1.0, 2.0, 3.0]), np.array([[0.0], [1.0], [1.0], [0.0]])
    >>> kept = keep_limits(t, y, {"position_max": 1.0})   # the quintic overshoots to 1.414 between 1 and 2
    >>> kept.method, bool(kept.certificate.kept()), kept(t)[:, 0].tolist()
    ('qp', True, [0.0, 1.0, 1.0, 0.0])
    """
    began = _time.perf_counter()
    prob = check_problem(times, values, limits, start, end, lower, upper, joints, refine)
    quintic = QuinticSpline(prob.times, prob.values, prob.start_state, prob.end_state)
    cost_quintic = continuous_cost(quintic)
    plain = certify(quintic.spline, prob.limits)
    if prob.band is None and plain.kept():
        return KeptLimits(quintic.spline, "quintic", plain, cost_quintic, cost_quintic, None, 0, (),
                          ("quintic keeps the limits",) * prob.n_joints, solver, _time.perf_counter() - began)
    prob.check_knots_in_range()
    # joints the quintic already serves keep it; the others get the program
    kept = np.all(plain.ratio <= 1.0 + 1e-12, axis=0) & (prob.band is None)
    needy = [j for j in range(prob.n_joints) if not kept[j]]
    struct = Structure.build(prob.scaled_times, refine)
    coef, cost, active, status = _solve_joints(prob, struct, needy, solver)
    bad = [j for j in needy if not np.isfinite(coef[:, j]).all()]
    if bad:
        raise _infeasible(prob, struct, bad, solver, status)
    user_knots = clamped_knots(breakpoints(prob.times, refine))
    coef = _fill_quintic(coef, quintic, user_knots, np.flatnonzero(kept))
    cost[kept] = cost_quintic[kept]
    from scipy.interpolate import BSpline

    spline = BSpline(user_knots, coef, DEGREE)
    cost_fine = np.where(kept, cost_quintic, _fine_cost(prob, 2 * refine, needy, solver)) if compare else None
    certificate = certify(spline, prob.limits)
    status = tuple("quintic keeps the limits" if kept[j] else status[j] for j in range(prob.n_joints))
    return KeptLimits(spline, "qp", certificate, cost, cost_quintic, cost_fine, refine, tuple(active), status,
                      solver, _time.perf_counter() - began)


def _fine_cost(prob: LimitProblem, refine: int, needy: list, solver: str) -> np.ndarray:
    """The optimal cost per joint at ``refine`` pieces; NaN where that solve failed (it cannot be infeasible:
    the coarser optimum is a point of the finer program, whose breakpoints include the coarser ones)."""
    coef, cost = _solve_joints(prob, Structure.build(prob.scaled_times, refine), needy, solver)[:2]
    cost[~np.isfinite(coef).all(axis=0)] = np.nan
    return cost


def _solve_joints(prob: LimitProblem, struct: Structure, needy: list, solver: str):
    """Control points (user units; NaN for an infeasible joint, 0 for one not solved), cost, active, status."""
    coef = np.zeros((struct.size, prob.n_joints))
    cost = np.zeros(prob.n_joints)
    active, status = [], [""] * prob.n_joints
    scale = prob.scaling
    for j in needy:
        rows = prob.rows(struct, j)
        out = solve_qp(struct.hessian, rows, solver)
        if out.x is None:
            coef[:, j] = np.nan
            status[j] = out.status
            continue
        polished = polish(struct.hessian, rows, out.x, out.duals)
        if polished is None:
            x, side = _project(rows, out.x), np.zeros(rows.upper.size, dtype=int)
            status[j] = f"{out.status} (not polished)"
        else:
            x, side = polished
            status[j] = f"{out.status} (polished)"
        coef[:, j] = scale.center[j] + scale.span[j] * x
        cost[j] = 0.5 * float(x @ (struct.hessian @ x)) * scale.span[j] ** 2 / scale.period**5
        active.extend(_active(prob, struct, rows, side, j))
    return coef, cost, active, status


def _project(rows, x: np.ndarray) -> np.ndarray:
    """``x`` moved the least distance onto the equalities (when the polish could not settle an active set)."""
    from scipy.sparse.linalg import spsolve

    e = rows.eq.tocsc()
    gap = rows.eq_rhs - e @ x
    return x + e.T @ np.atleast_1d(spsolve((e @ e.T).tocsc(), gap))


def _active(prob: LimitProblem, struct: Structure, rows, side: np.ndarray, j: int) -> list:
    out = []
    for i in np.flatnonzero(side):
        kind, index = int(rows.kinds[i]), int(rows.index[i])
        if kind < 0:
            where, name = float(prob.times[index]), "band"
        else:
            t = struct.knots[kind: struct.knots.size - kind]
            k = DEGREE - kind
            where = prob.scaling.origin + prob.scaling.period * float(np.mean(t[index + 1: index + k + 1]))
            name = QUANTITIES[kind]
        out.append(ActiveBound(j, name, "upper" if side[i] > 0 else "lower", where))
    return out


def _fill_quintic(coef: np.ndarray, quintic: QuinticSpline, knots: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """``coef`` with the given columns set to the plain quintic written on the refined ``knots``."""
    from scipy.interpolate import BSpline
    from scipy.sparse.linalg import splu

    if columns.size:
        # the quintic lies in the refined space: interpolating it at the Greville abscissae reproduces it
        n = coef.shape[0]
        greville = np.array([np.mean(knots[i + 1: i + DEGREE + 1]) for i in range(n)])
        # a mean of equal end knots can round a hair past the end, which the design matrix refuses
        greville = np.clip(greville, knots[DEGREE], knots[-DEGREE - 1])
        lu = splu(BSpline.design_matrix(greville, knots, DEGREE).tocsc())
        coef[:, columns] = lu.solve(np.ascontiguousarray(quintic.spline(greville)[:, columns]))
    return coef


def joint_feasible(prob: LimitProblem, struct: Structure, j: int, stretch: float = 1.0, solver: str = "clarabel",
                   drop: int | None = None) -> bool:
    """Whether joint ``j`` can keep its limits at the knot times stretched by ``stretch`` (without limit ``drop``)."""
    out = solve_qp(struct.hessian, prob.rows(struct, j, stretch, drop), solver, objective=False)
    return out.x is not None


def _joint_stretch(prob: LimitProblem, struct: Structure, j: int, solver: str, rtol: float) -> tuple[float, float]:
    """(lo, hi): the largest infeasible and smallest feasible stretch found for joint j; (1, 1) if feasible now."""
    if joint_feasible(prob, struct, j, 1.0, solver):
        return 1.0, 1.0
    lo, hi = 1.0, 2.0
    while not joint_feasible(prob, struct, j, hi, solver):
        lo, hi = hi, 2.0 * hi
        if hi > MAX_STRETCH:
            return lo, np.inf
    while hi > lo * (1.0 + rtol):
        mid = float(np.sqrt(lo * hi))
        if joint_feasible(prob, struct, j, mid, solver):
            hi = mid
        else:
            lo = mid
    return lo, hi


def feasible_stretch(times, values, limits, start=None, end=None, lower=None, upper=None, *,
                     refine: int = DEFAULT_REFINE, solver: str = "clarabel", rtol: float = STRETCH_RTOL,
                     joints=None) -> float:
    """The smallest uniform stretch ``s >= 1`` of the knot times at which :func:`keep_limits` is feasible.

    The times become ``t_0 + s (t - t_0)``.  Bisection to a relative bracket of ``rtol``: ``s`` is
    feasible and ``s / (1 + rtol)`` is not (so neither is ``0.99 s``).  Same parameters as
    :func:`keep_limits`.

    Returns
    -------
    float
        1.0 when the times are long enough already; ``inf`` when no stretch up to 1024 helps (a knot
        outside the position range, an end state beyond a limit).

    Examples
    --------
    >>> import numpy as np
    >>> s = feasible_stretch(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), {"velocity": 1.0})
    >>> 1.0 < s < 1.875   # at least 1 s at |v| <= 1; the min-jerk shape would need 1.875 s
    True
    """
    prob = check_problem(times, values, limits, start, end, lower, upper, joints, refine)
    if not prob.knots_in_range():
        return np.inf
    struct = Structure.build(prob.scaled_times, refine)
    return max(_joint_stretch(prob, struct, j, solver, rtol)[1] for j in range(prob.n_joints))


def _infeasible(prob: LimitProblem, struct: Structure, bad: list, solver: str, status: list) -> NumericalError:
    """The error for joints ``bad``: the binding joint, its binding quantity and the stretch that helps."""
    brackets = {j: _joint_stretch(prob, struct, j, solver, STRETCH_RTOL) for j in bad}
    worst = max(bad, key=lambda j: brackets[j][1])
    lo, hi = brackets[worst]
    name = prob.joint_names[worst]
    if hi <= 1.0:
        said = "; ".join(f"{prob.joint_names[j]}: {status[j]}" for j in bad)
        return NumericalError(f"limits: the {solver} QP solver failed on times that are feasible ({said}); try "
                              "another solver", keyword="solver")
    quantity = _binding_quantity(prob, struct, worst, lo, hi, solver)
    duration = float(prob.times[-1] - prob.times[0])
    if not np.isfinite(hi):
        return InfeasibleLimitsError(
            f"limits: joint {name}: its {quantity} limit cannot be kept at any stretch of the times up to "
            f"{MAX_STRETCH:g}x (check the end states and the limits)", joint=name, quantity=quantity, stretch=np.inf)
    return InfeasibleLimitsError(
        f"limits: the knot times are too short for joint {name}'s {quantity} limit: stretch them by at least "
        f"{hi:.4g}x (duration {duration * hi:.6g} s instead of {duration:.6g} s)",
        joint=name, quantity=quantity, stretch=float(hi))


def _binding_quantity(prob: LimitProblem, struct: Structure, j: int, lo: float, hi: float, solver: str) -> str:
    """The limit whose removal makes stretch ``lo`` feasible; among several, the one the optimum at ``hi``
    pays most for (multiplier times bound, summed over its rows)."""
    present = [p for p, key in enumerate(QUANTITIES) if prob.limited(j, p)]
    freeing = [p for p in present if joint_feasible(prob, struct, j, lo, solver, drop=p)]
    if len(freeing) == 1:
        return QUANTITIES[freeing[0]]
    candidates = freeing or present
    if np.isfinite(hi):
        rows = prob.rows(struct, j, hi)
        out = solve_qp(struct.hessian, rows, solver)
        if out.x is not None:
            price = np.abs(out.duals) * np.maximum(np.abs(rows.upper), np.abs(rows.lower))
            share = [float(price[rows.kinds == p].sum()) for p in candidates]
            return QUANTITIES[candidates[int(np.argmax(share))]]
    return QUANTITIES[candidates[0]] if candidates else "position"
