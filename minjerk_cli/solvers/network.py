"""``--solver network``: the paper's Platt-Barr neural network (Eqs. 4, 24).

The state of one network is ``y = (theta_1..theta_{N-1}, lambda_1..lambda_{L+2})``:
one theta neuron per free-standing sample and one lambda neuron per
constraint of Eq. (20).  Its dynamics are Eq. (24),

    dtheta/dt  = -2 A theta - b - G^T (lambda + c o g),
    dlambda/dt = c o g,              g = G theta - d,

with ``A``, ``b`` of Eqs. (22)-(23), ``G`` the selection of the constrained
samples and ``d`` their values.  The system is linear, ``dy/dt = J y + f``,
with the same ``J`` for every joint, so all joints (and all annealing
restarts) integrate as columns of one batch.

Integrators
-----------
``rk4`` is the classical Runge-Kutta method with the fixed step of the paper.
For a linear system one RK4 step is the affine map ``y -> R y + Q f`` with
``R = I + hJ + (hJ)^2/2 + (hJ)^3/6 + (hJ)^4/24`` and ``Q = h (I + hJ/2 +
(hJ)^2/6 + (hJ)^3/24)``; k steps are the k-th power of that map.  For up to
``network.dense_limit`` neurons the map is squared repeatedly (the only dense
matrix in the project: powers of R have no sparsity left), so a run of 10^9
steps costs about 30 matrix squarings, and the state after any k steps equals
step-by-step RK4 (tests check it against a plain loop).  Larger networks are
stepped one step at a time with sparse products.  ``stiff`` hands the same
system, with its sparse Jacobian, to scipy's BDF or Radau.

Stopping, energy and stability
------------------------------
``network.tolerance`` is relative to each joint's knot span.  A run stops at
the first convergence check where, for every column, ``max|dtheta/dt|``,
``max|g|`` and the distance ``max|theta - theta*|`` to the network's fixed
point (the exact optimum, which the piecewise solve gives in O(N)) are below
the tolerance times the span, or at ``network.max_time``; ``converged`` is
reported true only when the chosen trajectory's distance to the fixed point
and its knot errors are within that tolerance.  Checks (and records of the Lyapunov energy E of
Eq. 6) come every ``check_every`` steps at first and then at most 1/64 of the
elapsed steps apart.  Before any RK4 integration the largest eigenvalue of the
system is estimated (Lanczos on the symmetric block ``2A + G^T C G``, which
carries the fast modes) and a step outside RK4's stability region is refused
with the largest stable step in the message.  A non-finite state or a rising
energy stops the run with a NumericalError: never a CSV of NaNs.

Annealing (section 3)
---------------------
Once the first run has converged, ``annealing.restarts`` perturbed copies of
its state are run again (as one batch): each adds ``r u sqrt(n)`` to the theta
neurons, with ``u`` uniform on the unit sphere and ``r`` uniform in
``[0, annealing.perturbation]`` (so ``r`` is the RMS per neuron, in the knot
units); lambda keeps its converged value.  Per joint the best run is the one
with the lowest cost among those that meet the constraint tolerance.  The
problem is a convex QP, so every run converges to the same minimum; the
restarts are kept because they are the paper's method, and their spread is
reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec
from minjerk_cli.splines.quintic import QuinticSpline
from minjerk_cli.splines.trig import TrigSpline

__all__ = ["CHECK_FRACTION", "EIGSH_LIMIT", "ENERGY_RISE", "Network", "RK4Powers", "RK4Stepper", "RK4_REAL_LIMIT", "ROUNDING_FLOOR", "RunOutcome", "SOLVER", "STENCIL_SYMBOL_MAX", "STIFF_EVENT_FRACTION", "Target", "build_network", "column_scale", "column_tolerance", "initial_theta", "largest_eigenvalue", "rk4_reference", "rk4_stability_limit", "solve", "stencil_bound"]

#: |1 + z + z^2/2 + z^3/6 + z^4/24| = 1 on the negative real axis at z = -RK4_REAL_LIMIT.
RK4_REAL_LIMIT = 2.785293563405282
#: Checks are at most this fraction of the elapsed steps apart.
CHECK_FRACTION = 64
#: Allowed relative rise of the energy between checks before a run is called divergent.
ENERGY_RISE = 1e-6
#: max |2 sin 2w - 4 sin w|^2, the peak of the jerk stencil's squared symbol.
STENCIL_SYMBOL_MAX = 27.0
#: Above this many theta neurons the largest eigenvalue is bounded, not computed.
EIGSH_LIMIT = 4096
#: The stiff run's stop event fires at this fraction of network.tolerance.
STIFF_EVENT_FRACTION = 0.5


# ---------------------------------------------------------------------------
# the linear system


@dataclass(eq=False)
class Network:
    """The linear system ``dy/dt = J y + f`` of Eq. (24) for one problem.

    Attributes
    ----------
    jac : scipy.sparse.csr_matrix, shape (n + m, n + m)
        ``J``; n = N - 1 theta neurons, m = L + 2 lambda neurons.
    forcing : ndarray, shape (n + m, J)
        ``f`` per joint: ``(-b + G^T C d, -C d)``.
    weights : ndarray, shape (m,)
        The constraint weights c.
    """

    problem: Problem
    jac: object
    forcing: np.ndarray
    weights: np.ndarray
    hessian: object  # 2A + G^T C G, the symmetric theta block (negated in J)

    @property
    def n_theta(self) -> int:
        return self.problem.n - 1

    @property
    def n_lambda(self) -> int:
        return int(self.weights.size)

    @property
    def size(self) -> int:
        return self.n_theta + self.n_lambda

    def derivative(self, y: np.ndarray, forcing: np.ndarray) -> np.ndarray:
        """dy/dt for states ``y`` (size, K) with per-column forcing (size, K)."""
        return self.jac @ y + forcing

    def residuals(self, y: np.ndarray, forcing: np.ndarray):
        """``dtheta/dt`` (n, K) and the constraint residuals ``g`` (m, K)."""
        dy = self.derivative(y, forcing)
        n = self.n_theta
        g = dy[n:] / self.weights[:, None]  # dlambda/dt = c o g
        return dy[:n], g

    def energy(self, dtheta: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Lyapunov energy of Eq. (6): 1/2 sum dtheta^2 + 1/2 sum c g^2, per column."""
        return 0.5 * np.einsum("ik,ik->k", dtheta, dtheta) + 0.5 * np.einsum("i,ik,ik->k", self.weights, g, g)


