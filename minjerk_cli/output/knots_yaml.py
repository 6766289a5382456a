"""A knot table written back in the documented YAML schema (after a fit or a retime).

Values and times are written with 17 significant digits, so loading the text
back gives the same table.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.model.knots import Knots
from minjerk_cli.model.limits import LIMIT_KEYS
from minjerk_cli.model.robot import RobotModel

__all__ = ["knots_yaml"]


def knots_yaml(table: Knots) -> str:
    """The table in the documented YAML schema (explicit times), e.g. after ``--fit-duration``.

    Values and times are written with 17 significant digits, so loading the
    text back gives the same table.
    """
    import yaml  # PyYAML's emitter loads only when a table is written

    doc: dict[str, Any] = {
        "name": table.name, "units": table.units, "joints": list(table.joints),
        "sample_period": table.sample_period, "times": [float(t) for t in table.times],
        "knots": [[float(v) for v in row] for row in table.values],
    }
    if table.tolerance is not None:
        doc["tolerance"] = [[float(v) for v in row] for row in table.tolerance]
    for end in ("start", "end"):
        state = getattr(table, end)
        if not state.at_rest:
            doc[end] = {"velocity": [float(v) for v in state.velocity],
                        "acceleration": [float(v) for v in state.acceleration]}
    lim = table.limits
    if lim is not None and lim.any():
        entry: dict[str, Any] = {}
        for j, name in enumerate(table.joints):
            spec: dict[str, Any] = {}
            if np.isfinite(lim.position_min[j]) or np.isfinite(lim.position_max[j]):
                spec["position"] = [float(lim.position_min[j]), float(lim.position_max[j])]
            for key in LIMIT_KEYS[1:]:
                value = getattr(lim, key)[j]
                if np.isfinite(value):
                    spec[key] = float(value)
            if spec:
                entry[name] = spec
        doc["limits"] = entry
    if table.robot is not None and Path(table.robot.source).is_file():
        doc.update(_robot_entries(table.robot))
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def _robot_entries(robot: RobotModel) -> dict[str, Any]:
    """``urdf:`` (absolute: the table is read from the output folder) and the ``dynamics:`` the model was given.

    A model not read from a URDF file (built by hand) has nothing to name, and is not written.
    """
    dynamics: dict[str, Any] = {"gravity": [float(g) for g in robot.gravity]}
    if np.any(robot.armature):
        dynamics["armature"] = {name: float(a) for name, a in zip(robot.joints, robot.armature, strict=True) if a}
    if robot.payload is not None:
        dynamics["payload"] = {"mass": float(robot.payload.mass), "com": [float(c) for c in robot.payload.com]}
    return {"urdf": str(Path(robot.source).resolve()), "dynamics": dynamics}
