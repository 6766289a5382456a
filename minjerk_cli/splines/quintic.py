"""The continuous optimum: the C4 quintic spline through the knots.

Among all trajectories through the knots with given velocity and acceleration
at both ends (at rest by default), the minimizer of ``int theta'''(t)^2 dt``
is the quintic spline with knots at the knot times (the Euler-Lagrange
equation is theta^(6) = 0 between knots, and C4 continuity at the knots).
Its knot velocities and accelerations solve a banded symmetric positive
definite system (:func:`~minjerk_cli.splines.hermite.natural_states`); the
pieces are kept in scipy's ``PPoly`` layout and evaluated with numpy
(:mod:`minjerk_cli.core.piecewise_eval`), so planning loads no
``scipy.interpolate``.  The scipy ``BSpline`` users get from ``spline`` is
built on first access: scipy's :func:`~scipy.interpolate.make_interp_spline`
with ``k = 5`` and the same end conditions, the same spline to rounding.

Interior knots may also carry a velocity or an acceleration (waypoint
states): then the pieces come from the Hermite solve of
:mod:`minjerk_cli.splines.hermite`; the ``BSpline`` handle has a knot of
multiplicity three at every knot with a given state (the smoothness left
there), fitted to the pieces.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.piecewise_eval import evaluate
from minjerk_cli.splines.hermite import min_jerk_pieces, natural_states, piece_coefficients

__all__ = ["QuinticSpline", "exact_at_knots"]


#: Times from which a sorted array's knot samples are found by looking the knots up among the times.
_LOOKUP_KNOTS = 4096


def exact_at_knots(out: np.ndarray, t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Positions ``out`` (len(t), K) with every sample at a knot time set to that knot's value, in place.

    A spline meets its knots to rounding; a plan's samples at the knot times are the knot values bit for bit.

    Examples
    --------
    >>> exact_at_knots(np.array([[0.1], [0.9]]), np.array([0.0, 0.5]), np.array([0.0, 1.0]), np.array([[0.0], [1.0]]))
    array([[0. ],
           [0.9]])
    """
    if t.ndim != 1 or not t.size:
        return out
    if t.size > max(4 * times.size, _LOOKUP_KNOTS) and bool((t[1:] >= t[:-1]).all()):
        # sorted times, many per knot (a grid): look each knot up among them, O(L log N) not O(N log L)
        lo, hi = t.searchsorted(times, "left"), t.searchsorted(times, "right")
        count = hi - lo
        if count.any():
            first = np.repeat(lo - (np.cumsum(count) - count), count)  # each hit's row, less its rank
            out[first + np.arange(int(count.sum()))] = np.repeat(values, count, axis=0)
        return out
    at = np.minimum(times.searchsorted(t), times.size - 1)
    hit = times[at] == t
    if hit.any():
        out[hit] = values[at[hit]]
    return out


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

    Attributes
    ----------
    pieces : tuple of ndarray
        ``(c, x)``: ``PPoly`` coefficients (6, L-1, K) and the breakpoints (L,).

    Examples
    --------
    >>> import numpy as np
    >>> s = QuinticSpline(np.array([0.0, 2.0]), np.array([[0.0], [1.0]]))
    >>> float(s(np.array([1.0]))[0, 0]), float(s(np.array([0.0]), 1)[0, 0])
    (0.5, 0.0)
    >>> s.spline.k, round(float(s.spline(1.0)[0]), 12)
    (5, 0.5)
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, start: tuple | None = None,
                 end: tuple | None = None, velocity: np.ndarray | None = None,
                 acceleration: np.ndarray | None = None):
        values = np.asarray(values, dtype=float)
        times = np.asarray(times, dtype=float)
        zero = np.zeros(values.shape[1:])

        def ends(state: tuple | None) -> tuple[np.ndarray, np.ndarray]:
            if state is None:
                return zero, zero
            return np.asarray(state[0], dtype=float), np.asarray(state[1], dtype=float)

        self.breakpoints, self.values = times, values
        self._ends = (ends(start), ends(end))
        self._spline = None
        self._waypoints = _given(velocity) or _given(acceleration)
        if self._waypoints:
            given = {}
            for name, state, which in (("velocity", velocity, 0), ("acceleration", acceleration, 1)):
                table = np.full(values.shape, np.nan) if state is None else np.array(state, dtype=float)
                table[0], table[-1] = self._ends[0][which], self._ends[1][which]
                given[name] = table
            self._inner_given = ~np.isnan(given["velocity"][1:-1]) | ~np.isnan(given["acceleration"][1:-1])
            states = min_jerk_pieces(times, values, given["velocity"], given["acceleration"])
        else:
            states = natural_states(times, values, *self._ends)
        self.pieces = (piece_coefficients(times, states), times)

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """The ``nu``-th derivative at times ``t`` [s]: shape (len(t), K) [units/s^nu].

        At a knot time the position is the knot value bit for bit (the spline meets it to rounding).
        """
        t = np.asarray(t, dtype=float)
        c, x = self.pieces
        out = evaluate(c, x, t, nu).reshape(t.shape + (c.shape[2],))
        if nu == 0:
            exact_at_knots(out, t, self.breakpoints, self.values)
        return out

    @property
    def spline(self):
        """The spline as a scipy ``BSpline`` (k = 5, columns last), built on first access."""
        if self._spline is None:
            self._spline = self._lsq_spline() if self._waypoints else self._interp_spline()
        return self._spline

    def _interp_spline(self):
        from scipy.interpolate import make_interp_spline

        (v0, a0), (v1, a1) = self._ends
        return make_interp_spline(self.breakpoints, self.values, k=5, bc_type=([(1, v0), (2, a0)], [(1, v1), (2, a1)]))

    def _lsq_spline(self):
        """A ``BSpline`` on the pieces through given interior states."""
        from scipy.interpolate import make_lsq_spline

        times = self.breakpoints
        repeat = np.where(self._inner_given.any(axis=1), 3, 1)
        knots = np.concatenate([[times[0]] * 6, np.repeat(times[1:-1], repeat), [times[-1]] * 6])
        nodes, _ = np.polynomial.legendre.leggauss(6)
        mid, half = (times[1:] + times[:-1]) / 2, np.diff(times) / 2
        sites = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
        # the pieces lie in this spline space, so the least-squares fit reproduces them to rounding
        return make_lsq_spline(sites, evaluate(*self.pieces, sites), knots, k=5)


def _given(state: np.ndarray | None) -> bool:
    """True when an interior row of a state table gives a number."""
    return state is not None and bool(np.any(~np.isnan(np.asarray(state, dtype=float)[1:-1])))
