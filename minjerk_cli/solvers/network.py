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

Where the pieces are
--------------------
The system and its largest eigenvalue are in
:mod:`minjerk_cli.core.network_system`, the RK4 maps in
:mod:`minjerk_cli.core.network_rk4`, one run to convergence in
:mod:`minjerk_cli.core.network_runs`; this module checks the step, runs the
restarts, chooses among them and reports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.network_rk4 import RK4Powers, RK4Stepper, rk4_stability_limit
from minjerk_cli.core.network_runs import RunOutcome, Target, column_scale, column_tolerance, run_rk4, run_stiff
from minjerk_cli.core.network_system import Network, build_network, largest_eigenvalue
from minjerk_cli.core.piecewise import PiecewiseFactor, check_constraints
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec
from minjerk_cli.splines.quintic import QuinticSpline
from minjerk_cli.splines.trig import TrigSpline

# The network's machinery lives in core (solvers never import each other).  solve finds these names
# in this module's namespace when it runs, so they are part of this module's interface: replacing
# one here (the tests refuse or spy on integration that way) replaces it for the solver.
__all__ = ["RK4Powers", "RK4Stepper", "SOLVER", "Target", "build_network", "initial_theta", "largest_eigenvalue",
           "rk4_stability_limit", "run_rk4", "run_stiff", "solve"]


# ---------------------------------------------------------------------------
# before any integration


def _stability(net: Network, params: dict) -> dict:
    """The network's fastest decay rate and RK4's largest stable step; an RK4 step beyond it is refused."""
    rate, how = largest_eigenvalue(net)
    limit = rk4_stability_limit(rate)
    if params["integrator"] == "rk4" and params["step"] > limit:
        raise InputError(
            f"network.step: {params['step']:g} is beyond RK4's stability limit for this problem "
            f"(largest eigenvalue of the network {rate:.6g}; largest stable step {limit:.6g}); "
            f"use network.step <= {limit:.4g}"
        )
    return {"largest_eigenvalue": rate, "eigenvalue_method": how, "max_stable_step": limit}


def _rk4_engine(net: Network, params: dict):
    """The powered map for small networks, the sparse stepper (with a work cap) otherwise."""
    step = params["step"]
    if net.size <= params["dense_limit"]:
        return RK4Powers(net, step)
    max_steps = max(1, int(math.floor(params["max_time"] / step + 1e-9)))
    work = float(net.size) * max_steps
    if work > params["max_neuron_steps"]:
        # the remedy first: a message is cut to one short line, and what to do must survive the cut
        raise NumericalError(
            f"network: use the exact method (the network's fixed point) or network.integrator = stiff: rk4 "
            f"would take up to {work:.2g} neuron-steps ({net.size:,} neurons; limit network.max_neuron_steps = "
            f"{params['max_neuron_steps']:.2g}); at M = {int(net.problem.interval_samples.max())} samples per "
            "interval it converges after network time ~1e8 (M/80)^6"
        )
    return RK4Stepper(net, step)


def _propagation(net: Network, params: dict) -> str:
    """How the network was integrated, for the diagnostics."""
    if params["integrator"] != "rk4":
        return f"solve_ivp {params['stiff_method']} (sparse Jacobian)"
    return "powered RK4 map (dense)" if net.size <= params["dense_limit"] else "stepwise RK4 (sparse)"


def _fixed_point(problem: Problem) -> np.ndarray:
    """The network's fixed point: the exact minimizer of the discrete problem (N+1, K)."""
    fixed = problem.fixed_values
    samples = PiecewiseFactor(problem).solve(fixed)
    check_constraints(problem, samples, fixed, "the network's fixed point")
    return samples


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


def _initial_state(net: Network, params: dict) -> tuple[np.ndarray, str]:
    """``y0`` (size, J): the ``network.init`` theta, every lambda at ``network.lambda_initial``."""
    theta0, init_used = initial_theta(net.problem, params["init"])
    lam0 = np.full((net.n_lambda, net.problem.n_joints), params["lambda_initial"])
    return np.concatenate([theta0, lam0], axis=0), init_used


# ---------------------------------------------------------------------------
# the runs


@dataclass
class _Runs:
    """The first run, and every run's final state and report entry (the first run's at index 0)."""

    first: RunOutcome
    states: list[np.ndarray]   # (size, J) each
    entries: list[dict]
    restarts: int


def _perturbed(state: np.ndarray, n: int, anneal: dict, restarts: int) -> tuple[np.ndarray, np.ndarray]:
    """The restarts' starting batch (size, R J), restart-major, and each restart's RMS radius (R, 1, J)."""
    joints = state.shape[1]
    rng = np.random.default_rng(int(anneal["seed"]))
    direction = rng.standard_normal((restarts, n, joints))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = rng.uniform(0.0, anneal["perturbation"], size=(restarts, 1, joints))
    start = np.repeat(state[None], restarts, axis=0)
    start[:, :n] += radius * direction * math.sqrt(n)
    return np.concatenate(list(start), axis=1), radius