def build_network(problem: Problem, weights) -> Network:
    """Assemble J, f and c for a problem (all joints share J)."""
    import scipy.sparse as sp

    m = problem.constraint_index.size
    c = np.asarray(weights, dtype=float)
    if c.ndim == 0:
        c = np.full(m, float(c))
    elif c.size != m:
        raise InputError(
            f"network.constraint_weight: a list needs one weight per constraint of Eq. (20), "
            f"{m} for this table (L + 2 = {problem.n_knots} + 2), got {c.size}"
        )
    a = problem.quadratic_matrix
    g = problem.constraint_matrix
    cmat = sp.diags(c)
    hessian = (2.0 * a + g.T @ cmat @ g).tocsr()
    jac = sp.bmat([[-hessian, -g.T], [cmat @ g, None]], format="csr")
    d = problem.constraint_values
    forcing = np.concatenate([-problem.linear_term + g.T @ (c[:, None] * d), -(c[:, None] * d)], axis=0)
    return Network(problem=problem, jac=jac, forcing=forcing, weights=c, hessian=hessian)


def stencil_bound(net: Network) -> float:
    """An upper bound on the largest eigenvalue of 2A + G^T C G, free of any iteration.

    On the free samples D is a submatrix of the bi-infinite Toeplitz operator
    of the stencil (the rest extension only touches the fixed end samples),
    so ``|D|^2 <= max_w |2 sin 2w - 4 sin w|^2 = 27`` (at w = 2 pi/3), hence
    ``lambda_max(2A) <= 54``; ``G^T C G`` is diagonal with entries ``c``.
    """
    return 2.0 * STENCIL_SYMBOL_MAX + float(np.max(net.weights))


