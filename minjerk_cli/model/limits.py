"""Joint limits: the knot table's own, and one joint's as a robot description gives them.

:class:`JointLimits` holds per-joint bounds in the table's units (``inf``
means none); :class:`DescribedJoint` holds what a URDF or a MoveIt
``joint_limits.yaml`` says about one joint, in SI units, before
:func:`minjerk_cli.io.limits.merge_limits` converts and merges it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief
from minjerk_cli.model.validate import number

__all__ = ["LIMIT_KEYS", "DescribedJoint", "JointLimits", "check_limit_arrays", "parse_limits"]

#: The quantities a limit can bound, in the order reports show them.
LIMIT_KEYS = ("position", "velocity", "acceleration", "jerk")


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Per-joint kinematic limits; ``inf`` (or ``-inf``) means "no limit".

    Attributes
    ----------
    position_min, position_max : ndarray, shape (J,)
        Allowed position range [units].
    velocity, acceleration, jerk : ndarray, shape (J,)
        Largest allowed magnitude [units/s, units/s^2, units/s^3].
    """

    position_min: np.ndarray
    position_max: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def any(self) -> bool:
        """True when at least one finite limit is set."""
        return bool(
            np.isfinite(self.position_min).any() or np.isfinite(self.position_max).any()
            or np.isfinite(self.velocity).any() or np.isfinite(self.acceleration).any()
            or np.isfinite(self.jerk).any()
        )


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


def check_limit_arrays(lim: JointLimits, joints: tuple[str, ...], source: str) -> JointLimits:
    """A JointLimits built by hand, checked like the ``limits:`` of a file: one value per joint, ranges, signs."""
    n = len(joints)
    arrays = {}
    for key in ("position_min", "position_max", "velocity", "acceleration", "jerk"):
        try:
            arr = np.array(getattr(lim, key), dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError.at(source, f"limits.{key}", f"expected {n} numbers (one per joint), got "
                                                         f"{brief(getattr(lim, key))}") from None
        if arr.size != n:
            raise InputError.at(source, f"limits.{key}", f"has {arr.size} values but the table has {n} joints")
        if np.isnan(arr).any():
            raise InputError.at(source, f"limits.{key}", "NaN is not a limit; use inf for none")
        arrays[key] = arr
    bad = np.flatnonzero(arrays["position_min"] >= arrays["position_max"])
    if bad.size:
        j = int(bad[0])
        raise InputError.at(source, f"limits.{joints[j]}.position", f"min must be below max, got "
                                                                    f"[{arrays['position_min'][j]:g}, {arrays['position_max'][j]:g}]")
    for key in ("velocity", "acceleration", "jerk"):
        bad = np.flatnonzero(~(arrays[key] > 0))
        if bad.size:
            j = int(bad[0])
            raise InputError.at(source, f"limits.{joints[j]}.{key}", f"must be positive, got {arrays[key][j]:g}")
    return JointLimits(**arrays)


def parse_limits(raw: Any, joints: tuple[str, ...], source: str) -> JointLimits:
    if not isinstance(raw, dict):
        raise InputError.at(source, "limits", "expected a mapping from joint name to its limits")
    n = len(joints)
    pmin, pmax = np.full(n, -np.inf), np.full(n, np.inf)
    mags = {k: np.full(n, np.inf) for k in LIMIT_KEYS[1:]}
    for name, spec in raw.items():
        if name not in joints:
            raise InputError.at(source, f"limits.{name}", f"unknown joint; joints are {', '.join(joints)}")
        if not isinstance(spec, dict):
            raise InputError.at(source, f"limits.{name}", f"expected a mapping with keys {', '.join(LIMIT_KEYS)}")
        j = joints.index(name)
        for key, value in spec.items():
            where = f"limits.{name}.{key}"
            if key == "position":
                if not isinstance(value, (list, tuple)) or len(value) != 2:
                    raise InputError.at(source, where, f"expected [min, max], got {brief(value)}")
                lo, hi = (number(v, source, where) for v in value)
                if lo >= hi:
                    raise InputError.at(source, where, f"min must be below max, got [{lo:g}, {hi:g}]")
                pmin[j], pmax[j] = lo, hi
            elif key in mags:
                mags[key][j] = number(value, source, where, positive=True)
            else:
                raise InputError.at(source, where, f"unknown limit; known: {', '.join(LIMIT_KEYS)}")
    return JointLimits(pmin, pmax, mags["velocity"], mags["acceleration"], mags["jerk"])
