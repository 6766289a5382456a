"""Knot files: YAML in the documented schema, a ROS JointTrajectory, or a CSV table.

:func:`load_knots` reads one file into a validated
:class:`~minjerk_cli.model.knots.Knots`, with the joint limits of the URDF
and MoveIt files it names (or the caller gives) merged in.
"""

from __future__ import annotations

import csv
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.files import read_text
from minjerk_cli.io.limits import with_robot_limits
from minjerk_cli.io.ros import is_joint_trajectory, read_joint_trajectory
from minjerk_cli.io.urdf_dynamics import has_inertials, read_robot_model
from minjerk_cli.io.yaml import load
from minjerk_cli.messages import brief, clip
from minjerk_cli.model.grid import finish_times
from minjerk_cli.model.knots import Knots, KnotStates, parse_tolerance
from minjerk_cli.model.limits import parse_limits
from minjerk_cli.model.validate import check_joint_names, check_magnitude, number, number_row

__all__ = ["WAYPOINT_STATES", "load_knots", "parse_yaml", "with_robot_model"]

_TOP_LEVEL_KEYS = (
    "name", "description", "units", "joints", "sample_period", "duration",
    "times", "knots", "tolerance", "limits", "start", "end", "urdf", "joint_limits", "states", "dynamics",
)

#: What to do with the velocities and accelerations of a JointTrajectory's interior points.
WAYPOINT_STATES = ("keep", "ignore")


def parse_yaml(text: str, source: str) -> Any:
    """One YAML document as plain data (aliases, depth and duplicate keys bounded), or an InputError."""
    return load(text, source)


def _load_yaml(path: Path, h_override: float | None, t_override: float | None,
               units_override: str | None, described: dict, waypoint_states: str | None = None) -> Knots:
    source = str(path)
    doc = parse_yaml(read_text(path), source)
    if is_joint_trajectory(doc):
        table = _load_ros(path, h_override, t_override, units_override)
        return with_robot_model(with_robot_limits(_point_states(table, waypoint_states), **described),
                                described.get("urdf"))
    if not isinstance(doc, dict):
        raise InputError(f"{source}: expected a mapping with keys joints, sample_period, duration or times, knots")
    if isinstance(doc.get("joint_limits"), dict) and "knots" not in doc:
        raise InputError(f"{source}: this is a MoveIt joint_limits.yaml, not a knot table; give it as the joint "
                         "limits of a knot table (or as joint_limits: in a knot file)", keyword="joint_limits")
    unknown = [k for k in doc if k not in _TOP_LEVEL_KEYS]
    if unknown:
        raise InputError.at(source, str(unknown[0]), f"unknown field; known fields: {', '.join(_TOP_LEVEL_KEYS)}")

    joints_raw = doc.get("joints")
    if not isinstance(joints_raw, list) or not joints_raw:
        raise InputError.at(source, "joints", f"expected a non-empty list of joint names, got {brief(joints_raw)}")
    bad = next((j for j in joints_raw if not isinstance(j, (str, int)) or isinstance(j, bool)), None)
    if bad is not None or any(j is None for j in joints_raw):
        raise InputError.at(source, "joints", f"joint names must be text, got {brief(bad)}")
    joints = tuple(str(j) for j in joints_raw)
    check_joint_names(joints, source, "joints")

    rows = doc.get("knots")
    if not isinstance(rows, list):
        raise InputError.at(source, "knots", f"expected a list of rows (one per knot), got {brief(rows)}")
    if len(rows) < 2:
        raise InputError.at(source, "knots", f"needs at least 2 knots (start and end), got {len(rows)}")
    values = np.array([number_row(r, source, f"knots[{i}]", len(joints)) for i, r in enumerate(rows)], dtype=float)
    check_magnitude(values, joints, source, "knots")

    if h_override is not None:
        h = number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")
    elif "sample_period" in doc:
        h = number(doc["sample_period"], source, "sample_period", positive=True)
    else:
        raise InputError.at(source, "sample_period", "missing: give the controller period h in seconds")

    times = None
    duration = None
    if t_override is not None:
        if "times" in doc:
            raise InputError.at(source, "times", "the file gives explicit knot times; drop the duration override "
                                "(it sets T for equally spaced knots)", keyword="duration")
        duration = number(t_override, source, "duration (override)", positive=True, keyword="duration")
    elif "times" in doc:
        if "duration" in doc:
            raise InputError.at(source, "duration", "give either duration (equal spacing) or times, not both")
        raw_times = doc["times"]
        if not isinstance(raw_times, list):
            raise InputError.at(source, "times", f"expected a list of knot times in seconds, got {brief(raw_times)}")
        times = np.array([number(t, source, f"times[{i}]") for i, t in enumerate(raw_times)])
    elif "duration" in doc:
        duration = number(doc["duration"], source, "duration", positive=True)
    knot_times = finish_times(times, duration, len(rows), h, source)

    tolerance = parse_tolerance(doc["tolerance"], len(rows), joints, source) if "tolerance" in doc else None
    limits = parse_limits(doc["limits"], joints, source) if "limits" in doc else None
    units = units_override if units_override is not None else str(doc.get("units", "") or "")
    table = Knots(
        name=str(doc.get("name") or path.stem), units=units, joints=joints, values=values,
        times=knot_times, sample_period=h, source=source, tolerance=tolerance, limits=limits,
        start=doc.get("start"), end=doc.get("end"), states=doc.get("states"),
    )
    described, outside = _named_descriptions(doc, path, described)
    try:
        return with_robot_model(with_robot_limits(table, **described), described.get("urdf"), doc.get("dynamics"))
    except InputError as exc:
        # a description outside the knot file's folder: say it failed, but quote nothing of it
        named = next((described[k] for k in outside if str(exc).startswith(str(described[k]))), None)
        if named is None:
            raise
        key = next(k for k in outside if described[k] == named)
        raise InputError.at(source, key, f"{brief(doc[key], 40)} is not a usable {key.replace('_', ' ')} file (it is "
                            f"outside the knot file's folder, so its contents are not quoted; give it as the {key} "
                            "argument to see why)", keyword=key) from None


