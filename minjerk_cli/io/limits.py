"""A knot table's limits completed from its robot description (URDF, MoveIt), in its own units.

Precedence, quantity by quantity: the knot file's own limits, then MoveIt's
``joint_limits.yaml``, then the URDF — the order in which MoveIt itself
applies them.  Described SI limits are converted to the table's units.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.moveit import read_joint_limits
from minjerk_cli.io.units import ANGULAR_KINDS, LINEAR_KINDS, from_si, unit_of
from minjerk_cli.io.urdf import read_urdf
from minjerk_cli.messages import brief, names_list
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.limits import LIMIT_KEYS, DescribedJoint, JointLimits

__all__ = ["merge_limits", "with_robot_limits"]

_OWN = "knot file"


def _check_covers(joints: tuple[str, ...], described: dict, source: str) -> None:
    if any(j in described for j in joints):
        return
    lowered = {n.lower() for n in described}
    hint = " (joint names are case-sensitive)" if any(j.lower() in lowered for j in joints) else ""
    raise InputError(f"{source}: names none of the knot table's joints{hint}: the table has "
                     f"{names_list(joints)}; the file has {names_list(list(described))}")


def _check_kind(joint: str, kind: str, units: str, source: str) -> None:
    known = unit_of(units)
    if known is None:
        return  # units given only through --ros-scale: nothing to compare
    if kind in LINEAR_KINDS and known[2] == "angle":
        raise InputError.at(source, f"joint {joint}",
                            f"is {kind} (a length) but the knot table's units are {brief(units)} (an angle); "
                            "use m or mm, or plan this joint in its own table")
    if kind in ANGULAR_KINDS and known[2] == "length":
        raise InputError.at(source, f"joint {joint}",
                            f"is {kind} (an angle) but the knot table's units are {brief(units)} (a length); "
                            "use deg or rad, or plan this joint in its own table")


def merge_limits(joints: tuple[str, ...], units: str, own: JointLimits | None,
                 urdf: dict[str, DescribedJoint] | None, moveit: dict[str, DescribedJoint] | None, *,
                 urdf_source: str = "", moveit_source: str = "", ros_scale: float | None = None,
                 ) -> tuple[JointLimits | None, dict[str, dict[str, str]]]:
    """A knot table's limits completed from the robot description.

    Precedence, quantity by quantity (position range, velocity, acceleration,
    jerk): the knot file's own limits, then MoveIt's ``joint_limits.yaml``,
    then the URDF, the order in which MoveIt itself applies them.

    Parameters
    ----------
    joints : tuple of str
        The table's joint names.
    units : str
        The table's units; described SI limits are converted with
        :func:`from_si`.
    own : JointLimits or None
        The knot file's limits [table units].
    urdf, moveit : dict of str -> DescribedJoint, or None
        From :func:`read_urdf` and :func:`read_joint_limits`.  A table joint
        missing from a description is fine.
    urdf_source, moveit_source : str
        The files' paths, recorded in ``sources`` and error messages.
    ros_scale : float, optional
        Table units -> SI factor for units :func:`from_si` does not know.

    Returns
    -------
    limits : JointLimits or None
        Merged limits [table units]; ``None`` when no limit is set at all.
    sources : dict
        ``{joint: {quantity: "knot file" | urdf_source | moveit_source}}``
        for every table joint and every quantity that has a limit.

    Raises
    ------
    InputError
        A description that names none of the table's joints, a prismatic
        joint in angular units (or a revolute one in length units), or units
        with no known SI factor.

    Examples
    --------
    >>> urdf = {"j1": DescribedJoint("j1", "revolute", position=(-3.2, 3.2), velocity=0.35)}
    >>> moveit = {"j1": DescribedJoint("j1", "unknown", acceleration=1.0)}
    >>> limits, sources = merge_limits(("j1",), "deg", None, urdf, moveit,
    ...                                urdf_source="arm.urdf", moveit_source="joint_limits.yaml")
    >>> round(float(limits.velocity[0]), 4), round(float(limits.acceleration[0]), 3)
    (20.0535, 57.296)
    >>> sources["j1"]["velocity"], sources["j1"]["acceleration"]
    ('arm.urdf', 'joint_limits.yaml')
    """
    joints = tuple(joints)
    if own is not None and any(np.shape(getattr(own, f)) != (len(joints),) for f in
                               ("position_min", "position_max", "velocity", "acceleration", "jerk")):
        raise InputError(f"limits: the table's own limits must have one entry per joint ({len(joints)})",
                         keyword="limits")
    merged = _Merged(joints)
    # lowest precedence first, so each later source overwrites what it sets
    described = [(d, label) for d, label in ((urdf, urdf_source or "URDF"), (moveit, moveit_source or "joint_limits.yaml"))
                 if d is not None]
    if described:
        merged.described(described, _check_described(joints, units, described, ros_scale))
    if own is not None:
        merged.own(own)
    return merged.result()


def _check_described(joints: tuple[str, ...], units: str, described: list, ros_scale: float | None) -> float:
    """Refuse descriptions that name none of the joints or a joint of the wrong kind; the SI factor."""
    for desc, label in described:
        _check_covers(joints, desc, label)
    for name in joints:
        for desc, label in described:
            if name in desc:
                _check_kind(name, desc[name].kind, units, label)
    return from_si(units, ros_scale=ros_scale, source=described[0][1])


def _converted(value: float, si: float, label: str, joint: str, quantity: str) -> float:
    """A described limit in the table's units, refused where the conversion leaves double precision."""
    if not np.isfinite(value):
        raise InputError.at(label, f"joint {joint}", f"{quantity} limit {si:g} (SI) is beyond double precision in "
                                                     "the knot table's units; give a limit of a physical size")
    return value


