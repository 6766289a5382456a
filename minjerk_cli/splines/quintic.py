"""The continuous optimum: the C4 quintic spline through the knots.

Among all trajectories through the knots with given velocity and acceleration
at both ends (at rest by default), the minimizer of ``int theta'''(t)^2 dt``
is the quintic spline with knots at the knot times (the Euler-Lagrange
equation is theta^(6) = 0 between knots, and C4 continuity at the knots).
scipy's :func:`~scipy.interpolate.make_interp_spline` with ``k = 5`` and those
end conditions constructs it; we do not rewrite it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["QuinticSpline"]


class QuinticSpline:
    """Quintic interpolating spline with given end velocity and acceleration.

    Parameters
    ----------
    times : ndarray, shape (L,)
        Knot times [s], increasing.
    values : ndarray, shape (L, K)
        Knot values [units].
    start, end : tuple of ndarray, optional
        ``(velocity, acceleration)`` at t = 0 and t = T, each shape (K,)
        [units/s, units/s^2]; default at rest.

    Examples
    --------
    >>> import numpy as np
    >>> s = QuinticSpline(np.array([0.0, 2.0]), np.array([[0.0], [1.0]]))
    >>> float(s(np.array([1.0]))[0, 0]), float(s(np.array([0.0]), 1)[0, 0])
    (0.5, 0.0)
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, start: tuple | None = None,
                 end: tuple | None = None):
        from scipy.interpolate import make_interp_spline

        values = np.asarray(values, dtype=float)
        zero = np.zeros(values.shape[1:])

        def ends(state: tuple | None) -> list:
            if state is None:
                return [(1, zero), (2, zero)]
            return [(1, np.asarray(state[0], dtype=float)), (2, np.asarray(state[1], dtype=float))]

        self.breakpoints = np.asarray(times, dtype=float)
        self.values = values
        self.spline = make_interp_spline(self.breakpoints, values, k=5, bc_type=(ends(start), ends(end)))

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """The ``nu``-th derivative at times ``t`` [s]: shape (len(t), K) [units/s^nu].

        At a knot time the position is the knot value bit for bit (the spline meets it to rounding).
        """
        t = np.asarray(t, dtype=float)
        out = self.spline(t, nu)
        if nu == 0 and t.ndim == 1 and t.size:
            at = np.searchsorted(self.breakpoints, t).clip(0, self.breakpoints.size - 1)
            hit = self.breakpoints[at] == t
            if hit.any():
                out[hit] = self.values[at[hit]]
        return out
