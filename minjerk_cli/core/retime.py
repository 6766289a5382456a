"""Choose the knot times of a minimum-jerk trajectory.

The knot values and their order are given; the times are free.  The
trajectory through them is the C4 quintic spline at rest at both ends (the
continuous minimum-jerk solution, see :mod:`minjerk_cli.splines.quintic`),
built here with :func:`scipy.interpolate.make_interp_spline`.

* :func:`jerk_cost_gradient` -- the summed jerk cost ``1/2 int theta'''^2 dt``
  and its exact gradient with respect to every knot time.
* :func:`retime` -- knot times that minimize the jerk cost at a fixed
  duration (``"jerk"``), the duration under velocity, acceleration and jerk
  limits (``"time"``), or a weighted mix of both (``"time-jerk"``).
Putting the result on a sample grid is :mod:`minjerk_cli.core.snap`'s work.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from minjerk_cli.errors import InputError, NumericalError

__all__ = [
    "check_objective",
    "MIN_DURATION_FRACTION",
    "OBJECTIVES",
    "RetimeOutcome",
    "jerk_cost_gradient",
    "retime",
]

#: The objectives :func:`retime` knows.
OBJECTIVES = ("jerk", "time", "time-jerk")
#: Shortest interval the optimizers may choose, as a fraction of the mean
#: interval: coincident knots make the spline's collocation matrix singular.
MIN_DURATION_FRACTION = 1e-3

# Derivative orders the limits apply to: velocity, acceleration, jerk.
_ORDERS = (1, 2, 3)
_FACTORIAL = np.array([1.0, 1.0, 2.0, 6.0, 24.0, 120.0])
# Three Gauss-Legendre nodes integrate a degree-5 polynomial exactly, and
# jerk^2 is only quartic on each quintic piece.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(3)
# Relative step of the forward differences of the limit constraints in
# log-duration: the constraints are computed to ~1e-15, so the derivative is
# good to ~1e-8, plenty for SLSQP's quasi-Newton model.
_FD_STEP = 1e-7
# Bisection steps for the velocity extrema (the roots of a cubic on [0, 1])
# before three Newton steps take the root to full precision.
_BISECTIONS = 12
# Samples per chunk when checking a grid, to bound the memory of long grids.
_GRID_CHUNK = 1 << 16
_EPS = np.finfo(float).eps


@dataclass(frozen=True, eq=False)
class RetimeOutcome:
    """What :func:`retime` chose, and what it is compared against.

    Attributes
    ----------
    objective : str
        ``"jerk"``, ``"time"`` or ``"time-jerk"``.
    times : ndarray, shape (L,)
        The chosen knot times [s]; ``times[0]`` is the given start.
    duration : float
        ``times[-1] - times[0]`` [s].
    jerk_cost : float
        Summed ``1/2 int theta'''^2 dt`` over joints [units^2/s^5] at ``times``.
    baseline_times : ndarray, shape (L,)
        What the result is compared with: the given times for ``"jerk"``;
        for ``"time"`` and ``"time-jerk"`` the given times scaled by one
        factor to the shortest duration that meets the limits.
    baseline_duration : float
        [s].
    baseline_jerk_cost : float
        [units^2/s^5].
    iterations : int
        Optimizer iterations (0 when there was nothing to optimize).
    seconds : float
        Wall time of the call [s].
    feasible : bool
        Whether ``times`` meet every limit given (checked on the
        ``check_period`` grid, or exactly when it is None); always True
        for ``"time"`` and ``"time-jerk"``, and when no limits are given.
    """

    objective: str
    times: np.ndarray
    duration: float
    jerk_cost: float
    baseline_times: np.ndarray
    baseline_duration: float
    baseline_jerk_cost: float
    iterations: int
    seconds: float
    feasible: bool


# ---------------------------------------------------------------------------
# the spline and its pieces


def _spline(times: np.ndarray, values: np.ndarray):
    zero = np.zeros(values.shape[1])
    from scipy.interpolate import make_interp_spline  # scipy loads on first use: `minjerk --help` stays quick

    return make_interp_spline(times, values, k=5, bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))


def _pieces(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Taylor coefficients of every piece in its local time: shape (L-1, J, 6).

    ``theta(t_k + tau) = sum_m c[k, j, m] tau^m`` for ``0 <= tau <= t_{k+1} - t_k``.
    """
    spline = _spline(times, values)
    left = times[:-1]
    # A BSpline evaluated at a breakpoint uses the piece to its right, which
    # is the piece these coefficients describe.
    derivs = np.stack([spline(left, m) for m in range(6)], axis=-1)
    return derivs / _FACTORIAL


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


def jerk_cost_gradient(times, values) -> tuple[float, np.ndarray]:
    """Jerk cost of the quintic spline through the knots and its gradient in the knot times.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s], strictly increasing, ``L >= 2``.
    values : array_like, shape (L,) or (L, J)
        Knot values [units].

    Returns
    -------
    cost : float
        ``sum_j 1/2 int theta_j'''(t)^2 dt`` over ``[t_0, t_{L-1}]``
        [units^2/s^5], exact (Gauss-Legendre on each piece).
    grad : ndarray, shape (L,)
        ``d cost / d t_i`` with the values fixed [units^2/s^6].

    Notes
    -----
    With ``theta`` the C4 quintic at rest at both ends and the values held
    fixed:

    * interior knot: ``dJ/dt_i = sum_j theta'(t_i) (theta^(5)(t_i+) - theta^(5)(t_i-))``;
    * last knot: ``dJ/dt_{L-1} = -1/2 sum_j theta'''(t_{L-1}-)^2``;
    * first knot: ``dJ/dt_0 = +1/2 sum_j theta'''(t_0+)^2``.

    The gradient sums to zero (shifting every time changes nothing) and
    ``sum_i t_i grad_i = -5 cost`` (stretched by s, the cost scales as s^-5).

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.core.retime import jerk_cost_gradient
    >>> cost, grad = jerk_cost_gradient([0.0, 1.0], [[0.0], [1.0]])
    >>> round(cost, 6)  # the quintic 10t^3 - 15t^4 + 6t^5: 1/2 * 720
    360.0
    >>> np.round(grad, 6).tolist()  # +-1/2 * jerk(end)^2 = +-1/2 * 60^2; also -5 cost / T
    [1800.0, -1800.0]
    """
    times, values = _check_table(times, values)
    return _cost_and_gradient(_pieces(times, values), np.diff(times))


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

    # acceleration (cubic): where the jerk vanishes
    s_acc = _critical_quadratic(jrk[..., 0], jrk[..., 1], jrk[..., 2])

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
# validation


def _check_table(times, values) -> tuple[np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if times.ndim != 1 or times.size < 2:
        raise InputError(f"times: expected a 1-D array of at least 2 knot times, got shape {times.shape}")
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[0] != times.size or values.shape[1] == 0:
        raise InputError(f"values: expected shape ({times.size}, J) to match times, got {values.shape}")
    if not np.all(np.isfinite(times)):
        raise InputError(f"times: every knot time must be finite, got {times.tolist()}")
    if not np.all(np.isfinite(values)):
        raise InputError("values: every knot value must be finite (found NaN or inf)")
    gaps = np.diff(times)
    if not np.all(gaps > 0.0):
        k = int(np.argmax(~(gaps > 0.0)))
        raise InputError(f"times: knot times must increase strictly, got times[{k}] = {times[k]:g} "
                         f"and times[{k + 1}] = {times[k + 1]:g}")
    return times, values


def _check_limits(name: str, limit, n_joints: int) -> np.ndarray:
    """1/limit per joint (0 where there is no limit)."""
    if limit is None:
        return np.zeros(n_joints)
    arr = np.asarray(limit, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_joints, float(arr))
    if arr.shape != (n_joints,):
        raise InputError(f"{name}: expected one limit per joint, shape ({n_joints},), got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise InputError(f"{name}: limits must be > 0 (inf for no limit), got {arr.tolist()}")
    return 1.0 / arr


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


def _times_from(t0: float, durations: np.ndarray) -> np.ndarray:
    return t0 + np.concatenate([[0.0], np.cumsum(durations)])


def _fit_uniform(durations, ratio_of, *, grow_only: bool = False, fallback=None) -> np.ndarray:
    """Durations scaled by one factor so the worst ratio is <= 1 (and as close to it as the check allows).

    A uniform factor s divides every ratio by s, so one step suffices in
    exact arithmetic; the repeats absorb rounding and, on a sample grid, the
    samples moving relative to the shape.  With ``grow_only`` a feasible
    input is returned unchanged.
    """
    best = None
    d = np.array(durations, dtype=float)
    for _ in range(12):
        rho = ratio_of(d)
        if not np.isfinite(rho) or rho <= 0.0:
            raise NumericalError(f"limit check: worst normalized peak is {rho!r} for durations {d.tolist()}")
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


# ---------------------------------------------------------------------------
# optimizers


class _LimitModel:
    """Limit constraints ``1 - r >= 0`` in log-durations, with a cached forward-difference Jacobian.

    One constraint per candidate of :func:`_candidate_ratios` and limited
    joint, all of them rather than a working set: SLSQP copes with about a
    thousand (20 knots x 6 joints), while with the far-from-active ones
    left out its iterates wander to where those are broken.
    """

    def __init__(self, t0, values, inv_limit):
        self.t0 = t0
        self.values = values
        self.inv_limit = inv_limit
        self.mask = inv_limit > 0.0  # (3, J); joints that stay put are already 0
        self._key = self._jkey = None

    def ratios(self, x_batch: np.ndarray) -> np.ndarray:
        """Every limited ratio for each row of log-durations, shape (B, candidates)."""
        d = np.exp(x_batch)
        pieces = np.stack([_pieces(_times_from(self.t0, row), self.values) for row in d])
        cands = _candidate_ratios(pieces, d, self.inv_limit)
        return np.concatenate([c[:, :, self.mask[p]].reshape(len(d), -1) for p, c in enumerate(cands)], axis=1)

    def value(self, x):
        key = x.tobytes()
        if key != self._key:
            # not -log r, although that is linear along the uniform scaling:
            # a small ratio (a velocity crossing zero) gets a huge, erratic
            # gradient, and SLSQP then fails from most starts
            self._key, self._value = key, 1.0 - self.ratios(x[None, :])[0]
        return self._value

    def jacobian(self, x):
        key = x.tobytes()
        if key != self._jkey:
            base = self.value(x)
            bumped = x[None, :] + _FD_STEP * np.eye(x.size)
            self._jkey, self._jac = key, ((1.0 - self.ratios(bumped)) - base[None, :]).T / _FD_STEP
        return self._jac


def _min_duration_constraint(n: int):
    """``d_k >= MIN_DURATION_FRACTION * T / n`` as ``x_k - log(sum e^x) - log(fraction / n) >= 0``."""
    floor = math.log(MIN_DURATION_FRACTION / n)

    def fun(x):
        return x - _logsumexp(x) - floor

    def jac(x):
        return np.eye(x.size) - _softmax(x)[None, :]

    return {"type": "ineq", "fun": fun, "jac": jac}


def _logsumexp(x):
    top = np.max(x)
    return float(top + np.log(np.sum(np.exp(x - top))))


def _softmax(x):
    e = np.exp(x - np.max(x))
    return e / np.sum(e)


def _optimize_jerk(t0, durations, values):
    """Interior times minimizing the jerk cost at the given duration.

    The durations are ``T (f + (1 - n f) softmax(z))`` with ``f`` the
    smallest allowed fraction of T: the total stays T and no interval
    collapses, without constraints, so BFGS with the exact gradient applies.
    """
    n = durations.size
    total = float(np.sum(durations))
    floor = MIN_DURATION_FRACTION / n
    share = 1.0 - n * floor
    start = np.maximum(durations / total - floor, 1e-12 * share) / share
    z0 = np.log(start)
    z0 -= np.mean(z0)
    # dividing by the starting cost makes the gradient tolerance independent
    # of the units and of T (the cost scales as T^-5)
    scale = [None]

    def fun(z):
        sm = _softmax(z)
        d = total * (floor + share * sm)
        cost, grad_t = _cost_and_gradient(_pieces(_times_from(t0, d), values), d)
        if scale[0] is None:
            scale[0] = cost if cost > 0.0 else 1.0
        grad_d = np.cumsum(grad_t[::-1])[::-1][1:]  # t_i depends on d_k for every k < i
        grad_z = total * share * sm * (grad_d - np.dot(sm, grad_d))
        return cost / scale[0], grad_z / scale[0]

    from scipy.optimize import minimize

    res = minimize(fun, z0, jac=True, method="BFGS", options={"gtol": 1e-8, "maxiter": 200 + 20 * n})
    if not np.all(np.isfinite(res.x)) or not np.isfinite(res.fun):
        raise NumericalError(f"retime jerk: the optimizer diverged ({res.message})")
    sm = _softmax(res.x)
    return total * (floor + share * sm), int(res.nit)


def _optimize_limited(t0, start, values, model, *, weight: float, cap: float | None, norm_t: float,
                      norm_j: float):
    """SLSQP over log-durations: minimize ``weight T/norm_t + (1 - weight) J/norm_j`` within the limits.

    One constraint per place a peak can sit (see :func:`_candidate_ratios`):
    a maximum over several of them is not smooth where two are on the limit
    at once -- as they are at the optimum -- and SLSQP dithers there.
    """
    n = start.size
    x = np.log(start)
    top = math.log(float(np.sum(start)))
    # Bounds keep every iterate buildable (SLSQP honours bounds at every
    # step, constraints only at the solution); every feasible T is below the
    # start's, and MIN_DURATION_FRACTION binds long before the lower bound.
    bounds = [(top - math.log(1e6 * n), top)] * n
    extra = [_min_duration_constraint(n)]
    if cap is not None:
        log_cap = math.log(cap)
        extra.append({"type": "ineq", "fun": lambda x: np.array([log_cap - _logsumexp(x)]),
                      "jac": lambda x: -_softmax(x)[None, :]})
    if weight >= 1.0:
        # log T: a relative tolerance on T, whatever its units
        def fun(x):
            return _logsumexp(x), _softmax(x)
    else:
        def fun(x):
            d = np.exp(x)
            cost, grad_t = _cost_and_gradient(_pieces(_times_from(t0, d), values), d)
            grad_d = np.cumsum(grad_t[::-1])[::-1][1:]
            value = weight * np.sum(d) / norm_t + (1.0 - weight) * cost / norm_j
            grad = weight * d / norm_t + (1.0 - weight) * grad_d * d / norm_j
            return value, grad

    constraints = [{"type": "ineq", "fun": model.value, "jac": model.jacobian}, *extra]
    from scipy.optimize import minimize

    res = minimize(fun, x, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
                   options={"ftol": 1e-13, "maxiter": 200 + 20 * n})
    if not (np.all(np.isfinite(res.x)) and np.isfinite(res.fun)):
        raise NumericalError(f"retime: the optimizer diverged ({res.message})")
    return np.exp(res.x), int(res.nit)


# ---------------------------------------------------------------------------
# the public entry point


def check_objective(objective: str, weight: float | None) -> float | None:
    """The objective and its weight, checked: the weight only, and always, for ``"time-jerk"``, in [0, 1].

    Examples
    --------
    >>> check_objective("time-jerk", 0.25)
    0.25
    """
    if objective not in OBJECTIVES:
        raise InputError(f"objective: {objective!r} is not one of {', '.join(map(repr, OBJECTIVES))}",
                         keyword="retime")
    if objective == "time-jerk":
        if weight is None:
            raise InputError("weight: objective 'time-jerk' needs a weight in [0, 1] (1 = time only, 0 = jerk only)",
                             keyword="weight")
        try:
            weight = float(weight)
        except (TypeError, ValueError):
            raise InputError(f"weight: expected a number in [0, 1], got {weight!r}", keyword="weight") from None
        if not 0.0 <= weight <= 1.0:
            raise InputError(f"weight: {weight!r} is outside [0, 1] (1 = time only, 0 = jerk only)", keyword="weight")
    elif weight is not None:
        raise InputError(f"weight: {weight!r} is only used by objective 'time-jerk', not {objective!r}; leave it out",
                         keyword="weight")
    return weight


def retime(times, values, objective: str, *, weight: float | None = None, velocity=None, acceleration=None,
           jerk=None, check_period: float | None = None) -> RetimeOutcome:
    """Knot times for the minimum-jerk trajectory through the given knot values.

    Parameters
    ----------
    times : array_like, shape (L,)
        Given knot times [s], strictly increasing: the start of the
        optimizers and, for ``"jerk"``, the baseline (and the duration kept).
    values : array_like, shape (L,) or (L, J)
        Knot values [units], visited in this order.
    objective : {"jerk", "time", "time-jerk"}
        * ``"jerk"``: keep the duration, choose the interior times that
          minimize the summed jerk cost.  Limits, if given, are checked
          (``feasible``), not imposed.
        * ``"time"``: the shortest duration at which every joint stays
          within its limits.
        * ``"time-jerk"``: minimize ``weight T/T0 + (1 - weight) J/J0``
          within the limits and no longer than ``T0``, where ``T0`` and
          ``J0`` are the duration and jerk cost of the given times scaled
          by one factor onto the limits.  ``weight = 1`` is ``"time"``;
          ``weight = 0`` is the least jerk that meets the limits in ``T0``
          (without that cap the jerk cost, ~T^-5, would push T to infinity).
    weight : float in [0, 1], optional
        Only, and required, for ``"time-jerk"``.
    velocity, acceleration, jerk : array_like, shape (J,), optional
        Largest |first|, |second|, |third| derivative per joint
        [units/s, units/s^2, units/s^3]; ``inf`` is no limit, None none at
        all.  ``"time"`` and ``"time-jerk"`` need at least one.
    check_period : float, optional
        Sample period [s] of the grid on which the limits are checked and
        met (samples at multiples of it, plus both ends).  None checks the
        exact extrema of each spline piece, which meets the limits on every
        grid.

    Returns
    -------
    RetimeOutcome

    Raises
    ------
    InputError
        For an unknown objective, a misplaced or out-of-range weight,
        missing or non-positive limits, or a bad table.
    NumericalError
        When the optimizer diverges.

    Notes
    -----
    A fixed shape stretched to duration T has v ~ 1/T, a ~ 1/T^2 and
    j ~ 1/T^3, so ``r_p = (peak_p / limit_p)^(1/p)`` is homogeneous of
    degree -1 in the durations: scaling every duration by ``s`` divides it
    by ``s``.  ``"time"`` and ``"time-jerk"`` run SLSQP over log-durations
    with a constraint ``r <= 1`` for every joint and order at every knot
    and at every interior extremum of every piece (exact: roots of the next
    derivative), then scale the result by one factor so that the worst ratio
    on the check grid is at most 1 (``"time"`` scales down as well: its
    optimum is on the limits).  Should the optimizer end worse than the
    uniform fit, the uniform fit is returned.  ``"jerk"`` runs BFGS with
    the exact gradient of :func:`jerk_cost_gradient`.  No interval becomes
    shorter than ``MIN_DURATION_FRACTION`` of the mean.

    Examples
    --------
    >>> import numpy as np
    >>> from minjerk_cli.core.retime import retime
    >>> values = [[0.0], [10.0], [10.5], [30.0]]
    >>> out = retime([0, 1, 2, 3], values, "jerk")
    >>> bool(out.jerk_cost < out.baseline_jerk_cost), out.duration
    (True, 3.0)
    >>> fast = retime([0, 1, 2, 3], values, "time", velocity=[20.0], acceleration=[40.0])
    >>> bool(fast.duration < fast.baseline_duration), fast.feasible
    (True, True)
    """
    started = _time.perf_counter()
    weight = check_objective(objective, weight)
    times, values = _check_table(times, values)
    if check_period is not None:
        check_period = float(check_period)
        if not (math.isfinite(check_period) and check_period > 0.0):
            raise InputError(f"check_period: expected a sample period > 0 s or None, got {check_period!r}")

    n_joints = values.shape[1]
    inv_limit = np.stack([_check_limits(name, lim, n_joints)
                          for name, lim in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk))])
    moving = np.ptp(values, axis=0) > 0.0
    # a joint that stays put has nothing to limit (only rounding noise, which
    # a tiny limit would blow up)
    inv_limit = np.where(moving[None, :], inv_limit, 0.0)
    limited = bool(np.any(inv_limit > 0.0))
    t0 = float(times[0])
    given = np.diff(times)

    def exact_ratio(d):
        return _exact_ratio(d, t0, values, inv_limit)

    if check_period is None:
        ratio_of = exact_ratio
    else:
        def ratio_of(d):
            return _grid_ratio(d, t0, values, inv_limit, check_period)

    def exact_fallback(d):
        # feasible at every sample, whatever the grid
        return _fit_uniform(d, exact_ratio)

    def cost_of(d):
        return _cost_and_gradient(_pieces(_times_from(t0, d), values), d)[0]

    if objective == "jerk":
        if given.size > 1:
            best, iterations = _optimize_jerk(t0, given, values)
        else:
            best, iterations = given, 0
        cost, base_cost = cost_of(best), cost_of(given)
        if not cost <= base_cost:  # the optimizer never returns worse than its start, but be sure
            best, cost = given, base_cost
        feasible = (not limited) or ratio_of(best) <= 1.0
        chosen = _times_from(t0, best)
        chosen[-1] = times[-1]  # the duration is kept: exactly, not up to a cumsum's rounding
        return _outcome(objective, values, chosen, times, iterations, started, feasible)

    if not limited:
        if not np.any(moving):
            raise InputError(f"values: objective {objective!r} needs a joint that moves; every joint stays put")
        raise InputError(f"velocity, acceleration, jerk: objective {objective!r} needs at least one finite limit "
                         "on a joint that moves, got none")

    baseline = _fit_uniform(given, ratio_of, fallback=exact_fallback)
    base_cost = cost_of(baseline)
    if given.size == 1:
        # one interval: the uniform scaling is the only choice
        base_times = _times_from(t0, baseline)
        return _outcome(objective, values, base_times, base_times, 0, started, True)

    model = _LimitModel(t0, values, inv_limit)
    start = _fit_uniform(given, exact_ratio)  # a feasible start for SLSQP
    if objective == "time":
        found, iterations = _optimize_limited(t0, start, values, model, weight=1.0, cap=None,
                                                 norm_t=1.0, norm_j=1.0)
        best = _fit_uniform(found, ratio_of, fallback=exact_fallback)
    else:
        cap = float(np.sum(baseline))
        found, iterations = _optimize_limited(t0, start, values, model, weight=weight, cap=cap,
                                                 norm_t=cap, norm_j=base_cost)
        # repair only: the optimum need not touch a limit (small weights sit on the cap)
        best = _fit_uniform(found, ratio_of, grow_only=True, fallback=exact_fallback)
    cost = cost_of(best)
    if objective == "time":
        worse = np.sum(best) > np.sum(baseline)
    else:
        norm_t, norm_j = float(np.sum(baseline)), base_cost
        worse = (weight * np.sum(best) / norm_t + (1 - weight) * cost / norm_j
                 > weight * np.sum(baseline) / norm_t + (1 - weight))
    if worse:  # a local optimum worse than the uniform fit: keep the fit
        best, cost = baseline, base_cost
    return _outcome(objective, values, _times_from(t0, best), _times_from(t0, baseline), iterations, started, True)


def _outcome(objective, values, times, base, iterations, started, feasible):
    times = np.array(times, dtype=float)
    base = np.array(base, dtype=float)
    t0 = float(times[0])
    cost = _cost_and_gradient(_pieces(times, values), np.diff(times))[0]
    base_cost = _cost_and_gradient(_pieces(base, values), np.diff(base))[0]
    if not (np.all(np.isfinite(times)) and math.isfinite(cost) and math.isfinite(base_cost)):
        raise NumericalError(f"retime {objective}: non-finite result (times {times.tolist()}, jerk cost {cost!r})")
    times.flags.writeable = False
    base.flags.writeable = False
    return RetimeOutcome(
        objective=objective, times=times, duration=float(times[-1] - t0), jerk_cost=float(cost),
        baseline_times=base, baseline_duration=float(base[-1] - t0), baseline_jerk_cost=float(base_cost),
        iterations=int(iterations), seconds=_time.perf_counter() - started, feasible=bool(feasible),
    )


# ---------------------------------------------------------------------------
# sample grid
