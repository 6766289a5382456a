"""The optimizers of :mod:`minjerk_cli.core.retime`: least jerk at a fixed duration, and within the limits.

Both work on the interval durations of the quintic spline of
:mod:`minjerk_cli.core.retime_spline`.  :func:`_optimize_jerk` runs L-BFGS with
the exact gradient over a softmax parametrization that keeps the duration;
:func:`_optimize_limited` runs SLSQP over log-durations with the limit
constraints of :class:`minjerk_cli.core.retime_candidates.ExactLimits`.  scipy
loads inside them, on first use.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import math

import numpy as np

from minjerk_cli.core.retime_spline import _cost_and_gradient, _pieces, _times_from
from minjerk_cli.errors import NumericalError

# the private names are the interface of this module to minjerk_cli.core.retime
__all__ = ["MIN_DURATION_FRACTION", "_optimize_jerk", "_optimize_limited", "one_blas_thread"]

#: Shortest interval the optimizers may choose, as a fraction of the mean
#: interval: coincident knots make the spline's collocation matrix singular.
MIN_DURATION_FRACTION = 1e-3


def one_blas_thread():
    """A context in which BLAS and LAPACK run on one thread (threadpoolctl), for the optimizers' small solves.

    Their matrices are a few hundred rows at most; on a busy machine a
    second OpenBLAS thread makes them several times slower.  Scoped: the
    caller's settings come back on exit.  scipy's BLAS is loaded first, as a
    limit covers only the libraries loaded when it is set.  Without
    threadpoolctl, nothing changes.
    """
    import contextlib

    import scipy.linalg  # noqa: F401
    import scipy.optimize  # noqa: F401

    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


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
    collapses, without constraints, so L-BFGS with the exact gradient applies.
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

    # limited memory: BFGS's dense inverse update is O(n^2) memory and work a step, this is O(n)
    with one_blas_thread():
        res = minimize(fun, z0, jac=True, method="L-BFGS-B",
                       options={"gtol": 1e-8, "ftol": 1e-15, "maxcor": 20, "maxiter": 200 + 20 * n})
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

    with one_blas_thread():
        res = minimize(fun, x, jac=True, method="SLSQP", bounds=bounds, constraints=constraints,
                       options={"ftol": 1e-13, "maxiter": 200 + 20 * n})
    if not (np.all(np.isfinite(res.x)) and np.isfinite(res.fun)):
        raise NumericalError(f"retime: the optimizer diverged ({res.message})")
    return np.exp(res.x), int(res.nit)
