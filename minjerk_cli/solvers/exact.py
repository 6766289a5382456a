"""``--solver exact``: the exact minimizer of the discrete problem, the network's fixed point.

Why not the sample basis
------------------------
With the fixed samples eliminated, the normal equations in the samples are
banded (bandwidth four) and the same for every joint, but their smallest
eigenvalue falls like M^-6 (M = samples per knot interval): at M = 1000 a
banded Cholesky solve is already wrong by about a degree.  The problem itself
is well posed; the basis is not.  ``exact.method = banded`` keeps that solve
for grids where it is accurate (M <= 20, checked), and ``auto`` takes it where
it is both accurate and faster (:func:`uses_sample_basis`: short intervals,
and the zig-zag held often enough on both parities); elsewhere ``auto`` is
the piecewise formulation of :mod:`minjerk_cli.core.piecewise` (kernel pieces
per knot interval, accurate to 1e-12 relative from M = 3 to M = 5000 against
a 60-digit solve), O(N + L) in time and memory for all joints at once.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.linalg import spd_banded_solve
from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec

__all__ = ["BANDED_MAX_M", "BANDED_MAX_PARITY_GAP", "SOLVER", "banded_samples", "solve", "solve_fixed", "uses_sample_basis"]

#: Largest M for which the sample-basis Cholesky solve is used (accuracy
#: measured against a 50-digit solve: 4e-12 at M = 10, 4e-10 at M = 20,
#: 3e-8 at M = 50, 2e-6 at M = 100 on the PUMA knots).  ``auto`` takes it up
#: to here, where it is also the faster solve (``docs/exact_solver.md``).
BANDED_MAX_M = 20
#: Longest run of samples, in ``auto``, between two fixed samples of the same
#: parity: with every interval even the knots hold only the even samples, and
#: the sample-basis error grows with the run (1e-11 of the span at 5e4
#: samples, 1e-9 at 10^6: docs/exact_solver.md).
BANDED_MAX_PARITY_GAP = 50_000
#: Diagonals 0..4 of ``D^T D`` away from the ends: the autocorrelation of the
#: stencil (-1, 2, 0, -2, 1).
_GRAM_INTERIOR = (10.0, -4.0, -4.0, 4.0, -1.0)
#: Most columns whose right-hand sides are summed one column at a time (more: a row at a time).
_COLUMN_LOOP = 16
#: The end region of ``D^T D`` that differs from the interior (the rest
#: extension folds theta_{-1} into theta_0), built from a grid this long.
_GRAM_HEAD = 24


def _gram_direct(n: int) -> np.ndarray:
    """``D^T D`` over samples 0..N in LAPACK upper storage, shape (5, N+1), summed row by row of D."""
    weights = np.array([-1.0, 2.0, 0.0, -2.0, 1.0])
    rows = n - 1
    band = np.tile(weights, (rows, 1))  # row of S_i: samples i-2 .. i+2
    band[0, 1] += band[0, 0]  # theta_{-1} = theta_0
    band[0, 0] = 0.0
    band[-1, 3] += band[-1, 4]  # theta_{N+1} = theta_N
    band[-1, 4] = 0.0
    gram = np.zeros((5, n + 3))  # gram[k, a + 1] = G[a, a + k], a = -1 .. N+1
    for k in range(5):
        for o in range(5 - k):
            gram[k, o:o + rows] += band[:, o] * band[:, o + k]
    ab = np.zeros((5, n + 1))
    for k in range(5):
        ab[4 - k, k:] = gram[k, 1:n + 2 - k]
    return ab


def _gram_band(n: int) -> np.ndarray:
    """``D^T D`` over samples 0..N, upper storage (``ab[4 - k, j] = G[j - k, j]``), Fortran order."""
    if n <= 2 * _GRAM_HEAD:
        return np.asfortranarray(_gram_direct(n))
    head = _gram_direct(_GRAM_HEAD)[:, :_GRAM_HEAD // 2]
    rows = np.empty((n + 1, 5))  # filled row by contiguous row, then viewed in Fortran order
    rows[:] = np.array(_GRAM_INTERIOR[::-1])
    ab = rows.T
    width = head.shape[1]
    ab[:, :width] = head
    # time reversal: G[j - k, j] = G[N - j, N - j + k]
    for k in range(5):
        j = n - np.arange(width - k)
        ab[4 - k, j] = head[4 - k, n - j + k]
    return ab


def _sample_basis_system(problem: Problem, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The normal equations over all N+1 samples, each fixed sample's row and column replaced by identity.

    Keeping the fixed samples in the system (decoupled, with their values as
    right-hand sides) makes the solution the whole sample array: no gather
    into free samples, no scatter back.
    """
    n = problem.n
    ab = _gram_band(n)
    index = problem.fixed_index
    free = np.ones(n + 1, dtype=bool)
    free[index] = False
    # the fixed values move to the right-hand sides of their free neighbours (up to 4 samples away)
    offset = np.array([-4, -3, -2, -1, 1, 2, 3, 4])
    near = index[:, None] + offset[None, :]
    valid = (near >= 0) & (near <= n)
    valid[valid] = free[near[valid]]
    # G[near, b], read before b is cut out
    coupling = np.where(valid, ab[4 - np.abs(offset)[None, :], np.clip(np.maximum(near, index[:, None]), 0, n)], 0.0)
    columns = fixed.shape[1]
    # summed offset by offset (each sample is near a fixed one at most once per offset), in the same
    # order whatever the number of columns: a table's column comes out the same alone or in a batch
    if columns <= _COLUMN_LOOP:
        target = np.where(valid, near, n + 1).T.ravel()  # the invalid ones go to a spare bin past the end
        rhs = np.empty((n + 1, columns), order="F")
        for j in range(columns):
            weights = (-coupling * fixed[:, j:j + 1]).T.ravel()
            rhs[:, j] = np.bincount(target, weights=weights, minlength=n + 2)[:n + 1]
    else:
        rows = np.zeros((n + 1, columns))
        for s in range(offset.size):
            ok = valid[:, s]
            rows[near[ok, s]] += -coupling[ok, s, None] * fixed[ok]
        rhs = np.asfortranarray(rows)
    for k in range(1, 5):
        ab[4 - k, index] = 0.0  # G[b - k, b]
        above = index + k
        ab[4 - k, above[above <= n]] = 0.0  # G[b, b + k]
    ab[4, index] = 1.0
    rhs[index] = fixed
    return ab, rhs


