"""Units: factors between a knot table's units and the SI units of ROS and robot descriptions.

A knot table lives in its own units (``deg``, ``mm``, ...) while URDF, MoveIt
and ROS messages speak SI (rad, m, s).  Time is always seconds, so one factor
converts a position and every derivative.
"""

from __future__ import annotations

import math

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief

__all__ = ["ACCEPTED_UNITS", "ANGULAR_KINDS", "LINEAR_KINDS", "from_si", "si_scale", "unit_of"]

#: spelling -> (canonical unit, factor to SI, what it measures)
_UNITS = {
    **dict.fromkeys(("deg", "degree", "degrees"), ("deg", math.pi / 180.0, "angle")),
    **dict.fromkeys(("rad", "radian", "radians"), ("rad", 1.0, "angle")),
    **dict.fromkeys(("m", "meter", "meters", "metre", "metres"), ("m", 1.0, "length")),
    **dict.fromkeys(("mm", "millimeter", "millimeters", "millimetre", "millimetres"), ("mm", 1e-3, "length")),
}

ACCEPTED_UNITS = "deg, degree(s), rad, radian(s), m, meter(s), metre(s), mm"

#: the joint kinds whose position is an angle, and those whose position is a length
ANGULAR_KINDS = ("revolute", "continuous")
LINEAR_KINDS = ("prismatic",)


def unit_of(units: str) -> tuple[str, float, str] | None:
    """``(canonical unit, factor to SI, "angle" or "length")`` for a unit spelling, or None when unknown."""
    return _UNITS.get(str(units).strip().lower())


def _check_ros_scale(ros_scale: float, source: str) -> float:
    try:
        factor = float(ros_scale)
    except (TypeError, ValueError):
        raise InputError.at(source, "ros_scale", f"expected a number, got {brief(ros_scale)}", keyword="ros_scale") from None
    if isinstance(ros_scale, bool) or not math.isfinite(factor) or factor <= 0:
        raise InputError.at(source, "ros_scale", f"must be a positive finite factor, got {brief(ros_scale)}", keyword="ros_scale")
    return factor


def _unknown_units(units: str, source: str, direction: str) -> InputError:
    return InputError.at(
        source, "units",
        # short, so that a long path before it cannot push the remedy out of the one line
        f"{brief(units, 30)} has no known {direction} (deg, rad, m, mm and their spellings); give ros_scale, "
        "the factor from the table's units to SI",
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
    known = unit_of(units)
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
    known = unit_of(units)
    if known is None:
        raise _unknown_units(units, source, "factor from SI")
    # exact for the common cases: 180/pi rather than 1/(pi/180)
    return {"deg": 180.0 / math.pi, "mm": 1000.0}.get(known[0], 1.0)