def with_robot_model(table: Knots, urdf: str | Path | None, dynamics: dict | None = None) -> Knots:
    """The table with the arm's dynamics model when its URDF has link inertias (else as it is).

    A ``dynamics:`` section needs such a URDF: it says what a URDF cannot hold (armature, gravity, payload).
    """
    if urdf is None or not has_inertials(urdf):
        if dynamics is not None:
            where = "no urdf: is given" if urdf is None else f"{urdf} has no <inertial> elements"
            raise InputError.at(table.source, "dynamics", f"describes the arm's dynamics, but {where}; give a URDF "
                                                          "with link inertias", keyword="urdf")
        return table
    robot = read_robot_model(urdf, joints=table.joints, dynamics=dynamics, dynamics_source=table.source)
    return replace(table, robot=robot)


def _named_descriptions(doc: dict, path: Path, described: dict) -> tuple[dict, list[str]]:
    """The descriptions to read: the caller's, else the knot file's own (relative to it); which lie outside it."""
    described, outside = dict(described), []
    for key in ("urdf", "joint_limits"):
        # a description given by the caller replaces the file's
        if key in doc and described.get(key) is None:
            if not isinstance(doc[key], str) or not doc[key].strip():
                raise InputError.at(str(path), key, f"expected the path of a file (relative to the knot file), got "
                                                    f"{brief(doc[key])}")
            named = Path(doc[key])
            if named.is_absolute() or ".." in named.parts:
                outside.append(key)
            described[key] = path.parent / named
    return described, outside


