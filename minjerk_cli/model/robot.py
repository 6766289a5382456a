"""A rigid-body robot for inverse dynamics: a tree of moving joints and the bodies they carry.

:class:`RobotModel` is what :func:`minjerk_cli.io.urdf_dynamics.read_robot_model`
builds from a URDF with ``<inertial>`` elements and what
:mod:`minjerk_cli.core.dynamics` computes torques with.  Fixed joints are
already merged: every moving joint carries one body (its child link and every
link fixed to it) with one spatial inertia, in that joint's frame.  All
quantities are SI (m, kg, kg m^2, rad, N m, N, m/s^2).

Frames follow the URDF: the frame of joint ``i`` is the frame of its child
link.  It sits at ``translations[i]`` with axes ``rotations[i]`` in the frame
of the parent joint (the robot's root link for a joint whose parent is the
base), and then moves by ``q`` about (revolute, continuous) or along
(prismatic) ``axes[i]``, a unit vector in joint ``i``'s own frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief, names_list

__all__ = ["JOINT_KINDS", "Payload", "RobotModel", "check_inertia", "spatial_inertia"]

#: Moving joint kinds the dynamics model knows (fixed joints are merged away).
JOINT_KINDS = ("revolute", "continuous", "prismatic")

#: Relative slack on the inertia checks: URDFs print inertias to about six significant digits.
_INERTIA_SLACK = 1e-6


def _fmt(value: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in np.ravel(value)) + "]"


def check_inertia(mass: float, com: np.ndarray, inertia: np.ndarray, source: str, where: str) -> None:
    """Refuse a rigid body that no matter can have.

    ``mass`` must be finite and ``>= 0``; ``inertia`` (3x3, about the centre
    of mass) symmetric, positive semi-definite, and its principal moments must
    keep the triangle inequality (each at most the sum of the other two), to
    a relative slack of 1e-6 of its trace for six-digit files.

    Parameters
    ----------
    mass : float
        [kg].
    com : ndarray, shape (3,)
        Centre of mass [m].
    inertia : ndarray, shape (3, 3)
        Rotational inertia about the centre of mass [kg m^2].
    source, where : str
        The file and the element (``link forearm: inertial``), for the message.

    Raises
    ------
    InputError
        Naming ``where`` and the offending value.

    Examples
    --------
    >>> check_inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0]), "arm.urdf", "link a: inertial")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: arm.urdf: link a: inertial.inertia: principal moments [1, 1, 3] break the \
