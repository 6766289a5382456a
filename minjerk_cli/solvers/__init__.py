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

__all__ = ["REGISTRY", "get_solver", "methods_with"]

#: name -> module defining ``SOLVER``; the order is the order shown to users.
REGISTRY: dict[str, str] = {
    "quintic": "minjerk_cli.solvers.quintic",
    "exact": "minjerk_cli.solvers.exact",
    "network": "minjerk_cli.solvers.network",
    "trig": "minjerk_cli.solvers.trig",
    "tolerance": "minjerk_cli.solvers.tolerance",
    "soft": "minjerk_cli.solvers.soft",
}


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
    try:
        module = REGISTRY[name]
    except (KeyError, TypeError):
        raise InputError(f"method: unknown method {name!r}; available: {', '.join(REGISTRY)}",
                         keyword="method") from None
    return import_module(module).SOLVER


def methods_with(capability: str) -> list[str]:
    """Names of the methods declaring ``capability`` (a field of Capabilities).

    Examples
    --------
    >>> methods_with("continuous")
    ['quintic', 'trig']
    """
    return [name for name in REGISTRY if getattr(get_solver(name).capabilities, capability)]
