"""``--solver quintic``: the continuous optimum sampled on the grid.

With ``tolerance:`` in the knot file the interior knot values are chosen
inside their bands to minimize the spline's ``1/2 int theta'''^2 dt``: the
spline is linear in its knot values, so the cost is a quadratic in them
(its Hessian is the Gram matrix of the third derivatives of the splines
through unit knot values) and the bands make it a bounded least-squares
problem, solved like the tolerance solver's.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.bounded import bands, bounded_quadratic, on_bound
from minjerk_cli.core.limits_kept import kept_form, wants_kept
from minjerk_cli.core.quadrature import continuous_gram
from minjerk_cli.errors import InputError
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec
from minjerk_cli.splines.quintic import QuinticSpline

__all__ = ["METHOD", "SOLVER", "banded_knot_values", "solve"]

METHOD = "scipy.interpolate.make_interp_spline, k=5, given end velocity and acceleration"


def banded_knot_values(times: np.ndarray, values: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       start: tuple | None = None, end: tuple | None = None) -> tuple[np.ndarray, list[str]]:
    """Knot values inside ``[lower, upper]`` that minimize the quintic spline's jerk integral.

    Parameters
    ----------
    times : ndarray, shape (L,)
        Knot times [s].
    values : ndarray, shape (L, K)
        Knot values [units]; the end rows are kept.
    lower, upper : ndarray, shape (L-2, K)
        Bands of the interior knots [units].
    start, end : tuple of ndarray (K,), optional
        End velocity and acceleration (default at rest).

    Returns
    -------
    values : ndarray, shape (L, K)
    status : list of str
    """
    n, k = values.shape
    # the spline is affine in its knot values: L unit splines (ends at rest) plus, per column,
    # the spline with zero knot values carrying that column's end states
    basis_values = np.zeros((n, n + k))
    basis_values[:, :n] = np.eye(n)
    zero = np.zeros(n + k)

    def states(state: tuple | None) -> tuple | None:
        if state is None:
            return None
        return tuple(np.concatenate([zero[:n], np.asarray(s, dtype=float)]) for s in state)

    gram = continuous_gram(QuinticSpline(times, basis_values, states(start), states(end)))
    gram = 0.5 * (gram + gram.T)
    inner = np.arange(1, n - 1)
    ends = np.array([0, n - 1])
    # 1/2 v^T Q v with the ends fixed: Hessian Q_II, gradient Q_IE v_E + Q_I,psi (a constant drops out)
    hess = gram[np.ix_(inner, inner)]
    grad = gram[np.ix_(inner, ends)] @ values[ends] + gram[np.ix_(inner, n + np.arange(k))]
    x, status = bounded_quadratic(hess, grad, lower, upper)
    out = values.copy()
    out[1:-1] = x
    return out, status


def _end_states(problem: Problem) -> tuple[tuple | None, tuple | None]:
    """Start and end (velocity, acceleration) per column, or None at rest."""
    knots = problem.knots
    reps = problem.batch

    def tiled(state):
        if state.at_rest:
            return None
        return np.tile(state.velocity, reps), np.tile(state.acceleration, reps)

    return tiled(knots.start), tiled(knots.end)


def _knot_states(problem: Problem) -> dict:
    """The interior knots' given velocity and acceleration per column (NaN free), or none."""
    states = problem.knots.states
    if states is None:
        return {}
    if problem.tolerance is not None:
        raise InputError(f"{problem.knots.source}: states: waypoint states and tolerance bands together are not "
                         "supported (a band moves the knot its state is given at); drop one", keyword="method")
    reps = problem.batch
    return {"velocity": np.tile(states.velocity, (1, reps)), "acceleration": np.tile(states.acceleration, (1, reps))}


def solve(problem: Problem, config: dict) -> Result:
    """Sample the quintic spline through the knots (given end velocity and acceleration).

    Returns
    -------
    Result
        ``samples`` (N+1, K) [units], ``continuous`` the spline; with
        tolerance bands, ``knot_targets`` (L, K) the chosen knot values.
    """
    knots = problem.knots
    start, end = _end_states(problem)
    given = _knot_states(problem)
    values, targets = problem.values, None
    diagnostics = Diagnostics(method=METHOD)
    if wants_kept(problem, config):
        spline, details = kept_form(problem, config, problem.values, start, end)
        diagnostics.details.update(details)
        if problem.tolerance is not None:
            targets = spline.values
    else:
        if problem.tolerance is not None and knots.n_knots > 2:
            lower, upper = bands(problem)
            values, status = banded_knot_values(knots.times, problem.values, lower, upper, start, end)
            targets = values
            diagnostics.knots_on_bound = on_bound(problem, values[1:-1], lower, upper)
            diagnostics.details.update({
                "knot_values": "chosen inside the tolerance bands to minimize 1/2 int jerk^2 dt (BVLS)",
                "tolerance_max": float(np.max(knots.tolerance)),
                "knot_offset_max": np.max(np.abs(values - problem.values), axis=0).tolist(),
                "status": status,
            })
        spline = QuinticSpline(knots.times, values, start, end, **given)
        if knots.states is not None:
            diagnostics.details["knot_states"] = f"velocity/acceleration given at {knots.states.count} interior knot(s)"
    samples = spline(problem.times)  # the knots' samples are the knot values, bit for bit
    return Result(solver="quintic", problem=problem, samples=samples, continuous=spline,
                  diagnostics=diagnostics, knot_targets=targets)


SOLVER = SolverSpec(
    name="quintic",
    summary="the continuous minimum-jerk optimum (C4 quintic spline), exact at the knots, any rate",
    capabilities=Capabilities(tolerance_bands=True, continuous=True, boundary_states=True, waypoint_states=True,
                              keeps_limits=True),
    solve=solve,
)