def _all_runs(integrate: Callable, net: Network, y0: np.ndarray, target: Target, anneal: dict) -> _Runs:
    """The first run from ``y0``, then all annealing restarts from its state as one batch."""
    restarts = int(anneal["restarts"]) if anneal["enabled"] else 0
    first = integrate(y0, net.forcing, {"restart": 0, "restarts": restarts}, target)
    runs = _Runs(first, [first.state], [{"index": 0, "kind": "initial", "network_time": first.time,
                                         "steps": first.steps, "converged": first.converged.tolist()}], restarts)
    if not restarts:
        return runs
    joints = net.problem.n_joints
    batch, radius = _perturbed(first.state, net.n_theta, anneal, restarts)
    forcing = np.tile(net.forcing, (1, restarts))
    again = integrate(batch, forcing, {"restart": 1, "restarts": restarts}, target.tile(restarts))
    for r in range(restarts):
        cols = slice(r * joints, (r + 1) * joints)
        runs.states.append(again.state[:, cols])
        runs.entries.append({"index": r + 1, "kind": "restart", "perturbation_rms": radius[r, 0].tolist(),
                             "network_time": again.time, "steps": again.steps,
                             "converged": again.converged[cols].tolist()})
    return runs


# ---------------------------------------------------------------------------
# the choice among the runs


def _samples(problem: Problem, theta: np.ndarray) -> np.ndarray:
    """Full trajectory (N+1, K) from theta neurons, with the hard end values."""
    v = problem.values
    cols = theta.shape[1]
    reps = cols // problem.n_joints
    first = np.tile(v[0], reps)[None]
    last = np.tile(v[-1], reps)[None]
    return np.concatenate([first, theta, last], axis=0)


