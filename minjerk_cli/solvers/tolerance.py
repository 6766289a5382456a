"""``--solver tolerance``: the least discrete jerk with every interior knot inside its band.

The paper treats the interior knots as "centers of tolerance" (section 3).
Here the band is explicit: knot ``i`` of joint ``j`` may sit anywhere in
``[phi_ij - tol_ij, phi_ij + tol_ij]`` (the end knots, and the rest samples
next to them, stay exact).  Given the knot sample values ``x`` the rest of
the trajectory is the exact solver's minimizer, and the discrete objective
is an exact quadratic in ``x`` (:meth:`PiecewiseFactor.knot_quadratic`, accurate
at any sampling rate), so the problem reduces to ``L - 2`` variables per
joint with box bounds: a bounded least-squares problem, solved exactly by the BVLS active-set method
(scipy.optimize.lsq_linear).
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.bounded import bands, bounded_quadratic, on_bound
from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec

__all__ = ["SOLVER", "solve"]


def solve(problem: Problem, config: dict) -> Result:
    """Least discrete jerk with each interior knot in ``[phi - tol, phi + tol]``.

    Returns
    -------
    Result
        ``samples`` (N+1, K) [units]; ``knot_targets`` (L, K) the chosen knot
        values; the diagnostics list the knots on their bound.
    """
    lower, upper = bands(problem)
    factor = PiecewiseFactor(problem)
    fixed = problem.fixed_values.copy()
    rows = problem.interior_knot_rows
    hess, grad = factor.knot_quadratic(fixed)
    x, status = bounded_quadratic(hess, grad, lower, upper)
    fixed[rows] = x
    samples = factor.solve(fixed)
    residual = check_constraints(problem, samples, fixed, "tolerance solver")
    targets = problem.values.copy()
    targets[1:-1] = x
    diagnostics = Diagnostics(
        method="knot values by bounded least squares (BVLS) on the exact reduced quadratic; "
               "trajectory by the piecewise exact solver",
        constraint_residual=residual,
        knots_on_bound=on_bound(problem, x, lower, upper),
        details={
            "variables_per_joint": int(rows.size),
            "tolerance_max": float(np.max(problem.tolerance)),
            "knot_offset_max": np.max(np.abs(targets - problem.values), axis=0).tolist(),
            "status": status,
        },
    )
    return Result(solver="tolerance", problem=problem, samples=samples, diagnostics=diagnostics,
                  knot_targets=targets)


SOLVER = SolverSpec(
    name="tolerance",
    summary="least discrete jerk with every interior knot inside its tolerance band (exact BVLS)",
    capabilities=Capabilities(tolerance_bands=True, discrete=True),
    solve=solve,
)
