"""A knot table: what the user knows about a motion, validated on construction.

A knot table holds the joint names, the knot values (one row per knot, one
column per joint), when each knot is reached, and the controller's sample
period ``h``; optionally tolerance bands, joint limits and the states at the
ends.  Building a :class:`Knots` validates it exactly as a knot file is
validated (the readers in :mod:`minjerk_cli.io` build one), so every problem
raises :class:`~minjerk_cli.errors.InputError` with a one-line message naming
the source, the field, the knot or joint, the value and what would be
accepted.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief
from minjerk_cli.model.grid import check_spacing, finish_times, grid_indices, grid_issue, grid_times
from minjerk_cli.model.limits import JointLimits, check_limit_arrays, parse_limits
from minjerk_cli.model.robot import RobotModel
from minjerk_cli.model.validate import check_joint_names, check_magnitude, number, number_row, time_list, value_table

__all__ = ["BoundaryState", "KnotStates", "Knots", "parse_knot_states", "parse_state", "parse_tolerance"]

_STATE_KEYS = ("velocity", "acceleration")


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
        v, a = self.velocity, self.acceleration
        if isinstance(v, np.ndarray) and isinstance(a, np.ndarray):  # the arrays' own methods: a plan asks often
            return not (v.any() or a.any())
        return not (np.any(v) or np.any(a))

    @classmethod
    def rest(cls, n_joints: int) -> BoundaryState:
        """Zero velocity and acceleration."""
        return cls(np.zeros(n_joints), np.zeros(n_joints))


@dataclass(frozen=True, eq=False)
class KnotStates:
    """Velocities and accelerations the trajectory must have at interior knots (waypoint states).

    Attributes
    ----------
    velocity, acceleration : ndarray, shape (L, J)
        [units/s], [units/s^2]; NaN where the state is free.  The end rows
        are always NaN: the ends' states are ``start`` and ``end``.
    required : bool
        False for states a reader kept by default (a JointTrajectory's):
        a method that cannot meet them plans without them, saying so,
        instead of refusing.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    required: bool = True

    @property
    def count(self) -> int:
        """How many interior knots carry a velocity or an acceleration."""
        given = ~np.isnan(self.velocity) | ~np.isnan(self.acceleration)
        return int(given.any(axis=1).sum())


@dataclass(frozen=True, eq=False)
class Knots:
    """A validated knot table: what the user knows about a motion.

    Building one validates it exactly as a knot file is validated.

    Parameters
    ----------
    times : array_like, shape (L,)
        Knot times [s]: increasing, the first 0, the last on the ``h`` grid.
        The discrete methods need every knot on the grid and at least three
        samples from its neighbours (:attr:`on_grid`); the splines take
        interior knots at any time.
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
    states : KnotStates or mapping, optional
        Waypoint states: ``{knot: {velocity: [...], acceleration: [...]}}``
        with ``knot`` the 1-based number of an interior knot; a key left
        out is free (chosen for least jerk).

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
    minjerk_cli.errors.InputError: Knots: times[1]: the last knot at t = 0.013 s is not on the sample grid of h = 0.01 s (1.3 samples): the output ends at the end time, so use a multiple of h, e.g. 0.01 or 0.02
    >>> off = mj.Knots(times=[0, 1.2333333, 2.0], values=[[0], [1], [0]], sample_period=0.001)
    >>> off.on_grid, float(off.times[1])
    (False, 1.2333333)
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
    states: KnotStates | None = None
    notes: tuple[str, ...] = ()
    robot: RobotModel | None = None

    def __post_init__(self) -> None:
        src = str(self.source)
        put = object.__setattr__
        put(self, "source", src)
        h = number(self.sample_period, src, "sample_period", positive=True)
        put(self, "sample_period", h)
        values = value_table(self.values, src, "values")
        put(self, "values", values)
        n_knots, n_joints = values.shape
        if self.joints is None:
            joints = tuple(f"j{j + 1}" for j in range(n_joints))
        else:
            if isinstance(self.joints, str) or not all(isinstance(j, str) for j in self.joints):
                raise InputError.at(src, "joints", f"expected a list of joint names (text), got {brief(self.joints)}")
            joints = tuple(self.joints)
        if len(joints) != n_joints:
            raise InputError.at(src, "joints", f"{len(joints)} names for {n_joints} columns of values; "
                                               "give one name per joint")
        check_joint_names(joints, src, "joints")
        put(self, "joints", joints)
        check_magnitude(values, joints, src, "values")
        put(self, "times", finish_times(time_list(self.times, src), None, n_knots, h, src))
        put(self, "units", str(self.units or ""))
        put(self, "name", str(self.name or ""))
        if self.tolerance is not None:
            raw = self.tolerance.tolist() if isinstance(self.tolerance, np.ndarray) else self.tolerance
            put(self, "tolerance", parse_tolerance(raw, n_knots, joints, src))
        if isinstance(self.limits, JointLimits):
            put(self, "limits", check_limit_arrays(self.limits, joints, src))
        elif self.limits is not None:
            put(self, "limits", parse_limits(self.limits, joints, src))
        for end in ("start", "end"):
            put(self, end, parse_state(getattr(self, end), joints, src, end))
        if self.states is not None:
            put(self, "states", parse_knot_states(self.states, n_knots, joints, src))
        put(self, "notes", tuple(str(n) for n in self.notes))
        if self.robot is not None:
            if not isinstance(self.robot, RobotModel):
                raise InputError.at(src, "robot", f"expected a RobotModel (mj.read_robot_model), got "
                                                  f"{type(self.robot).__name__}")
            if tuple(self.robot.names) != joints:
                put(self, "robot", self.robot.with_columns(joints))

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
    def on_grid(self) -> bool:
        """True when every knot is on the ``h`` grid, spaced as the discrete problem needs."""
        return grid_issue(self.times, self.sample_period, self.source, "times") is None

    @property
    def knot_index(self) -> np.ndarray:
        """Sample index of every knot, shape (L,), ``knot_index[-1] == N``.

        Raises
        ------
        InputError
            When a knot is off the grid or too close to a neighbour (see :attr:`on_grid`).
        """
        issue = grid_issue(self.times, self.sample_period, self.source, "times")
        if issue is not None:
            raise issue
        return np.rint(self.times / self.sample_period).astype(np.int64)

    @property
    def nearest_index(self) -> np.ndarray:
        """The sample nearest every knot, shape (L,); the first is 0 and the last N, exactly."""
        return np.rint(self.times / self.sample_period).astype(np.int64)

    @property
    def at_rest(self) -> bool:
        """True when the motion starts and ends at rest."""
        return self.start.at_rest and self.end.at_rest

    def with_duration(self, duration: float, anywhere: bool = False) -> Knots:
        """The same knots re-timed to a new duration (knot times scale with T).

        Raises InputError when the new times are not on the ``h`` grid (with
        ``anywhere``: when the end is not; the splines take interior knots anywhere).
        """
        scaled = self.times * (duration / self.duration)
        if anywhere:
            return replace(self, times=scaled)
        grid = grid_indices(scaled, self.sample_period, self.source, "duration")
        times = grid_times(grid, self.sample_period)
        check_spacing(grid, times, self.sample_period, self.source, "duration")
        return replace(self, times=times)

    def with_times(self, times: np.ndarray) -> Knots:
        """The same knots at new times (validated like a file's ``times``)."""
        return replace(self, times=np.asarray(times, dtype=float))

    def with_limit_scale(self, velocity: float = 1.0, acceleration: float = 1.0) -> Knots:
        """The same knots with the velocity and acceleration limits scaled, as MoveIt's scaling factors do.

        Each factor is in (0, 1]; a joint without a limit stays without one.

        Examples
        --------
        >>> k = Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01, limits={"j1": {"velocity": 2.0}})
        >>> float(k.with_limit_scale(velocity=0.5).limits.velocity[0])
        1.0
        """
        factors = {}
        for name, value in (("velocity_scale", velocity), ("acceleration_scale", acceleration)):
            factor = number(value, self.source, name, positive=True, keyword=name)
            if factor > 1.0:
                raise InputError.at(self.source, name, f"must be in (0, 1], got {factor:g}", keyword=name)
            factors[name] = factor
        if self.limits is None or (factors["velocity_scale"] == 1.0 and factors["acceleration_scale"] == 1.0):
            return self
        lim = self.limits
        scaled = JointLimits(lim.position_min, lim.position_max, lim.velocity * factors["velocity_scale"],
                             lim.acceleration * factors["acceleration_scale"], lim.jerk)
        return replace(self, limits=scaled)

    def with_tolerance(self, band: float) -> Knots:
        """The same knots with one tolerance band ``+-band`` [units] on every interior knot.

        Raises InputError for a negative or non-finite band.
        """
        value = number(band, self.source, "knot_tolerance", keyword="knot_tolerance")
        if value < 0:
            raise InputError.at(self.source, "knot_tolerance", f"must be >= 0, got {value:g}", keyword="knot_tolerance")
        tol = np.full(self.values.shape, value)
        tol[0] = tol[-1] = 0.0
        return replace(self, tolerance=tol)


def parse_state(raw: Any, joints: tuple[str, ...], source: str, end: str) -> BoundaryState:
    """``{velocity: [...], acceleration: [...]}`` -> BoundaryState (a key left out is zero)."""
    n = len(joints)
    if raw is None:
        return BoundaryState.rest(n)
    if isinstance(raw, BoundaryState):
        raw = {"velocity": raw.velocity, "acceleration": raw.acceleration}
    if not isinstance(raw, dict):
        raise InputError.at(source, end, f"expected a mapping with velocity and/or acceleration (one value per "
                                         f"joint), got {brief(raw)}")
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
        out[key] = np.array(number_row(value, source, f"{end}.{key}", n))
    check_magnitude(np.stack([out["velocity"], out["acceleration"]]), joints, source, end)
    return BoundaryState(out["velocity"], out["acceleration"])


def parse_knot_states(raw: Any, n_knots: int, joints: tuple[str, ...], source: str) -> KnotStates | None:
    """``{knot: {velocity, acceleration}}`` (1-based interior knots) -> KnotStates, or None when empty.

    Examples
    --------
    >>> s = parse_knot_states({2: {"velocity": [0.5]}}, 3, ("j1",), "t.yaml")
    >>> s.velocity[:, 0].tolist()[1], s.count
    (0.5, 1)
    """
    if isinstance(raw, KnotStates):
        arrays = [np.array(raw.velocity, dtype=float), np.array(raw.acceleration, dtype=float)]
        if any(a.shape != (n_knots, len(joints)) for a in arrays):
            raise InputError.at(source, "states", f"expected arrays of shape ({n_knots}, {len(joints)}), got "
                                                  f"{arrays[0].shape} and {arrays[1].shape}")
        if any(np.isinf(a).any() for a in arrays):
            raise InputError.at(source, "states", "expected finite numbers or NaN (free), got an infinity")
        for a in arrays:
            a[[0, -1]] = np.nan
        check_magnitude(np.nan_to_num(np.concatenate(arrays)), joints, source, "states")
        states = KnotStates(arrays[0], arrays[1], raw.required)
        return states if states.count else None
    if not isinstance(raw, dict):
        raise InputError.at(source, "states", f"expected a mapping from interior knot numbers (2..{n_knots - 1}) to "
                                              f"{{velocity, acceleration}}, got {brief(raw)}")
    required = True
    out = {key: np.full((n_knots, len(joints)), np.nan) for key in _STATE_KEYS}
    for knot, state in raw.items():
        if isinstance(knot, bool) or not isinstance(knot, int) or not 2 <= knot <= n_knots - 1:
            raise InputError.at(source, f"states.{brief(knot, 20)}", f"expected the number of an interior knot, "
                                f"2..{n_knots - 1} (the ends' states are start and end)")
        if not isinstance(state, dict) or not state or any(k not in _STATE_KEYS for k in state):
            raise InputError.at(source, f"states.{knot}", f"expected a mapping with velocity and/or acceleration "
                                                          f"(one value per joint), got {brief(state)}")
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                value = value.tolist()
            out[key][knot - 1] = number_row(value, source, f"states.{knot}.{key}", len(joints))
    check_magnitude(np.nan_to_num(np.concatenate(list(out.values()))), joints, source, "states")
    states = KnotStates(out["velocity"], out["acceleration"], required)
    return states if states.count else None


def parse_tolerance(raw: Any, n_knots: int, joints: tuple[str, ...], source: str) -> np.ndarray:
    """Scalar, one per joint, or one per knot and joint -> (L, J), ends zero."""
    n_joints = len(joints)
    if isinstance(raw, (list, tuple)) and raw and isinstance(raw[0], (list, tuple)):
        if len(raw) != n_knots:
            raise InputError.at(source, "tolerance", f"has {len(raw)} rows but there are {n_knots} knots")
        band = np.array([number_row(r, source, f"tolerance[{i}]", n_joints) for i, r in enumerate(raw)])
    elif isinstance(raw, (list, tuple)):
        band = np.tile(number_row(raw, source, "tolerance", n_joints), (n_knots, 1))
    elif isinstance(raw, dict):
        unknown = [k for k in raw if k not in joints]
        if unknown:
            raise InputError.at(source, f"tolerance.{unknown[0]}", f"unknown joint; joints are {', '.join(joints)}")
        band = np.zeros((n_knots, n_joints))
        for j, name in enumerate(joints):
            if name in raw:
                band[:, j] = number(raw[name], source, f"tolerance.{name}")
    else:
        band = np.full((n_knots, n_joints), number(raw, source, "tolerance"))
    if (band < 0).any():
        i, j = np.argwhere(band < 0)[0]
        raise InputError.at(source, "tolerance", f"knot {i + 1}, joint {joints[j]}: must be >= 0, got {band[i, j]:g}")
    band = band.copy()
    band[0] = band[-1] = 0.0  # the end knots are hard constraints (section 3)
    return band