triangle inequality (each must be at most the sum of the other two): no rigid body has them
    """
    if not np.isfinite(mass) or mass < 0:
        raise InputError.at(source, f"{where}.mass", f"must be a finite number >= 0 [kg], got {brief(mass)}")
    if not np.all(np.isfinite(com)):
        raise InputError.at(source, f"{where}.origin", f"centre of mass must be finite, got {_fmt(com)}")
    inertia = np.asarray(inertia, dtype=float)
    if not np.all(np.isfinite(inertia)):
        raise InputError.at(source, f"{where}.inertia", f"must be finite, got {_fmt(inertia)}")
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > 1e-12 * scale:
        raise InputError.at(source, f"{where}.inertia", f"must be symmetric, got {_fmt(inertia)}")
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    slack = _INERTIA_SLACK * max(float(moments.sum()), 0.0) + 1e-300
    if moments[0] < -slack:
        raise InputError.at(source, f"{where}.inertia", f"is not positive semi-definite (principal moments "
                            f"{_fmt(moments)}); every moment of inertia is >= 0")
    if moments[2] > moments[0] + moments[1] + slack:
        raise InputError.at(source, f"{where}.inertia", f"principal moments {_fmt(moments)} break the triangle "
                            "inequality (each must be at most the sum of the other two): no rigid body has them")


def spatial_inertia(mass: float, com: np.ndarray, inertia: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """A body's inertia about its frame's origin: ``(mass, first moment m c, rotational inertia)``.

    The origin's rotational inertia is ``I_c + m (|c|^2 E - c c^T)`` (the
    parallel-axis theorem).  In this form bodies add: merging fixed links is
    a sum once each is expressed in the same frame.

    Examples
    --------
    >>> m, h, i0 = spatial_inertia(2.0, np.array([0.5, 0.0, 0.0]), np.zeros((3, 3)))
    >>> h.tolist(), np.diag(i0).tolist()
    ([1.0, 0.0, 0.0], [0.0, 0.5, 0.5])
    """
    com = np.asarray(com, dtype=float)
    return float(mass), mass * com, np.asarray(inertia, dtype=float) + mass * (com @ com * np.eye(3)
                                                                               - np.outer(com, com))


@dataclass(frozen=True)
class Payload:
    """A point mass carried by the last link (a tool, a load): mass [kg], centre [m] in the last joint's frame."""

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _readonly(value, shape: tuple[int, ...], source: str, what: str) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise InputError.at(source, what, f"expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError.at(source, what, "must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A fixed-base tree of moving joints with their merged bodies, validated on construction.

    Attributes
    ----------
    joints : tuple of str
        Moving joint names in tree order (every parent before its children).
    parents : tuple of int
        Index (into ``joints``) of each joint's parent joint; -1 for the base.
    kinds : tuple of str
        ``revolute``, ``continuous`` or ``prismatic``.
    rotations : ndarray, shape (J, 3, 3)
        Fixed rotation from the parent joint's frame to this joint's frame
        (fixed links between them merged), before the joint moves.
    translations : ndarray, shape (J, 3)
        Origin of this joint's frame in the parent joint's frame [m].
    axes : ndarray, shape (J, 3)
        Unit joint axis in this joint's frame.
    masses : ndarray, shape (J,)
        Mass of the body the joint moves (its child link and every link fixed to it) [kg].
    coms : ndarray, shape (J, 3)
        That body's centre of mass in the joint's frame [m].
    inertias : ndarray, shape (J, 3, 3)
        That body's rotational inertia about its centre of mass, axes of the joint's frame [kg m^2].
    efforts : tuple of (float or None)
        Effort limit per joint [N m or N]; None where the URDF gives none.
    armature : ndarray, shape (J,)
        Reflected rotor inertia per joint [kg m^2 or kg]: adds ``armature * qdd`` to the torque.
    gravity : ndarray, shape (3,)
        Gravitational acceleration in the root link's frame [m/s^2].
    payload : Payload or None
        A point mass on the last joint's body, kept apart from its inertia.
    columns : tuple of int
        For each column of ``q`` the dynamics functions take (a knot table's
        joint order), the index of its joint in ``joints``; default tree order.
    source : str
        Where the model came from (the URDF's path), for messages.

    Examples
    --------
    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",),
    ...                    rotations=np.eye(3)[None], translations=np.zeros((1, 3)), axes=[[0, 0, 1]],
    ...                    masses=[2.0], coms=[[0.5, 0, 0]], inertias=np.zeros((1, 3, 3)), efforts=(10.0,))
    >>> robot.names, robot.effort_limits().tolist()
    (('j1',), [10.0])
    """

    joints: tuple[str, ...]
    parents: tuple[int, ...]
    kinds: tuple[str, ...]
    rotations: np.ndarray
    translations: np.ndarray
    axes: np.ndarray
    masses: np.ndarray
    coms: np.ndarray
    inertias: np.ndarray
    efforts: tuple[float | None, ...]
    armature: np.ndarray | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    payload: Payload | None = None
    columns: tuple[int, ...] | None = None
    source: str = "robot"

    def __post_init__(self) -> None:
        source, n = self.source, len(self.joints)
        if n < 1:
            raise InputError(f"{source}: the robot has no moving joint")
        if len(set(self.joints)) != n:
            dup = next(j for j in self.joints if self.joints.count(j) > 1)
            raise InputError.at(source, f"joint {brief(dup)}", "appears more than once")
        for what, seq in (("parents", self.parents), ("kinds", self.kinds), ("efforts", self.efforts)):
            if len(seq) != n:
                raise InputError.at(source, what, f"has {len(seq)} entries for {n} joints")
        for i, (name, parent, kind) in enumerate(zip(self.joints, self.parents, self.kinds, strict=True)):
            if not -1 <= parent < i:
                raise InputError.at(source, f"joint {name}: parent", f"index {parent} is not an earlier joint (tree "
                                    "order puts every parent before its children)")
            if kind not in JOINT_KINDS:
                raise InputError.at(source, f"joint {name}: kind", f"got {brief(kind)}; one of {', '.join(JOINT_KINDS)}")
        self._arrays(source, n)
        self._check_joints(source)
        self._check_extras(source, n)

    def _arrays(self, source: str, n: int) -> None:
        put = object.__setattr__
        put(self, "joints", tuple(self.joints))
        put(self, "parents", tuple(int(p) for p in self.parents))
        put(self, "kinds", tuple(self.kinds))
        put(self, "rotations", _readonly(self.rotations, (n, 3, 3), source, "rotations"))
        put(self, "translations", _readonly(self.translations, (n, 3), source, "translations"))
        put(self, "axes", _readonly(self.axes, (n, 3), source, "axes"))
        put(self, "masses", _readonly(self.masses, (n,), source, "masses"))
        put(self, "coms", _readonly(self.coms, (n, 3), source, "coms"))
        put(self, "inertias", _readonly(self.inertias, (n, 3, 3), source, "inertias"))
        put(self, "armature", _readonly(np.zeros(n) if self.armature is None else self.armature, (n,), source,
                                        "armature"))
        put(self, "gravity", _readonly(self.gravity, (3,), source, "gravity"))
        put(self, "columns", tuple(range(n)) if self.columns is None else tuple(int(c) for c in self.columns))

    def _check_joints(self, source: str) -> None:
        for i, name in enumerate(self.joints):
            rot = self.rotations[i]
            if np.abs(rot.T @ rot - np.eye(3)).max() > 1e-9 or np.linalg.det(rot) < 0:
                raise InputError.at(source, f"joint {name}: rotation", f"is not a rotation matrix: {_fmt(rot)}")
            if abs(np.linalg.norm(self.axes[i]) - 1.0) > 1e-9:
                raise InputError.at(source, f"joint {name}: axis", f"must be a unit vector, got {_fmt(self.axes[i])}")
            check_inertia(float(self.masses[i]), self.coms[i], self.inertias[i], source, f"joint {name}: body")
            effort = self.efforts[i]
            if effort is not None and not (np.isfinite(effort) and effort > 0):
                raise InputError.at(source, f"joint {name}: effort", f"must be a positive number or None, got "
                                    f"{brief(effort)}")
            if self.armature[i] < 0:
                raise InputError.at(source, f"joint {name}: armature", f"must be >= 0, got {self.armature[i]:g}")

    def _check_extras(self, source: str, n: int) -> None:
        if sorted(self.columns) != list(range(len(self.columns))) or len(self.columns) != n:
            raise InputError.at(source, "columns", f"must name each of the {n} joints once, got {list(self.columns)}")
        if self.payload is not None:
            mass, com = self.payload.mass, np.asarray(self.payload.com, dtype=float)
            if not (np.isfinite(mass) and mass >= 0) or com.shape != (3,) or not np.all(np.isfinite(com)):
                raise InputError.at(source, "payload", f"needs a finite mass >= 0 and a com [x, y, z], got mass "
                                    f"{brief(mass)}, com {brief(self.payload.com)}")

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in column order: the order of the columns of ``q``, ``qd``, ``qdd`` and the torques."""
        return tuple(self.joints[c] for c in self.columns)

    def effort_limits(self) -> np.ndarray:
        """Effort limit per column [N m or N]; ``inf`` where none is given."""
        return np.array([np.inf if self.efforts[c] is None else self.efforts[c] for c in self.columns])

    def with_columns(self, names: tuple[str, ...] | list[str]) -> RobotModel:
        """The same robot with its columns in the order of ``names`` (each a joint of the model, once).

        Raises
        ------
        InputError
            On an unknown name, listing the model's joints, or a joint missing or repeated.
        """
        names = tuple(names)
        unknown = [j for j in names if j not in self.joints]
        if unknown:
            raise InputError.at(self.source, f"joint {brief(unknown[0])}", f"is not a moving joint of the robot; "
                                f"its moving joints: {names_list(self.joints)}")
        if len(set(names)) != len(names) or len(names) != len(self.joints):
            missing = [j for j in self.joints if j not in names]
            raise InputError.at(self.source, "joints", f"the columns must name every moving joint once; missing: "
                                f"{names_list(missing) if missing else '(none, but one is repeated)'}")
        return replace(self, columns=tuple(self.joints.index(j) for j in names))

    def bodies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per joint, its body about the joint frame's origin: masses (J,), first moments (J, 3), inertias (J, 3, 3).

        The payload is added to the last joint's body here (see :func:`spatial_inertia`).
        """
        parts = [spatial_inertia(m, c, i) for m, c, i in zip(self.masses, self.coms, self.inertias, strict=True)]
        masses = np.array([p[0] for p in parts])
        moments = np.array([p[1] for p in parts])
        inertias = np.array([p[2] for p in parts])
        if self.payload is not None and self.payload.mass > 0:
            m, h, i0 = spatial_inertia(self.payload.mass, np.asarray(self.payload.com, dtype=float), np.zeros((3, 3)))
            masses[-1] += m
            moments[-1] += h
            inertias[-1] += i0
        return masses, moments, inertias

