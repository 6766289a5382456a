"""Validators every reader shares: numbers, rows of numbers, value tables, joint names.

A knot file, a CSV, a ROS message, a URDF, a MoveIt file and the Python API
all come through these functions, so a value is accepted or refused the same
way whatever carried it, with one message shape: ``source: field: problem``,
the value shown by :func:`~minjerk_cli.messages.brief`.  They allocate O(1)
beyond what they return.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief

__all__ = [
    "DERIVATIVE_SUFFIXES",
    "MAX_ABS_VALUE",
    "MAX_NAME_CHARS",
    "check_joint_names",
    "check_magnitude",
    "number",
    "number_row",
    "time_list",
    "value_table",
]

#: Derivative column suffixes the CSV writer appends to joint names.
DERIVATIVE_SUFFIXES = ("velocity", "acceleration", "jerk")

#: Knot values beyond this magnitude would overflow the squared jerk in double precision.
MAX_ABS_VALUE = 1e100


#: Longest joint name: a name becomes the name of its plot file, which the file system bounds.
MAX_NAME_CHARS = 100
#: Characters a joint name may not contain: they would break the CSV header or the ROS YAML.
_BAD_NAME_CHARS = (",", '"', "\n", "\r")


def check_magnitude(values: np.ndarray, joints: tuple[str, ...], source: str, fieldname: str) -> None:
    big = np.abs(values) > MAX_ABS_VALUE
    if big.any():
        i, j = np.argwhere(big)[0]
        raise InputError.at(source, fieldname, f"knot {i + 1}, joint {joints[j]}: {values[i, j]:g} is beyond "
                                               f"+-{MAX_ABS_VALUE:g}; the jerk cost would overflow (change units?)")


def check_joint_names(joints: tuple[str, ...], source: str, fieldname: str) -> None:
    """Refuse names an output could not carry faithfully.

    Empty, ``time``, CSV/YAML specials, surrounding white space, control
    characters, duplicates (without case), and a name equal to another's
    derivative column (``a`` and ``a_velocity``) all make a CSV that
    ``report``, ``check`` or ``resample`` could not read back as written.
    """
    for j in joints:
        if not j.strip():
            raise InputError.at(source, fieldname, "a joint name is empty")
        if len(j) > MAX_NAME_CHARS:
            raise InputError.at(source, fieldname, f"joint name {brief(j)} is {len(j)} characters long; use at most "
                                                   f"{MAX_NAME_CHARS} (each joint names its own plot file)")
        if j != j.strip():
            raise InputError.at(source, fieldname, f"joint name {brief(j)} has leading or trailing white space; "
                                                   "remove it")
        if any(ord(c) < 32 or 0x7F <= ord(c) <= 0x9F for c in j):
            raise InputError.at(source, fieldname, f"joint name {brief(j)} contains a control character; "
                                                   "use letters, digits, _ or -")
        if j.lower() == "time":
            raise InputError.at(source, fieldname, "'time' cannot be a joint name (it is the CSV's time column)")
        bad = next((c for c in _BAD_NAME_CHARS if c in j), None)
        if bad is not None:
            raise InputError.at(source, fieldname, f"joint name {brief(j)} contains {bad!r}, which would break the "
                                                   "CSV header; use letters, digits, _ or -")
    lowered = [j.lower() for j in joints]
    if len(set(lowered)) != len(lowered):
        dup = next(j for j in joints if lowered.count(j.lower()) > 1)
        raise InputError.at(source, fieldname, f"joint name {brief(dup)} appears more than once (names are compared "
                                               "without case)")
    generated = {f"{j}_{d}": j for j in lowered for d in DERIVATIVE_SUFFIXES}
    clash = next((j for j in joints if j.lower() in generated), None)
    if clash is not None:
        raise InputError.at(source, fieldname, f"joint name {brief(clash)} is the derivative column of joint "
                                               f"{brief(generated[clash.lower()])} in the CSV; rename one of them")


def value_table(raw: Any, source: str, fieldname: str) -> np.ndarray:
    """Knot values as a finite (L, J) float array, or an InputError naming the row."""
    if isinstance(raw, np.ndarray) and raw.dtype.kind in "fiub":
        arr = np.array(raw, dtype=float)
        if arr.ndim != 2:
            raise InputError.at(source, fieldname, f"expected one row per knot and one column per joint, shape "
                                                   f"(L, J); got shape {arr.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise InputError.at(source, f"{fieldname}[{i}][{j}]", f"expected a finite number, got {arr[i, j]!r}")
    else:
        if not isinstance(raw, (list, tuple, np.ndarray)):
            raise InputError.at(source, fieldname, f"expected a list of rows (one per knot), got {brief(raw)}")
        rows = [r.tolist() if isinstance(r, np.ndarray) else r for r in raw]
        if rows and not isinstance(rows[0], (list, tuple)):
            raise InputError.at(source, f"{fieldname}[0]", f"expected a list of numbers (one per joint), got "
                                                           f"{brief(rows[0])}")
        width = len(rows[0]) if rows else 0
        arr = np.array([number_row(r, source, f"{fieldname}[{i}]", width) for i, r in enumerate(rows)],
                       dtype=float).reshape(len(rows), width)
    if arr.shape[0] < 2:
        raise InputError.at(source, fieldname, f"needs at least 2 knots (start and end), got {arr.shape[0]}")
    if arr.shape[1] < 1:
        raise InputError.at(source, fieldname, "needs at least one joint (one value per knot)")
    return arr


def time_list(raw: Any, source: str) -> np.ndarray:
    """Knot times as a 1-D float array, or an InputError naming the entry."""
    if isinstance(raw, np.ndarray) and raw.dtype.kind in "fiu" and raw.ndim == 1:
        times = raw.astype(float)
        bad = ~np.isfinite(times)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError.at(source, f"times[{i}]", f"expected a finite number, got {times[i]!r}")
        return times
    if isinstance(raw, np.ndarray):
        raw = raw.tolist()
    if not isinstance(raw, (list, tuple)) or any(isinstance(t, (list, tuple)) for t in raw):
        raise InputError.at(source, "times", f"expected a list of knot times in seconds, got {brief(raw)}")
    return np.array([number(t, source, f"times[{i}]") for i, t in enumerate(raw)], dtype=float)


def number(value: Any, source: str, where: str, *, positive: bool = False, keyword: str | None = None) -> float:
    """One finite float from a YAML/CSV value, or an InputError naming it."""
    try:
        return _finite(value, source, where, positive)
    except InputError as exc:
        exc.keyword = keyword
        raise


def _finite(value: Any, source: str, where: str, positive: bool) -> float:
    if isinstance(value, bool) or value is None:
        raise InputError.at(source, where, f"expected a number, got {brief(value)}")
    if isinstance(value, str):
        text = value.strip()
        try:
            number = float(text)
        except ValueError:
            raise InputError.at(source, where, f"expected a number, got {brief(value)}") from None
    elif isinstance(value, (int, float, np.integer, np.floating)):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond the float range
            number = math.inf
    else:
        raise InputError.at(source, where, f"expected a number, got {brief(value)}")
    if not math.isfinite(number):
        raise InputError.at(source, where, f"expected a finite number, got {brief(value)}")
    if positive and number <= 0:
        raise InputError.at(source, where, f"must be positive, got {brief(value)}")
    return number


def number_row(row: Any, source: str, where: str, width: int) -> list[float]:
    if isinstance(row, np.ndarray) and row.ndim == 1:
        row = row.tolist()
    if not isinstance(row, (list, tuple)):
        raise InputError.at(source, where, f"expected a list of {width} numbers, got {brief(row)}")
    if len(row) != width:
        raise InputError.at(
            source, where,
            f"has {len(row)} values but the table has {width} joints; every row needs one value per joint",
        )
    return [number(v, source, f"{where}[{i}]") for i, v in enumerate(row)]