def largest_eigenvalue(net: Network) -> tuple[float, str]:
    """Largest eigenvalue of 2A + G^T C G (the fastest decay rate of the network).

    Returns the value and how it was obtained: exactly (dense or Lanczos) for
    networks up to :data:`EIGSH_LIMIT` theta neurons, else the bound of
    :func:`stencil_bound` (within 2 % on the PUMA sample, and safe: the top of
    the spectrum clusters near 54 on long grids, where Lanczos converges
    slowly).
    """
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh

    h = net.hessian
    if h.shape[0] <= 64:
        return float(np.linalg.eigvalsh(h.toarray())[-1]), "dense eigvalsh"
    if h.shape[0] > EIGSH_LIMIT:
        return stencil_bound(net), "upper bound 54 + max c (stencil symbol)"
    try:
        value = eigsh(h, k=1, which="LA", tol=1e-8, return_eigenvectors=False, maxiter=5000)[0]
        return float(value), "Lanczos (eigsh)"
    except ArpackNoConvergence:
        return stencil_bound(net), "upper bound 54 + max c (stencil symbol)"


def rk4_stability_limit(rate: float) -> float:
    """Largest stable RK4 step for a decay rate ``rate`` (eigenvalue -rate)."""
    return RK4_REAL_LIMIT / rate


# ---------------------------------------------------------------------------
# RK4 as an affine map, and its powers


class RK4Powers:
    """Powers ``R^(2^p)`` of the one-step RK4 matrix, shared by every run of a problem.

    One step is ``y -> R y + Q f``; ``2^p`` steps are ``y -> R^(2^p) y + F_p``
    with ``F_{p+1} = F_p + R^(2^p) F_p`` (kept per forcing by :meth:`advance`).
    """

    def __init__(self, net: Network, step: float):
        hj = step * net.jac.toarray()
        eye = np.eye(net.size)
        hj2 = hj @ hj
        poly = eye + hj / 2.0 + hj2 / 6.0 + (hj2 @ hj) / 24.0  # P(hJ)
        self.powers = [eye + hj @ poly]  # R
        self.one_step = step * poly      # Q

    def bind(self, forcing: np.ndarray) -> _BoundPowers:
        """A propagator for one forcing (size, K); the powers of R are shared."""
        return _BoundPowers(self, forcing)

    def power(self, p: int) -> np.ndarray:
        """``R^(2^p)``, squaring as needed."""
        while len(self.powers) <= p:
            self.powers.append(self.powers[-1] @ self.powers[-1])
        return self.powers[p]


class _BoundPowers:
    def __init__(self, powers: RK4Powers, forcing: np.ndarray):
        self.powers = powers
        self.offsets = [powers.one_step @ forcing]

    def advance(self, y: np.ndarray, steps: int) -> np.ndarray:
        """State after ``steps`` RK4 steps from ``y`` (size, K)."""
        p = 0
        while steps:
            if steps & 1:
                while len(self.offsets) <= p:
                    q = len(self.offsets) - 1
                    self.offsets.append(self.offsets[q] + self.powers.power(q) @ self.offsets[q])
                y = self.powers.power(p) @ y + self.offsets[p]
            steps >>= 1
            p += 1
        return y


class RK4Stepper:
    """Plain sparse RK4, one step at a time (for networks too large to power)."""

    def __init__(self, net: Network, step: float, forcing: np.ndarray | None = None):
        self.net = net
        self.jac = net.jac
        self.step = step
        self.forcing = forcing

    def bind(self, forcing: np.ndarray) -> RK4Stepper:
        """A stepper for one forcing (size, K)."""
        return RK4Stepper(self.net, self.step, forcing)

    def advance(self, y: np.ndarray, steps: int) -> np.ndarray:
        """State after ``steps`` RK4 steps from ``y`` (size, K)."""
        h, jac, f = self.step, self.jac, self.forcing
        for _ in range(steps):
            k1 = jac @ y + f
            k2 = jac @ (y + 0.5 * h * k1) + f
            k3 = jac @ (y + 0.5 * h * k2) + f
            k4 = jac @ (y + h * k3) + f
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return y


def rk4_reference(net: Network, y0: np.ndarray, forcing: np.ndarray, step: float, steps: int) -> np.ndarray:
    """Step-by-step RK4 (the plain reference the powered map must reproduce)."""
    return RK4Stepper(net, step, forcing).advance(y0, steps)


