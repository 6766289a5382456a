"""The peaks of the retimed spline against the limits, and the uniform fit onto them.

For :mod:`minjerk_cli.core.retime`: the normalized peak ratio
``r = (|theta^(p)| / limit_p)^(1/p)`` at every place a peak can sit
(:func:`_candidate_ratios`), its worst value exactly or on a sample grid, and
one scale factor that puts the durations onto the limits (:func:`_fit_uniform`).
The optimizers' constraints on them are :mod:`minjerk_cli.core.retime_candidates`.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import math

import numpy as np

from minjerk_cli.core.retime_spline import _pieces, _spline, _times_from
from minjerk_cli.errors import InputError, NumericalError

# the private names are the interface of this module to the other retime modules
__all__ = ["MAX_STRETCH", "_candidate_ratios", "_critical_points", "_exact_ratio", "_fit_uniform", "_grid_ratio",
           "_horner"]

# Derivative orders the limits apply to: velocity, acceleration, jerk.
_ORDERS = (1, 2, 3)
# Bisection steps for the velocity extrema (the roots of a cubic on [0, 1])
# before three Newton steps take the root to full precision.
_BISECTIONS = 12
# Samples per chunk when checking a grid, to bound the memory of long grids.
_GRID_CHUNK = 1 << 16
_EPS = np.finfo(float).eps


# ---------------------------------------------------------------------------
# peaks of the derivatives


def _horner(coef: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Polynomial with coefficients ``coef[..., m]`` (ascending) at ``s`` (broadcast on ``...``)."""
    out = np.zeros(np.broadcast_shapes(coef.shape[:-1], s.shape))
    for m in range(coef.shape[-1] - 1, -1, -1):
        out = out * s + coef[..., m]
    return out


def _critical_quadratic(c0, c1, c2) -> np.ndarray:
    """Critical points in [0, 1] that the roots of ``c0 + c1 s + c2 s^2`` give, shape (..., 2).

    Real roots are clipped to [0, 1]; a complex pair gives the vertex twice
    (where the pair merged), so each slot moves continuously as roots enter,
    leave or merge.
    """
    with np.errstate(all="ignore"):
        disc = c1 * c1 - 4.0 * c0 * c2
        # the cancellation-free pair; c2 -> 0 sends r1 to the infinity on its side
        q = -0.5 * (c1 + np.where(c1 >= 0.0, 1.0, -1.0) * np.sqrt(np.maximum(disc, 0.0)))
        r1 = q / c2
        r2 = c0 / q
        vertex = np.nan_to_num(-c1 / (2.0 * c2), nan=0.0)
    real = (disc >= 0.0)[..., None]
    roots = np.stack([r1, r2], axis=-1)
    roots = np.where(real & ~np.isnan(roots), roots, vertex[..., None])
    return np.clip(roots, 0.0, 1.0)


