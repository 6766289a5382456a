"""The continuous optimum: the C4 quintic spline through the knots.

Among all trajectories through the knots with given velocity and acceleration
at both ends (at rest by default), the minimizer of ``int theta'''(t)^2 dt``
is the quintic spline with knots at the knot times (the Euler-Lagrange
equation is theta^(6) = 0 between knots, and C4 continuity at the knots).
scipy's :func:`~scipy.interpolate.make_interp_spline` with ``k = 5`` and those
end conditions constructs it; we do not rewrite it.

Interior knots may also carry a velocity or an acceleration (waypoint
states): then the pieces come from the Hermite solve of
:mod:`minjerk_cli.splines.hermite` and are evaluated exactly as a
``PPoly``; the ``BSpline`` handle has a knot of multiplicity three at every
knot with a given state (the smoothness left there), fitted to the pieces.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.splines.hermite import min_jerk_pieces, piece_coefficients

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
    velocity, acceleration : ndarray, shape (L, K), optional
        States the spline must have at interior knots; NaN where free
        (the end rows are ignored: ``start`` and ``end`` hold those).

    Examples
    --------
    >>> import numpy as np
    >>> s = QuinticSpline(np.array([0.0, 2.0]), np.array([[0.0], [1.0]]))
    >>> float(s(np.array([1.0]))[0, 0]), float(s(np.array([0.0]), 1)[0, 0])
    (0.5, 0.0)
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, start: tuple | None = None,
                 end: tuple | None = None, velocity: np.ndarray | None = None,
                 acceleration: np.ndarray | None = None):
        from scipy.interpolate import make_interp_spline

        values = np.asarray(values, dtype=float)
        zero = np.zeros(values.shape[1:])
        self._pieces = None
        if _given(velocity) or _given(acceleration):
            self._waypoints(np.asarray(times, dtype=float), values, start, end, velocity, acceleration)
            return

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
        out = self.spline(t, nu) if self._pieces is None else self._pieces(t, nu)
        if nu == 0 and t.ndim == 1 and t.size:
            at = np.searchsorted(self.breakpoints, t).clip(0, self.breakpoints.size - 1)
            hit = self.breakpoints[at] == t
            if hit.any():
                out[hit] = self.values[at[hit]]
        return out

    def _waypoints(self, times: np.ndarray, values: np.ndarray, start: tuple | None, end: tuple | None,
                   velocity: np.ndarray | None, acceleration: np.ndarray | None) -> None:
        """The pieces through given interior states, and a ``BSpline`` handle on them."""
        from scipy.interpolate import PPoly, make_lsq_spline

        given = {}
        for name, state, which in (("velocity", velocity, 0), ("acceleration", acceleration, 1)):
            table = np.full(values.shape, np.nan) if state is None else np.array(state, dtype=float)
            table[0] = 0.0 if start is None else start[which]
            table[-1] = 0.0 if end is None else end[which]
            given[name] = table
        states = min_jerk_pieces(times, values, given["velocity"], given["acceleration"])
        self.breakpoints, self.values = times, values
        self._pieces = PPoly(piece_coefficients(times, states), times)
        inner = ~np.isnan(given["velocity"][1:-1]) | ~np.isnan(given["acceleration"][1:-1])
        repeat = np.where(inner.any(axis=1), 3, 1)
        knots = np.concatenate([[times[0]] * 6, np.repeat(times[1:-1], repeat), [times[-1]] * 6])
        nodes, _ = np.polynomial.legendre.leggauss(6)
        mid, half = (times[1:] + times[:-1]) / 2, np.diff(times) / 2
        sites = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
        # the pieces lie in this spline space, so the least-squares fit reproduces them to rounding
        self.spline = make_lsq_spline(sites, self._pieces(sites), knots, k=5)


def _given(state: np.ndarray | None) -> bool:
    """True when an interior row of a state table gives a number."""
    return state is not None and bool(np.any(~np.isnan(np.asarray(state, dtype=float)[1:-1])))
