"""Read the robot stack's formats: URDF limits, MoveIt joint limits, ROS trajectories.

A knot table lives in its own units (``deg``, ``mm``, ...) while the robot
description and the ROS messages speak SI (rad, m, s).  This module reads

* joint limits from a URDF (``<joint><limit .../></joint>``) and from a
  MoveIt ``joint_limits.yaml``, as :class:`DescribedJoint` in SI units;
* a ``trajectory_msgs/JointTrajectory`` as ``ros2 topic echo`` prints it,
  as a :class:`RosTrajectory` of knots;

and merges described limits into a knot table's :class:`JointLimits` in the
table's units.  Everything is a pure function returning typed data; every
problem raises :class:`~minjerk_cli.errors.InputError` with a one-line
message naming the file, the field and the value.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.knots import JointLimits, read_text

__all__ = [
    "DescribedJoint",
    "RosTrajectory",
    "from_si",
    "is_joint_trajectory",
    "merge_limits",
    "read_joint_limits",
    "read_joint_trajectory",
    "read_urdf",
    "si_scale",
]

# ---------------------------------------------------------------------------
# units

#: spelling -> (canonical unit, factor to SI, what it measures)
_UNITS = {
    **dict.fromkeys(("deg", "degree", "degrees"), ("deg", math.pi / 180.0, "angle")),
    **dict.fromkeys(("rad", "radian", "radians"), ("rad", 1.0, "angle")),
    **dict.fromkeys(("m", "meter", "meters", "metre", "metres"), ("m", 1.0, "length")),
    **dict.fromkeys(("mm", "millimeter", "millimeters", "millimetre", "millimetres"), ("mm", 1e-3, "length")),
}
_ACCEPTED_UNITS = "deg, degree(s), rad, radian(s), m, meter(s), metre(s), mm"
#: the joint kinds whose position is an angle, and those whose position is a length
_ANGULAR_KINDS = ("revolute", "continuous")
_LINEAR_KINDS = ("prismatic",)


def _unit(units: str) -> tuple[str, float, str] | None:
    return _UNITS.get(str(units).strip().lower())


def _check_ros_scale(ros_scale: float, source: str) -> float:
    try:
        factor = float(ros_scale)
    except (TypeError, ValueError):
        raise InputError.at(source, "ros_scale", f"expected a number, got {ros_scale!r}", keyword="ros_scale") from None
    if isinstance(ros_scale, bool) or not math.isfinite(factor) or factor <= 0:
        raise InputError.at(source, "ros_scale", f"must be a positive finite factor, got {ros_scale!r}", keyword="ros_scale")
    return factor


def _unknown_units(units: str, source: str, direction: str) -> InputError:
    return InputError.at(
        source, "units",
        f"{units!r} has no known {direction}; accepted: {_ACCEPTED_UNITS}; for other units give "
        "ros_scale, the factor from the table's units to ROS SI units",
        keyword="ros_scale",
    )


def si_scale(units: str, *, ros_scale: float | None = None, source: str = "") -> float:
    """Factor from a knot table's units to ROS SI units (rad or m).

    Parameters
    ----------
    units : str
        The table's unit label; case and surrounding spaces are ignored.
    ros_scale : float, optional
        An explicit factor (positive, finite) used whatever the units are,
        for tables in units this module does not know.
    source : str
        File named in error messages.

    Returns
    -------
    float
        ``value_SI = value_table * factor``.

    Raises
    ------
    InputError
        Unknown (or empty) units without ``ros_scale``, or a bad ``ros_scale``.

    Examples
    --------
    >>> import math
    >>> si_scale("Degrees") == math.pi / 180
    True
    >>> si_scale("mm")
    0.001
    >>> si_scale("counts", ros_scale=2.5e-4)
    0.00025
    """
    if ros_scale is not None:
        return _check_ros_scale(ros_scale, source)
    known = _unit(units)
    if known is None:
        raise _unknown_units(units, source, "factor to SI")
    return known[1]


def from_si(units: str, *, ros_scale: float | None = None, source: str = "") -> float:
    """Factor from SI values (rad, rad/s, m, m/s, ...) to a knot table's units.

    The inverse of :func:`si_scale`: ``value_table = value_SI * factor``.
    Time stays in seconds, so the same factor converts positions and every
    derivative.

    Parameters
    ----------
    units : str
        The table's unit label (see :func:`si_scale`).
    ros_scale : float, optional
        Table units -> SI factor for units this module does not know.
    source : str
        File named in error messages.

    Returns
    -------
    float

    Raises
    ------
    InputError
        Unknown units without ``ros_scale``.

    Examples
    --------
    >>> round(0.35 * from_si("deg"), 4)
    20.0535
    >>> from_si("mm")
    1000.0
    >>> from_si("rad")
    1.0
    """
    if ros_scale is not None:
        return 1.0 / _check_ros_scale(ros_scale, source)
    known = _unit(units)
    if known is None:
        raise _unknown_units(units, source, "factor from SI")
    # exact for the common cases: 180/pi rather than 1/(pi/180)
    return {"deg": 180.0 / math.pi, "mm": 1000.0}.get(known[0], 1.0)


# ---------------------------------------------------------------------------
# shared helpers


@dataclass(frozen=True)
class DescribedJoint:
    """One joint's limits as a robot description gives them, in SI units.

    Attributes
    ----------
    name : str
        Joint name, exactly as in the file.
    kind : str
        ``"revolute"``, ``"prismatic"``, ``"continuous"`` (also ``"fixed"``,
        ``"floating"``, ``"planar"`` from a URDF); ``"unknown"`` when the
        file does not say (MoveIt's ``joint_limits.yaml``).
    position : tuple of float or None
        ``(lower, upper)`` [rad or m]; ``None`` when unlimited.
    velocity, acceleration, jerk : float or None
        Largest magnitude [rad/s^k or m/s^k]; ``None`` when not given.
    """

    name: str
    kind: str
    position: tuple[float, float] | None = None
    velocity: float | None = None
    acceleration: float | None = None
    jerk: float | None = None


def _number(value: Any, source: str, where: str) -> float:
    """One finite float; numeric strings count, since PyYAML reads ``1e3`` as text."""
    if isinstance(value, bool) or value is None:
        raise InputError.at(source, where, f"expected a number, got {value!r}")
    if isinstance(value, str):
        try:
            number = float(value.strip())
        except ValueError:
            raise InputError.at(source, where, f"expected a number, got {value!r}") from None
    elif isinstance(value, (int, float, np.integer, np.floating)):
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
    else:
        raise InputError.at(source, where, f"expected a number, got {value!r}")
    if not math.isfinite(number):
        raise InputError.at(source, where, f"expected a finite number, got {value!r}")
    return number


def _names_list(names: list[str] | tuple[str, ...], limit: int = 8) -> str:
    """At most ``limit`` names, so a 100-joint description stays a one-line message."""
    names = list(names)
    shown = ", ".join(names[:limit]) or "(none)"
    return shown + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")


# ---------------------------------------------------------------------------
# URDF

_URDF_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_XACRO_NS = "{http://www.ros.org/wiki/xacro}"
# entity declarations only appear inside a DOCTYPE; refusing both keeps
# entity-expansion bombs out whatever the XML parser would do with them
_DTD = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


def _urdf_limit(node: ET.Element, name: str, kind: str, source: str) -> DescribedJoint:
    limit = node.find("limit")
    if limit is None:
        return DescribedJoint(name=name, kind=kind)

    def attr(key: str) -> float | None:
        raw = limit.get(key)
        if raw is None:
            return None
        return _number(raw, source, f"joint {name}: limit.{key}")

    lower, upper, velocity = attr("lower"), attr("upper"), attr("velocity")
    effort = attr("effort")  # validated, not used: the plan is kinematic
    for key, value in (("velocity", velocity), ("effort", effort)):
        if value is not None and value < 0:
            raise InputError.at(source, f"joint {name}: limit.{key}", f"must be >= 0, got {value:g}")
    position = None
    if kind in ("revolute", "prismatic"):
        # the URDF spec defaults a missing bound to 0, and ros_control enforces it so
        lo = 0.0 if lower is None else lower
        hi = 0.0 if upper is None else upper
        if lo > hi:
            raise InputError.at(source, f"joint {name}: limit.lower", f"{lo:g} is above limit.upper {hi:g}")
        position = (lo, hi)
    # velocity="0" is the usual "unspecified" in hand-written URDFs; as a
    # real limit it would forbid any motion
    return DescribedJoint(name=name, kind=kind, position=position,
                          velocity=velocity if velocity else None)


def read_urdf(path: str | Path) -> dict[str, DescribedJoint]:
    """Joint limits from a URDF file.

    Only ``<joint name type>`` elements directly under ``<robot>`` and their
    ``<limit lower upper velocity effort/>`` are read: no links, meshes or
    kinematics.  URDF has no acceleration or jerk limits.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    dict of str -> DescribedJoint
        Every joint by name, in file order, limits in SI units (rad or m).
        A ``continuous`` joint has no position range; a missing ``lower`` or
        ``upper`` of a revolute/prismatic joint is 0, as the URDF spec says;
        ``velocity="0"`` means "not given".

    Raises
    ------
    InputError
        Unreadable or malformed XML, a DOCTYPE or ENTITY declaration, an
        unexpanded xacro file, a non-numeric attribute, ``lower > upper`` or
        a negative velocity or effort.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> urdf = pathlib.Path(tempfile.mkdtemp()) / "arm.urdf"
    >>> _ = urdf.write_text(
    ...     '<robot name="arm">'
    ...     '<joint name="shoulder" type="revolute">'
    ...     '<limit lower="-1.5" upper="1.5" velocity="0.35" effort="80"/></joint>'
    ...     '<joint name="wrist" type="continuous"><limit velocity="2" effort="5"/></joint>'
    ...     '</robot>')
    >>> joints = read_urdf(urdf)
    >>> joints["shoulder"].position, joints["shoulder"].velocity
    ((-1.5, 1.5), 0.35)
    >>> joints["wrist"].kind, joints["wrist"].position
    ('continuous', None)
    """
    path = Path(path)
    source = str(path)
    text = read_text(path, "a file")
    if _DTD.search(text):
        raise InputError(f"{source}: the URDF contains a DOCTYPE or ENTITY declaration; these are refused "
                         "(entity expansion can exhaust memory) and a URDF never needs them; remove it")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{source}: invalid XML: {exc}") from None
    if any(el.tag.startswith(_XACRO_NS) for el in root.iter() if isinstance(el.tag, str)):
        raise InputError(f"{source}: is a xacro file, not a URDF; expand it first: xacro {path.name} > robot.urdf")
    if root.tag != "robot":
        raise InputError(f"{source}: expected a URDF with a <robot> root element, got <{root.tag}>")
    out: dict[str, DescribedJoint] = {}
    for number, node in enumerate(root.findall("joint"), start=1):
        name = node.get("name")
        if not name or not name.strip():
            raise InputError.at(source, f"joint #{number}", "has no name attribute")
        kind = node.get("type")
        if kind not in _URDF_KINDS:
            raise InputError.at(source, f"joint {name}: type",
                                f"got {kind!r}; a URDF joint type is one of {', '.join(_URDF_KINDS)}")
        if name in out:
            raise InputError.at(source, f"joint {name}", "appears more than once (URDF joint names are unique)")
        out[name] = _urdf_limit(node, name, kind, source)
    return out


# ---------------------------------------------------------------------------
# MoveIt joint_limits.yaml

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


def _parse_yaml(text: str, source: str) -> Any:
    """The one YAML entry point of this module: one document -> Python data.

    Raises InputError for invalid YAML (aliases, depth and duplicate keys bounded), naming the line.
    """
    from minjerk_cli.safe_yaml import load

    return load(text, source)


def _moveit_joint(name: str, spec: Any, source: str) -> DescribedJoint:
    base = f"joint_limits.{name}"
    if spec is None:
        return DescribedJoint(name=name, kind="unknown")
    if not isinstance(spec, dict):
        raise InputError.at(source, base, f"expected a mapping of has_*_limits flags and values, got {spec!r}")
    unknown = [k for k in spec if k not in _MOVEIT_KEYS]
    if unknown:
        raise InputError.at(source, f"{base}.{unknown[0]}",
                            f"unknown key; known: {', '.join(_MOVEIT_KEYS[:9])} (and ros2_control's effort, "
                            "deceleration and soft-limit keys, which are ignored)")
    found: dict[str, float] = {}
    for flag, keys in _MOVEIT_FLAGS.items():
        raw = spec.get(flag, False)
        if not isinstance(raw, bool):
            raise InputError.at(source, f"{base}.{flag}", f"expected true or false, got {raw!r}")
        if not raw:
            continue  # MoveIt ignores a value whose flag is false; so do we
        for key in keys:
            if key not in spec:
                raise InputError.at(source, f"{base}.{key}", f"missing: {flag} is true but {key} is not given")
            found[key] = _number(spec[key], source, f"{base}.{key}")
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
    doc = _parse_yaml(read_text(path, "a file"), source)
    if not isinstance(doc, dict) or "joint_limits" not in doc:
        raise InputError(f"{source}: expected a MoveIt joint_limits.yaml: a mapping with a joint_limits key")
    table = doc["joint_limits"]
    if not isinstance(table, dict):
        raise InputError.at(source, "joint_limits", f"expected a mapping from joint name to limits, got {table!r}")
    return {str(name): _moveit_joint(str(name), spec, source) for name, spec in table.items()}


# ---------------------------------------------------------------------------
# merging into a knot table's limits

_QUANTITIES = ("position", "velocity", "acceleration", "jerk")
_OWN = "knot file"


def _check_covers(joints: tuple[str, ...], described: dict, source: str) -> None:
    if any(j in described for j in joints):
        return
    lowered = {n.lower() for n in described}
    hint = " (joint names are case-sensitive)" if any(j.lower() in lowered for j in joints) else ""
    raise InputError(f"{source}: names none of the knot table's joints{hint}: the table has "
                     f"{_names_list(joints)}; the file has {_names_list(list(described))}")


def _check_kind(joint: str, kind: str, units: str, source: str) -> None:
    known = _unit(units)
    if known is None:
        return  # units given only through --ros-scale: nothing to compare
    if kind in _LINEAR_KINDS and known[2] == "angle":
        raise InputError.at(source, f"joint {joint}",
                            f"is {kind} (a length) but the knot table's units are {units!r} (an angle); "
                            "use m or mm, or plan this joint in its own table")
    if kind in _ANGULAR_KINDS and known[2] == "length":
        raise InputError.at(source, f"joint {joint}",
                            f"is {kind} (an angle) but the knot table's units are {units!r} (a length); "
                            "use deg or rad, or plan this joint in its own table")


def merge_limits(
    joints: tuple[str, ...],
    units: str,
    own: JointLimits | None,
    urdf: dict[str, DescribedJoint] | None,
    moveit: dict[str, DescribedJoint] | None,
    *,
    urdf_source: str = "",
    moveit_source: str = "",
    ros_scale: float | None = None,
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
    n = len(joints)
    if own is not None and any(np.shape(getattr(own, f)) != (n,) for f in
                               ("position_min", "position_max", "velocity", "acceleration", "jerk")):
        raise ValueError(f"own limits must have one entry per joint ({n})")
    urdf_label = urdf_source or "URDF"
    moveit_label = moveit_source or "joint_limits.yaml"
    pmin, pmax = np.full(n, -np.inf), np.full(n, np.inf)
    mags = {q: np.full(n, np.inf) for q in _QUANTITIES[1:]}
    sources: dict[str, dict[str, str]] = {j: {} for j in joints}

    # lowest precedence first, so each later source overwrites what it sets
    described = [(d, label) for d, label in ((urdf, urdf_label), (moveit, moveit_label)) if d is not None]
    if described:
        for desc, label in described:
            _check_covers(joints, desc, label)
        for name in joints:
            for desc, label in described:
                if name in desc:
                    _check_kind(name, desc[name].kind, units, label)
        scale = from_si(units, ros_scale=ros_scale, source=described[0][1])
        for desc, label in described:
            for j, name in enumerate(joints):
                entry = desc.get(name)
                if entry is None:
                    continue
                if entry.position is not None:
                    pmin[j], pmax[j] = entry.position[0] * scale, entry.position[1] * scale
                    sources[name]["position"] = label
                for q in mags:
                    value = getattr(entry, q)
                    if value is not None:
                        mags[q][j] = value * scale
                        sources[name][q] = label

    if own is not None:
        for j, name in enumerate(joints):
            # a position range is one quantity: the file's pair replaces the description's
            if np.isfinite(own.position_min[j]) or np.isfinite(own.position_max[j]):
                pmin[j], pmax[j] = own.position_min[j], own.position_max[j]
                sources[name]["position"] = _OWN
            for q in mags:
                value = getattr(own, q)[j]
                if np.isfinite(value):
                    mags[q][j] = value
                    sources[name][q] = _OWN

    for name in joints:  # report in a fixed order whatever the precedence pass did
        sources[name] = {q: sources[name][q] for q in _QUANTITIES if q in sources[name]}
    merged = JointLimits(pmin, pmax, mags["velocity"], mags["acceleration"], mags["jerk"])
    return (merged if merged.any() else None), sources


# ---------------------------------------------------------------------------
# ROS JointTrajectory

_TRAJECTORY_KEYS = ("header", "joint_names", "points")
_POINT_KEYS = ("positions", "velocities", "accelerations", "effort", "time_from_start")
_TIME_STYLES = (("sec", "nanosec"), ("secs", "nsecs"))  # ROS 2, ROS 1
_NANO = 1_000_000_000
# a line that is only a YAML document marker; at column 0 it always is one
_DOC_MARKER = re.compile(r"^(---|\.\.\.)[ \t]*(#.*)?$")


@dataclass(frozen=True, eq=False)
class RosTrajectory:
    """The knots of a ROS ``trajectory_msgs/JointTrajectory``.

    Attributes
    ----------
    joint_names : tuple of str, length J
    times : ndarray, shape (L,)
        ``time_from_start`` of each point [s]; ``times[0] == 0``, increasing.
    positions : ndarray, shape (L, J)
        [units].
    start_velocity, start_acceleration : ndarray, shape (J,), or None
        The first point's velocities/accelerations [units/s, units/s^2];
        ``None`` when the point gives none.
    end_velocity, end_acceleration : ndarray, shape (J,), or None
        The same for the last point.
    units : str
        ``"rad"`` unless overridden (ROS uses SI).
    """

    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    start_velocity: np.ndarray | None
    start_acceleration: np.ndarray | None
    end_velocity: np.ndarray | None
    end_acceleration: np.ndarray | None
    units: str


def is_joint_trajectory(doc: Any) -> bool:
    """True for a parsed YAML document shaped like a JointTrajectory (``joint_names`` and ``points``).

    Examples
    --------
    >>> is_joint_trajectory({"joint_names": ["j1"], "points": []})
    True
    >>> is_joint_trajectory({"joints": ["j1"], "knots": [[0], [1]]})
    False
    """
    return isinstance(doc, dict) and "joint_names" in doc and "points" in doc


def _one_message(text: str, source: str) -> str:
    """The text of the single message in a ``ros2 topic echo`` stream.

    The echo ends every message with ``---``; the markers are blanked rather
    than removed so YAML error lines still match the file.
    """
    lines = text.splitlines()
    markers = [i for i, line in enumerate(lines) if _DOC_MARKER.match(line)]
    if not markers:
        return text
    bounds = [-1, *markers, len(lines)]
    filled = 0
    for a, b in pairwise(bounds):
        if any(line.strip() and not line.lstrip().startswith("#") for line in lines[a + 1:b]):
            filled += 1
    if filled > 1:
        raise InputError(f"{source}: holds {filled} messages separated by ---; save one "
                         "(ros2 topic echo --once TOPIC > file.yaml)")
    for i in markers:
        lines[i] = ""
    return "\n".join(lines) + "\n"


def _time(raw: Any, source: str, where: str) -> float:
    if not isinstance(raw, dict):
        raise InputError.at(source, where, f"expected {{sec, nanosec}} (ROS 2) or {{secs, nsecs}} (ROS 1), got {raw!r}")
    styles = [s for s in _TIME_STYLES if s[0] in raw or s[1] in raw]
    if len(styles) != 1:
        raise InputError.at(source, where, f"expected {{sec, nanosec}} (ROS 2) or {{secs, nsecs}} (ROS 1), "
                                           f"got keys {', '.join(map(str, raw)) or '(none)'}")
    sec_key, nano_key = styles[0]
    extra = [k for k in raw if k not in styles[0]]
    if extra:
        raise InputError.at(source, f"{where}.{extra[0]}", f"unknown key; expected {sec_key} and {nano_key}")
    whole = []
    for key in styles[0]:
        value = raw.get(key, 0)
        number = _number(value, source, f"{where}.{key}")
        if number != int(number):
            raise InputError.at(source, f"{where}.{key}", f"expected a whole number, got {value!r}")
        whole.append(int(number))
    sec, nano = whole
    if sec < 0:
        raise InputError.at(source, f"{where}.{sec_key}", f"must be >= 0, got {sec}")
    if not 0 <= nano < _NANO:
        raise InputError.at(source, f"{where}.{nano_key}", f"must be in [0, 1000000000), got {nano} "
                                                           f"(carry whole seconds into {sec_key})")
    return sec + nano / _NANO


def _vector(raw: Any, width: int, source: str, where: str, *, optional: bool) -> np.ndarray | None:
    if optional and (raw is None or (isinstance(raw, (list, tuple)) and len(raw) == 0)):
        return None
    if not isinstance(raw, (list, tuple)):
        raise InputError.at(source, where, f"expected a list of {width} numbers, got {raw!r}")
    if len(raw) != width:
        raise InputError.at(source, where, f"has {len(raw)} values but joint_names has {width}; "
                                           "give one value per joint")
    return np.array([_number(v, source, f"{where}[{i}]") for i, v in enumerate(raw)], dtype=float)


def read_joint_trajectory(path: str | Path, *, units_override: str | None = None) -> RosTrajectory:
    """Knots from a ``trajectory_msgs/JointTrajectory`` in YAML, as ``ros2 topic echo`` prints it.

    Parameters
    ----------
    path : str or Path
        ``joint_names``, ``points[].positions``, optional ``velocities``,
        ``accelerations``, ``effort`` (ignored) and ``time_from_start`` as
        ``{sec, nanosec}`` (ROS 2) or ``{secs, nsecs}`` (ROS 1); ``header``
        optional; one trailing ``---`` (the echo's separator) allowed.
    units_override : str, optional
        The positions' units; default ``"rad"``.

    Returns
    -------
    RosTrajectory

    Raises
    ------
    InputError
        Invalid YAML, more than one message, fewer than 2 points, a list of
        the wrong length, a non-finite value, a first point not at t = 0,
        times that do not increase, or a nanosec outside [0, 1e9).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "traj.yaml"
    >>> _ = path.write_text(
    ...     "joint_names: [a, b]\\n"
    ...     "points:\\n"
    ...     "- {positions: [0.0, 1.0], velocities: [0.0, 0.0], time_from_start: {sec: 0, nanosec: 0}}\\n"
    ...     "- {positions: [0.5, 2.0], time_from_start: {sec: 1, nanosec: 500000000}}\\n"
    ...     "---\\n")
    >>> traj = read_joint_trajectory(path)
    >>> traj.times.tolist(), traj.positions[-1].tolist(), traj.units
    ([0.0, 1.5], [0.5, 2.0], 'rad')
    >>> traj.start_velocity.tolist(), traj.end_velocity is None
    ([0.0, 0.0], True)
    """
    path = Path(path)
    source = str(path)
    doc = _parse_yaml(_one_message(read_text(path, "a file"), source), source)
    if not is_joint_trajectory(doc):
        raise InputError(f"{source}: expected a JointTrajectory: a mapping with joint_names and points")
    unknown = [k for k in doc if k not in _TRAJECTORY_KEYS]
    if unknown:
        raise InputError.at(source, str(unknown[0]), f"unknown field; a JointTrajectory has "
                                                     f"{', '.join(_TRAJECTORY_KEYS)}")
    names_raw = doc["joint_names"]
    if not isinstance(names_raw, list) or not names_raw:
        raise InputError.at(source, "joint_names", f"expected a non-empty list of joint names, got {names_raw!r}")
    for i, name in enumerate(names_raw):
        if not isinstance(name, str) or not name.strip():
            raise InputError.at(source, f"joint_names[{i}]", f"expected a joint name, got {name!r}")
    names = tuple(names_raw)
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError.at(source, "joint_names", f"{dup!r} appears more than once")
    width = len(names)

    points = doc["points"]
    if not isinstance(points, list):
        raise InputError.at(source, "points", f"expected a list of trajectory points, got {points!r}")
    if len(points) < 2:
        raise InputError.at(source, "points", f"needs at least 2 points (start and end), got {len(points)}")
    positions, times, vel, acc = [], [], [], []
    for i, point in enumerate(points):
        where = f"points[{i}]"
        if not isinstance(point, dict):
            raise InputError.at(source, where, f"expected a mapping with positions and time_from_start, got {point!r}")
        extra = [k for k in point if k not in _POINT_KEYS]
        if extra:
            raise InputError.at(source, f"{where}.{extra[0]}", f"unknown field; a point has {', '.join(_POINT_KEYS)}")
        if "positions" not in point:
            raise InputError.at(source, f"{where}.positions", "missing: every point needs one position per joint")
        if "time_from_start" not in point:
            raise InputError.at(source, f"{where}.time_from_start", "missing: every point needs its time")
        positions.append(_vector(point["positions"], width, source, f"{where}.positions", optional=False))
        vel.append(_vector(point.get("velocities"), width, source, f"{where}.velocities", optional=True))
        acc.append(_vector(point.get("accelerations"), width, source, f"{where}.accelerations", optional=True))
        times.append(_time(point["time_from_start"], source, f"{where}.time_from_start"))
    if times[0] != 0:
        raise InputError.at(source, "points[0].time_from_start",
                            f"the first point is at t = {times[0]:.9g} s; a knot table starts at t = 0, so "
                            "subtract the first time_from_start from every point")
    for i in range(1, len(times)):
        # strictly: a knot table's times must increase, and so must a controller's
        if times[i] <= times[i - 1]:
            raise InputError.at(source, f"points[{i}].time_from_start",
                                f"t = {times[i]:.9g} s is not after points[{i - 1}] at t = {times[i - 1]:.9g} s; "
                                "time_from_start must increase")
    return RosTrajectory(
        joint_names=names, times=np.array(times, dtype=float), positions=np.array(positions),
        start_velocity=vel[0], start_acceleration=acc[0], end_velocity=vel[-1], end_acceleration=acc[-1],
        units=units_override if units_override is not None else "rad",
    )
