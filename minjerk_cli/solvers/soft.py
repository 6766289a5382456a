"""``--solver soft``: interior knots as weighted penalties, the convex counterpart of the paper's c.

Minimizes ``sum S_i^2 + (w/2) sum_k (theta_{n_k} - phi_k)^2`` over the
interior knots k, with the end values and the rest samples of Eq. (20)
(theta_0 = theta_1 = theta_2 = phi_1 and theta_{N-2} = theta_{N-1} =
theta_N = phi_L) kept hard: the arm still starts and stops at rest exactly
at the end knots, and only the knots it passes through are soft.  This is
the energy the paper's network minimizes with constraint weight c = w on the
knots and no Lagrange multipliers; as w grows the knot errors fall and the
jerk rises, monotonically (penalty theory), towards the exact solution.

Given the interior knot sample values ``x``, the rest of the trajectory is
the exact solver's minimizer and the objective is an exact quadratic in
``x`` (:meth:`PiecewiseFactor.knot_quadratic`): one (L-2) x (L-2) solve,
accurate at any sampling rate.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec

__all__ = ["SOLVER", "solve"]


def solve(problem: Problem, config: dict) -> Result:
    """The penalty optimum for ``soft.knot_weight``.

    Returns
    -------
    Result
        ``samples`` (N+1, K) [units]; ``knot_targets`` (L, K) where the knot
        samples ended up.
    """
    from scipy.linalg import cho_factor, cho_solve

    w = float(config["soft"]["knot_weight"])
    factor = PiecewiseFactor(problem)
    fixed = problem.fixed_values.copy()
    rows = problem.interior_knot_rows
    target = fixed[rows]
    if rows.size:
        hess, grad = factor.knot_quadratic(fixed)
        # stationarity: grad + hess x + w (x - target) = 0
        fixed[rows] = cho_solve(cho_factor(hess + w * np.eye(rows.size)), w * target - grad)
    samples = factor.solve(fixed)
    residual = check_constraints(problem, samples, fixed, "soft solver")
    offset = np.max(np.abs(fixed[rows] - target), axis=0) if rows.size else np.zeros(problem.n_joints)
    diagnostics = Diagnostics(
        method="penalty optimum: exact reduced quadratic in the interior knot values, one dense solve",
        constraint_residual=residual,
        details={
            "knot_weight": w,
            "objective": "sum S_i^2 + (knot_weight/2) sum over interior knots (theta_k - phi_k)^2; "
                         "end values and rest samples exact",
            "knot_offset_max": offset.tolist(),
        },
    )
    return Result(solver="soft", problem=problem, samples=samples, diagnostics=diagnostics,
                  knot_targets=samples[problem.knot_index].copy())


SOLVER = SolverSpec(
    name="soft",
    summary="interior knots as weighted penalties (soft.knot_weight), the convex counterpart of the paper's c",
    capabilities=Capabilities(discrete=True),
    solve=solve,
)
