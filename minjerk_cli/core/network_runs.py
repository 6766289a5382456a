"""One run of the network to convergence: a batch of columns, RK4 or an implicit integrator.

Both runners share one signature, ``run(net, engine, y0, forcing, params,
rate, progress, label, target)``, so the solver picks one by
``network.integrator`` and calls it the same way for the first run and for
the batch of annealing restarts.  What "converged", the convergence checks
and the energy records mean is told in :mod:`minjerk_cli.solvers.network`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.network_system import Network
from minjerk_cli.errors import NumericalError

__all__ = ["CHECK_FRACTION", "ENERGY_RISE", "ROUNDING_FLOOR", "RunOutcome", "STIFF_EVENT_FRACTION", "Target",
           "column_scale", "column_tolerance", "run_rk4", "run_stiff"]

#: Checks are at most this fraction of the elapsed steps apart.
CHECK_FRACTION = 64
#: Allowed relative rise of the energy between checks before a run is called divergent.
ENERGY_RISE = 1e-6
#: The stiff run's stop event fires at this fraction of network.tolerance.
STIFF_EVENT_FRACTION = 0.5
#: The relative tolerance is never tighter than this many rounding units of a column's magnitude:
#: below it the state cannot get closer to the fixed point, however long the run.
ROUNDING_FLOOR = 1e4


@dataclass
class RunOutcome:
    """Final state and diagnostics of one batched run."""

    state: np.ndarray           # (size, K)
    converged: np.ndarray       # (K,) bool
    time: float                 # network time at the end of the run
    steps: int                  # RK4 steps (or solver steps for stiff)
    converged_time: np.ndarray  # (K,) network time of the first passing check (nan if never)
    trace_time: np.ndarray      # (T,)
    trace_energy: np.ndarray    # (T, K)


@dataclass(eq=False)
class Target:
    """What "converged" means for every column of a run.

    ``tol`` (K,) is ``network.tolerance`` times the column's knot span (the
    tolerance is relative, so a stage moving micrometres in metres is held to
    the same standard as an arm moving degrees); ``theta`` (n, K) is the
    network's fixed point, the exact optimum of the discrete problem.  A
    column has converged when its residuals max|dtheta/dt|, max|g| and its
    distance max|theta - theta*| are all below ``tol``.
    """

    tol: np.ndarray
    theta: np.ndarray

    def tile(self, reps: int) -> Target:
        return Target(np.tile(self.tol, reps), np.tile(self.theta, (1, reps)))


def column_scale(values: np.ndarray) -> np.ndarray:
    """The knot span of every column [units]: what the relative tolerance is relative to."""
    span = values.max(axis=0) - values.min(axis=0)
    fallback = np.maximum(np.abs(values).max(axis=0), 1.0)
    return np.where(span > 0, span, fallback)


def column_tolerance(values: np.ndarray, tolerance: float) -> np.ndarray:
    """``tolerance`` times each column's span, floored at what rounding of its magnitude allows [units]."""
    floor = ROUNDING_FLOOR * np.finfo(float).eps * np.abs(values).max(axis=0)
    return np.maximum(tolerance * column_scale(values), floor)


def _check(net: Network, y: np.ndarray, forcing: np.ndarray, target: Target):
    dtheta, g = net.residuals(y, forcing)
    worst = np.maximum(np.max(np.abs(dtheta), axis=0), np.max(np.abs(g), axis=0))
    worst = np.maximum(worst, np.max(np.abs(y[:net.n_theta] - target.theta), axis=0))
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        ratio = worst / target.tol
    return ratio < 1.0, net.energy(dtheta, g), ratio


def _noise_floor(net: Network, y: np.ndarray, forcing: np.ndarray, rate: float) -> float:
    """Energy that rounding alone can produce: dtheta = J y + f loses ~eps (|J||y| + |f|)."""
    scale = rate * float(np.max(np.abs(y))) + float(np.max(np.abs(forcing)))
    return net.size * (64 * np.finfo(float).eps * scale) ** 2