def _score(problem: Problem, runs: _Runs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every run's samples (R+1, N+1, J), cost and constraint error (R+1, J), also written to its entry.

    Runs are scored with the project's one discrete cost, so the choice and the report agree.
    """
    n, joints = problem.n - 1, problem.n_joints
    all_theta = np.stack([s[:n] for s in runs.states])          # (R+1, n, J)
    samples = _samples(problem, np.concatenate(list(all_theta), axis=1)).reshape(problem.n + 1, len(runs.states),
                                                                                   joints)
    samples = np.moveaxis(samples, 1, 0)                        # (R+1, N+1, J)
    cost = np.stack([discrete_cost(s, problem.h) for s in samples])
    kerr = samples[:, problem.knot_index] - problem.values[None]
    g_max = np.stack([np.max(np.abs(s[problem.constraint_index] - problem.constraint_values), axis=0) for s in samples])
    for i, entry in enumerate(runs.entries):
        entry.update({
            "cost": cost[i].tolist(),
            "knot_error_rms": np.sqrt(np.mean(kerr[i] ** 2, axis=0)).tolist(),
            "knot_error_max": np.max(np.abs(kerr[i]), axis=0).tolist(),
            "constraint_error_max": g_max[i].tolist(),
        })
    return samples, cost, g_max


@dataclass
class _Choice:
    """The run kept for each joint and the verdict on it."""

    best: np.ndarray        # (J,) index of the kept run
    samples: np.ndarray     # (N+1, J)
    state: np.ndarray       # (size, J) the kept runs' final network states
    cost: np.ndarray        # (R+1, J) every run's cost
    distance: np.ndarray    # (J,) max |samples - fixed point|
    columns: np.ndarray     # (J,) bool, each joint converged
    converged: bool


def _choose(problem: Problem, runs: _Runs, target: Target, optimum: np.ndarray) -> _Choice:
    """Per joint the cheapest run within the constraint tolerance, else the one nearest to it."""
    joints = problem.n_joints
    samples, cost, g_max = _score(problem, runs)
    feasible = g_max <= target.tol[None]
    best = np.where(feasible.any(axis=0),
                    np.argmin(np.where(feasible, cost, np.inf), axis=0),
                    np.argmin(g_max, axis=0))
    chosen = samples[best, :, np.arange(joints)].T               # (N+1, J)
    state = np.stack([runs.states[best[j]][:, j] for j in range(joints)], axis=1)
    run_converged = np.array([runs.entries[best[j]]["converged"][j] for j in range(joints)])
    # the verdict is checked on the chosen trajectory itself: its distance to the fixed point and
    # its knot errors, both within the relative tolerance
    distance = np.max(np.abs(chosen - optimum), axis=0)
    knot_error = np.max(np.abs(chosen[problem.knot_index] - problem.values), axis=0)
    within = (distance <= target.tol) & (knot_error <= target.tol)
    kept_feasible = feasible[best, np.arange(joints)]
    converged = bool(run_converged.all() and kept_feasible.all() and within.all())
    return _Choice(best=best, samples=chosen, state=state, cost=cost, distance=distance,
                   columns=run_converged & within & kept_feasible, converged=converged)


# ---------------------------------------------------------------------------
# the report


def _details(net: Network, config: dict, init_used: str, stability: dict, target: Target, runs: _Runs,
             choice: _Choice) -> dict:
    """The solver's own report: the network, its stability, every run and the choice among them."""
    params, anneal, problem = config["network"], config["annealing"], net.problem
    dtheta, g = net.residuals(choice.state, net.forcing)
    return {
        "integrator": params["integrator"],
        "step": params["step"] if params["integrator"] == "rk4" else None,
        "neurons": {"theta": net.n_theta, "lambda": net.n_lambda, "total": net.size},
        "constraint_weight": params["constraint_weight"],
        "init": init_used,
        "lambda_initial": params["lambda_initial"],
        "tolerance": params["tolerance"],
        "tolerance_units": target.tol.tolist(),
        "distance_to_optimum_relative": (choice.distance / column_scale(problem.values)).tolist(),
        "converged_time": [None if math.isnan(x) else _clean_time(x) for x in runs.first.converged_time],
        "final_residuals": {
            "dtheta_max": np.max(np.abs(dtheta), axis=0).tolist(),
            "g_max": np.max(np.abs(g), axis=0).tolist(),
        },
        "stability": stability,
        "annealing": {"enabled": bool(anneal["enabled"]), "restarts": runs.restarts,
                      "perturbation": anneal["perturbation"], "seed": anneal["seed"]},
        "restarts": runs.entries,
        "best_restart": {name: int(choice.best[j]) for j, name in enumerate(problem.knots.joints)},
        "restart_cost_spread": (choice.cost.max(axis=0) - choice.cost.min(axis=0)).tolist(),
    }


def _reason(problem: Problem, params: dict, end_time: float, choice: _Choice, target: Target) -> str | None:
    """Why an unconverged run stopped short, naming the joint farthest from the fixed point."""
    if choice.converged:
        return None
    scale = column_scale(problem.values)
    worst = int(np.argmax(choice.distance / target.tol))
    # the remedy first: a warning line is cut to 300 characters
    return (f"raise network.max_time or use the exact method (the same fixed point): stopped at network time "
            f"{end_time:g}, {float(choice.distance[worst] / scale[worst]):.3g} of the knot span from the fixed "
            f"point (joint {problem.column_names[worst]}; network.tolerance = {params['tolerance']:g}); the slowest "
            f"decay falls like M^-6, M = {int(problem.interval_samples.max())} here")


def _clean_time(t: float) -> float:
    """Network time without the last-bit noise of ``steps * step`` (1577.0000000000002)."""
    return round(float(t), 9)


# ---------------------------------------------------------------------------
# the solver


def solve(problem: Problem, config: dict, *, progress: Callable | None = None) -> Result:
    """Integrate the network of Eq. (24) to convergence, with annealing restarts."""
    params = config["network"]
    net = build_network(problem, params["constraint_weight"])
    stability = _stability(net, params)
    rk4 = params["integrator"] == "rk4"
    run = run_rk4 if rk4 else run_stiff
    engine = _rk4_engine(net, params) if rk4 else None
    rate = stability["largest_eigenvalue"]

    def integrate(y0: np.ndarray, forcing: np.ndarray, label: dict, target: Target) -> RunOutcome:
        return run(net, engine, y0, forcing, params, rate, progress, label, target)

    optimum = _fixed_point(problem)
    target = Target(column_tolerance(problem.values, params["tolerance"]), optimum[1:-1])
    y0, init_used = _initial_state(net, params)
    runs = _all_runs(integrate, net, y0, target, config["annealing"])
    choice = _choose(problem, runs, target, optimum)
    first = runs.first
    diagnostics = Diagnostics(
        method=_propagation(net, params), converged=choice.converged,
        reason=_reason(problem, params, first.time, choice, target),
        network_time=_clean_time(first.time), steps=int(first.steps), restarts=runs.restarts,
        distance_to_optimum=choice.distance, converged_columns=choice.columns,
        details=_details(net, config, init_used, stability, target, runs, choice),
    )
    return Result(solver="network", problem=problem, samples=np.ascontiguousarray(choice.samples),
                  diagnostics=diagnostics, traces={"energy_time": first.trace_time, "energy": first.trace_energy})


SOLVER = SolverSpec(
    name="network",
    summary="the paper's Platt-Barr network (Eq. 24): RK4 or an implicit integrator, annealing restarts",
    capabilities=Capabilities(progress=True, discrete=True),
    solve=solve,
)
