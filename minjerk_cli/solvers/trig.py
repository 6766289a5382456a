"""``--solver trig``: the minimum-jerk trigonometric spline sampled on the grid.

The paper's comparison method (Table 2, reference [33]) and the network's
initial state.  It passes exactly through every knot, is C3, and is at rest
(zero velocity, acceleration and jerk) at both ends; see
:mod:`minjerk_cli.splines.trig` for the basis, the tau scaling and why.
"""

from __future__ import annotations

from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Diagnostics, Result
from minjerk_cli.solvers.base import Capabilities, SolverSpec
from minjerk_cli.splines.trig import TrigSpline

__all__ = ["SOLVER", "solve"]


def solve(problem: Problem, config: dict) -> Result:
    """Sample the trigonometric spline through the knots on the ``h`` grid.

    Returns
    -------
    Result
        ``samples`` of shape (N+1, K) [units], ``continuous`` the spline, the
        diagnostics carry its description (tau scaling, basis, condition).
    """
    spline = TrigSpline(problem.knots.times, problem.values)
    info = dict(spline.info)
    return Result(solver="trig", problem=problem, samples=spline(problem.times), continuous=spline,
                  diagnostics=Diagnostics(method=str(info.pop("method", "trigonometric spline")), details=info))


SOLVER = SolverSpec(
    name="trig",
    summary="the minimum-jerk trigonometric spline of the paper's Table 2 (C3, at rest at both ends)",
    capabilities=Capabilities(continuous=True),
    solve=solve,
)
