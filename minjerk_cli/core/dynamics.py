"""Inverse dynamics along a trajectory: joint torques, their rate, gravity, and the stretch effort allows.

The recursive Newton-Euler algorithm (RNEA; Featherstone, *Rigid Body
Dynamics Algorithms*, 2008, ch. 5) in spatial vectors, vectorized over
samples: the loop runs over the robot's bodies, each step an array operation
on every sample of a chunk (``CHUNK`` rows at a time, so memory stays
bounded whatever the trajectory's length).  Each body's frame is turned once,
at set-up, so that its joint axis is ``z``: a joint's motion is then a plane
rotation and every fixed transform one 6x6 product.

The torque rate ``dtau/dt`` is the tangent (forward-mode derivative) of the
same recursion along ``(qd, qdd, qddd)``: analytic, exact to rounding, and
written in operations a complex number passes through, so a complex step on
it differentiates it again (the minimum torque-change solver's Jacobian).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.model.robot import RobotModel

__all__ = ["CHUNK", "EffortStretch", "gravity_torque", "inverse_dynamics", "torque_rate", "torques_and_rates",
           "uniform_stretch_for_effort"]

#: Samples per chunk: the arrays of one body step stay in cache, and a long trajectory in bounded memory.
CHUNK = 4096


class _Body(NamedTuple):
    parent: int
    revolute: bool
    motion: np.ndarray     # (6, 6): parent body frame -> this body's frame before the joint moves
    force: np.ndarray      # (6, 6): its transpose, forces back to the parent
    inertia: np.ndarray    # (6, 6): spatial inertia about the body frame's origin
    armature: float


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _axis_frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axis`` (the identity for ``z``)."""
    if np.allclose(axis, (0.0, 0.0, 1.0), rtol=0.0, atol=1e-15):
        return np.eye(3)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = helper - (helper @ axis) * axis
    u /= np.linalg.norm(u)
    return np.column_stack((u, np.cross(axis, u), axis))


def _bodies(robot: RobotModel) -> tuple[list[_Body], np.ndarray]:
    """Per body its constant transforms and inertia in its axis-``z`` frame; the base acceleration."""
    masses, moments, inertias = robot.bodies()
    frames = [_axis_frame(a) for a in robot.axes]
    out = []
    for i, parent in enumerate(robot.parents):
        q_parent = np.eye(3) if parent < 0 else frames[parent]
        q_self = frames[i]
        turn = q_parent.T @ robot.rotations[i] @ q_self        # parent body axes -> this body's, joint at 0
        shift = q_parent.T @ robot.translations[i]             # this origin in parent body coordinates
        motion = np.zeros((6, 6))
        motion[:3, :3] = motion[3:, 3:] = turn.T
        motion[3:, :3] = -turn.T @ _skew(shift)
        h = q_self.T @ moments[i]
        spatial = np.zeros((6, 6))
        spatial[:3, :3] = q_self.T @ inertias[i] @ q_self
        spatial[:3, 3:] = _skew(h)
        spatial[3:, :3] = -_skew(h)
        spatial[3:, 3:] = masses[i] * np.eye(3)
        out.append(_Body(parent, robot.kinds[i] != "prismatic", motion, motion.T.copy(), spatial,
                         float(robot.armature[i])))
    base = np.concatenate((np.zeros(3), -np.asarray(robot.gravity, dtype=float)))  # gravity as a base acceleration
    return out, base