def _load_ros(path: Path, h_override: float | None, t_override: float | None,
              units_override: str | None) -> tuple[Knots, Any]:
    """A ``trajectory_msgs/JointTrajectory`` YAML: its points are the knots."""
    source = str(path)
    ros = read_joint_trajectory(path, units_override=units_override)
    if h_override is None:
        raise InputError.at(source, "sample_period", "a ROS JointTrajectory carries no controller period; give one",
                            keyword="sample_period")
    if t_override is not None:
        raise InputError.at(source, "duration", "a ROS JointTrajectory has its own times; drop the duration override",
                            keyword="duration")
    h = number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")

    def state(velocity, acceleration):
        if velocity is None and acceleration is None:
            return None
        return {"velocity": velocity, "acceleration": acceleration}

    table = Knots(name=path.stem, units=ros.units, joints=ros.joint_names, values=ros.positions,
                  times=finish_times(ros.times, None, ros.times.size, h, source), sample_period=h, source=source,
                  start=state(ros.start_velocity, ros.start_acceleration),
                  end=state(ros.end_velocity, ros.end_acceleration))
    return table, ros


def _point_states(loaded: tuple, mode: str | None) -> Knots:
    """The table with its interior points' velocities/accelerations as waypoint states, or a note they were not.

    By default they are kept when every interior point gives one of them, since a time parameterization
    (MoveIt's) sets them on every point; given on only some points they are more likely leftovers.
    """
    table, ros = loaded
    inner = {"velocity": ros.velocities[1:-1], "acceleration": ros.accelerations[1:-1]}
    given = {k: ~np.isnan(v).any(axis=1) for k, v in inner.items()}
    if not any(g.any() for g in given.values()):
        return table
    every = any(g.all() for g in given.values())
    if mode == "ignore" or (mode is None and not every):
        which = " and ".join(f"{k} at {int(g.sum())} of {g.size}" for k, g in given.items() if g.any())
        why = "as asked" if mode == "ignore" else "since not every interior point gives them; keep them with waypoint_states=keep"
        note = f"{table.source}: the interior points' states ({which}) are not used, {why}"
        return replace(table, notes=table.notes + (clip(note, 280),))
    pad = np.full((1, table.n_joints), np.nan)
    states = KnotStates(*(np.concatenate([pad, v, pad]) for v in inner.values()), required=mode == "keep")
    return replace(table, states=states)


