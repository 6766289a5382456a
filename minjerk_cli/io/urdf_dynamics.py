"""URDF with inertias: the robot's kinematic tree and rigid bodies, as a :class:`RobotModel`.

The same safe reading as :mod:`minjerk_cli.io.urdf` (a DOCTYPE or ENTITY
declaration and unexpanded xacro are refused; ``<limit>`` is validated the
same way), then ``<link><inertial>`` and the ``<joint>`` tree: ``parent``,
``child``, ``origin xyz rpy``, ``axis``, ``limit effort``.  Fixed joints
are merged: each link fixed to a moving joint's child adds its inertia to
that joint's body (transformed, parallel-axis theorem).  What a URDF cannot
hold -- rotor inertia, another gravity, a payload -- comes from a knot file's
``dynamics:`` section.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.urdf import check_limit, joint_name_and_kind, urdf_root
from minjerk_cli.messages import brief, names_list
from minjerk_cli.model.robot import JOINT_KINDS, Payload, RobotModel, check_inertia, spatial_inertia
from minjerk_cli.model.validate import number, number_row

__all__ = ["DYNAMICS_KEYS", "has_inertials", "read_robot_model"]

#: The keys of a knot file's ``dynamics:`` section.
DYNAMICS_KEYS = ("armature", "gravity", "payload")

_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _key(key: Any) -> str:
    """A mapping key as a field name: plain when it is a short word, else quoted and escaped."""
    text = str(key)
    return text if len(text) <= 60 and text.replace("_", "a").replace("-", "a").isalnum() else brief(key)


def _root(path: str | Path) -> tuple[ET.Element, str]:
    return urdf_root(path, "a URDF file")


def has_inertials(path: str | Path) -> bool:
    """Whether a URDF gives any link an ``<inertial>``: a dynamics model can be built, else only limits are read.

    Raises
    ------
    InputError
        The file cannot be read or is not a safe URDF (as :func:`read_robot_model`).

    Examples
    --------
    >>> has_inertials("sample_knots/puma560_dynamics.urdf"), has_inertials("sample_knots/puma560.urdf")
    (True, False)
    """
    root, _ = _root(path)
    return any(link.find("inertial") is not None for link in root.findall("link"))


def _one(node: ET.Element, tag: str, source: str, where: str) -> ET.Element | None:
    found = node.findall(tag)
    if len(found) > 1:
        raise InputError.at(source, where, f"has {len(found)} <{tag}> elements; a URDF allows one")
    return found[0] if found else None


def _triple(node: ET.Element | None, key: str, default: tuple, source: str, where: str) -> np.ndarray:
    raw = None if node is None else node.get(key)
    if raw is None:
        return np.array(default, dtype=float)
    parts = raw.split()
    if len(parts) != 3:
        raise InputError.at(source, f"{where}.{key}", f"expected three numbers, got {brief(raw)}")
    return np.array([number(p, source, f"{where}.{key}") for p in parts], dtype=float)


def _rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw: about fixed x, then y, then z."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(node: ET.Element, source: str, where: str) -> tuple[np.ndarray, np.ndarray]:
    origin = _one(node, "origin", source, where)
    xyz = _triple(origin, "xyz", (0, 0, 0), source, f"{where}: origin")
    return _rpy(_triple(origin, "rpy", (0, 0, 0), source, f"{where}: origin")), xyz


def _inertial(link: ET.Element, name: str, source: str) -> tuple[float, np.ndarray, np.ndarray] | None:
    """A link's ``(mass, first moment, inertia about the link origin)`` in the link frame, or None."""
    where = f"link {name}: inertial"
    node = _one(link, "inertial", source, f"link {name}")
    if node is None:
        return None
    mass_node = _one(node, "mass", source, where)
    if mass_node is None or mass_node.get("value") is None:
        raise InputError.at(source, f"{where}.mass", "missing: give <mass value=\"...\"/> [kg]")
    mass = number(mass_node.get("value"), source, f"{where}.mass")
    tensor = _one(node, "inertia", source, where)
    if tensor is None:
        raise InputError.at(source, f"{where}.inertia", "missing: give <inertia ixx ixy ixz iyy iyz izz/> [kg m^2]")
    missing = [k for k in _INERTIA_KEYS if tensor.get(k) is None]
    if missing:
        raise InputError.at(source, f"{where}.inertia", f"{', '.join(missing)} missing; a URDF inertia gives all of "
                            f"{', '.join(_INERTIA_KEYS)}")
    i = {k: number(tensor.get(k), source, f"{where}.inertia.{k}") for k in _INERTIA_KEYS}
    local = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]])
    check_inertia(mass, np.zeros(3), local, source, where)
    turn, com = _origin(node, source, where)
    return spatial_inertia(mass, com, turn @ local @ turn.T)