def _mul(matrix: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """``matrix @ flat`` for a real 6x6 matrix; a complex ``flat`` as its interleaved real view.

    A real matrix acts on real and imaginary parts alike, and a threaded BLAS
    can take many times longer over a small complex product than over the
    real one of twice the width.
    """
    if np.iscomplexobj(flat):
        return (matrix @ np.ascontiguousarray(flat).view(np.float64)).view(np.complex128)
    return matrix @ flat


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def _cross_force(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Spatial ``v x* f`` of a motion and a force, each (6, n)."""
    w = v[:3]
    return np.concatenate((_cross(w, f[:3]) + _cross(v[3:], f[3:]), _cross(w, f[3:])))


def _times_axis(x: np.ndarray, revolute: bool) -> np.ndarray:
    """Motion ``x x S`` for the joint's motion subspace ``S`` (z rotation or z translation): also ``dX/dq x``."""
    out = np.zeros_like(x)
    if revolute:
        out[0], out[1], out[3], out[4] = x[1], -x[0], x[4], -x[3]
    else:
        out[3], out[4] = x[1], -x[0]
    return out


def _axis_force(f: np.ndarray, revolute: bool) -> np.ndarray:
    """Force ``S x* f``: what ``d(X^T)/dq`` does to a force before ``X^T``."""
    out = np.zeros_like(f)
    if revolute:
        out[0], out[1], out[3], out[4] = -f[1], f[0], -f[4], f[3]
    else:
        out[0], out[1] = -f[4], f[3]
    return out


def _to_child(body: _Body, m: np.ndarray, c: np.ndarray, s: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``X(q) m`` for motions stacked (6, k, n) (or (6, k, 1) from the base)."""
    y = _mul(body.motion, m.reshape(6, -1)).reshape(m.shape)
    if not body.revolute:
        return y + q * _times_axis(y, False)
    b = y.reshape(2, 3, *y.shape[1:])
    out = np.empty(np.broadcast_shapes(b.shape, c.shape), dtype=np.result_type(b, c))
    out[:, 0] = c * b[:, 0] + s * b[:, 1]
    out[:, 1] = c * b[:, 1] - s * b[:, 0]
    out[:, 2] = b[:, 2]
    return out.reshape(6, *out.shape[2:])


def _to_parent(body: _Body, f: np.ndarray, c: np.ndarray, s: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``X(q)^T f`` for forces stacked (6, k, n)."""
    if body.revolute:
        b = f.reshape(2, 3, *f.shape[1:])
        turned = np.empty_like(b)
        turned[:, 0] = c * b[:, 0] - s * b[:, 1]
        turned[:, 1] = s * b[:, 0] + c * b[:, 1]
        turned[:, 2] = b[:, 2]
        f = turned.reshape(f.shape)
    else:
        f = f + q * _axis_force(f, False)
    return _mul(body.force, f.reshape(6, -1)).reshape(f.shape)


def _rnea(bodies: list[_Body], base: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Torques (J, n) for one chunk, joints in tree order along the first axis."""
    n, dtype = q.shape[1], np.result_type(q, qd, qdd, float)
    cos, sin = np.cos(q), np.sin(q)
    start = np.zeros((6, 2, 1))
    start[:, 1, 0] = base
    states, forces = [], []
    for i, body in enumerate(bodies):
        parent = start if body.parent < 0 else states[body.parent]
        u = _to_child(body, parent, cos[i], sin[i], q[i])
        row = 2 if body.revolute else 5
        va = np.empty((6, 2, n), dtype=dtype)
        va[:] = u
        va[row, 0] += qd[i]
        va[row, 1] += qdd[i]
        va[:, 1] += _times_axis(va[:, 0], body.revolute) * qd[i]
        states.append(va)
        momenta = _mul(body.inertia, va.reshape(6, -1)).reshape(6, 2, n)
        forces.append(momenta[:, 1] + _cross_force(va[:, 0], momenta[:, 0]))
    tau = np.empty((len(bodies), n), dtype=dtype)
    for i in range(len(bodies) - 1, -1, -1):
        body = bodies[i]
        tau[i] = forces[i][2 if body.revolute else 5] + body.armature * qdd[i]
        if body.parent >= 0:
            forces[body.parent] += _to_parent(body, forces[i][:, None], cos[i], sin[i], q[i])[:, 0]
    return tau


def _forward_tangent(bodies: list[_Body], base: np.ndarray, q, qd, qdd, dq, dqd, dqdd, cos, sin) -> list:
    """Per body (6, 2, n) forces and their tangents along ``(dq, dqd, dqdd)``."""
    n, dtype = q.shape[1], np.result_type(q, qd, qdd, dq, dqd, dqdd, float)
    start = np.zeros((6, 4, 1))
    start[:, 1, 0] = base
    states, forces = [], []
    for i, body in enumerate(bodies):
        parent = start if body.parent < 0 else states[body.parent]
        u = _to_child(body, parent, cos[i], sin[i], q[i])
        rev, row = body.revolute, (2 if body.revolute else 5)
        s = np.empty((6, 4, n), dtype=dtype)  # v, a, dv, da
        s[:] = u
        s[:, 2] += _times_axis(s[:, 0], rev) * dq[i]
        s[:, 3] += _times_axis(s[:, 1], rev) * dq[i]
        s[row, 0] += qd[i]
        s[row, 1] += qdd[i]
        s[row, 2] += dqd[i]
        s[row, 3] += dqdd[i]
        s[:, 1] += _times_axis(s[:, 0], rev) * qd[i]
        s[:, 3] += _times_axis(s[:, 2], rev) * qd[i] + _times_axis(s[:, 0], rev) * dqd[i]
        states.append(s)
        mom = _mul(body.inertia, s.reshape(6, -1)).reshape(6, 4, n)
        f = np.empty((6, 2, n), dtype=dtype)
        f[:, 0] = mom[:, 1] + _cross_force(s[:, 0], mom[:, 0])
        f[:, 1] = mom[:, 3] + _cross_force(s[:, 2], mom[:, 0]) + _cross_force(s[:, 0], mom[:, 2])
        forces.append(f)
    return forces


def _rnea_tangent(bodies: list[_Body], base: np.ndarray, q, qd, qdd, dq, dqd, dqdd) -> tuple[np.ndarray, np.ndarray]:
    """Torques and their tangent, each (J, n), for one chunk in tree order."""
    cos, sin = np.cos(q), np.sin(q)
    forces = _forward_tangent(bodies, base, q, qd, qdd, dq, dqd, dqdd, cos, sin)
    dtype = forces[0].dtype
    tau = np.empty((len(bodies), q.shape[1]), dtype=dtype)
    rate = np.empty_like(tau)
    for i in range(len(bodies) - 1, -1, -1):
        body, f = bodies[i], forces[i]
        row = 2 if body.revolute else 5
        tau[i] = f[row, 0] + body.armature * qdd[i]
        rate[i] = f[row, 1] + body.armature * dqdd[i]
        if body.parent >= 0:
            f = f.copy()
            f[:, 1] += _axis_force(f[:, 0], body.revolute) * dq[i]
            forces[body.parent] += _to_parent(body, f, cos[i], sin[i], q[i])
    return tau, rate


def _samples(robot: RobotModel, arrays: dict[str, np.ndarray]) -> tuple[list[np.ndarray], bool]:
    """The arrays as (N, J) in column order (complex kept, for complex steps); whether one sample came as (J,)."""
    width = len(robot.joints)
    out, single, rows = [], None, None
    for name, value in arrays.items():
        arr = np.asarray(value)
        if arr.dtype.kind not in "fiuc":
            raise InputError(f"{name}: expected numbers, got an array of {arr.dtype}", keyword=name)
        arr = arr.astype(np.result_type(arr, float), copy=False)
        one = arr.ndim == 1
        arr = arr[None] if one else arr
        if arr.ndim != 2 or arr.shape[1] != width:
            raise InputError(f"{name}: expected shape (N, {width}) (one column per joint: "
                             f"{', '.join(robot.names)}), got {np.shape(value)}", keyword=name)
        if rows is not None and (arr.shape[0] != rows or one != single):
            raise InputError(f"{name}: has {arr.shape[0]} samples, the others {rows}", keyword=name)
        rows, single = arr.shape[0], one
        out.append(arr)
    return out, bool(single)


def _chunked(robot: RobotModel, arrays: dict[str, np.ndarray], step, outputs: int) -> list[np.ndarray]:
    """Run ``step`` (tree-order (J, n) arrays in, ``outputs`` such arrays out) over chunks; column order out."""
    given, single = _samples(robot, arrays)
    bodies, base = _bodies(robot)
    columns = np.asarray(robot.columns)
    tree = np.argsort(columns)  # tree joint i is column tree[i]
    rows = given[0].shape[0]
    dtype = np.result_type(*given)
    results = [np.empty((rows, len(columns)), dtype=dtype) for _ in range(outputs)]
    for lo in range(0, rows, CHUNK):
        part = [np.ascontiguousarray(a[lo:lo + CHUNK, tree].T) for a in given]
        got = step(bodies, base, *part)
        for res, g in zip(results, got if outputs > 1 else (got,), strict=True):
            res[lo:lo + CHUNK] = g.T[:, columns]
    return [r[0] if single else r for r in results]


def inverse_dynamics(robot: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Joint torques that make the robot follow ``q, qd, qdd``: ``tau = M(q) qdd + C(q, qd) qd + g(q)``.

    Rigid bodies with the model's gravity and payload, plus ``armature * qdd``
    (rotor inertia).  No friction.

    Parameters
    ----------
    robot : RobotModel
    q, qd, qdd : ndarray, shape (N, J) or (J,)
        Positions, velocities and accelerations per sample, one column per
        joint in ``robot.names`` order, SI (rad or m, per s, per s^2).

    Returns
    -------
    ndarray, shape (N, J) or (J,)
        Torques [N m] (forces [N] for prismatic joints), same column order.
        A complex input stays complex (for complex-step differentiation).

    Raises
    ------
    InputError
        An array of the wrong shape, naming it.

    Examples
    --------
    A 2 kg point at 0.5 m on a horizontal arm about ``z``, gravity along ``-y``:

    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",), rotations=np.eye(3)[None],
    ...                    translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[2.0], coms=[[0.5, 0, 0]],
    ...                    inertias=np.zeros((1, 3, 3)), efforts=(None,), gravity=[0, -9.81, 0])
    >>> inverse_dynamics(robot, np.zeros(1), np.zeros(1), np.array([1.0])).round(6).tolist()  # m l^2 + m g l
    [10.31]
    """
    return _chunked(robot, {"q": q, "qd": qd, "qdd": qdd}, _rnea, 1)[0]


def torques_and_rates(robot: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                      qddd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Torques and their time derivative in one pass: ``(tau, dtau/dt)``, each (N, J) [N m, N m/s].

    ``dtau/dt = dtau/dq qd + dtau/dqd qdd + M(q) qddd`` along the trajectory,
    computed as the analytic tangent of the Newton-Euler recursion (not by
    differences).  Arguments as :func:`inverse_dynamics`, plus ``qddd`` the
    jerk [rad/s^3 or m/s^3].

    Examples
    --------
    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",), rotations=np.eye(3)[None],
    ...                    translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[2.0], coms=[[0.5, 0, 0]],
    ...                    inertias=np.zeros((1, 3, 3)), efforts=(None,), gravity=[0, -9.81, 0])
    >>> tau, rate = torques_and_rates(robot, np.zeros(1), np.array([1.0]), np.zeros(1), np.array([2.0]))
    >>> float(rate[0])   # m l^2 qddd - m g l sin(q) qd
    1.0
    """
    def step(bodies, base, q_, qd_, qdd_, qddd_):
        return _rnea_tangent(bodies, base, q_, qd_, qdd_, qd_, qdd_, qddd_)

    tau, rate = _chunked(robot, {"q": q, "qd": qd, "qdd": qdd, "qddd": qddd}, step, 2)
    return tau, rate


def torque_rate(robot: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, qddd: np.ndarray) -> np.ndarray:
    """The torque rate ``dtau/dt`` along a trajectory, (N, J) [N m/s]: see :func:`torques_and_rates`.

    Examples
    --------
    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("prismatic",), rotations=np.eye(3)[None],
    ...                    translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[3.0], coms=[[0, 0, 0]],
    ...                    inertias=np.zeros((1, 3, 3)), efforts=(None,))
    >>> torque_rate(robot, np.zeros(1), np.zeros(1), np.zeros(1), np.array([2.0])).tolist()   # m * jerk
    [6.0]
    """
    return torques_and_rates(robot, q, qd, qdd, qddd)[1]


def gravity_torque(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """The torques that hold the robot still at ``q``: ``g(q)``, (N, J) or (J,) [N m].

    Examples
    --------
    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",), rotations=np.eye(3)[None],
    ...                    translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[2.0], coms=[[0.5, 0, 0]],
    ...                    inertias=np.zeros((1, 3, 3)), efforts=(None,), gravity=[0, -9.81, 0])
    >>> gravity_torque(robot, np.zeros(1)).round(6).tolist()
    [9.81]
    """
    zero = np.zeros(np.shape(q))
    return inverse_dynamics(robot, q, zero, zero)


class EffortStretch(NamedTuple):
    """The smallest uniform time stretch under the effort limits, and where it binds.

    Attributes
    ----------
    factor : float
        ``lambda``: the trajectory ``q(t / lambda)`` over ``lambda T`` keeps
        ``|tau| <= effort`` everywhere sampled, and touches it at one sample;
        below 1 the trajectory could run faster.  0 when nothing moves.
    sample, column : int or None
        The sample and the joint (column) where it binds; None when nothing moves.
    """

    factor: float
    sample: int | None
    column: int | None


def uniform_stretch_for_effort(robot: RobotModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                               effort: np.ndarray | None = None) -> EffortStretch:
    """The smallest uniform time stretch ``lambda`` that keeps ``|tau| <= effort`` at every sample.

    Stretching time by ``lambda`` (``t -> lambda t``) divides velocities by
    ``lambda`` and accelerations by ``lambda^2``, so every torque is exactly
    ``tau(lambda) = (tau - g(q)) / lambda^2 + g(q)`` with ``tau`` the
    unstretched torque: the limit is linear in ``1 / lambda^2`` per sample
    and joint, and the answer is closed form (no search).  Sample densely
    (the output rate or finer): between samples the torque is not checked.

    Parameters
    ----------
    robot : RobotModel
    q, qd, qdd : ndarray, shape (N, J)
        The unstretched trajectory's samples (any times), columns in ``robot.names`` order, SI.
    effort : ndarray, shape (J,), optional
        Limits [N m or N]; default ``robot.effort_limits()`` (``inf`` ignores a joint).

    Returns
    -------
    EffortStretch
        ``factor`` (below 1 when the trajectory could run faster), and the binding sample and column.

    Raises
    ------
    InputError
        No joint has an effort limit, or gravity alone needs the full effort
        of a joint at some sample (no stretch helps), naming the joint.

    Examples
    --------
    >>> robot = RobotModel(joints=("j1",), parents=(-1,), kinds=("revolute",), rotations=np.eye(3)[None],
    ...                    translations=np.zeros((1, 3)), axes=[[0, 0, 1]], masses=[2.0], coms=[[0.5, 0, 0]],
    ...                    inertias=np.zeros((1, 3, 3)), efforts=(2.0,))
    >>> stretch = uniform_stretch_for_effort(robot, np.zeros((1, 1)), np.zeros((1, 1)), np.array([[8.0]]))
    >>> round(stretch.factor, 12), stretch.sample, stretch.column   # 0.5 kg m^2 * 8 rad/s^2 / lambda^2 = 2 N m
    (1.414213562373, 0, 0)
    """
    limit = robot.effort_limits() if effort is None else np.asarray(effort, dtype=float)
    if limit.shape != (len(robot.joints),) or not np.any(np.isfinite(limit)):
        raise InputError(f"{robot.source}: no joint has an effort limit, so there is no stretch to find",
                         keyword="effort")
    tau = inverse_dynamics(robot, q, qd, qdd)
    hold = gravity_torque(robot, q)
    tau, hold = np.atleast_2d(tau), np.atleast_2d(hold)
    held = np.isfinite(limit)
    over = (np.abs(hold) >= limit) & held
    if over.any():
        k, j = np.argwhere(over)[0]
        raise InputError(f"{robot.source}: joint {robot.names[j]}: holding sample {k} against gravity takes "
                         f"{abs(hold[k, j]):.6g}, at or above its effort {limit[j]:.6g}; no time stretch helps",
                         keyword="effort")
    moving = tau - hold
    with np.errstate(divide="ignore", invalid="ignore"):
        # the largest 1/lambda^2 each sample allows: the side of the band the motion pushes towards
        room = np.where(held & (moving != 0), (limit - np.sign(moving) * hold) / np.abs(moving), np.inf)
    if not np.isfinite(room).any():
        return EffortStretch(0.0, None, None)
    k, j = np.unravel_index(int(np.argmin(room)), room.shape)
    return EffortStretch(float(1.0 / np.sqrt(room[k, j])), int(k), int(j))
