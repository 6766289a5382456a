"""ROS ``trajectory_msgs/JointTrajectory`` as ``ros2 topic echo`` prints it: its points are knots.

Accepts ROS 2 (``sec``/``nanosec``) and ROS 1 (``secs``/``nsecs``) times,
an optional ``header`` and one trailing ``---`` (the echo's separator).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.files import read_text
from minjerk_cli.io.yaml import load
from minjerk_cli.messages import brief, clip
from minjerk_cli.model.validate import number

__all__ = ["RosTrajectory", "is_joint_trajectory", "read_joint_trajectory"]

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
    velocities, accelerations : ndarray, shape (L, J)
        Every point's velocities/accelerations; NaN rows where a point gives none.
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
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None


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
        raise InputError.at(source, where, f"expected {{sec, nanosec}} (ROS 2) or {{secs, nsecs}} (ROS 1), got {brief(raw)}")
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
        count = number(value, source, f"{where}.{key}")
        if count != int(count):
            raise InputError.at(source, f"{where}.{key}", f"expected a whole number, got {brief(value)}")
        whole.append(int(count))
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
        raise InputError.at(source, where, f"expected a list of {width} numbers, got {brief(raw)}")
    if len(raw) != width:
        raise InputError.at(source, where, f"has {len(raw)} values but joint_names has {width}; "
                                           "give one value per joint")
    return np.array([number(v, source, f"{where}[{i}]") for i, v in enumerate(raw)], dtype=float)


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
    doc = load(_one_message(read_text(path, "a file"), source), source)
    if not is_joint_trajectory(doc):
        raise InputError(f"{source}: expected a JointTrajectory: a mapping with joint_names and points")
    unknown = [k for k in doc if k not in _TRAJECTORY_KEYS]
    if unknown:
        raise InputError.at(source, str(unknown[0]), f"unknown field; a JointTrajectory has "
                                                     f"{', '.join(_TRAJECTORY_KEYS)}")
    names = _joint_names(doc["joint_names"], source)
    times, positions, vel, acc = _points(doc["points"], len(names), source)
    return RosTrajectory(
        joint_names=names, times=np.array(times, dtype=float), positions=np.array(positions),
        start_velocity=vel[0], start_acceleration=acc[0], end_velocity=vel[-1], end_acceleration=acc[-1],
        units=units_override if units_override is not None else "rad",
        velocities=_rows(vel, len(names)), accelerations=_rows(acc, len(names)),
    )


def _rows(per_point: list, width: int) -> np.ndarray:
    """One row per point, NaN where the point gives none."""
    return np.array([np.full(width, np.nan) if row is None else row for row in per_point], dtype=float)


def _joint_names(raw: Any, source: str) -> tuple[str, ...]:
    if not isinstance(raw, list) or not raw:
        raise InputError.at(source, "joint_names", f"expected a non-empty list of joint names, got {brief(raw)}")
    for i, name in enumerate(raw):
        if not isinstance(name, str) or not name.strip():
            raise InputError.at(source, f"joint_names[{i}]", f"expected a joint name, got {brief(name)}")
    names = tuple(raw)
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError.at(source, "joint_names", f"{brief(dup)} appears more than once")
    return names


def _points(points: Any, width: int, source: str) -> tuple[list[float], list, list, list]:
    """Each point's time, positions, velocities and accelerations (``None`` where not given)."""
    if not isinstance(points, list):
        raise InputError.at(source, "points", f"expected a list of trajectory points, got {brief(points)}")
    if len(points) < 2:
        raise InputError.at(source, "points", f"needs at least 2 points (start and end), got {len(points)}")
    positions, times, vel, acc = [], [], [], []
    for i, point in enumerate(points):
        where = f"points[{i}]"
        if not isinstance(point, dict):
            raise InputError.at(source, where, f"expected a mapping with positions and time_from_start, got "
                                               f"{brief(point)}")
        extra = [k for k in point if k not in _POINT_KEYS]
        if extra:
            raise InputError.at(source, f"{where}.{clip(str(extra[0]), 30)}", f"unknown field; a point has "
                                                                             f"{', '.join(_POINT_KEYS)}")
        for key, need in (("positions", "one position per joint"), ("time_from_start", "its time")):
            if key not in point:
                raise InputError.at(source, f"{where}.{key}", f"missing: every point needs {need}")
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
    return times, positions, vel, acc