def _moved(body: tuple[float, np.ndarray, np.ndarray], turn: np.ndarray, shift: np.ndarray):
    """A body about an origin, expressed in a frame where that origin's frame sits at ``shift`` with axes ``turn``."""
    mass, h, inertia = body
    rh = turn @ h
    cross_p = np.array([[0.0, -shift[2], shift[1]], [shift[2], 0.0, -shift[0]], [-shift[1], shift[0], 0.0]])
    cross_h = np.array([[0.0, -rh[2], rh[1]], [rh[2], 0.0, -rh[0]], [-rh[1], rh[0], 0.0]])
    return mass, rh + mass * shift, turn @ inertia @ turn.T - cross_h @ cross_p - cross_p @ cross_h \
        - mass * cross_p @ cross_p


def _joint(node: ET.Element, index: int, source: str) -> dict[str, Any]:
    name, kind = joint_name_and_kind(node, index, source)
    if kind not in JOINT_KINDS + ("fixed",):
        raise InputError.at(source, f"joint {name}: type", f"{kind} joints are not supported: the dynamics model is "
                            "a fixed-base tree of revolute, continuous, prismatic and fixed joints")
    links = {}
    for end in ("parent", "child"):
        element = _one(node, end, source, f"joint {name}")
        links[end] = None if element is None else element.get("link")
        if not links[end]:
            raise InputError.at(source, f"joint {name}: {end}", "missing: give <" + end + " link=\"...\"/>")
    check_limit(node, name, kind, source)  # the limits reader's checks, so both readers accept the same file
    limit = node.find("limit")
    effort = None if limit is None or limit.get("effort") is None else number(
        limit.get("effort"), source, f"joint {name}: limit.effort")
    axis = _triple(_one(node, "axis", source, f"joint {name}"), "xyz", (1, 0, 0), source, f"joint {name}: axis")
    if kind != "fixed" and not np.linalg.norm(axis) > 0:
        raise InputError.at(source, f"joint {name}: axis.xyz", "is the zero vector; give the joint's direction")
    turn, shift = _origin(node, source, f"joint {name}")
    return {"name": name, "kind": kind, "parent": links["parent"], "child": links["child"], "turn": turn,
            "shift": shift, "axis": axis / (np.linalg.norm(axis) or 1.0), "effort": effort or None,
            "mimic": node.find("mimic") is not None}


def _tree(root: ET.Element, source: str) -> tuple[str, dict[str, list[dict]], dict[str, ET.Element], list[dict]]:
    """The root link, each link's child joints in file order, the links by name, and every joint."""
    links: dict[str, ET.Element] = {}
    for index, link in enumerate(root.findall("link"), start=1):
        name = link.get("name")
        if not name or not name.strip():
            raise InputError.at(source, f"link #{index}", "has no name attribute")
        if name in links:
            raise InputError.at(source, f"link {name}", "appears more than once (URDF link names are unique)")
        links[name] = link
    joints = [_joint(node, i, source) for i, node in enumerate(root.findall("joint"), start=1)]
    children: dict[str, list[dict]] = {name: [] for name in links}
    parent_of: dict[str, str] = {}
    seen: set[str] = set()
    for joint in joints:
        if joint["name"] in seen:
            raise InputError.at(source, f"joint {joint['name']}", "appears more than once (URDF joint names are unique)")
        seen.add(joint["name"])
        for end in ("parent", "child"):
            if joint[end] not in links:
                raise InputError.at(source, f"joint {joint['name']}: {end}", f"link {brief(joint[end])} is not a "
                                    "<link> of the URDF")
        if joint["child"] in parent_of:
            raise InputError.at(source, f"link {joint['child']}", f"is the child of both joint "
                                f"{parent_of[joint['child']]} and joint {joint['name']}; a URDF is a tree")
        parent_of[joint["child"]] = joint["name"]
        children[joint["parent"]].append(joint)
    roots = [name for name in links if name not in parent_of]
    if not roots:
        raise InputError(f"{source}: the joints form a cycle (every link is some joint's child); a URDF is a tree")
    if len(roots) > 1:
        raise InputError(f"{source}: {len(roots)} links have no parent joint ({names_list(roots)}); a URDF is one "
                         "tree with one root link")
    return roots[0], children, links, joints