# ---------------------------------------------------------------------------
# one run (a batch of columns) to convergence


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


def _check(net: Network, y: np.ndarray, forcing: np.ndarray, target: Target):
    dtheta, g = net.residuals(y, forcing)
    worst = np.maximum(np.max(np.abs(dtheta), axis=0), np.max(np.abs(g), axis=0))
    worst = np.maximum(worst, np.max(np.abs(y[:net.n_theta] - target.theta), axis=0))
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        ratio = worst / target.tol
    return ratio < 1.0, net.energy(dtheta, g), ratio


def _fixed_point(problem: Problem) -> np.ndarray:
    """The network's fixed point: the exact minimizer of the discrete problem (N+1, K)."""
    fixed = problem.fixed_values
    samples = PiecewiseFactor(problem).solve(fixed)
    check_constraints(problem, samples, fixed, "the network's fixed point")
    return samples


#: The relative tolerance is never tighter than this many rounding units of a column's magnitude:
#: below it the state cannot get closer to the fixed point, however long the run.
ROUNDING_FLOOR = 1e4


def column_scale(values: np.ndarray) -> np.ndarray:
    """The knot span of every column [units]: what the relative tolerance is relative to."""
    span = values.max(axis=0) - values.min(axis=0)
    fallback = np.maximum(np.abs(values).max(axis=0), 1.0)
    return np.where(span > 0, span, fallback)


def column_tolerance(values: np.ndarray, tolerance: float) -> np.ndarray:
    """``tolerance`` times each column's span, floored at what rounding of its magnitude allows [units]."""
    floor = ROUNDING_FLOOR * np.finfo(float).eps * np.abs(values).max(axis=0)
    return np.maximum(tolerance * column_scale(values), floor)


def _rk4_engine(net: Network, params: dict):
    """The powered map for small networks, the sparse stepper (with a work cap) otherwise."""
    step = params["step"]
    if net.size <= params["dense_limit"]:
        return RK4Powers(net, step)
    max_steps = max(1, int(math.floor(params["max_time"] / step + 1e-9)))
    work = float(net.size) * max_steps
    if work > params["max_neuron_steps"]:
        raise NumericalError(
            f"network.max_time: rk4 stepped one step at a time would take up to {max_steps:,} steps of "
            f"{net.size:,} neurons ({work:.2g} neuron-steps, limit network.max_neuron_steps = "
            f"{params['max_neuron_steps']:.2g}); use the exact method (the network's fixed point, any rate), "
            f"or network.integrator = stiff (at M = {int(net.problem.interval_samples.max())} samples per "
            "knot interval the network needs network time ~1e8 (M/80)^6 to converge), or a smaller "
            "network.max_time"
        )
    return RK4Stepper(net, step)


def _noise_floor(net: Network, y: np.ndarray, forcing: np.ndarray, rate: float) -> float:
    """Energy that rounding alone can produce: dtheta = J y + f loses ~eps (|J||y| + |f|)."""
    scale = rate * float(np.max(np.abs(y))) + float(np.max(np.abs(forcing)))
    return net.size * (64 * np.finfo(float).eps * scale) ** 2


def _run_rk4(net: Network, engine, y0: np.ndarray, forcing: np.ndarray, params: dict, rate: float,
             progress: Callable | None, label: dict, target: Target) -> RunOutcome:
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


def _run_stiff(net: Network, engine, y0: np.ndarray, forcing: np.ndarray, params: dict, rate: float,
               progress: Callable | None, label: dict, target: Target) -> RunOutcome:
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


# ---------------------------------------------------------------------------
# initial state


def initial_theta(problem: Problem, init: str) -> tuple[np.ndarray, str]:
    """Initial theta neurons (samples 1..N-1) for ``network.init``, shape (N-1, J)."""
    t = problem.times[1:-1]
    if init == "trig":
        return TrigSpline(problem.knots.times, problem.values)(t), "trig"
    if init == "quintic":
        return QuinticSpline(problem.knots.times, problem.values)(t), "quintic"
    if init == "linear":
        cols = [np.interp(t, problem.knots.times, problem.values[:, j]) for j in range(problem.n_joints)]
        return np.stack(cols, axis=1), "linear"
    return np.zeros((t.size, problem.n_joints)), "zeros"


