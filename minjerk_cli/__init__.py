"""minjerk: minimum-jerk robot joint trajectories through knots.

After D. Simon, "The application of neural networks to optimal robot
trajectory planning" (Robotics and Autonomous Systems, 1993).

>>> import minjerk_cli as mj
>>> knots = mj.Knots(times=[0, 1.2, 2.0], values=[[0, 10], [30, 5], [10, 0]],
...                  sample_period=0.01, joints=["shoulder", "elbow"], units="deg")
>>> traj = mj.plan(knots)                       # the quintic: the continuous optimum
>>> traj.positions.shape
(201, 2)

The library is layered (``docs/architecture.md``): ``model`` (typed data
and its validation), ``io`` (readers), ``core`` (numerics), ``solvers``,
``api`` (orchestration: :func:`plan`, :func:`retime`), ``output``
(serializers: :func:`write`, :func:`report`), ``batch`` (:func:`plan_many`)
and ``cli``, the thin Typer front end; each imports only from below.  Names
are imported here on first use, so ``import minjerk_cli`` stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.4.2"

__all__ = [
    "BoundaryState",
    "Certificate",
    "Diagnostics",
    "FolderBusyError",
    "InputError",
    "Interval",
    "JointLimits",
    "KnotStates",
    "Knots",
    "MinjerkError",
    "NumericalError",
    "OutputError",
    "Outcome",
    "RobotModel",
    "Score",
    "TorqueScore",
    "Trajectory",
    "Violation",
    "inverse_dynamics",
    "load_knots",
    "methods",
    "plan",
    "plan_many",
    "read_robot_model",
    "report",
    "retime",
    "write",
]

_WHERE = {
    "BoundaryState": "minjerk_cli.model.knots",
    "KnotStates": "minjerk_cli.model.knots",
    "Knots": "minjerk_cli.model.knots",
    "RobotModel": "minjerk_cli.model.robot",
    "TorqueScore": "minjerk_cli.model.torques",
    "Certificate": "minjerk_cli.model.score",
    "Interval": "minjerk_cli.model.score",
    "JointLimits": "minjerk_cli.model.limits",
    "Diagnostics": "minjerk_cli.model.result",
    "Score": "minjerk_cli.model.score",
    "Violation": "minjerk_cli.model.score",
    "Trajectory": "minjerk_cli.model.trajectory",
    "FolderBusyError": "minjerk_cli.errors",
    "InputError": "minjerk_cli.errors",
    "MinjerkError": "minjerk_cli.errors",
    "NumericalError": "minjerk_cli.errors",
    "OutputError": "minjerk_cli.errors",
    "load_knots": "minjerk_cli.io.knot_file",
    "read_robot_model": "minjerk_cli.io.urdf_dynamics",
    "inverse_dynamics": "minjerk_cli.core.dynamics",
    "plan": "minjerk_cli.api.planner",
    "retime": "minjerk_cli.api.retiming",
    "report": "minjerk_cli.output.report",
    "write": "minjerk_cli.output.writer",
    "Outcome": "minjerk_cli.batch",
    "plan_many": "minjerk_cli.batch",
}

if TYPE_CHECKING:
    from minjerk_cli.api.planner import plan
    from minjerk_cli.api.retiming import retime
    from minjerk_cli.batch import Outcome, plan_many
    from minjerk_cli.core.dynamics import inverse_dynamics
    from minjerk_cli.errors import FolderBusyError, InputError, MinjerkError, NumericalError, OutputError
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.io.urdf_dynamics import read_robot_model
    from minjerk_cli.model.knots import BoundaryState, Knots, KnotStates
    from minjerk_cli.model.limits import JointLimits
    from minjerk_cli.model.result import Diagnostics
    from minjerk_cli.model.robot import RobotModel
    from minjerk_cli.model.score import Certificate, Interval, Score, Violation
    from minjerk_cli.model.torques import TorqueScore
    from minjerk_cli.model.trajectory import Trajectory
    from minjerk_cli.output.report import report
    from minjerk_cli.output.writer import write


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
