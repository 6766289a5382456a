"""The solver protocol: what every method declares, takes and returns.

A method is a :class:`SolverSpec`: its name, a one-line summary, the
:class:`Capabilities` it supports and its ``solve`` function.  The registry
(:mod:`minjerk_cli.solvers`) reads the capabilities; nothing else keeps lists
of which method can do what.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

from minjerk_cli.model.problem import Problem
from minjerk_cli.model.result import Result

__all__ = ["Capabilities", "SolverSpec"]


@dataclass(frozen=True)
class Capabilities:
    """What a method supports.

    Attributes
    ----------
    tolerance_bands : bool
        Uses the knot table's tolerance bands (moves knots inside them).
    continuous : bool
        Has a continuous form: exact derivatives at any time, any output rate.
    boundary_states : bool
        Honours non-rest start and end velocity and acceleration.
    progress : bool
        Reports progress during long runs (takes a ``progress`` callback).
    discrete : bool
        Solves the paper's discrete problem on the ``h`` grid (Eq. 20).
    waypoint_states : bool
        Meets velocities and accelerations given at interior knots.
    keeps_limits : bool
        Plans within the joint limits for all t (``limits.mode`` keep), not only reports them.
    """

    tolerance_bands: bool = False
    continuous: bool = False
    boundary_states: bool = False
    progress: bool = False
    discrete: bool = False
    waypoint_states: bool = False
    keeps_limits: bool = False

    def names(self) -> list[str]:
        """The capabilities that are on, by field name."""
        return [f.name for f in fields(self) if getattr(self, f.name)]


@dataclass(frozen=True)
class SolverSpec:
    """One registered method.

    Attributes
    ----------
    name : str
    summary : str
        One line for tables and help.
    capabilities : Capabilities
    solve : callable
        ``solve(problem, config) -> Result``, plus ``progress=`` when
        ``capabilities.progress``.
    """

    name: str
    summary: str
    capabilities: Capabilities
    solve: Callable[..., Result]

    def __call__(self, problem: Problem, config: dict, *, progress: Callable | None = None) -> Result:
        """Run the method (``progress`` is passed only to methods that report it)."""
        if self.capabilities.progress:
            return self.solve(problem, config, progress=progress)
        return self.solve(problem, config)