def _load_csv(path: Path, h_override: float | None, t_override: float | None,
              units_override: str | None, default_duration: float | None = None) -> Knots:
    source = str(path)
    reader = csv.reader(read_text(path).splitlines())
    try:
        table = [row for row in reader if row and any(cell.strip() for cell in row)]
    except csv.Error as exc:  # a cell over the csv module's field limit, a stray quote
        raise InputError.at(source, f"line {reader.line_num}", f"malformed CSV: {exc}") from None
    if not table:
        raise InputError(f"{source}: empty CSV; expected a header of joint names and one row per knot")
    header = [cell.strip() for cell in table[0]]
    if all(_is_number(cell) for cell in header):
        raise InputError.at(source, "header", "no header row: the first line is numbers; add a header with the "
                                              "joint names (and optionally time)")
    if any(not name for name in header):
        raise InputError.at(source, "header", f"column {header.index('') + 1} has no name")
    if len(set(n.lower() for n in header)) != len(header):
        dup = next(n for n in header if [m.lower() for m in header].count(n.lower()) > 1)
        raise InputError.at(source, "header", f"column name {brief(dup)} appears more than once (names are compared "
                                              "without case)")
    time_col = next((i for i, name in enumerate(header) if name.lower() == "time"), None)
    joints = tuple(name for i, name in enumerate(header) if i != time_col)
    if not joints:
        raise InputError.at(source, "header", "no joint columns: expected one column per joint (and optionally time)")
    check_joint_names(joints, source, "header")
    body = table[1:]
    if len(body) < 2:
        raise InputError.at(source, "rows", f"needs at least 2 knots (start and end), got {len(body)}")
    cells = []
    for r, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise InputError.at(
                source, f"line {r}", f"has {len(row)} values but the header has {len(header)} columns",
            )
        cells.append([number(cell, source, f"line {r}, column {header[c]}") for c, cell in enumerate(row)])
    data = np.array(cells, dtype=float)
    check_magnitude(np.delete(data, time_col, axis=1) if time_col is not None else data, joints, source, "rows")
    if h_override is None:
        raise InputError.at(source, "sample_period", "a CSV knot table carries no sample period; give one",
                            keyword="sample_period")
    h = number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")
    times = data[:, time_col] if time_col is not None else None
    if times is not None and t_override is not None:
        raise InputError.at(source, "duration", "the table has a time column; drop the duration override",
                            keyword="duration")
    duration = None
    if times is None:
        if t_override is None and default_duration is not None:
            t_override = default_duration
        if t_override is None:
            raise InputError.at(source, "duration", "the table has no time column; give a duration", keyword="duration")
        duration = number(t_override, source, "duration (override)", positive=True, keyword="duration")
    values = np.delete(data, time_col, axis=1) if time_col is not None else data
    knot_times = finish_times(times, duration, values.shape[0], h, source)
    return Knots(
        name=path.stem, units=units_override or "", joints=joints, values=values,
        times=knot_times, sample_period=h, source=source,
    )


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def load_knots(
    path: str | Path,
    *,
    sample_period: float | None = None,
    duration: float | None = None,
    units: str | None = None,
    default_duration: float | None = None,
    urdf: str | Path | None = None,
    joint_limits: str | Path | None = None,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    ros_scale: float | None = None,
    waypoint_states: str | None = None,
) -> Knots:
    """Read and validate a knot table.

    Parameters
    ----------
    path : str or Path
        A ``.yaml``/``.yml`` file in the documented schema, a ROS
        ``trajectory_msgs/JointTrajectory`` as ``ros2 topic echo`` prints it
        (its points are the knots; give ``sample_period``), or a ``.csv``
        table (header of joint names, optional ``time`` column).
    sample_period : float, optional
        ``h`` [s]; overrides the file's value (required for CSV).
    duration : float, optional
        ``T`` [s] for equally spaced knots; overrides the file's value.
    units : str, optional
        Unit label; overrides the file's value.
    default_duration : float, optional
        ``T`` [s] for a CSV table without a time column when ``duration`` is
        not given (``report``/``check`` take it from the trajectory).
    urdf, joint_limits : str or Path, optional
        A URDF and a MoveIt ``joint_limits.yaml`` to take joint limits from
        (after the file's own ``urdf:``/``joint_limits:``; see
        :func:`with_robot_limits`).
    ros_scale : float, optional
        Table units -> SI factor, for units with no known one, to convert the
        descriptions' limits.
    velocity_scale, acceleration_scale : float in (0, 1]
        Factors on every velocity and acceleration limit once they are
        merged, as MoveIt's scaling factors.
    waypoint_states : {"keep", "ignore"}, optional
        For a JointTrajectory: whether the interior points' velocities and
        accelerations are states the plan must meet; by default they are
        kept when every interior point gives them (else ignored, with a
        note in ``Knots.notes``).

    Returns
    -------
    Knots

    Raises
    ------
    InputError
        On any problem with the file, naming the file and the field.
    """
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise InputError(f"path: expected the path of a knot file (str or Path), got {type(path).__name__}",
                         keyword="knots")
    if waypoint_states is not None and waypoint_states not in WAYPOINT_STATES:
        raise InputError(f"waypoint_states: expected one of {', '.join(WAYPOINT_STATES)}, got "
                         f"{brief(waypoint_states)}", keyword="waypoint_states")
    path = Path(path)
    suffix = path.suffix.lower()
    described = {"urdf": urdf, "joint_limits": joint_limits, "ros_scale": ros_scale}
    if suffix in (".yaml", ".yml"):
        table = _load_yaml(path, sample_period, duration, units, described, waypoint_states)
    elif suffix == ".csv":
        table = with_robot_model(with_robot_limits(_load_csv(path, sample_period, duration, units, default_duration),
                                                   **described), urdf)
    else:
        table = None
    if table is not None:
        return table.with_limit_scale(velocity=velocity_scale, acceleration=acceleration_scale)
    if not path.exists():
        raise InputError(f"{path}: file not found")
    raise InputError(f"{path}: unknown knot file type {suffix or '(none)'!r}; use .yaml, .yml or .csv")
