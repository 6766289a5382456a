"""URDF: joint limits read from ``<joint><limit .../></joint>``, in SI units.

Only ``<joint name type>`` elements directly under ``<robot>`` and their
``<limit lower upper velocity effort/>`` are read; a DOCTYPE or ENTITY
declaration and unexpanded xacro are refused.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from minjerk_cli.errors import InputError
from minjerk_cli.io.files import read_text
from minjerk_cli.messages import brief
from minjerk_cli.model.limits import DescribedJoint
from minjerk_cli.model.validate import number

__all__ = ["URDF_KINDS", "check_limit", "joint_name_and_kind", "read_urdf", "urdf_root"]

URDF_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


_XACRO_NS = "{http://www.ros.org/wiki/xacro}"


# entity declarations only appear inside a DOCTYPE; refusing both keeps
# entity-expansion bombs out whatever the XML parser would do with them
_DTD = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


def urdf_root(path: str | Path, what: str = "a file") -> tuple[ET.Element, str]:
    """The ``<robot>`` element of a URDF and its source name, refusing DTDs, xacro and malformed XML.

    Raises
    ------
    InputError
        One line naming the file and what is wrong with it.
    """
    path = Path(path)
    source = str(path)
    text = read_text(path, what)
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
    return root, source


def joint_name_and_kind(node: ET.Element, index: int, source: str) -> tuple[str, str]:
    """A ``<joint>``'s name and type, refused in one line when either is missing or unknown."""
    name = node.get("name")
    if not name or not name.strip():
        raise InputError.at(source, f"joint #{index}", "has no name attribute")
    kind = node.get("type")
    if kind not in URDF_KINDS:
        raise InputError.at(source, f"joint {name}: type",
                            f"got {brief(kind)}; a URDF joint type is one of {', '.join(URDF_KINDS)}")
    return name, kind


def check_limit(node: ET.Element, name: str, kind: str, source: str) -> DescribedJoint:
    """A joint's ``<limit>``, validated as the limits reader validates it."""
    return _urdf_limit(node, name, kind, source)


def _urdf_limit(node: ET.Element, name: str, kind: str, source: str) -> DescribedJoint:
    limits = node.findall("limit")
    if len(limits) > 1:
        raise InputError.at(source, f"joint {name}", f"has {len(limits)} <limit> elements; a URDF joint has at most one")
    if not limits:
        return DescribedJoint(name=name, kind=kind)
    limit = limits[0]

    def attr(key: str) -> float | None:
        raw = limit.get(key)
        if raw is None:
            return None
        return number(raw, source, f"joint {name}: limit.{key}")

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
        if lo == hi:
            missing = [k for k, v in (("lower", lower), ("upper", upper)) if v is None]
            given = f"{' and '.join(missing)} missing (the URDF default is 0)" if missing else f"both {lo:g}"
            raise InputError.at(source, f"joint {name}: limit", f"lower and upper are {given}: the joint could not "
                                f"move; give its range, or make it a fixed joint")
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
    root, source = urdf_root(path)
    out: dict[str, DescribedJoint] = {}
    for index, node in enumerate(root.findall("joint"), start=1):
        name, kind = joint_name_and_kind(node, index, source)
        if name in out:
            raise InputError.at(source, f"joint {name}", "appears more than once (URDF joint names are unique)")
        out[name] = _urdf_limit(node, name, kind, source)
    return out