def run_rk4(net: Network, engine, y0: np.ndarray, forcing: np.ndarray, params: dict, rate: float,
            progress: Callable | None, label: dict, target: Target) -> RunOutcome:
    """Advance ``y0`` with ``engine`` (a powered map or a stepper) until every column has converged.

    Raises
    ------
    NumericalError
        When the state stops being finite or the energy of Eq. (6) rises.
    """
    step = params["step"]
    max_steps = max(1, int(math.floor(params["max_time"] / step + 1e-9)))
    every = int(params["check_every"])
    floor = _noise_floor(net, y0, forcing, rate)
    propagate = engine.bind(forcing)
    y = y0
    k = 0
    ok, energy, _ = _check(net, y, forcing, target)
    converged_time = np.where(ok, 0.0, np.nan)
    times, energies = [0.0], [energy]
    while not ok.all() and k < max_steps:
        q = int(math.floor(math.log2(k / (every * CHECK_FRACTION)))) if k >= every * CHECK_FRACTION else 0
        delta = min(every << q, max_steps - k)
        y = propagate.advance(y, delta)
        k += delta
        ok, new_energy, _ = _check(net, y, forcing, target)
        if not np.isfinite(y).all() or not np.isfinite(new_energy).all():
            raise NumericalError(f"the network diverged at network time {k * step:g}: the state is no longer finite")
        rising = new_energy > energy * (1.0 + ENERGY_RISE) + floor
        if rising.any():
            j = int(np.argmax(rising))
            raise NumericalError(
                f"the network diverged at network time {k * step:g}: its energy rose from "
                f"{energy[j]:.6g} to {new_energy[j]:.6g} (Eq. 6 must not increase); "
                "try a smaller network.step"
            )
        energy = new_energy
        converged_time = np.where(np.isnan(converged_time) & ok, k * step, converged_time)
        times.append(k * step)
        energies.append(energy)
        if progress is not None:
            progress(time=k * step, max_time=params["max_time"], **label)
    return RunOutcome(y, ok, k * step, k, converged_time, np.array(times), np.array(energies))


def run_stiff(net: Network, engine, y0: np.ndarray, forcing: np.ndarray, params: dict, rate: float,
              progress: Callable | None, label: dict, target: Target) -> RunOutcome:
    """Hand the batch to scipy's ``solve_ivp`` (BDF or Radau) with the sparse Jacobian.

    ``engine`` and ``rate`` are unused: they keep the signature of :func:`run_rk4`.

    Raises
    ------
    NumericalError
        When the integrator fails or the state stops being finite.
    """
    import scipy.sparse as sp
    from scipy.integrate import solve_ivp

    size, cols = y0.shape
    ok0, e0, _ = _check(net, y0, forcing, target)
    if ok0.all():
        return RunOutcome(y0, ok0, 0.0, 0, np.zeros(cols), np.array([0.0]), e0[None])
    jac = sp.kron(sp.identity(cols, format="csr"), net.jac, format="csr")
    f_flat = forcing.T.ravel()
    trace_t, trace_e = [0.0], [e0]
    conv_time = np.where(ok0, 0.0, np.nan)

    def rhs(_t, y):
        return jac @ y + f_flat

    def done(t, y):
        # called at every accepted step: record the energy there (no stored trajectory)
        nonlocal conv_time
        state = y.reshape(cols, size).T
        ok, e, ratio = _check(net, state, forcing, target)
        if t > trace_t[-1]:
            trace_t.append(float(t))
            trace_e.append(e)
            conv_time = np.where(np.isnan(conv_time) & ok, t, conv_time)
            if progress is not None:
                progress(time=float(t), max_time=params["max_time"], **label)
        # stop at half the tolerance: the event is located on the interpolant, whose residuals
        # carry rounding noise of a few 1e-4 relative at this level, and the final check is at tol
        return math.log(max(float(np.max(ratio)), 1e-300) / STIFF_EVENT_FRACTION)

    done.terminal = True
    done.direction = -1
    sol = solve_ivp(rhs, (0.0, params["max_time"]), y0.T.ravel(), method=params["stiff_method"],
                    jac=jac, rtol=params["rtol"], atol=params["atol"], events=done,
                    t_eval=[params["max_time"]])
    if sol.status < 0:
        raise NumericalError(f"the stiff integrator failed: {sol.message}")
    if sol.status == 1:
        end_t, final = float(sol.t_events[0][0]), sol.y_events[0][0]
    else:
        end_t, final = float(sol.t[-1]), sol.y[:, -1]
    final = final.reshape(cols, size).T
    if not np.isfinite(final).all():
        raise NumericalError("the network diverged under the stiff integrator: the state is no longer finite")
    ok, e, _ = _check(net, final, forcing, target)
    # the solver's last accepted step may lie beyond the located event: keep the record to end_t
    keep = [i for i, t in enumerate(trace_t) if t < end_t]
    trace_t = [trace_t[i] for i in keep] + [end_t]
    trace_e = [trace_e[i] for i in keep] + [e]
    conv_time = np.where(conv_time > end_t, end_t, conv_time)
    conv_time = np.where(np.isnan(conv_time) & ok, end_t, conv_time)
    return RunOutcome(final, ok, end_t, int(sol.nfev), conv_time, np.array(trace_t), np.array(trace_e))