def _walk(source: str, root: str, children: dict, links: dict, chosen: set[str]) -> tuple[list[dict], list]:
    """Depth-first from the root: the chosen moving joints in tree order, and each one's merged body."""
    bodies: list[list] = []
    order: list[dict] = []
    stack = [(root, -1, np.eye(3), np.zeros(3))]
    reached = set()
    while stack:
        link, body, turn, shift = stack.pop()
        reached.add(link)
        mass = _inertial(links[link], link, source)
        if mass is not None and body >= 0:
            moved = _moved(mass, turn, shift)
            total = bodies[body]
            bodies[body] = [total[0] + moved[0], total[1] + moved[1], total[2] + moved[2]]
        pending = []
        for joint in children[link]:
            j_turn, j_shift = turn @ joint["turn"], turn @ joint["shift"] + shift
            if joint["name"] in chosen:
                order.append({**joint, "parent_body": body, "turn": j_turn, "shift": j_shift})
                bodies.append([0.0, np.zeros(3), np.zeros((3, 3))])
                pending.append((joint["child"], len(bodies) - 1, np.eye(3), np.zeros(3)))
            else:  # fixed, or a moving joint left out of the table: locked at its zero position
                pending.append((joint["child"], body, j_turn, j_shift))
        stack.extend(reversed(pending))
    unreached = [name for name in links if name not in reached]
    if unreached:
        raise InputError(f"{source}: links {names_list(unreached)} are not reached from the root link {root}: "
                         "their joints form a cycle; a URDF is a tree")
    return order, bodies


def _selection(joints: list[dict], wanted, source: str) -> tuple[str, ...]:
    moving = [j["name"] for j in joints if j["kind"] != "fixed"]
    if wanted is None:
        return tuple(moving)
    wanted = tuple(str(j) for j in wanted)
    kinds = {j["name"]: j["kind"] for j in joints}
    for name in wanted:
        if kinds.get(name) == "fixed":
            raise InputError.at(source, f"joint {brief(name)}", f"is a fixed joint in the URDF, so it cannot follow "
                                f"a knot column; its moving joints: {names_list(moving)}", keyword="joints")
        if name not in kinds:
            raise InputError.at(source, f"joint {brief(name)}", f"is not a joint of the URDF; its moving joints: "
                                f"{names_list(moving)}", keyword="joints")
    if len(set(wanted)) != len(wanted):
        dup = next(j for j in wanted if wanted.count(j) > 1)
        raise InputError.at(source, f"joint {brief(dup)}", "is named twice", keyword="joints")
    return wanted


def _armature(raw: Any, names: tuple[str, ...], source: str) -> np.ndarray:
    """``armature:`` as a list in column order or a mapping joint -> value (others 0)."""
    if isinstance(raw, dict):
        unknown = [k for k in raw if str(k) not in names]
        if unknown:
            raise InputError.at(source, f"dynamics.armature.{_key(unknown[0])}", f"is not a joint of the model; its "
                                f"joints: {names_list(names)}")
        values = [number(raw.get(j, 0.0), source, f"dynamics.armature.{j}") for j in names]
    elif isinstance(raw, (list, tuple)):
        values = number_row(raw, source, "dynamics.armature", len(names))
    else:
        raise InputError.at(source, "dynamics.armature", f"expected a list (one value per joint, in the table's "
                            f"order) or a mapping joint: value [kg m^2], got {brief(raw)}")
    for name, value in zip(names, values, strict=True):
        if value < 0:
            raise InputError.at(source, f"dynamics.armature.{name}", f"must be >= 0 [kg m^2], got {value:g}")
    return np.array(values, dtype=float)


def _payload(raw: Any, source: str) -> Payload:
    if not isinstance(raw, dict):
        raise InputError.at(source, "dynamics.payload", f"expected a mapping with mass [kg] and com [x, y, z] [m], "
                            f"got {brief(raw)}")
    unknown = [k for k in raw if k not in ("mass", "com")]
    if unknown:
        raise InputError.at(source, f"dynamics.payload.{_key(unknown[0])}", "unknown field; known fields: mass, com")
    if "mass" not in raw:
        raise InputError.at(source, "dynamics.payload.mass", "missing: give the payload's mass [kg]")
    mass = number(raw["mass"], source, "dynamics.payload.mass")
    if mass < 0:
        raise InputError.at(source, "dynamics.payload.mass", f"must be >= 0 [kg], got {mass:g}")
    com = number_row(raw.get("com", [0.0, 0.0, 0.0]), source, "dynamics.payload.com", 3)
    return Payload(mass=mass, com=(com[0], com[1], com[2]))


def _dynamics(raw: Any, names: tuple[str, ...], source: str) -> dict[str, Any]:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise InputError.at(source, "dynamics", f"expected a mapping with keys {', '.join(DYNAMICS_KEYS)}, got "
                            f"{brief(raw)}")
    unknown = [k for k in raw if k not in DYNAMICS_KEYS]
    if unknown:
        raise InputError.at(source, f"dynamics.{_key(unknown[0])}", f"unknown field; known fields: "
                            f"{', '.join(DYNAMICS_KEYS)}")
    out: dict[str, Any] = {}
    if raw.get("armature") is not None:
        out["armature"] = _armature(raw["armature"], names, source)
    if raw.get("gravity") is not None:
        out["gravity"] = np.array(number_row(raw["gravity"], source, "dynamics.gravity", 3))
    if raw.get("payload") is not None:
        out["payload"] = _payload(raw["payload"], source)
    return out


