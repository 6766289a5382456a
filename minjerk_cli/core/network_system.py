"""The linear system of the Platt-Barr network (Simon 1993, Eq. 24) and its fastest mode.

The network's state is ``y = (theta, lambda)``: one theta neuron per
free-standing sample, one lambda neuron per constraint of Eq. (20).  Its
dynamics are linear, ``dy/dt = J y + f``, with the same ``J`` for every joint,
so joints (and annealing restarts) are columns of one batch.  The solver that
integrates it, and the rest of the model, is :mod:`minjerk_cli.solvers.network`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.model.problem import Problem

__all__ = ["EIGSH_LIMIT", "Network", "STENCIL_SYMBOL_MAX", "build_network", "largest_eigenvalue", "stencil_bound"]

#: max |2 sin 2w - 4 sin w|^2, the peak of the jerk stencil's squared symbol.
STENCIL_SYMBOL_MAX = 27.0
#: Above this many theta neurons the largest eigenvalue is bounded, not computed.
EIGSH_LIMIT = 4096


@dataclass(eq=False)
class Network:
    """The linear system ``dy/dt = J y + f`` of Eq. (24) for one problem.

    Attributes
    ----------
    jac : scipy.sparse.csr_matrix, shape (n + m, n + m)
        ``J``; n = N - 1 theta neurons, m = L + 2 lambda neurons.
    forcing : ndarray, shape (n + m, J)
        ``f`` per joint: ``(-b + G^T C d, -C d)``.
    weights : ndarray, shape (m,)
        The constraint weights c.
    """

    problem: Problem
    jac: object
    forcing: np.ndarray
    weights: np.ndarray
    hessian: object  # 2A + G^T C G, the symmetric theta block (negated in J)

    @property
    def n_theta(self) -> int:
        return self.problem.n - 1

    @property
    def n_lambda(self) -> int:
        return int(self.weights.size)

    @property
    def size(self) -> int:
        return self.n_theta + self.n_lambda

    def derivative(self, y: np.ndarray, forcing: np.ndarray) -> np.ndarray:
        """dy/dt for states ``y`` (size, K) with per-column forcing (size, K)."""
        return self.jac @ y + forcing

    def residuals(self, y: np.ndarray, forcing: np.ndarray):
        """``dtheta/dt`` (n, K) and the constraint residuals ``g`` (m, K)."""
        dy = self.derivative(y, forcing)
        n = self.n_theta
        g = dy[n:] / self.weights[:, None]  # dlambda/dt = c o g
        return dy[:n], g

    def energy(self, dtheta: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Lyapunov energy of Eq. (6): 1/2 sum dtheta^2 + 1/2 sum c g^2, per column."""
        return 0.5 * np.einsum("ik,ik->k", dtheta, dtheta) + 0.5 * np.einsum("i,ik,ik->k", self.weights, g, g)


def build_network(problem: Problem, weights) -> Network:
    """Assemble J, f and c for a problem (all joints share J)."""
    import scipy.sparse as sp

    m = problem.constraint_index.size
    c = np.asarray(weights, dtype=float)
    if c.ndim == 0:
        c = np.full(m, float(c))
    elif c.size != m:
        raise InputError(
            f"network.constraint_weight: a list needs one weight per constraint of Eq. (20), "
            f"{m} for this table (L + 2 = {problem.n_knots} + 2), got {c.size}"
        )
    a = problem.quadratic_matrix
    g = problem.constraint_matrix
    cmat = sp.diags(c)
    hessian = (2.0 * a + g.T @ cmat @ g).tocsr()
    jac = sp.bmat([[-hessian, -g.T], [cmat @ g, None]], format="csr")
    d = problem.constraint_values
    forcing = np.concatenate([-problem.linear_term + g.T @ (c[:, None] * d), -(c[:, None] * d)], axis=0)
    return Network(problem=problem, jac=jac, forcing=forcing, weights=c, hessian=hessian)


def stencil_bound(net: Network) -> float:
    """An upper bound on the largest eigenvalue of 2A + G^T C G, free of any iteration.

    On the free samples D is a submatrix of the bi-infinite Toeplitz operator
    of the stencil (the rest extension only touches the fixed end samples),
    so ``|D|^2 <= max_w |2 sin 2w - 4 sin w|^2 = 27`` (at w = 2 pi/3), hence
    ``lambda_max(2A) <= 54``; ``G^T C G`` is diagonal with entries ``c``.
    """
    return 2.0 * STENCIL_SYMBOL_MAX + float(np.max(net.weights))


def largest_eigenvalue(net: Network) -> tuple[float, str]:
    """Largest eigenvalue of 2A + G^T C G (the fastest decay rate of the network).

    Returns the value and how it was obtained: exactly (dense or Lanczos) for
    networks up to :data:`EIGSH_LIMIT` theta neurons, else the bound of
    :func:`stencil_bound` (within 2 % on the PUMA sample, and safe: the top of
    the spectrum clusters near 54 on long grids, where Lanczos converges
    slowly).
    """
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh

    h = net.hessian
    if h.shape[0] <= 64:
        return float(np.linalg.eigvalsh(h.toarray())[-1]), "dense eigvalsh"
    if h.shape[0] > EIGSH_LIMIT:
        return stencil_bound(net), "upper bound 54 + max c (stencil symbol)"
    try:
        value = eigsh(h, k=1, which="LA", tol=1e-8, return_eigenvectors=False, maxiter=5000)[0]
        return float(value), "Lanczos (eigsh)"
    except ArpackNoConvergence:
        return stencil_bound(net), "upper bound 54 + max c (stencil symbol)"
