"""Load and validate knot tables (YAML or CSV) into one typed object.

A knot table is what the user knows about a motion: the joint names, the knot
values (one row per knot, one column per joint), when each knot is reached,
and the controller's sample period ``h``.  Everything here is validated
against the discrete problem of Simon (1993), section 3: the knots sit on the
``h`` grid, at least three samples apart, so that the end conditions of
Eq. (20) and the knot constraints never fall on the same sample.

Every problem raises :class:`~minjerk_cli.errors.InputError` with a one-line
message naming the file, the field, the knot or joint, the offending value
and what would be accepted.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError

#: Knots closer than this many samples would put two constraints of Eq. (20)
#: on neighbouring samples (the paper's grid has M = 10).
MIN_KNOT_SPACING = 3
#: A two-knot table holds three samples at rest at each end (theta_0..theta_2
#: and theta_{N-2}..theta_N), so it needs N >= 5.
MIN_TWO_KNOT_SAMPLES = 5
#: Relative slack when deciding that a time is a whole number of samples.
GRID_RTOL = 1e-9
#: Above 2**53 a float cannot tell neighbouring sample indices apart (and the
#: index soon overflows int64), so the grid checks would be meaningless.
MAX_SAMPLES = 2**53

_TOP_LEVEL_KEYS = (
    "name", "description", "units", "joints", "sample_period", "duration",
    "times", "knots", "tolerance", "limits", "start", "end", "urdf", "joint_limits",
)
_STATE_KEYS = ("velocity", "acceleration")
#: Derivative column suffixes the CSV writer appends to joint names.
DERIVATIVE_SUFFIXES = ("velocity", "acceleration", "jerk")
_LIMIT_KEYS = ("position", "velocity", "acceleration", "jerk")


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


@dataclass(frozen=True, eq=False)
class BoundaryState:
    """Velocity and acceleration of every joint at one end of the motion.

    Attributes
    ----------
    velocity, acceleration : ndarray, shape (J,)
        [units/s], [units/s^2]; zeros mean at rest.
    """

    velocity: np.ndarray
    acceleration: np.ndarray

    @property
    def at_rest(self) -> bool:
        """True when both are zero for every joint."""
        return not (np.any(self.velocity) or np.any(self.acceleration))

    @classmethod
    def rest(cls, n_joints: int) -> BoundaryState:
        """Zero velocity and acceleration."""
        return cls(np.zeros(n_joints), np.zeros(n_joints))


@dataclass(frozen=True, eq=False)
class Knots:
    """A validated knot table: what the user knows about a motion.

    Building one validates it exactly as a knot file is validated.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s]: increasing, the first 0, each on the ``h`` grid and
        at least three samples from its neighbours.
    values : array_like, shape (L, J)
        Knot values [units], one row per knot, one column per joint.
    sample_period : float
        ``h`` [s], the controller period and the grid of the discrete problem.
    joints : sequence of str, optional
        Joint names, unique (default ``j1 .. jJ``).
    units : str
        Unit of the values, carried into every output (``deg``, ``rad``, ``mm``, ...).
    name : str
        Title (default: the source).
    source : str
        Where the table came from, used in every message.
    tolerance : array_like or mapping, optional
        Half-width of each knot's band [units]: a number, one per joint, one
        per knot and joint (L, J), or ``{joint: number}``; the end knots are
        always exact.
    limits : JointLimits or mapping, optional
        Joint limits, or ``{joint: {position: [lo, hi], velocity, acceleration, jerk}}``.
    start, end : BoundaryState or mapping, optional
        ``{velocity: [...], acceleration: [...]}`` at t = 0 and t = T
        (default: at rest; a key left out is zero).
    limit_sources : mapping, optional
        ``{joint: {quantity: source}}``: where each limit came from (the knot
        file, a URDF, a MoveIt ``joint_limits.yaml``), for the report.

    Raises
    ------
    InputError
        With a one-line message naming the source, the field, the knot or
        joint, the value and what would be accepted.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> k = mj.Knots(times=[0, 1.2, 2.0], values=[[0, 10], [30, 5], [10, 0]],
    ...              sample_period=0.01, joints=["shoulder", "elbow"], units="deg")
    >>> k.n_knots, k.n_joints, k.duration
    (3, 2, 2.0)
    >>> mj.Knots(times=[0, 0.013], values=[[0], [1]], sample_period=0.01)
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: Knots: times[1]: knot 2 at t = 0.013 s is not on the sample grid of h = 0.01 s (1.3 samples); use a multiple of h, e.g. 0.01 or 0.02
    """

    times: np.ndarray
    values: np.ndarray
    sample_period: float
    joints: tuple[str, ...] | None = None
    units: str = ""
    name: str = ""
    source: str = "Knots"
    tolerance: np.ndarray | None = None
    limits: JointLimits | None = None
    start: BoundaryState | None = None
    end: BoundaryState | None = None
    limit_sources: dict | None = None

    def __post_init__(self) -> None:
        src = str(self.source)
        put = object.__setattr__
        put(self, "source", src)
        h = _number(self.sample_period, src, "sample_period", positive=True)
        put(self, "sample_period", h)
        values = _value_table(self.values, src, "values")
        put(self, "values", values)
        n_knots, n_joints = values.shape
        if self.joints is None:
            joints = tuple(f"j{j + 1}" for j in range(n_joints))
        else:
            if isinstance(self.joints, str) or not all(isinstance(j, str) for j in self.joints):
                raise InputError.at(src, "joints", f"expected a list of joint names (text), got {_brief(self.joints)}")
            joints = tuple(self.joints)
        if len(joints) != n_joints:
            raise InputError.at(src, "joints", f"{len(joints)} names for {n_joints} columns of values; "
                                               "give one name per joint")
        check_joint_names(joints, src, "joints")
        put(self, "joints", joints)
        _check_magnitude(values, joints, src, "values")
        put(self, "times", _finish_times(_time_list(self.times, src), None, n_knots, h, src))
        put(self, "units", str(self.units or ""))
        put(self, "name", str(self.name or ""))
        if self.tolerance is not None:
            raw = self.tolerance.tolist() if isinstance(self.tolerance, np.ndarray) else self.tolerance
            put(self, "tolerance", _parse_tolerance(raw, n_knots, joints, src))
        if isinstance(self.limits, JointLimits):
            put(self, "limits", _check_limit_arrays(self.limits, joints, src))
        elif self.limits is not None:
            put(self, "limits", _parse_limits(self.limits, joints, src))
        for end in ("start", "end"):
            put(self, end, _parse_state(getattr(self, end), joints, src, end))

    @property
    def n_knots(self) -> int:
        """L, the number of knots."""
        return int(self.values.shape[0])

    @property
    def n_joints(self) -> int:
        """J, the number of joints."""
        return int(self.values.shape[1])

    @property
    def duration(self) -> float:
        """T [s], the time of the last knot."""
        return float(self.times[-1])

    @property
    def knot_index(self) -> np.ndarray:
        """Sample index of every knot, shape (L,), ``knot_index[-1] == N``."""
        return np.rint(self.times / self.sample_period).astype(np.int64)

    @property
    def at_rest(self) -> bool:
        """True when the motion starts and ends at rest."""
        return self.start.at_rest and self.end.at_rest

    def with_duration(self, duration: float) -> Knots:
        """The same knots re-timed to a new duration (knot times scale with T).

        Raises InputError when the new times are not on the ``h`` grid.
        """
        scaled = self.times * (duration / self.duration)
        grid = _grid_indices(scaled, self.sample_period, self.source, "duration")
        times = grid_times(grid, self.sample_period)
        _check_spacing(grid, times, self.sample_period, self.source, "duration")
        return replace(self, times=times)

    def with_times(self, times: np.ndarray) -> Knots:
        """The same knots at new times (validated like a file's ``times``)."""
        return replace(self, times=np.asarray(times, dtype=float))

    def with_tolerance(self, band: float) -> Knots:
        """The same knots with one tolerance band ``+-band`` [units] on every interior knot.

        Raises InputError for a negative or non-finite band.
        """
        value = _number(band, self.source, "knot_tolerance", keyword="knot_tolerance")
        if value < 0:
            raise InputError.at(self.source, "knot_tolerance", f"must be >= 0, got {value:g}", keyword="knot_tolerance")
        tol = np.full(self.values.shape, value)
        tol[0] = tol[-1] = 0.0
        return replace(self, tolerance=tol)


# ---------------------------------------------------------------------------
# scalar helpers


def grid_times(index: np.ndarray, h: float) -> np.ndarray:
    """Times ``index * h`` [s] at 12 significant digits.

    Drops the last-bit noise of the product (132 * 0.1 = 13.200000000000001)
    so reports and durations read as the user wrote them; 12 digits keep
    every grid point distinct for any N the memory check allows.
    """
    return np.array([seconds(t) for t in np.asarray(index) * h])


def seconds(t: float) -> float:
    """A time [s] at 12 significant digits, as reports and durations show it (13.2, not 13.200000000000001)."""
    return float(f"{float(t):.12g}")


#: Knot values beyond this magnitude would overflow the squared jerk in double precision.
MAX_ABS_VALUE = 1e100
#: Characters a joint name may not contain: they would break the CSV header or the ROS YAML.
_BAD_NAME_CHARS = (",", '"', "\n", "\r")


def _check_magnitude(values: np.ndarray, joints: tuple[str, ...], source: str, fieldname: str) -> None:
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
        if j != j.strip():
            raise InputError.at(source, fieldname, f"joint name {_brief(j)} has leading or trailing white space; "
                                                   "remove it")
        if any(ord(c) < 32 or 0x7F <= ord(c) <= 0x9F for c in j):
            raise InputError.at(source, fieldname, f"joint name {_brief(j)} contains a control character; "
                                                   "use letters, digits, _ or -")
        if j.lower() == "time":
            raise InputError.at(source, fieldname, "'time' cannot be a joint name (it is the CSV's time column)")
        bad = next((c for c in _BAD_NAME_CHARS if c in j), None)
        if bad is not None:
            raise InputError.at(source, fieldname, f"joint name {_brief(j)} contains {bad!r}, which would break the "
                                                   "CSV header; use letters, digits, _ or -")
    lowered = [j.lower() for j in joints]
    if len(set(lowered)) != len(lowered):
        dup = next(j for j in joints if lowered.count(j.lower()) > 1)
        raise InputError.at(source, fieldname, f"joint name {_brief(dup)} appears more than once (names are compared "
                                               "without case)")
    generated = {f"{j}_{d}": j for j in lowered for d in DERIVATIVE_SUFFIXES}
    clash = next((j for j in joints if j.lower() in generated), None)
    if clash is not None:
        raise InputError.at(source, fieldname, f"joint name {_brief(clash)} is the derivative column of joint "
                                               f"{_brief(generated[clash.lower()])} in the CSV; rename one of them")


def _brief(value: Any, limit: int = 60) -> str:
    """A repr for messages: bounded length, control characters escaped."""
    from minjerk_cli.safe_yaml import brief

    return brief(value, limit)


def _value_table(raw: Any, source: str, fieldname: str) -> np.ndarray:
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
            raise InputError.at(source, fieldname, f"expected a list of rows (one per knot), got {_brief(raw)}")
        rows = [r.tolist() if isinstance(r, np.ndarray) else r for r in raw]
        if rows and not isinstance(rows[0], (list, tuple)):
            raise InputError.at(source, f"{fieldname}[0]", f"expected a list of numbers (one per joint), got "
                                                           f"{_brief(rows[0])}")
        width = len(rows[0]) if rows else 0
        arr = np.array([_number_row(r, source, f"{fieldname}[{i}]", width) for i, r in enumerate(rows)],
                       dtype=float).reshape(len(rows), width)
    if arr.shape[0] < 2:
        raise InputError.at(source, fieldname, f"needs at least 2 knots (start and end), got {arr.shape[0]}")
    if arr.shape[1] < 1:
        raise InputError.at(source, fieldname, "needs at least one joint (one value per knot)")
    return arr


def _time_list(raw: Any, source: str) -> np.ndarray:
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
        raise InputError.at(source, "times", f"expected a list of knot times in seconds, got {_brief(raw)}")
    return np.array([_number(t, source, f"times[{i}]") for i, t in enumerate(raw)], dtype=float)


def _parse_state(raw: Any, joints: tuple[str, ...], source: str, end: str) -> BoundaryState:
    """``{velocity: [...], acceleration: [...]}`` -> BoundaryState (a key left out is zero)."""
    n = len(joints)
    if raw is None:
        return BoundaryState.rest(n)
    if isinstance(raw, BoundaryState):
        raw = {"velocity": raw.velocity, "acceleration": raw.acceleration}
    if not isinstance(raw, dict):
        raise InputError.at(source, end, f"expected a mapping with velocity and/or acceleration (one value per "
                                         f"joint), got {_brief(raw)}")
    unknown = [k for k in raw if k not in _STATE_KEYS]
    if unknown:
        raise InputError.at(source, f"{end}.{unknown[0]}", f"unknown key; known: {', '.join(_STATE_KEYS)}")
    out = {}
    for key in _STATE_KEYS:
        value = raw.get(key)
        if value is None:
            out[key] = np.zeros(n)
            continue
        if isinstance(value, np.ndarray):
            value = value.tolist()
        out[key] = np.array(_number_row(value, source, f"{end}.{key}", n))
    _check_magnitude(np.stack([out["velocity"], out["acceleration"]]), joints, source, end)
    return BoundaryState(out["velocity"], out["acceleration"])


def _number(value: Any, source: str, where: str, *, positive: bool = False, keyword: str | None = None) -> float:
    """One finite float from a YAML/CSV value, or an InputError naming it."""
    try:
        return _finite(value, source, where, positive)
    except InputError as exc:
        exc.keyword = keyword
        raise


def _finite(value: Any, source: str, where: str, positive: bool) -> float:
    if isinstance(value, bool) or value is None:
        raise InputError.at(source, where, f"expected a number, got {_brief(value)}")
    if isinstance(value, str):
        text = value.strip()
        try:
            number = float(text)
        except ValueError:
            raise InputError.at(source, where, f"expected a number, got {_brief(value)}") from None
    elif isinstance(value, (int, float, np.integer, np.floating)):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond the float range
            number = math.inf
    else:
        raise InputError.at(source, where, f"expected a number, got {_brief(value)}")
    if not math.isfinite(number):
        raise InputError.at(source, where, f"expected a finite number, got {_brief(value)}")
    if positive and number <= 0:
        raise InputError.at(source, where, f"must be positive, got {_brief(value)}")
    return number


def _number_row(row: Any, source: str, where: str, width: int) -> list[float]:
    if isinstance(row, np.ndarray) and row.ndim == 1:
        row = row.tolist()
    if not isinstance(row, (list, tuple)):
        raise InputError.at(source, where, f"expected a list of {width} numbers, got {_brief(row)}")
    if len(row) != width:
        raise InputError.at(
            source, where,
            f"has {len(row)} values but the table has {width} joints; every row needs one value per joint",
        )
    return [_number(v, source, f"{where}[{i}]") for i, v in enumerate(row)]


# ---------------------------------------------------------------------------
# the time grid


def _check_sample_count(samples: float, h: float, duration: float, source: str) -> None:
    """Refuse a grid whose sample count no index can hold (``samples`` may be inf)."""
    if not samples <= MAX_SAMPLES:
        raise InputError.at(
            source, "sample_period",
            f"h = {h:g} s gives {samples:.3g} samples over T = {duration:g} s, more than the "
            f"{MAX_SAMPLES:.3g} a sample index can hold (and far more than memory); use a larger sample_period",
        )


def _grid_indices(times: np.ndarray, h: float, source: str, fieldname: str) -> np.ndarray:
    """Sample index of each time, or an InputError for a time off the grid."""
    with np.errstate(over="ignore"):  # a denormal h: the count is inf, refused next
        ratio = times / h
    _check_sample_count(float(np.max(np.abs(ratio))), h, float(np.max(np.abs(times))), source)
    index = np.rint(ratio)
    off = np.abs(ratio - index) > GRID_RTOL * np.maximum(1.0, np.abs(ratio))
    if off.any():
        j = int(np.argmax(off))
        raise InputError.at(
            source, f"{fieldname}[{j}]",
            f"knot {j + 1} at t = {times[j]:g} s is not on the sample grid of h = {h:g} s "
            f"({ratio[j]:.6g} samples); use a multiple of h, e.g. {np.floor(ratio[j]) * h:g} "
            f"or {np.ceil(ratio[j]) * h:g}",
        )
    return index.astype(np.int64)


def _check_spacing(index: np.ndarray, times: np.ndarray, h: float, source: str, fieldname: str) -> None:
    gaps = np.diff(index)
    if index.size == 2 and gaps[0] < MIN_TWO_KNOT_SAMPLES:
        raise InputError.at(
            source, fieldname,
            f"a two-knot table needs at least {MIN_TWO_KNOT_SAMPLES} samples between its knots "
            f"(three samples rest at each end), got {int(gaps[0])} at h = {h:g} s; "
            f"use a duration of at least {MIN_TWO_KNOT_SAMPLES * h:g} s or a smaller sample_period",
        )
    close = np.flatnonzero(gaps < MIN_KNOT_SPACING)
    if close.size:
        j = int(close[0])
        raise InputError.at(
            source, fieldname,
            f"knots {j + 1} and {j + 2} (t = {times[j]:g} s and {times[j + 1]:g} s) are "
            f"{int(gaps[j])} sample(s) apart at h = {h:g} s; knots must be at least "
            f"{MIN_KNOT_SPACING} samples ({MIN_KNOT_SPACING * h:g} s) apart",
        )


def _equal_times(duration: float, n_knots: int, h: float, source: str) -> np.ndarray:
    """Eq. (15): L knots equally spaced over [0, T], each on the h grid (Eq. 16)."""
    per_interval = duration / ((n_knots - 1) * h)
    _check_sample_count(per_interval * (n_knots - 1), h, duration, source)
    whole = round(per_interval)
    if abs(per_interval - whole) > GRID_RTOL * max(1.0, per_interval) or whole < 1:
        # suggest only spacings that _check_spacing accepts
        # the controller period is fixed: suggest durations at this h, not another h
        fewest = MIN_TWO_KNOT_SAMPLES if n_knots == 2 else MIN_KNOT_SPACING
        options = sorted({max(m, fewest) for m in (math.floor(per_interval), math.ceil(per_interval))})
        hint = " or ".join(f"{seconds(m * (n_knots - 1) * h):g} s (M = {m})" for m in options)
        raise InputError.at(
            source, "duration",
            f"T/((L-1)h) = {duration:g}/({n_knots - 1}*{h:g}) = {per_interval:.6g} samples per knot "
            f"interval is not a whole number; at h = {h:g} s use a duration of {hint}, or give explicit times",
        )
    index = np.arange(n_knots, dtype=np.int64) * whole
    return grid_times(index, h)


def _finish_times(
    times: np.ndarray | None, duration: float | None, n_knots: int, h: float, source: str,
) -> np.ndarray:
    if times is None:
        if duration is None:
            raise InputError.at(
                source, "duration",
                "missing: give the duration T in seconds (knots equally spaced) or explicit times",
            )
        times = _equal_times(duration, n_knots, h, source)
    else:
        if times.size != n_knots:
            raise InputError.at(source, "times", f"has {times.size} entries but there are {n_knots} knots")
        if abs(times[0]) > GRID_RTOL * h:
            raise InputError.at(source, "times[0]", f"the first knot must be at t = 0, got {times[0]:g}")
        steps = np.diff(times)
        if (steps <= 0).any():
            j = int(np.argmax(steps <= 0))
            raise InputError.at(
                source, f"times[{j + 1}]",
                f"knot times must increase: knot {j + 2} at t = {times[j + 1]:g} s is not after "
                f"knot {j + 1} at t = {times[j]:g} s",
            )
    fieldname = "times" if duration is None else "duration"
    index = _grid_indices(times, h, source, fieldname)
    on_grid = grid_times(index, h)
    _check_spacing(index, on_grid, h, source, fieldname)
    return on_grid


# ---------------------------------------------------------------------------
# tolerance bands and limits (used by the tolerance/quintic solvers and checks)


def _parse_tolerance(raw: Any, n_knots: int, joints: tuple[str, ...], source: str) -> np.ndarray:
    """Scalar, one per joint, or one per knot and joint -> (L, J), ends zero."""
    n_joints = len(joints)
    if isinstance(raw, (list, tuple)) and raw and isinstance(raw[0], (list, tuple)):
        if len(raw) != n_knots:
            raise InputError.at(source, "tolerance", f"has {len(raw)} rows but there are {n_knots} knots")
        band = np.array([_number_row(r, source, f"tolerance[{i}]", n_joints) for i, r in enumerate(raw)])
    elif isinstance(raw, (list, tuple)):
        band = np.tile(_number_row(raw, source, "tolerance", n_joints), (n_knots, 1))
    elif isinstance(raw, dict):
        unknown = [k for k in raw if k not in joints]
        if unknown:
            raise InputError.at(source, f"tolerance.{unknown[0]}", f"unknown joint; joints are {', '.join(joints)}")
        band = np.zeros((n_knots, n_joints))
        for j, name in enumerate(joints):
            if name in raw:
                band[:, j] = _number(raw[name], source, f"tolerance.{name}")
    else:
        band = np.full((n_knots, n_joints), _number(raw, source, "tolerance"))
    if (band < 0).any():
        i, j = np.argwhere(band < 0)[0]
        raise InputError.at(source, "tolerance", f"knot {i + 1}, joint {joints[j]}: must be >= 0, got {band[i, j]:g}")
    band = band.copy()
    band[0] = band[-1] = 0.0  # the end knots are hard constraints (section 3)
    return band


def _check_limit_arrays(lim: JointLimits, joints: tuple[str, ...], source: str) -> JointLimits:
    """A JointLimits built by hand, checked like the ``limits:`` of a file: one value per joint, ranges, signs."""
    n = len(joints)
    arrays = {}
    for key in ("position_min", "position_max", "velocity", "acceleration", "jerk"):
        try:
            arr = np.array(getattr(lim, key), dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError.at(source, f"limits.{key}", f"expected {n} numbers (one per joint), got "
                                                         f"{_brief(getattr(lim, key))}") from None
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


def _parse_limits(raw: Any, joints: tuple[str, ...], source: str) -> JointLimits:
    if not isinstance(raw, dict):
        raise InputError.at(source, "limits", "expected a mapping from joint name to its limits")
    n = len(joints)
    pmin, pmax = np.full(n, -np.inf), np.full(n, np.inf)
    mags = {k: np.full(n, np.inf) for k in _LIMIT_KEYS[1:]}
    for name, spec in raw.items():
        if name not in joints:
            raise InputError.at(source, f"limits.{name}", f"unknown joint; joints are {', '.join(joints)}")
        if not isinstance(spec, dict):
            raise InputError.at(source, f"limits.{name}", f"expected a mapping with keys {', '.join(_LIMIT_KEYS)}")
        j = joints.index(name)
        for key, value in spec.items():
            where = f"limits.{name}.{key}"
            if key == "position":
                if not isinstance(value, (list, tuple)) or len(value) != 2:
                    raise InputError.at(source, where, f"expected [min, max], got {_brief(value)}")
                lo, hi = (_number(v, source, where) for v in value)
                if lo >= hi:
                    raise InputError.at(source, where, f"min must be below max, got [{lo:g}, {hi:g}]")
                pmin[j], pmax[j] = lo, hi
            elif key in mags:
                mags[key][j] = _number(value, source, where, positive=True)
            else:
                raise InputError.at(source, where, f"unknown limit; known: {', '.join(_LIMIT_KEYS)}")
    return JointLimits(pmin, pmax, mags["velocity"], mags["acceleration"], mags["jerk"])


# ---------------------------------------------------------------------------
# loaders


def read_bytes(path: str | Path, expected: str, source: str | None = None) -> bytes:
    """An input file's bytes, or an InputError naming it (``source``, default ``path``) and the reason."""
    source = str(path) if source is None else source
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"{source}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{source}: is a folder, expected {expected}") from None
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None


def read_text(path: Path, expected: str = "a knot file (.yaml, .yml or .csv)") -> str:
    """A UTF-8 input file's text (a leading BOM dropped), or an InputError naming the file and the reason."""
    data = read_bytes(path, expected)
    try:
        return data.decode("utf-8-sig")  # a spreadsheet's CSV may start with a BOM
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8") from None


def parse_yaml(text: str, source: str) -> Any:
    """One YAML document as plain data (aliases, depth and duplicate keys bounded), or an InputError."""
    from minjerk_cli.safe_yaml import load

    return load(text, source)


def _load_yaml(path: Path, h_override: float | None, t_override: float | None,
               units_override: str | None, described: dict) -> Knots:
    from minjerk_cli.robot import is_joint_trajectory

    source = str(path)
    doc = parse_yaml(read_text(path), source)
    if is_joint_trajectory(doc):
        return with_robot_limits(_load_ros(path, h_override, t_override, units_override), **described)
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
        raise InputError.at(source, "joints", f"expected a non-empty list of joint names, got {_brief(joints_raw)}")
    bad = next((j for j in joints_raw if not isinstance(j, (str, int)) or isinstance(j, bool)), None)
    if bad is not None or any(j is None for j in joints_raw):
        raise InputError.at(source, "joints", f"joint names must be text, got {_brief(bad)}")
    joints = tuple(str(j) for j in joints_raw)
    check_joint_names(joints, source, "joints")

    rows = doc.get("knots")
    if not isinstance(rows, list):
        raise InputError.at(source, "knots", f"expected a list of rows (one per knot), got {_brief(rows)}")
    if len(rows) < 2:
        raise InputError.at(source, "knots", f"needs at least 2 knots (start and end), got {len(rows)}")
    values = np.array([_number_row(r, source, f"knots[{i}]", len(joints)) for i, r in enumerate(rows)], dtype=float)
    _check_magnitude(values, joints, source, "knots")

    if h_override is not None:
        h = _number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")
    elif "sample_period" in doc:
        h = _number(doc["sample_period"], source, "sample_period", positive=True)
    else:
        raise InputError.at(source, "sample_period", "missing: give the controller period h in seconds")

    times = None
    duration = None
    if t_override is not None:
        if "times" in doc:
            raise InputError.at(source, "times", "the file gives explicit knot times; drop the duration override "
                                "(it sets T for equally spaced knots)", keyword="duration")
        duration = _number(t_override, source, "duration (override)", positive=True, keyword="duration")
    elif "times" in doc:
        if "duration" in doc:
            raise InputError.at(source, "duration", "give either duration (equal spacing) or times, not both")
        raw_times = doc["times"]
        if not isinstance(raw_times, list):
            raise InputError.at(source, "times", f"expected a list of knot times in seconds, got {_brief(raw_times)}")
        times = np.array([_number(t, source, f"times[{i}]") for i, t in enumerate(raw_times)])
    elif "duration" in doc:
        duration = _number(doc["duration"], source, "duration", positive=True)
    knot_times = _finish_times(times, duration, len(rows), h, source)

    tolerance = _parse_tolerance(doc["tolerance"], len(rows), joints, source) if "tolerance" in doc else None
    limits = _parse_limits(doc["limits"], joints, source) if "limits" in doc else None
    units = units_override if units_override is not None else str(doc.get("units", "") or "")
    table = Knots(
        name=str(doc.get("name") or path.stem), units=units, joints=joints, values=values,
        times=knot_times, sample_period=h, source=source, tolerance=tolerance, limits=limits,
        start=doc.get("start"), end=doc.get("end"),
    )
    described = dict(described)
    for key in ("urdf", "joint_limits"):
        # a description given by the caller replaces the file's
        if key in doc and described.get(key) is None:
            if not isinstance(doc[key], str) or not doc[key].strip():
                raise InputError.at(source, key, f"expected the path of a file (relative to the knot file), got "
                                                 f"{_brief(doc[key])}")
            described[key] = path.parent / doc[key]
    return with_robot_limits(table, **described) if described else table


def _load_ros(path: Path, h_override: float | None, t_override: float | None, units_override: str | None) -> Knots:
    """A ``trajectory_msgs/JointTrajectory`` YAML: its points are the knots."""
    from minjerk_cli.robot import read_joint_trajectory

    source = str(path)
    ros = read_joint_trajectory(path, units_override=units_override)
    if h_override is None:
        raise InputError.at(source, "sample_period", "a ROS JointTrajectory carries no controller period; give one",
                            keyword="sample_period")
    if t_override is not None:
        raise InputError.at(source, "duration", "a ROS JointTrajectory has its own times; drop the duration override",
                            keyword="duration")
    h = _number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")

    def state(velocity, acceleration):
        if velocity is None and acceleration is None:
            return None
        return {"velocity": velocity, "acceleration": acceleration}

    return Knots(name=path.stem, units=ros.units, joints=ros.joint_names, values=ros.positions,
                 times=_finish_times(ros.times, None, ros.times.size, h, source), sample_period=h, source=source,
                 start=state(ros.start_velocity, ros.start_acceleration),
                 end=state(ros.end_velocity, ros.end_acceleration))


def with_robot_limits(table: Knots, *, urdf: str | Path | None = None, joint_limits: str | Path | None = None,
                      ros_scale: float | None = None) -> Knots:
    """The table's limits completed from a URDF and/or a MoveIt ``joint_limits.yaml``.

    Limits in the knot file win, field by field; then MoveIt's, then the
    URDF's, converted to the table's units.  A joint missing from a
    description is fine; a description naming none of the table's joints is
    refused.

    Examples
    --------
    >>> k = with_robot_limits(load_knots("sample_knots/puma560.yaml"), urdf="sample_knots/puma560.urdf")
    >>> round(float(k.limits.velocity[0]), 4), k.limit_sources["j1"]["velocity"]
    (20.0535, 'sample_knots/puma560.urdf')
    """
    from minjerk_cli.robot import merge_limits, read_joint_limits, read_urdf

    if urdf is None and joint_limits is None:
        return table
    described_urdf = read_urdf(urdf) if urdf is not None else None
    described_moveit = read_joint_limits(joint_limits) if joint_limits is not None else None
    limits, sources = merge_limits(table.joints, table.units, table.limits, described_urdf, described_moveit,
                                   urdf_source=str(urdf or ""), moveit_source=str(joint_limits or ""),
                                   ros_scale=ros_scale)
    return replace(table, limits=limits, limit_sources=sources)


def _load_csv(path: Path, h_override: float | None, t_override: float | None,
              units_override: str | None, default_duration: float | None = None) -> Knots:
    source = str(path)
    reader = csv.reader(read_text(path).splitlines())
    table = [row for row in reader if row and any(cell.strip() for cell in row)]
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
        raise InputError.at(source, "header", f"column name {dup!r} appears more than once (names are compared "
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
        cells.append([_number(cell, source, f"line {r}, column {header[c]}") for c, cell in enumerate(row)])
    data = np.array(cells, dtype=float)
    _check_magnitude(np.delete(data, time_col, axis=1) if time_col is not None else data, joints, source, "rows")
    if h_override is None:
        raise InputError.at(source, "sample_period", "a CSV knot table carries no sample period; give one",
                            keyword="sample_period")
    h = _number(h_override, source, "sample_period (override)", positive=True, keyword="sample_period")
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
        duration = _number(t_override, source, "duration (override)", positive=True, keyword="duration")
    values = np.delete(data, time_col, axis=1) if time_col is not None else data
    knot_times = _finish_times(times, duration, values.shape[0], h, source)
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

    Returns
    -------
    Knots

    Raises
    ------
    InputError
        On any problem with the file, naming the file and the field.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    described = {"urdf": urdf, "joint_limits": joint_limits}
    if suffix in (".yaml", ".yml"):
        return _load_yaml(path, sample_period, duration, units, described)
    if suffix == ".csv":
        return with_robot_limits(_load_csv(path, sample_period, duration, units, default_duration), **described)
    if not path.exists():
        raise InputError(f"{path}: file not found")
    raise InputError(f"{path}: unknown knot file type {suffix or '(none)'!r}; use .yaml, .yml or .csv")


def knots_yaml(table: Knots) -> str:
    """The table in the documented YAML schema (explicit times), e.g. after ``--fit-duration``.

    Values and times are written with 17 significant digits, so loading the
    text back gives the same table.
    """
    import yaml

    doc: dict[str, Any] = {
        "name": table.name, "units": table.units, "joints": list(table.joints),
        "sample_period": table.sample_period, "times": [float(t) for t in table.times],
        "knots": [[float(v) for v in row] for row in table.values],
    }
    if table.tolerance is not None:
        doc["tolerance"] = [[float(v) for v in row] for row in table.tolerance]
    for end in ("start", "end"):
        state = getattr(table, end)
        if not state.at_rest:
            doc[end] = {"velocity": [float(v) for v in state.velocity],
                        "acceleration": [float(v) for v in state.acceleration]}
    lim = table.limits
    if lim is not None and lim.any():
        entry: dict[str, Any] = {}
        for j, name in enumerate(table.joints):
            spec: dict[str, Any] = {}
            if np.isfinite(lim.position_min[j]) or np.isfinite(lim.position_max[j]):
                spec["position"] = [float(lim.position_min[j]), float(lim.position_max[j])]
            for key in _LIMIT_KEYS[1:]:
                value = getattr(lim, key)[j]
                if np.isfinite(value):
                    spec[key] = float(value)
            if spec:
                entry[name] = spec
        doc["limits"] = entry
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