class _Merged:
    """Limits and their sources being merged, one source after another, a later one overriding."""

    def __init__(self, joints: tuple[str, ...]):
        n = len(joints)
        self.joints = joints
        self.pmin, self.pmax = np.full(n, -np.inf), np.full(n, np.inf)
        self.mags = {q: np.full(n, np.inf) for q in LIMIT_KEYS[1:]}
        self.sources: dict[str, dict[str, str]] = {j: {} for j in joints}

    def described(self, described: list, scale: float) -> None:
        for desc, label in described:
            for j, name in enumerate(self.joints):
                entry = desc.get(name)
                if entry is None:
                    continue
                if entry.position is not None:
                    lo, hi = (_converted(v * scale, v, label, name, "position") for v in entry.position)
                    self.pmin[j], self.pmax[j] = lo, hi
                    self.sources[name]["position"] = label
                for q in self.mags:
                    if getattr(entry, q) is not None:
                        self.mags[q][j] = _converted(getattr(entry, q) * scale, getattr(entry, q), label, name, q)
                        self.sources[name][q] = label

    def own(self, own: JointLimits) -> None:
        for j, name in enumerate(self.joints):
            # a position range is one quantity: the file's pair replaces the description's
            if np.isfinite(own.position_min[j]) or np.isfinite(own.position_max[j]):
                self.pmin[j], self.pmax[j] = own.position_min[j], own.position_max[j]
                self.sources[name]["position"] = _OWN
            for q in self.mags:
                value = getattr(own, q)[j]
                if np.isfinite(value):
                    self.mags[q][j] = value
                    self.sources[name][q] = _OWN

    def result(self) -> tuple[JointLimits | None, dict[str, dict[str, str]]]:
        # report in a fixed order whatever the precedence pass did
        sources = {name: {q: s[q] for q in LIMIT_KEYS if q in s} for name, s in self.sources.items()}
        merged = JointLimits(self.pmin, self.pmax, self.mags["velocity"], self.mags["acceleration"], self.mags["jerk"])
        return (merged if merged.any() else None), sources


def with_robot_limits(table: Knots, *, urdf: str | Path | None = None, joint_limits: str | Path | None = None,
                      ros_scale: float | None = None) -> Knots:
    """The table's limits completed from a URDF and/or a MoveIt ``joint_limits.yaml``.

    Limits in the knot file win, field by field; then MoveIt's, then the
    URDF's, converted to the table's units.  A joint missing from a
    description is fine; a description naming none of the table's joints is
    refused.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> k = with_robot_limits(mj.load_knots("sample_knots/puma560.yaml"), urdf="sample_knots/puma560.urdf")
    >>> round(float(k.limits.velocity[0]), 4), k.limit_sources["j1"]["velocity"]
    (20.0535, 'sample_knots/puma560.urdf')
    """
    if urdf is None and joint_limits is None:
        return table
    described_urdf = read_urdf(urdf) if urdf is not None else None
    described_moveit = read_joint_limits(joint_limits) if joint_limits is not None else None
    limits, sources = merge_limits(table.joints, table.units, table.limits, described_urdf, described_moveit,
                                   urdf_source=str(urdf or ""), moveit_source=str(joint_limits or ""),
                                   ros_scale=ros_scale)
    bare = [name for name in table.joints if not sources.get(name)]
    notes = table.notes
    if bare:
        named = " and ".join(str(p) for p in (urdf, joint_limits) if p is not None)
        notes += (f"{named}: no limits for joint{'s' if len(bare) > 1 else ''} {names_list(bare)} "
                  "(not described there); those joints are planned without limits",)
    return replace(table, limits=limits, limit_sources=sources, notes=notes)