def _about_com(body: list) -> tuple[float, np.ndarray, np.ndarray]:
    mass, h, inertia = body
    if mass <= 0:
        return 0.0, np.zeros(3), inertia
    com = h / mass
    return mass, com, inertia - mass * (com @ com * np.eye(3) - np.outer(com, com))


def read_robot_model(path: str | Path, joints: tuple[str, ...] | list[str] | None = None,
                     dynamics: dict | None = None, *, dynamics_source: str | None = None) -> RobotModel:
    """The dynamics model of a URDF with link inertias.

    Parameters
    ----------
    path : str or Path
        A URDF (not xacro) whose links carry ``<inertial>`` elements.
    joints : sequence of str, optional
        The moving joints to model, in the order of a knot table's columns
        (the model's ``names``).  A moving joint left out is locked at its
        zero position (its links merge into its parent's body), as fingers
        a table does not drive.  Default: every moving joint, in tree order.
    dynamics : dict, optional
        A knot file's ``dynamics:`` section: ``armature`` (a list in column
        order, or ``{joint: value}``, others 0) [kg m^2 or kg], ``gravity``
        ``[x, y, z]`` in the root link's frame [m/s^2] (default
        ``[0, 0, -9.81]``), ``payload`` ``{mass, com}`` on the last joint's
        body, ``com`` in its frame [kg, m].
    dynamics_source : str, optional
        Where ``dynamics`` came from (the knot file), for messages; default ``dynamics``.

    Returns
    -------
    RobotModel
        Joints in tree order, columns in ``joints`` order, SI units.

    Raises
    ------
    InputError
        One line naming the file and the field: no ``<inertial>`` on any link
        (the inertials are missing), an unsafe or malformed URDF, a negative
        mass, an inertia that is not positive semi-definite or breaks the
        triangle inequality, a joint loop or several root links, a floating
        or planar joint, an unknown joint in ``joints`` (listing the URDF's),
        a mimic joint among them, or a bad ``dynamics`` entry.

    Examples
    --------
    >>> robot = read_robot_model("sample_knots/puma560_dynamics.urdf", joints=["j1", "j2", "j3", "j4", "j5", "j6"],
    ...                          dynamics={"armature": {"j1": 0.78}})
    >>> robot.names[:2], robot.kinds[0], robot.effort_limits()[:2].tolist(), float(robot.armature[0])
    (('j1', 'j2'), 'revolute', [97.6, 186.4], 0.78)
    >>> read_robot_model("sample_knots/puma560.urdf")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: sample_knots/puma560.urdf: no link has an <inertial>: the inertials are missing, \
so torques cannot be computed; give the links <inertial> elements (mass, origin, inertia)
    """
    root, source = _root(path)
    if not any(link.find("inertial") is not None for link in root.findall("link")):
        raise InputError(f"{source}: no link has an <inertial>: the inertials are missing, so torques cannot be "
                         "computed; give the links <inertial> elements (mass, origin, inertia)", keyword="urdf")
    base, children, links, all_joints = _tree(root, source)
    names = _selection(all_joints, joints, source)
    order, bodies = _walk(source, base, children, links, set(names))
    mimic = next((j["name"] for j in order if j["mimic"]), None)
    if mimic is not None:
        raise InputError.at(source, f"joint {mimic}", "is a mimic joint; the dynamics model drives every joint by its "
                            "own column: leave it out of the table (it is then locked at 0)", keyword="joints")
    return _model(source, order, bodies, names, _dynamics(dynamics, names, dynamics_source or "dynamics"))


def _model(source: str, order: list[dict], bodies: list, names: tuple[str, ...], extra: dict) -> RobotModel:
    tree_names = [j["name"] for j in order]
    merged = [_about_com(b) for b in bodies]
    armature = extra.get("armature")
    return RobotModel(
        joints=tuple(tree_names),
        parents=tuple(j["parent_body"] for j in order),
        kinds=tuple(j["kind"] for j in order),
        rotations=np.array([j["turn"] for j in order]),
        translations=np.array([j["shift"] for j in order]),
        axes=np.array([j["axis"] for j in order]),
        masses=np.array([m[0] for m in merged]),
        coms=np.array([m[1] for m in merged]),
        inertias=np.array([m[2] for m in merged]),
        efforts=tuple(j["effort"] for j in order),
        armature=None if armature is None else armature[[names.index(n) for n in tree_names]],
        gravity=extra.get("gravity", np.array([0.0, 0.0, -9.81])),
        payload=extra.get("payload"),
        columns=tuple(tree_names.index(n) for n in names),
        source=source,
    )
