"""The quintic spline of :mod:`minjerk_cli.core.retime`: its pieces and their jerk cost.

The trajectory through the knots is the C4 quintic spline at rest at both
ends (the continuous minimum-jerk solution, see
:mod:`minjerk_cli.splines.quintic`): its pieces from the Hermite form of
:mod:`minjerk_cli.core.retime_hermite`, a B-spline of it for evaluation on
a grid from :func:`scipy.interpolate.make_interp_spline`.  The peak checks
(:mod:`minjerk_cli.core.retime_limits`) and the optimizers
(:mod:`minjerk_cli.core.retime_optimize`) work on its pieces.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.retime_hermite import HermiteSpline

# the private names are the interface of this module to the other retime modules
__all__ = ["_cost_and_gradient", "_pieces", "_spline", "_times_from"]

# Three Gauss-Legendre nodes integrate a degree-5 polynomial exactly, and
# jerk^2 is only quartic on each quintic piece.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(3)


def _spline(times: np.ndarray, values: np.ndarray):
    zero = np.zeros(values.shape[1])
    from scipy.interpolate import make_interp_spline  # scipy loads on first use: `minjerk --help` stays quick

    return make_interp_spline(times, values, k=5, bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))


def _pieces(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Taylor coefficients of every piece in its local time: shape (L-1, J, 6).

    ``theta(t_k + tau) = sum_m c[k, j, m] tau^m`` for ``0 <= tau <= t_{k+1} - t_k``,
    from the knot states of :class:`~minjerk_cli.core.retime_hermite.HermiteSpline`
    (the same spline as :func:`_spline`'s to rounding, and exact at the knots).
    """
    return HermiteSpline(np.diff(times), values).pieces


def _cost_and_gradient(pieces: np.ndarray, durations: np.ndarray) -> tuple[float, np.ndarray]:
    """Summed jerk cost and its gradient with respect to the L knot times."""
    c3, c4, c5 = pieces[..., 3], pieces[..., 4], pieces[..., 5]
    d = durations[:, None]
    tau = 0.5 * d[..., None] * (1.0 + _GL_X)  # (n, 1, 3)
    jerk = 6.0 * c3[..., None] + 24.0 * c4[..., None] * tau + 60.0 * c5[..., None] * tau**2
    cost = 0.25 * float(np.sum(d[..., None] * _GL_W * jerk**2))

    n_knots = durations.size + 1
    grad = np.empty(n_knots)
    # End knot: a longer range adds 1/2 jerk(T)^2, and carrying the rest
    # conditions along with the end (w''(T) = -jerk(T) for the variation w)
    # takes back twice that.  The first knot mirrors it.
    jerk_start = 6.0 * c3[0]
    jerk_end = 6.0 * c3[-1] + 24.0 * c4[-1] * d[-1] + 60.0 * c5[-1] * d[-1] ** 2
    grad[0] = 0.5 * float(np.sum(jerk_start**2))
    grad[-1] = -0.5 * float(np.sum(jerk_end**2))
    # Interior knot i: integrating the first variation by parts three times
    # leaves only w(t_i) * [theta^(5)] with w(t_i) = -theta'(t_i) (the knot
    # keeps its value while it moves), so dJ/dt_i = theta'(t_i) (theta5(t_i+) - theta5(t_i-)).
    if n_knots > 2:
        velocity = pieces[1:, :, 1]  # theta'(t_i) from the piece starting there
        jump = 120.0 * (c5[1:] - c5[:-1])
        grad[1:-1] = np.sum(velocity * jump, axis=-1)
    return cost, grad


def _times_from(t0: float, durations: np.ndarray) -> np.ndarray:
    return t0 + np.concatenate([[0.0], np.cumsum(durations)])