# ---------------------------------------------------------------------------
# the solver


def _samples(problem: Problem, theta: np.ndarray) -> np.ndarray:
    """Full trajectory (N+1, K) from theta neurons, with the hard end values."""
    v = problem.values
    cols = theta.shape[1]
    reps = cols // problem.n_joints
    first = np.tile(v[0], reps)[None]
    last = np.tile(v[-1], reps)[None]
    return np.concatenate([first, theta, last], axis=0)


def solve(problem: Problem, config: dict, *, progress: Callable | None = None) -> Result:
    """Integrate the network of Eq. (24) to convergence, with annealing restarts."""
    params = config["network"]
    anneal = config["annealing"]
    net = build_network(problem, params["constraint_weight"])
    n, joints = net.n_theta, problem.n_joints

    rate, how = largest_eigenvalue(net)
    limit = rk4_stability_limit(rate)
    stability = {"largest_eigenvalue": rate, "eigenvalue_method": how, "max_stable_step": limit}
    if params["integrator"] == "rk4" and params["step"] > limit:
        raise InputError(
            f"network.step: {params['step']:g} is beyond RK4's stability limit for this problem "
            f"(largest eigenvalue of the network {rate:.6g}; largest stable step {limit:.6g}); "
            f"use network.step <= {limit:.4g}"
        )
    run = _run_rk4 if params["integrator"] == "rk4" else _run_stiff
    engine = _rk4_engine(net, params) if params["integrator"] == "rk4" else None

    optimum = _fixed_point(problem)
    scale = column_scale(problem.values)
    target = Target(column_tolerance(problem.values, params["tolerance"]), optimum[1:-1])
    theta0, init_used = initial_theta(problem, params["init"])
    y0 = np.concatenate([theta0, np.full((net.n_lambda, joints), params["lambda_initial"])], axis=0)
    restarts = int(anneal["restarts"]) if anneal["enabled"] else 0
    label = {"restart": 0, "restarts": restarts}
    first = run(net, engine, y0, net.forcing, params, rate, progress, label, target)

    states = [first.state]
    runs = [{"index": 0, "kind": "initial", "network_time": first.time, "steps": first.steps,
             "converged": first.converged.tolist()}]
    if restarts:
        rng = np.random.default_rng(int(anneal["seed"]))
        direction = rng.standard_normal((restarts, n, joints))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        radius = rng.uniform(0.0, anneal["perturbation"], size=(restarts, 1, joints))
        start = np.repeat(first.state[None], restarts, axis=0)
        start[:, :n] += radius * direction * math.sqrt(n)
        batch = np.concatenate(list(start), axis=1)  # columns: restart-major, joint-minor
        forcing = np.tile(net.forcing, (1, restarts))
        again = run(net, engine, batch, forcing, params, rate, progress, {"restart": 1, "restarts": restarts},
                    target.tile(restarts))
        for r in range(restarts):
            cols = slice(r * joints, (r + 1) * joints)
            states.append(again.state[:, cols])
            runs.append({"index": r + 1, "kind": "restart", "perturbation_rms": radius[r, 0].tolist(),
                         "network_time": again.time, "steps": again.steps,
                         "converged": again.converged[cols].tolist()})

    # score every run with the project's one metric, then keep the best per joint
    all_theta = np.stack([s[:n] for s in states])              # (R+1, n, J)
    samples = _samples(problem, np.concatenate(list(all_theta), axis=1)).reshape(problem.n + 1, len(states), joints)
    samples = np.moveaxis(samples, 1, 0)                        # (R+1, N+1, J)
    cost = np.stack([discrete_cost(s, problem.h) for s in samples])
    kerr = samples[:, problem.knot_index] - problem.values[None]
    g_max = np.stack([np.max(np.abs(s[problem.constraint_index] - problem.constraint_values), axis=0) for s in samples])
    for i, entry in enumerate(runs):
        entry.update({
            "cost": cost[i].tolist(),
            "knot_error_rms": np.sqrt(np.mean(kerr[i] ** 2, axis=0)).tolist(),
            "knot_error_max": np.max(np.abs(kerr[i]), axis=0).tolist(),
            "constraint_error_max": g_max[i].tolist(),
        })
    feasible = g_max <= target.tol[None]
    best = np.where(feasible.any(axis=0),
                    np.argmin(np.where(feasible, cost, np.inf), axis=0),
                    np.argmin(g_max, axis=0))
    chosen = samples[best, :, np.arange(joints)].T               # (N+1, J)
    state = np.stack([states[best[j]][:, j] for j in range(joints)], axis=1)
    dtheta, g = net.residuals(state, net.forcing)
    run_converged = np.array([runs[best[j]]["converged"][j] for j in range(joints)])
    # the verdict is checked on the chosen trajectory itself: its distance to the fixed point and
    # its knot errors, both within the relative tolerance
    distance = np.max(np.abs(chosen - optimum), axis=0)
    knot_error = np.max(np.abs(chosen[problem.knot_index] - problem.values), axis=0)
    within = (distance <= target.tol) & (knot_error <= target.tol)
    converged = bool(run_converged.all() and feasible[best, np.arange(joints)].all() and within.all())

    info = {
        "integrator": params["integrator"],
        "step": params["step"] if params["integrator"] == "rk4" else None,
        "propagation": ("powered RK4 map (dense)" if net.size <= params["dense_limit"] else "stepwise RK4 (sparse)")
        if params["integrator"] == "rk4" else f"solve_ivp {params['stiff_method']} (sparse Jacobian)",
        "neurons": {"theta": n, "lambda": net.n_lambda, "total": net.size},
        "constraint_weight": params["constraint_weight"],
        "init": init_used,
        "lambda_initial": params["lambda_initial"],
        "tolerance": params["tolerance"],
        "tolerance_units": target.tol.tolist(),
        "distance_to_optimum_relative": (distance / scale).tolist(),
        "converged_time": [None if math.isnan(x) else _clean_time(x) for x in first.converged_time],
        "final_residuals": {
            "dtheta_max": np.max(np.abs(dtheta), axis=0).tolist(),
            "g_max": np.max(np.abs(g), axis=0).tolist(),
        },
        "stability": stability,
        "annealing": {"enabled": bool(anneal["enabled"]), "restarts": restarts,
                      "perturbation": anneal["perturbation"], "seed": anneal["seed"]},
        "restarts": runs,
        "best_restart": {name: int(best[j]) for j, name in enumerate(problem.knots.joints)},
        "restart_cost_spread": (cost.max(axis=0) - cost.min(axis=0)).tolist(),
    }
    reason = None
    if not converged:
        worst = int(np.argmax(distance / target.tol))
        reason = (f"stopped at network time {first.time:g} (network.max_time = {params['max_time']:g}) "
                  f"{float(distance[worst] / scale[worst]):.3g} of the knot span from the exact fixed point "
                  f"(joint {problem.column_names[worst]}), above network.tolerance = {params['tolerance']:g} "
                  f"(relative); the network's slowest decay rate falls like M^-6, with "
                  f"M = {int(problem.interval_samples.max())} samples per knot interval here: raise "
                  "network.max_time, or use the exact method for the same fixed point at any sampling rate")
    diagnostics = Diagnostics(
        method=info.pop("propagation"), converged=converged, reason=reason,
        network_time=_clean_time(first.time), steps=int(first.steps), restarts=restarts,
        distance_to_optimum=distance, converged_columns=run_converged & within & feasible[best, np.arange(joints)],
        details=info,
    )
    return Result(solver="network", problem=problem, samples=np.ascontiguousarray(chosen), diagnostics=diagnostics,
                  traces={"energy_time": first.trace_time, "energy": first.trace_energy})


def _clean_time(t: float) -> float:
    """Network time without the last-bit noise of ``steps * step`` (1577.0000000000002)."""
    return round(float(t), 9)


SOLVER = SolverSpec(
    name="network",
    summary="the paper's Platt-Barr network (Eq. 24): RK4 or an implicit integrator, annealing restarts",
    capabilities=Capabilities(progress=True, discrete=True),
    solve=solve,
)
