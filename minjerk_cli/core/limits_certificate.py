"""The certificate of a piecewise-polynomial trajectory: its exact extremes against the limits.

On every polynomial piece the extremes of ``theta^(p)`` sit at the piece's
ends or at the real roots of ``theta^(p+1)`` inside it, so evaluating there
gives the largest value over every t, not over a sample grid
(:func:`certify`, from :func:`~minjerk_cli.core.extrema.derivative_extrema`,
the extrema a plan's score certifies too).  Used by :mod:`minjerk_cli.core.limits_qp` both to decide
whether the plain quintic already keeps the limits and to report the kept
result.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.extrema import derivative_extrema, piecewise_polynomial
from minjerk_cli.core.limits_qp_build import QUANTITIES

__all__ = ["Certificate", "certify"]


@dataclass(frozen=True, eq=False)
class Certificate:
    """Per joint and quantity, the extreme of the continuous trajectory and how it compares to the limit.

    Rows follow :data:`~minjerk_cli.core.limits_qp_build.QUANTITIES`
    (position, velocity, acceleration, jerk); columns are joints.

    Attributes
    ----------
    peak : ndarray, shape (4, J)
        Velocity, acceleration, jerk: the largest magnitude [units/s^p].
        Position: the extreme (lowest or highest value) on the side nearer its bound [units].
    limit : ndarray, shape (4, J)
        The limit ``peak`` is compared with (position: the bound of that side); ``inf`` for none.
    ratio : ndarray, shape (4, J)
        ``peak / limit`` (0 without a limit).  Position: the distance of the extreme from the middle of
        the range (of the trajectory's own range when one side is open) over the bound's; 1 on the bound.
    time : ndarray, shape (4, J)
        Where ``peak`` is reached [s].
    position_min, position_max : ndarray, shape (J,)
        The lowest and highest position of the trajectory [units].
    """

    peak: np.ndarray
    limit: np.ndarray
    ratio: np.ndarray
    time: np.ndarray
    position_min: np.ndarray
    position_max: np.ndarray

    def kept(self, rtol: float = 1e-12) -> bool:
        """True when every ratio is at most ``1 + rtol`` (by default: to the rounding of the evaluation)."""
        return bool(np.all(self.ratio <= 1.0 + rtol))

    def worst(self) -> tuple[int, str, float]:
        """(joint, quantity, ratio) of the largest ratio."""
        p, j = np.unravel_index(int(np.argmax(self.ratio)), self.ratio.shape)
        return int(j), QUANTITIES[p], float(self.ratio[p, j])


def certify(spline, limits: dict) -> Certificate:
    """The exact extremes of a scipy ``BSpline`` (coefficients (n, J)) against per-joint limits.

    Parameters
    ----------
    spline : scipy.interpolate.BSpline
    limits : dict
        ``position_min``, ``position_max``, ``velocity``, ``acceleration``, ``jerk``: arrays (J,), inf for none.

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.splines.quintic import QuinticSpline
    >>> s = QuinticSpline(np.array([0.0, 1.0]), np.array([[0.0], [1.0]])).spline
    >>> inf = np.array([np.inf])
    >>> c = certify(s, {"position_min": -inf, "position_max": inf, "velocity": np.array([2.0]),
    ...                 "acceleration": inf, "jerk": inf})
    >>> float(c.peak[1, 0]), float(c.ratio[1, 0]), float(c.time[1, 0])   # 15/8 D/T at mid-move
    (1.875, 0.9375, 0.5)
    """
    pp = piecewise_polynomial(spline)
    top, t_top, bottom, t_bottom = derivative_extrema(pp.c, pp.x, rounding=0.0)
    count = top.shape[1]
    peak, limit, ratio, when = (np.zeros((4, count)) for _ in range(4))
    for j in range(count):
        p, r, at, bound = _position_ratio(bottom[0, j], top[0, j], float(limits["position_min"][j]),
                                          float(limits["position_max"][j]))
        peak[0, j], ratio[0, j], limit[0, j], when[0, j] = p, r, bound, t_bottom[0, j] if at < 0 else t_top[0, j]
    up = top[1:] >= -bottom[1:]
    peak[1:], when[1:] = np.where(up, top[1:], -bottom[1:]), np.where(up, t_top[1:], t_bottom[1:])
    limit[1:] = np.stack([np.asarray(limits[key], dtype=float) for key in QUANTITIES[1:]])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio[1:] = np.where(np.isfinite(limit[1:]), peak[1:] / limit[1:], 0.0)
    return Certificate(peak, limit, ratio, when, bottom[0].copy(), top[0].copy())


def _position_ratio(low: float, high: float, bound_lo: float, bound_hi: float) -> tuple[float, float, int, float]:
    """(extreme, ratio, side, bound) of the position side nearer its bound; side -1 low, +1 high."""
    if not (np.isfinite(bound_lo) or np.isfinite(bound_hi)):
        return high, 0.0, 1, np.inf
    both = np.isfinite(bound_lo) and np.isfinite(bound_hi)
    middle = 0.5 * (bound_lo + bound_hi) if both else 0.5 * (low + high)

    def side(extreme: float, bound: float, sign: float) -> float:
        if not np.isfinite(bound):
            return 0.0
        if extreme == bound:
            return 1.0
        reach = sign * (bound - middle)
        # a bound at or past the middle with the extreme beyond it: violated whatever the distances
        return sign * (extreme - middle) / reach if reach > 0 else np.inf

    r_lo, r_hi = side(low, bound_lo, -1.0), side(high, bound_hi, 1.0)
    if r_lo > r_hi:
        return low, r_lo, -1, bound_lo
    return high, r_hi, 1, bound_hi
