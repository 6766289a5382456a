"""Interchangeable methods behind one protocol (:class:`~minjerk_cli.solvers.base.SolverSpec`).

Every method lives in its own module, which defines ``SOLVER``: its name, a
summary, the capabilities it declares and ``solve(problem, config)``.  The
registry maps a name to its module and imports it only when the method is
used, so ``minjerk --help`` stays cheap.  Which methods can do what is read
from their declared capabilities, never from lists kept elsewhere.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

from minjerk_cli.errors import InputError

if TYPE_CHECKING:
    from minjerk_cli.solvers.base import SolverSpec

__all__ = ["REGISTRY", "get_solver", "methods_with", "require"]

#: name -> module defining ``SOLVER``; the order is the order shown to users.
REGISTRY: dict[str, str] = {
    "quintic": "minjerk_cli.solvers.quintic",
    "exact": "minjerk_cli.solvers.exact",
    "network": "minjerk_cli.solvers.network",
    "trig": "minjerk_cli.solvers.trig",
    "tolerance": "minjerk_cli.solvers.tolerance",
    "soft": "minjerk_cli.solvers.soft",
    "torque-change": "minjerk_cli.solvers.torque_change",
}


#: The methods imported so far, by name (a plan asks for its method several times).
_LOADED: dict[str, SolverSpec] = {}
#: The methods declaring each capability asked about so far (the registry does not change at run time).
_HAVING: dict[str, tuple[str, ...]] = {}


def get_solver(name: str) -> SolverSpec:
    """The method registered under ``name``.

    Raises
    ------
    InputError
        For an unknown name, listing the known ones.

    Examples
    --------
    >>> get_solver("quintic").capabilities.continuous
    True
    """
    spec = _LOADED.get(name) if isinstance(name, str) else None
    if spec is not None:
        return spec
    try:
        module = REGISTRY[name]
    except (KeyError, TypeError):
        raise InputError(f"method: unknown method {name!r}; available: {', '.join(REGISTRY)}",
                         keyword="method") from None
    spec = _LOADED[name] = import_module(module).SOLVER
    return spec


def methods_with(capability: str) -> list[str]:
    """Names of the methods declaring ``capability`` (a field of Capabilities).

    Examples
    --------
    >>> methods_with("continuous")
    ['quintic', 'trig', 'torque-change']
    """
    known = _HAVING.get(capability)
    if known is None:
        known = _HAVING[capability] = tuple(name for name in REGISTRY if getattr(get_solver(name).capabilities, capability))
    return list(known)


#: What a method lacking a capability cannot do, for the one message every caller raises.
_LACKS = {
    "tolerance_bands": ("knot_tolerance", "does not use tolerance bands; methods that do"),
    "boundary_states": ("method", "plans only rest-to-rest motions; methods that honour start and end states"),
    "continuous": ("method", "has no continuous form; methods with one"),
    "keeps_limits": ("limits", "does not keep the joint limits (it plans, then reports them); methods that do"),
    "waypoint_states": ("method", "does not meet velocities or accelerations given at interior knots; methods that do"),
}


def require(name: str, capability: str, where: str = "") -> SolverSpec:
    """The method ``name``, refused with one line when it lacks ``capability``.

    ``where`` starts the message (default: the argument concerned, e.g. ``knot_tolerance``).

    Raises
    ------
    InputError
        Naming the argument, the method and the methods that have the capability.

    Examples
    --------
    >>> require("exact", "tolerance_bands")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: knot_tolerance: the exact method does not use tolerance bands; methods that do: quintic, tolerance
    """
    spec = get_solver(name)
    if not getattr(spec.capabilities, capability):
        keyword, lacks = _LACKS[capability]
        raise InputError(f"{where or keyword}: the {name} method {lacks}: {', '.join(methods_with(capability))}",
                         keyword=keyword)
    return spec
