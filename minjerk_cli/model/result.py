"""What a method returns, as data: its samples, its continuous form, its diagnostics.

Every solver in :mod:`minjerk_cli.solvers` returns a :class:`Result`; a
method with a continuous form (the splines) attaches one that satisfies the
:class:`Continuous` protocol, so scoring, resampling and ``traj(t)`` work the
same for all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from minjerk_cli.model.problem import Problem

__all__ = ["Continuous", "Diagnostics", "Result"]


class Continuous(Protocol):
    """A trajectory defined at every time (splines).

    ``rep(t, nu)`` returns the ``nu``-th time derivative at times ``t``
    [s], shape (len(t), K), in units/s^nu; ``rep.breakpoints`` are the times
    where the pieces meet (the knot times), so integrals can be split there.
    """

    breakpoints: np.ndarray

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray: ...


@dataclass(eq=False)
class Diagnostics:
    """What a solver says about its own run.

    Attributes
    ----------
    method : str
        How the solve was done, in words.
    converged : bool or None
        For iterative methods; ``None`` for direct ones (always exact).
    reason : str or None
        Why an iterative method stopped short.
    constraint_residual : float or None
        Largest deviation of a constrained sample before it was snapped [units].
    knots_on_bound : list
        Interior knots on a tolerance-band edge (:class:`~minjerk_cli.core.bounded.BoundKnot`).
    network_time : float or None
        Network time at the end of the first run (the network).
    steps : int or None
        Integrator steps of the first run.
    restarts : int
        Annealing restarts run after the first.
    distance_to_optimum : ndarray or None, shape (K,)
        Largest ``|theta - theta*|`` per column against the exact fixed point [units].
    converged_columns : ndarray of bool or None, shape (K,)
        Per column, for iterative methods.
    details : dict
        Further JSON-ready, method-specific figures (the report's ``solver_info``).
    """

    method: str
    converged: bool | None = None
    reason: str | None = None
    constraint_residual: float | None = None
    knots_on_bound: list = field(default_factory=list)
    network_time: float | None = None
    steps: int | None = None
    restarts: int = 0
    distance_to_optimum: np.ndarray | None = None
    converged_columns: np.ndarray | None = None
    details: dict[str, Any] = field(default_factory=dict)

    def take(self, columns: np.ndarray, total: int) -> Diagnostics:
        """The diagnostics of some columns (one table of a batch of ``total`` columns), renumbered from 0."""
        cols = np.asarray(columns)
        first, chosen = int(cols[0]), set(cols.tolist())

        def pick(value: Any) -> Any:
            if isinstance(value, list) and len(value) == total:
                return [value[c] for c in cols]
            if isinstance(value, dict):
                return {k: pick(v) for k, v in value.items()}
            return value

        conv_cols = None if self.converged_columns is None else np.asarray(self.converged_columns)[cols]
        return replace(
            self,
            converged=self.converged if conv_cols is None else bool(conv_cols.all()),
            knots_on_bound=[replace(b, column=b.column - first) for b in self.knots_on_bound if b.column in chosen],
            distance_to_optimum=None if self.distance_to_optimum is None else self.distance_to_optimum[cols],
            converged_columns=conv_cols,
            details=pick(dict(self.details)),
        )

    def to_dict(self, columns: tuple[str, ...]) -> dict[str, Any]:
        """JSON-ready form (the report's ``solver_info``); ``columns`` names the columns."""
        out: dict[str, Any] = {"method": self.method}
        if self.converged is not None:
            out["converged"] = bool(self.converged)
        if self.reason is not None:
            out["reason"] = self.reason
        if self.constraint_residual is not None:
            out["constraint_residual_max"] = float(self.constraint_residual)
        if self.network_time is not None:
            out["network_time"] = float(self.network_time)
        if self.steps is not None:
            out["steps"] = int(self.steps)
        if self.distance_to_optimum is not None:
            out["distance_to_optimum"] = [float(v) for v in self.distance_to_optimum]
        out.update(self.details)
        if self.knots_on_bound or "tolerance_max" in self.details:
            out["knots_on_bound"] = [
                {"joint": columns[b.column], "knot": b.knot, "time": b.time, "side": b.side,
                 "value": b.value, "offset": b.offset} for b in self.knots_on_bound]
            out["knots_on_bound_count"] = len(self.knots_on_bound)
        return out


@dataclass(eq=False)
class Result:
    """What a solver returns.

    Attributes
    ----------
    solver : str
        The registry name of the method.
    problem : Problem
        The problem it solved (grid, knots, constraints).
    samples : ndarray, shape (N+1, K)
        The trajectory on the ``h`` grid [units]; never contains NaN.
    diagnostics : Diagnostics
    continuous : Continuous or None
        The method's continuous form, where it has one.
    traces : dict of str -> ndarray
        Larger diagnostics kept out of the JSON (e.g. the network energy).
    knot_targets : ndarray, shape (L, K), or None
        Where the method put the knots when it may move them (tolerance
        bands, soft knots); ``None`` means the knot table's values.
    """

    solver: str
    problem: Problem
    samples: np.ndarray
    diagnostics: Diagnostics
    continuous: Continuous | None = None
    traces: dict[str, np.ndarray] = field(default_factory=dict)
    knot_targets: np.ndarray | None = None

    @property
    def info(self) -> dict[str, Any]:
        """The JSON-ready solver information (typed fields and details merged)."""
        return self.diagnostics.to_dict(self.problem.column_names)