def _critical_points(pieces: np.ndarray, durations: np.ndarray, order: int | None = None):
    """Where the peaks of velocity, acceleration and jerk can sit inside each piece, in s = tau / d.

    Returns the polynomials of the three derivatives in s (coefficients
    ascending, shapes (..., n, J, 5), (..., 4), (..., 3), each times
    ``d^p``) and the slots, shapes (..., n, J, 3), (..., 2), (..., 1): the
    roots of the next derivative in [0, 1], or where one would enter.
    With ``order``, only that order's slots.
    """
    d = durations[..., None, None]
    # In s = tau / d in [0, 1] the coefficients are all of one magnitude.
    b = pieces * d ** np.arange(6)
    b1, b2, b3, b4, b5 = (b[..., m] for m in range(1, 6))
    vel = np.stack([b1, 2 * b2, 3 * b3, 4 * b4, 5 * b5], axis=-1)
    acc = np.stack([2 * b2, 6 * b3, 12 * b4, 20 * b5], axis=-1)
    jrk = np.stack([6 * b3, 24 * b4, 60 * b5], axis=-1)

    # jerk (quadratic): its vertex, the root of the linear snap
    with np.errstate(all="ignore"):
        vertex = np.nan_to_num(-jrk[..., 1] / (2.0 * jrk[..., 2]), nan=0.0)
    s_jerk = np.clip(vertex, 0.0, 1.0)[..., None]
    if order == 3:
        return s_jerk

    # acceleration (cubic): where the jerk vanishes
    s_acc = _critical_quadratic(jrk[..., 0], jrk[..., 1], jrk[..., 2])
    if order == 2:
        return s_acc

    # velocity (quartic): where the acceleration vanishes.  Between the jerk
    # roots the acceleration is monotone, so each of three brackets holds at
    # most one root; bisection finds it whatever the cubic's degree.
    split = np.sort(s_acc, axis=-1)
    lo = np.concatenate([np.zeros(split.shape[:-1] + (1,)), split], axis=-1)
    hi = np.concatenate([split, np.ones(split.shape[:-1] + (1,))], axis=-1)
    acc3 = acc[..., None, :]
    f_lo = _horner(acc3, lo)
    f_hi = _horner(acc3, hi)
    crossing = (f_lo * f_hi) < 0.0
    # no root: the end where one would enter (the smaller |acceleration|)
    idle = np.where(np.abs(f_lo) <= np.abs(f_hi), lo, hi)
    rising = f_lo < f_hi
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        below = (_horner(acc3, mid) < 0.0) == rising
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    root = 0.5 * (lo + hi)
    # Newton from within 2^-_BISECTIONS: quadratic convergence to full precision
    jrk3 = jrk[..., None, :]
    for _ in range(3):
        with np.errstate(all="ignore"):
            step = _horner(acc3, root) / _horner(jrk3, root)
        root = np.clip(np.where(np.isfinite(step), root - step, root), lo, hi)
    s_vel = np.where(crossing, root, idle)
    if order == 1:
        return s_vel
    return [vel, acc, jrk], [s_vel, s_acc, s_jerk]


def _candidate_ratios(pieces: np.ndarray, durations: np.ndarray, inv_limit: np.ndarray) -> list[np.ndarray]:
    """Normalized derivative values at every point where a peak can sit.

    ``r = (|theta^(p)| / limit_p)^(1/p)``, which scales as 1/duration for a
    fixed shape; 0 where there is no limit.  One array per order p = 1, 2, 3,
    shape (..., L + S_p n, J): the L knots, then S_p = 3, 2, 1 interior
    slots per piece (the roots of the next derivative -- a cubic, a
    quadratic, a line -- in the piece).  Their maximum is the exact peak.

    Each candidate moves continuously with the durations (a slot without a
    root sits where one would enter) and smoothly while it is a peak, so a
    trajectory that the optimum presses onto the limit at several places
    gives one smooth constraint for each, not a kink in a per-piece maximum.

    ``pieces`` is (..., n, J, 6) Taylor coefficients in local time,
    ``durations`` (..., n), ``inv_limit`` (3, J) with 1/limit (0 for none).
    """
    (vel, acc, jrk), (s_vel, s_acc, s_jerk) = _critical_points(pieces, durations)
    n = durations.shape[-1]
    inv_d = 1.0 / durations[..., None]
    out = []
    for p, poly, slots in ((1, vel, s_vel), (2, acc, s_acc), (3, jrk, s_jerk)):
        poly = poly[..., None, :]
        # knots: the start of every piece and the end of the last
        at_knots = np.concatenate([poly[..., :, :, 0, 0], _horner(poly[..., -1:, :, :, :], np.ones(1))[..., 0]],
                                  axis=-2)
        inside = _horner(poly, slots)  # (..., n, J, S)
        knot_scale = np.concatenate([inv_d, inv_d[..., -1:, :]], axis=-2) ** p
        values = np.concatenate([
            np.abs(at_knots) * knot_scale,
            np.moveaxis(np.abs(inside) * (inv_d ** p)[..., None], -1, -3).reshape(
                inside.shape[:-3] + (slots.shape[-1] * n, inside.shape[-2])),
        ], axis=-2)
        out.append((values * inv_limit[p - 1]) ** (1.0 / p))
    return out


