"""minjerk: minimum-jerk robot joint trajectories through knots.

After D. Simon, "The application of neural networks to optimal robot
trajectory planning" (Robotics and Autonomous Systems, 1993).

>>> import minjerk_cli as mj
>>> knots = mj.Knots(times=[0, 1.2, 2.0], values=[[0, 10], [30, 5], [10, 0]],
...                  sample_period=0.01, joints=["shoulder", "elbow"], units="deg")
>>> traj = mj.plan(knots)                       # the quintic: the continuous optimum
>>> traj.positions.shape
(201, 2)

The library (knots, problem, solvers, metrics, writers) never prints and
never imports the command-line stack; ``minjerk_cli.cli`` is the thin Typer
front end.  Names are imported on first use, so ``minjerk --help`` does not
pay for numpy.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.2.0"

__all__ = [
    "BoundaryState",
    "Diagnostics",
    "InputError",
    "JointLimits",
    "Knots",
    "MinjerkError",
    "NumericalError",
    "Score",
    "Trajectory",
    "Violation",
    "load_knots",
    "methods",
    "plan",
    "retime",
]

_WHERE = {
    "BoundaryState": "minjerk_cli.knots",
    "JointLimits": "minjerk_cli.knots",
    "Knots": "minjerk_cli.knots",
    "load_knots": "minjerk_cli.knots",
    "Diagnostics": "minjerk_cli.solvers.base",
    "InputError": "minjerk_cli.errors",
    "MinjerkError": "minjerk_cli.errors",
    "NumericalError": "minjerk_cli.errors",
    "Score": "minjerk_cli.metrics",
    "Violation": "minjerk_cli.metrics",
    "Trajectory": "minjerk_cli.api",
    "plan": "minjerk_cli.api",
    "retime": "minjerk_cli.api",
}

if TYPE_CHECKING:
    from minjerk_cli.api import Trajectory, plan, retime
    from minjerk_cli.errors import InputError, MinjerkError, NumericalError
    from minjerk_cli.knots import BoundaryState, JointLimits, Knots, load_knots
    from minjerk_cli.metrics import Score, Violation
    from minjerk_cli.solvers.base import Diagnostics


def methods() -> dict[str, Any]:
    """Every method by name, with its summary and declared capabilities.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> m = mj.methods()
    >>> list(m)[:3], m["quintic"].capabilities.boundary_states
    (['quintic', 'exact', 'network'], True)
    """
    from minjerk_cli.solvers import REGISTRY, get_solver

    return {name: get_solver(name) for name in REGISTRY}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(import_module(_WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'minjerk_cli' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
