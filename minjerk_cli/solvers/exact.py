"""``--solver exact``: the exact minimizer of the discrete problem, the network's fixed point.

Why not the sample basis
------------------------
With the fixed samples eliminated, the normal equations in the samples are
banded (bandwidth four) and the same for every joint, but their smallest
eigenvalue falls like M^-6 (M = samples per knot interval): at M = 1000 a
banded Cholesky solve is already wrong by about a degree.  The problem itself
is well posed; the basis is not.  ``exact.method = banded`` keeps that solve
for grids where it is accurate (M <= 20, checked) because it is an
independent computation; the default is the piecewise formulation of
:mod:`minjerk_cli.core.piecewise` (kernel pieces per knot interval, accurate
to 1e-12 relative from M = 3 to M = 5000 against a 60-digit solve), O(N + L)
in time and memory for all joints at once.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.errors import InputError
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec

__all__ = ["BANDED_MAX_M", "SOLVER", "banded_samples", "solve", "solve_fixed"]

#: Largest M for which the sample-basis Cholesky solve is kept (accuracy
#: measured against a 50-digit solve: 4e-12 at M = 10, 4e-10 at M = 20,
#: 3e-8 at M = 50, 2e-6 at M = 100 on the PUMA knots).
BANDED_MAX_M = 20


def banded_samples(problem: Problem, fixed: np.ndarray) -> np.ndarray:
    """The sample-basis solve: banded Cholesky of the reduced normal equations.

    Accurate only on coarse grids (see :data:`BANDED_MAX_M`).

    Parameters
    ----------
    fixed : ndarray, shape (L+4, K)

    Returns
    -------
    ndarray, shape (N+1, K)
    """
    from scipy.linalg import solveh_banded

    d = problem.stencil_matrix.tocsc()
    free = problem.free_index
    d_free = d[:, free]
    gram = (d_free.T @ d_free).todia()
    ab = np.zeros((5, free.size))
    for k in range(5):
        ab[4 - k, k:] = gram.diagonal(k)
    rhs = -(d_free.T @ (d[:, problem.fixed_index] @ fixed))
    out = np.empty((problem.n + 1, fixed.shape[1]))
    out[problem.fixed_index] = fixed
    out[free] = solveh_banded(ab, rhs)
    return out


def solve_fixed(problem: Problem, fixed: np.ndarray, method: str = "auto") -> tuple[np.ndarray, Diagnostics]:
    """Minimize the discrete jerk with the given fixed-sample values.

    Parameters
    ----------
    problem : Problem
    fixed : ndarray, shape (L+4, K)
        Values for samples ``problem.fixed_index``.
    method : {"auto", "piecewise", "banded"}

    Returns
    -------
    samples : ndarray, shape (N+1, K)
    diagnostics : Diagnostics
    """
    if method == "banded":
        worst_m = int(problem.interval_samples.max())
        if worst_m > BANDED_MAX_M:
            raise InputError(
                f"exact.method: 'banded' (Cholesky in the sample basis) is accurate only up to "
                f"{BANDED_MAX_M} samples per knot interval; this table has M = {worst_m}; "
                "use exact.method = auto"
            )
        samples = banded_samples(problem, fixed)
    else:
        method = "piecewise"
        factor = PiecewiseFactor(problem)
        samples = factor.solve(fixed)
    residual = check_constraints(problem, samples, fixed, f"exact solver ({method})")
    return samples, Diagnostics(method=method, constraint_residual=residual,
                                details={"unknowns": 8 * int(problem.interval_samples.size)})


def solve(problem: Problem, config: dict) -> Result:
    """The exact minimizer of the discrete problem (Eqs. 16-23), all columns at once."""
    samples, diagnostics = solve_fixed(problem, problem.fixed_values, config["exact"]["method"])
    return Result(solver="exact", problem=problem, samples=samples, diagnostics=diagnostics)


SOLVER = SolverSpec(
    name="exact",
    summary="the exact minimizer of the paper's discrete problem (the network's fixed point), any rate",
    capabilities=Capabilities(discrete=True),
    solve=solve,
)