def _worst(candidates: list[np.ndarray]) -> np.ndarray:
    """The exact peak ratio of each trajectory in the batch."""
    return np.max(np.stack([np.max(c, axis=(-2, -1)) for c in candidates]), axis=0)


# ---------------------------------------------------------------------------
# limit checks and uniform scaling


def _exact_ratio(durations, t0, values, inv_limit) -> float:
    """Worst normalized peak over the whole trajectory, from the exact per-piece extrema."""
    times = _times_from(t0, durations)
    return float(_worst(_candidate_ratios(_pieces(times, values), durations, inv_limit)))


def _grid_ratio(durations, t0, values, inv_limit, period) -> float:
    """Worst normalized peak at the samples ``k * period`` in [t0, T] (and at t0, T themselves)."""
    times = _times_from(t0, durations)
    spline = _spline(times, values)
    first = math.ceil(t0 / period - 1e-9)
    last = math.floor(times[-1] / period + 1e-9)
    if last - first + 1 > 1e8:
        raise InputError(f"check_period: {period:g} s gives {last - first + 1:.3g} samples over "
                         f"{times[-1] - t0:g} s; use a larger check_period or None (exact check)")
    peaks = np.zeros((3, values.shape[1]))
    starts = range(first, last + 1, _GRID_CHUNK)
    for start in starts:
        t = np.arange(start, min(start + _GRID_CHUNK, last + 1)) * period
        t = t[(t >= t0) & (t <= times[-1])]
        if start == first:
            t = np.concatenate([[t0, times[-1]], t])
        for i, p in enumerate(_ORDERS):
            peaks[i] = np.maximum(peaks[i], np.max(np.abs(spline(t, p)), axis=0))
    order = np.array(_ORDERS, dtype=float)[:, None]
    return float(np.max((peaks * inv_limit) ** (1.0 / order)))


#: Largest factor a uniform stretch may change the duration by: beyond it the limits are not of the
#: motion's scale (a unit mistake), and the spline's collocation matrix would be singular anyway.
MAX_STRETCH = 1e6


def _fit_uniform(durations, ratio_of, *, grow_only: bool = False, fallback=None) -> np.ndarray:
    """Durations scaled by one factor so the worst ratio is <= 1 (and as close to it as the check allows).

    A uniform factor s divides every ratio by s, so one step suffices in
    exact arithmetic; the repeats absorb rounding and, on a sample grid, the
    samples moving relative to the shape.  With ``grow_only`` a feasible
    input is returned unchanged.
    """
    best = None
    d = np.array(durations, dtype=float)
    total = float(np.sum(d))
    for _ in range(12):
        stretch = float(np.sum(d)) / total
        if not 1.0 / MAX_STRETCH <= stretch <= MAX_STRETCH:
            raise InputError(f"limits: keeping them would take {stretch:.3g} times the knots' duration; check the "
                             "limits and their units against the knot values", keyword="limits")
        rho = ratio_of(d)
        if not np.isfinite(rho) or rho <= 0.0:
            raise NumericalError(f"limit check: the worst peak over its limit is {rho!r} at a duration of "
                                 f"{np.sum(d):.6g} s; the values or limits are beyond double precision")
        if rho <= 1.0:
            if grow_only:
                return d
            if best is None or np.sum(d) < np.sum(best):
                best = d
            if rho >= 1.0 - 1e-9:
                return best
        d = d * (rho * (1.0 + 4.0 * _EPS) if rho > 1.0 else rho)
    if best is not None:
        return best
    if fallback is not None:
        return fallback(d)
    raise NumericalError("limit check: could not scale the durations onto the limits")
