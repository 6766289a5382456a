"""The core of ``minjerk sweep``: one plan per value of a numeric config key.

Reproduces the layout of the paper's Table 3 (the effect of the constraint
weight c on joint 1): one row per value with the jerk cost and the RMS and
max knot errors.  No printing, no CLI imports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from minjerk_cli.api.planner import plan
from minjerk_cli.errors import InputError
from minjerk_cli.io.config import SCHEMA, merge, parse_assignment
from minjerk_cli.model.knots import Knots

__all__ = ["MAX_VALUES", "SweepResult", "parse_range", "sweep"]

#: A sweep of more values than this is almost certainly a typo in the step.
MAX_VALUES = 1000


@dataclass(eq=False)
class SweepResult:
    """Figures of every plan of a sweep.

    Attributes
    ----------
    key : str
        The swept ``section.key``.
    values : ndarray, shape (V,)
        The swept values.
    joints : tuple of str
        The joints reported (all, or those chosen with ``--joint``).
    cost : ndarray, shape (V, J)
        Discrete jerk cost [units^2/s^5].
    knot_error_rms, knot_error_max : ndarray, shape (V, J)
        Knot errors [units].
    converged : list of (bool or None), length V
        The solver's ``converged`` flag, where it has one.
    solver_info : list of dict, length V
        Each plan's solver info, for the JSON output.
    """

    key: str
    solver: str
    units: str
    values: np.ndarray
    joints: tuple[str, ...]
    cost: np.ndarray
    knot_error_rms: np.ndarray
    knot_error_max: np.ndarray
    converged: list
    solver_info: list = field(default_factory=list)

    COLUMNS = ("value", "joint", "cost", "knot_error_rms", "knot_error_max", "converged")

    def rows(self) -> list[list[Any]]:
        """Long-form rows, value-major: (value, joint, cost, rms, max, converged)."""
        out = []
        for v, value in enumerate(self.values):
            for j, name in enumerate(self.joints):
                out.append([float(value), name, float(self.cost[v, j]), float(self.knot_error_rms[v, j]),
                            float(self.knot_error_max[v, j]), self.converged[v]])
        return out

    def to_dict(self) -> dict:
        return {
            "key": self.key, "solver": self.solver, "units": self.units,
            "metric": "discrete jerk cost 1/2 sum (S_i/(2h^3))^2 h [units^2/s^5]",
            "rows": [dict(zip(self.COLUMNS, row, strict=True)) for row in self.rows()],
        }


def parse_range(text: str, option: str = "set_range") -> tuple[str, str, np.ndarray]:
    """Parse ``section.key=start:stop:step`` (stop included) or ``section.key=v1,v2,...``.

    ``option`` names the range in messages (the command line passes its ``--set-range``).

    Returns
    -------
    section, key : str
    values : ndarray, shape (V,)

    Raises
    ------
    InputError
        Unknown or non-numeric key, malformed range, empty or huge range.
    """
    section, key, raw = parse_assignment(text, option)
    param = SCHEMA[section][key]
    numeric = param.weights or (isinstance(param.default, (int, float)) and not isinstance(param.default, bool))
    if not numeric:
        raise InputError(f"{option} {section}.{key}: not a numeric key (its default is {param.default!r}); "
                         "only numbers can be swept")
    what = f"{option} {text!r}"
    try:
        if ":" in raw:
            parts = [float(p) for p in raw.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(p) for p in parts) or step == 0 or (stop - start) / step < 0:
                raise InputError(f"{what}: start:stop:step must be finite with step of the sign of stop - start")
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            if count > MAX_VALUES:
                raise InputError(f"{what}: {count} values; at most {MAX_VALUES} (use a larger step)")
            values = start + step * np.arange(count)
            # 0.2:1.4:0.2 should give 1.4, not 1.4000000000000001
            values = np.array([float(f"{v:.12g}") for v in values])
        else:
            values = np.array([float(p) for p in raw.split(",")])
    except InputError:
        raise
    except ValueError:
        raise InputError(f"{what}: expected start:stop:step (stop included) or a comma list, "
                         "e.g. network.constraint_weight=0.2:1.4:0.2") from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise InputError(f"{what}: no finite values")
    return section, key, values


def sweep(
    knots: Knots,
    config: dict,
    section: str,
    key: str,
    values: np.ndarray,
    solver: str = "network",
    joints: list[str] | None = None,
    progress: Callable[..., None] | None = None,
) -> SweepResult:
    """Plan once per value of ``section.key`` and collect the figures.

    Parameters
    ----------
    knots : Knots
    config : dict
        Validated configuration; each value is merged over it (and
        validated like a ``--set``).
    section, key : str
        The swept key.
    values : ndarray, shape (V,)
    solver : str
        A solver name of :data:`minjerk_cli.solvers.REGISTRY`.
    joints : list of str, optional
        Report only these joints (all are planned: the joints are one batch).
    progress : callable, optional
        Called as ``progress(index=v, total=V, value=x)`` before each plan.

    Returns
    -------
    SweepResult
    """
    if joints:
        unknown = [j for j in joints if j not in knots.joints]
        if unknown:
            raise InputError(f"joints: {unknown[0]!r} is not a joint of {knots.source}; "
                             f"its joints are {', '.join(knots.joints)}", keyword="joint")
        cols = [knots.joints.index(j) for j in joints]
    else:
        cols = list(range(knots.n_joints))
    # validate every value before the first (possibly long) plan
    configs = [merge(config, {section: {key: float(v)}}, "set_range") for v in values]
    cost, rms, worst, converged, infos = [], [], [], [], []
    for i, (value, cfg) in enumerate(zip(values, configs, strict=True)):
        if progress is not None:
            progress(index=i, total=len(values), value=float(value))
        result = plan(knots, solver, config=cfg)
        s = result.score
        cost.append(s.cost[cols])
        rms.append(s.knot_error_rms[cols])
        worst.append(s.knot_error_max[cols])
        converged.append(result.diagnostics.converged)
        infos.append(result.result.info)
    return SweepResult(
        key=f"{section}.{key}", solver=solver, units=knots.units, values=np.asarray(values, dtype=float),
        joints=tuple(knots.joints[c] for c in cols), cost=np.array(cost), knot_error_rms=np.array(rms),
        knot_error_max=np.array(worst), converged=converged, solver_info=infos,
    )
