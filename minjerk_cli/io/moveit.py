"""MoveIt ``joint_limits.yaml``: velocity, acceleration, jerk and position limits, in SI units.

A value counts only when its ``has_*_limits`` flag is true, as in MoveIt;
ros2_control's effort, deceleration and soft-limit keys are accepted and
ignored by a kinematic plan.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from minjerk_cli.errors import InputError
from minjerk_cli.io.files import read_text
from minjerk_cli.io.yaml import load
from minjerk_cli.messages import brief
from minjerk_cli.model.limits import DescribedJoint
from minjerk_cli.model.validate import number

__all__ = ["read_joint_limits"]

#: flag -> the values it enables; a value counts only when its flag is true
_MOVEIT_FLAGS = {
    "has_position_limits": ("min_position", "max_position"),
    "has_velocity_limits": ("max_velocity",),
    "has_acceleration_limits": ("max_acceleration",),
    "has_jerk_limits": ("max_jerk",),
}

#: keys MoveIt and ros2_control also use that a kinematic plan has no use for
_MOVEIT_IGNORED = (
    "has_effort_limits", "max_effort", "has_deceleration_limits", "max_deceleration",
    "angle_wraparound", "has_soft_limits", "k_position", "k_velocity",
    "soft_lower_limit", "soft_upper_limit",
)
_MOVEIT_KEYS = tuple(_MOVEIT_FLAGS) + tuple(v for vs in _MOVEIT_FLAGS.values() for v in vs) + _MOVEIT_IGNORED


def _moveit_joint(name: str, spec: Any, source: str) -> DescribedJoint:
    base = f"joint_limits.{name}"
    if spec is None:
        raise InputError.at(source, base, "is empty; give its has_*_limits flags and values, or leave the joint out")
    if not isinstance(spec, dict):
        raise InputError.at(source, base, f"expected a mapping of has_*_limits flags and values, got {brief(spec)}")
    unknown = [k for k in spec if k not in _MOVEIT_KEYS]
    if unknown:
        raise InputError.at(source, f"{base}.{unknown[0]}",
                            f"unknown key; known: {', '.join(_MOVEIT_KEYS[:9])} (and ros2_control's effort, "
                            "deceleration and soft-limit keys, which are ignored)")
    found: dict[str, float] = {}
    for flag, keys in _MOVEIT_FLAGS.items():
        raw = spec.get(flag, False)
        if not isinstance(raw, bool):
            raise InputError.at(source, f"{base}.{flag}", f"expected true or false, got {brief(raw)}")
        if not raw:
            continue  # MoveIt ignores a value whose flag is false; so do we
        for key in keys:
            if key not in spec:
                raise InputError.at(source, f"{base}.{key}", f"missing: {flag} is true but {key} is not given")
            found[key] = number(spec[key], source, f"{base}.{key}")
    position = None
    if "min_position" in found:
        lo, hi = found["min_position"], found["max_position"]
        if lo > hi:
            raise InputError.at(source, f"{base}.min_position", f"{lo:g} is above max_position {hi:g}")
        position = (lo, hi)
    for key in ("max_velocity", "max_acceleration", "max_jerk"):
        if key in found and found[key] <= 0:
            flag = key.replace("max_", "has_") + "_limits"
            raise InputError.at(source, f"{base}.{key}",
                                f"must be positive, got {found[key]:g}; for no limit set {flag}: false")
    return DescribedJoint(name=name, kind="unknown", position=position, velocity=found.get("max_velocity"),
                          acceleration=found.get("max_acceleration"), jerk=found.get("max_jerk"))


def read_joint_limits(path: str | Path) -> dict[str, DescribedJoint]:
    """Joint limits from a MoveIt ``joint_limits.yaml``.

    Parameters
    ----------
    path : str or Path
        ``joint_limits: {NAME: {has_velocity_limits: true, max_velocity: ...}}``
        in SI units; other top-level keys (``default_velocity_scaling_factor``,
        ...) are ignored.

    Returns
    -------
    dict of str -> DescribedJoint
        Every joint by name with ``kind="unknown"`` (the file does not say);
        a value is set only when its ``has_*_limits`` flag is true.

    Raises
    ------
    InputError
        Invalid YAML, no ``joint_limits`` mapping, an unknown key, a flag that
        is not true/false, a flagged value that is missing or not a positive
        number, or ``min_position > max_position``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "joint_limits.yaml"
    >>> _ = path.write_text(
    ...     "default_velocity_scaling_factor: 0.1\\n"
    ...     "joint_limits:\\n"
    ...     "  j1: {has_velocity_limits: true, max_velocity: 0.35,\\n"
    ...     "       has_acceleration_limits: false, max_acceleration: 0}\\n")
    >>> j1 = read_joint_limits(path)["j1"]
    >>> j1.velocity, j1.acceleration
    (0.35, None)
    """
    path = Path(path)
    source = str(path)
    doc = load(read_text(path, "a file"), source)
    if not isinstance(doc, dict) or "joint_limits" not in doc:
        raise InputError(f"{source}: expected a MoveIt joint_limits.yaml: a mapping with a joint_limits key")
    table = doc["joint_limits"]
    if not isinstance(table, dict):
        raise InputError.at(source, "joint_limits", f"expected a mapping from joint name to limits, got {brief(table)}")
    bad = [name for name in table if not isinstance(name, str) or not name.strip()]
    if bad:
        raise InputError.at(source, "joint_limits", f"{brief(bad[0])} is not a joint name")
    return {name: _moveit_joint(name, spec, source) for name, spec in table.items()}
