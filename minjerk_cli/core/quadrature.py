"""Exact integrals of continuous forms: the jerk cost and its Gram matrix."""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING

import numpy as np

from minjerk_cli.core.piecewise_eval import derivative_coefficients

if TYPE_CHECKING:
    from minjerk_cli.model.result import Continuous

__all__ = ["GAUSS_NODES", "continuous_cost", "continuous_gram"]

#: Gauss-Legendre nodes per knot interval for continuous integrals of a form
#: without polynomial pieces: exact for polynomials up to degree 39, and the
#: trig spline's jerk^2 is a trigonometric polynomial of low order on an
#: interval of at most ~pi radians.
GAUSS_NODES = 20


@cache
def _gauss(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (computed once per count)."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


def _piece_jerk(pieces: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Jerk of polynomial pieces at just enough Gauss nodes for its square to integrate exactly."""
    c, x = pieces
    c = np.asarray(c, dtype=float)
    c = c.reshape(c.shape[0], c.shape[1], -1)
    jerk = derivative_coefficients(c, 3)  # (deg-2, m, K), highest power first
    count = max(1, jerk.shape[0])  # jerk^2 has degree 2 (deg-3): count nodes are exact up to 2 count - 1
    nodes, weights = _gauss(count)
    x = np.asarray(x, dtype=float)
    half = 0.5 * np.diff(x)
    tau = half[:, None] * (1.0 + nodes[None, :])  # (m, G) local times
    value = np.broadcast_to(jerk[0][:, None, :], tau.shape + (c.shape[2],)).copy()
    for row in jerk[1:]:
        value *= tau[:, :, None]
        value += row[:, None, :]
    return value, half[:, None] * weights[None, :]


def _gauss_jerk(rep: Continuous) -> tuple[np.ndarray, np.ndarray]:
    """Jerk at Gauss-Legendre nodes of every breakpoint interval, and the quadrature weights.

    Returns ``jerk`` of shape (I, G, K) and ``w`` of shape (I, G) such that
    ``sum w * f`` is the integral of ``f``: for polynomial pieces (a form
    with ``pieces``) exact with the fewest nodes, else with
    :data:`GAUSS_NODES` (exact for degree < 2 G on each interval).
    """
    pieces = getattr(rep, "pieces", None)
    if pieces is not None:
        return _piece_jerk(pieces)
    nodes, weights = _gauss(GAUSS_NODES)
    edges = np.asarray(rep.breakpoints, dtype=float)
    left, right = edges[:-1], edges[1:]
    half = 0.5 * (right - left)
    t = (0.5 * (left + right))[:, None] + half[:, None] * nodes[None, :]  # (I, G)
    jerk = np.asarray(rep(t.ravel(), 3)).reshape(t.shape + (-1,))
    return jerk, half[:, None] * weights[None, :]


def continuous_cost(rep: Continuous) -> np.ndarray:
    """Exact ``1/2 int theta'''(t)^2 dt`` over the breakpoints, per column [units^2/s^5].

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.splines.quintic import QuinticSpline
    >>> s = QuinticSpline(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]))
    >>> round(float(continuous_cost(s)[0]), 9)   # the rest-to-rest minimum-jerk move: 360 D^2 / T^5
    360.0
    """
    jerk, w = _gauss_jerk(rep)
    return 0.5 * np.einsum("ig,igj->j", w, jerk**2)


def continuous_gram(rep: Continuous) -> np.ndarray:
    """``int theta_a'''(t) theta_b'''(t) dt`` between every pair of columns, shape (K, K).

    For a representation that is linear in its knot values (built with the
    identity as values), this is the Hessian of ``int theta'''^2 dt`` in
    those values [units^2/s^5 per unit^2].
    """
    jerk, w = _gauss_jerk(rep)
    return np.einsum("ig,iga,igb->ab", w, jerk, jerk)
