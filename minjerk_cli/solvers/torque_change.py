"""``--solver torque-change``: least change of the joint torques through the knots (Uno, Kawato & Suzuki 1989).

The paper's last section names the next step: "minimum energy or minimum
torque-change trajectories could be generated with the network discussed in
this paper".  This method minimizes ``1/2 int |dtau/dt|^2 dt + mu 1/2 int
|theta'''|^2 dt`` over the knots' velocities and accelerations of a
piecewise quintic (:mod:`minjerk_cli.core.torque_change`), the knots exact,
the end states kept, ``mu = rho C_tau / C_jerk`` of the minimum-jerk plan
(``torque_change.jerk_weight`` = rho, 0.01 by default: without it the
problem is ill-posed where a joint barely changes any torque,
``docs/dynamics.md``).  It needs the arm's dynamics: a URDF with link
inertias (``urdf:`` in the knot file, or ``--urdf``).
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.torque_change import minimum_torque_change
from minjerk_cli.errors import InputError
from minjerk_cli.io.units import si_scale
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec
from minjerk_cli.splines.quintic import exact_at_knots

__all__ = ["METHOD", "SOLVER", "TorqueChangeForm", "solve"]

METHOD = "minimum torque-change: Levenberg-Marquardt over the knot velocities and accelerations of a quintic Hermite"


class TorqueChangeForm:
    """The SI solution in the table's units: ``rep(t, nu)``, ``breakpoints``, ``spline``; knots bit for bit."""

    def __init__(self, pieces, scale: float, times: np.ndarray, values: np.ndarray):
        from scipy.interpolate import PPoly

        self.spline = PPoly(pieces.c / scale, pieces.x)
        self.breakpoints = np.asarray(times, dtype=float)
        self.values = values

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = self.spline(t, nu)
        if nu == 0:
            exact_at_knots(out, t, self.breakpoints, self.values)
        return out


def _robot(problem: Problem):
    knots = problem.knots
    if knots.robot is not None:
        return knots.robot
    urdfs = sorted({s for joint in (knots.limit_sources or {}).values() for s in joint.values()
                    if str(s).lower().endswith(".urdf")})
    why = (f"{urdfs[0]} has no <inertial> elements: the inertials are missing" if urdfs else
           "give a URDF with link inertias (urdf: in the knot file, or --urdf)")
    raise InputError(f"{knots.source}: urdf: the torque-change method needs the arm's dynamics; {why}", keyword="urdf")


def solve(problem: Problem, config: dict) -> Result:
    """Plan the minimum torque-change trajectory through the knots of every table of ``problem``.

    Returns
    -------
    Result
        ``samples`` (N+1, K) [units], ``continuous`` the piecewise quintic.
    """
    knots = problem.knots
    robot = _robot(problem)
    if problem.batch != 1:
        raise InputError("values: the torque-change method plans one table at a time", keyword="values")
    scale = si_scale(knots.units, source=knots.source)
    section = config.get("torque_change", {})
    start = None if knots.start.at_rest else (knots.start.velocity * scale, knots.start.acceleration * scale)
    end = None if knots.end.at_rest else (knots.end.velocity * scale, knots.end.acceleration * scale)
    found = minimum_torque_change(robot, knots.times, problem.values * scale, start, end,
                                  rho=float(section.get("jerk_weight", 0.01)), restarts=int(section.get("starts", 1)) - 1,
                                  seed=int(section.get("start_seed", 0)),
                                  perturbation=float(section.get("start_scale", 0.5)))
    form = TorqueChangeForm(found.spline, scale, knots.times, problem.values)
    diagnostics = Diagnostics(method=METHOD, restarts=len(found.start_objectives) - 1)
    diagnostics.details.update({
        "torque_rate_cost": found.torque_rate_cost, "torque_rate_cost_quintic": found.quintic_torque_rate_cost,
        "torque_rate_reduction": 1.0 - found.torque_rate_cost / found.quintic_torque_rate_cost
        if found.quintic_torque_rate_cost > 0 else 0.0,
        "jerk_cost_si": found.jerk_cost, "jerk_cost_quintic_si": found.quintic_jerk_cost,
        "jerk_weight": found.rho, "mu": found.mu, "iterations": found.iterations,
        "start_objectives": list(found.start_objectives),
        "spread_between_starts": (found.spread_per_joint / scale).tolist(),
        "deviation_from_quintic": (found.deviation / scale).tolist(),
    })
    return Result(solver="torque-change", problem=problem, samples=form(problem.times), continuous=form,
                  diagnostics=diagnostics)


SOLVER = SolverSpec(
    name="torque-change",
    summary="least change of the joint torques (Uno, Kawato & Suzuki), knots exact; needs a URDF with inertias",
    capabilities=Capabilities(continuous=True, boundary_states=True),
    solve=solve,
)