def banded_samples(problem: Problem, fixed: np.ndarray) -> np.ndarray:
    """The sample-basis solve: banded Cholesky of the normal equations in the samples.

    Accurate only on coarse grids (see :data:`BANDED_MAX_M`); there, the
    fastest solve.  ``D^T D`` is written straight into LAPACK's banded
    storage (constant diagonals but for a few samples at each end) and
    solved in place.

    Parameters
    ----------
    fixed : ndarray, shape (L+4, K)

    Returns
    -------
    ndarray, shape (N+1, K)
    """
    ab, rhs = _sample_basis_system(problem, np.asarray(fixed, dtype=float))
    samples, info = spd_banded_solve(ab, rhs)
    if info != 0:
        raise NumericalError(f"the sample-basis minimum-jerk system is not positive definite (LAPACK dpbtrf "
                             f"info={info}); this should not happen for a valid knot table")
    return samples


def uses_sample_basis(problem: Problem) -> bool:
    """Whether ``exact.method = auto`` solves in the sample basis (:func:`banded_samples`).

    Only where that solve is accurate to 1e-10 of the knot span and faster
    than the piecewise factorization: every interval at most
    :data:`BANDED_MAX_M` samples, and no run longer than
    :data:`BANDED_MAX_PARITY_GAP` samples without a fixed sample of each
    parity (``docs/exact_solver.md``: the zig-zag on the other parity's
    samples is then held only far away, and the sample-basis error grows
    with the run).

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> coarse = mj.load_knots("sample_knots/puma560.yaml")  # 5 s apart at h = 0.5 s: M = 10
    >>> fine = mj.load_knots("sample_knots/puma560.yaml", sample_period=0.05)  # M = 100
    >>> uses_sample_basis(Problem.from_knots(coarse)), uses_sample_basis(Problem.from_knots(fine))
    (True, False)
    """
    if int(problem.interval_samples.max()) > BANDED_MAX_M:
        return False
    fixed = problem.fixed_index
    for parity in (0, 1):
        held = fixed[fixed % 2 == parity]
        if held.size > 1 and int(np.diff(held).max()) > BANDED_MAX_PARITY_GAP:
            return False
    return True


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
    if method == "auto":
        method = "banded" if uses_sample_basis(problem) else "piecewise"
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
