"""Minimum torque-change through the knots (Uno, Kawato & Suzuki 1989), regularized by jerk.

The trajectory is a piecewise quintic Hermite: on each knot interval it is
the quintic with the knot values, velocities and accelerations at both ends.
The knot values (exact) and the end states (rest by default) are fixed; the
interior knot velocities and accelerations are chosen to minimize

    J = 1/2 int |dtau/dt|^2 dt  +  mu 1/2 int |theta'''|^2 dt,
    mu = rho C_tau / C_jerk   (both costs of the minimum-jerk quintic spline),

so ``rho`` is the jerk term's weight relative to the torque-change term at
the minimum-jerk plan, whatever the units.  With ``rho = 0`` the problem is
ill-posed when some joint hardly changes any torque, or can trade a little
of its own for less on the heavy joints (a light wrist): the objective is
almost flat along its knot derivatives, the minima form a valley, and the
solution is wherever the iteration stops (docs/dynamics.md).

The integrals are Gauss-Legendre sums over each interval (the jerk term
exactly, the torque rate with nodes doubled until it has converged); the
solver is Levenberg-Marquardt (MINPACK, through scipy's ``least_squares``)
on the residuals ``sqrt(w) dtau/dt`` and ``sqrt(mu w) theta'''`` at the
nodes, started from the minimum-jerk quintic spline's own knot derivatives,
with an exact Jacobian: a complex step through the analytic torque rate of
:mod:`minjerk_cli.core.dynamics`, the knots of one parity stepped together
(each interval sees only its two ends).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from minjerk_cli.core.dynamics import torque_rate, torques_and_rates
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.model.robot import RobotModel
from minjerk_cli.splines.quintic import QuinticSpline, exact_at_knots

if TYPE_CHECKING:
    from minjerk_cli.model.result import Continuous

__all__ = ["DEFAULT_RHO", "GAUSS_NODES_TORQUE", "TorqueChange", "minimum_torque_change", "torque_rate_cost"]

#: The jerk weight ``rho`` by default: keeps most of the torque-change gain and makes the minimum unique.
DEFAULT_RHO = 0.01
#: Gauss-Legendre nodes per knot interval for the torque-rate integral at the start (doubled until it has converged).
GAUSS_NODES_TORQUE = 20
_MAX_NODES = 128
#: Relative agreement of the objective between n and 2n nodes that counts as converged quadrature.
_QUADRATURE_RTOL = 1e-9
_STEP = 1e-30  # complex step: no cancellation, so any tiny step is exact to rounding

# Monomial coefficients (in s = (t - t_k)/h) of the quintic with data [y0, h v0, h^2 a0, y1, h v1, h^2 a1].
_HERMITE = np.array([
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
    [-10.0, -6.0, -1.5, 10.0, -4.0, 0.5],
    [15.0, 8.0, 1.5, -15.0, 7.0, -1.0],
    [-6.0, -3.0, -0.5, 6.0, -3.0, 0.5],
])


class _Layout(NamedTuple):
    times: np.ndarray       # (L,)
    h: np.ndarray           # (P,) interval lengths
    values: np.ndarray      # (L, J)
    ends: np.ndarray        # (2, 2, J): [start, end] x [velocity, acceleration]
    scale: float            # unknowns are v * scale and a * scale^2 (positions' units)
    basis: np.ndarray       # (4, G, 6): d^n/ds^n of each Hermite datum's polynomial at the nodes
    weights: np.ndarray     # (P, G) quadrature weights in t

    @property
    def interior(self) -> int:
        return self.times.size - 2


def _layout(times: np.ndarray, values: np.ndarray, ends: np.ndarray, nodes: int) -> _Layout:
    s, w = np.polynomial.legendre.leggauss(nodes)
    s, w = 0.5 * (s + 1.0), 0.5 * w
    powers = np.arange(6)
    basis = np.zeros((4, nodes, 6))
    for n in range(4):
        falling = np.array([np.prod(np.arange(k - n + 1, k + 1)) if k >= n else 0.0 for k in powers])
        monomials = falling[None, :] * s[:, None] ** np.clip(powers - n, 0, None)[None, :]  # (G, 6)
        basis[n] = monomials @ _HERMITE
    h = np.diff(times)
    return _Layout(times, h, values, ends, float(h.mean()), basis, h[:, None] * w[None, :])


def _knot_derivatives(lay: _Layout, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knot velocities and accelerations (L, J) from the unknowns (real or complex)."""
    inner = x.reshape(lay.interior, 2, lay.values.shape[1])
    vel = np.concatenate((lay.ends[0, 0][None], inner[:, 0] / lay.scale, lay.ends[1, 0][None]))
    acc = np.concatenate((lay.ends[0, 1][None], inner[:, 1] / lay.scale**2, lay.ends[1, 1][None]))
    return vel, acc


def _states(lay: _Layout, x: np.ndarray) -> list[np.ndarray]:
    """Position, velocity, acceleration and jerk at every node, each (P * G, J)."""
    vel, acc = _knot_derivatives(lay, x)
    h = lay.h[:, None]
    data = np.stack((lay.values[:-1], h * vel[:-1], h**2 * acc[:-1],
                     lay.values[1:], h * vel[1:], h**2 * acc[1:]), axis=1)  # (P, 6, J)
    out = []
    for n in range(4):
        d = np.einsum("ge,pej->pgj", lay.basis[n], data) / lay.h[:, None, None] ** n
        out.append(d.reshape(-1, d.shape[-1]))
    return out


def _residual(robot: RobotModel, lay: _Layout, mu: float, x: np.ndarray) -> np.ndarray:
    q, qd, qdd, qddd = _states(lay, x)
    rate = torques_and_rates(robot, q, qd, qdd, qddd)[1]
    root = np.sqrt(lay.weights).reshape(-1, 1)
    out = np.concatenate(((root * rate).ravel(), (np.sqrt(mu) * root * qddd).ravel()))
    if not np.all(np.isfinite(out)):
        raise NumericalError("torque change: the torque rate is no longer finite (the iteration diverged); raise "
                             "the jerk weight rho", keyword="rho")
    return out


def _jacobian(robot: RobotModel, lay: _Layout, mu: float, x: np.ndarray) -> np.ndarray:
    """Exact ``dr/dx`` by complex steps, one per (knot parity, velocity or acceleration, joint)."""
    pieces, nodes, joints = lay.weights.shape[0], lay.weights.shape[1], lay.values.shape[1]
    parities = [p for p in (0, 1) if np.any(np.arange(1, lay.interior + 1) % 2 == p)]
    colours = [(p, d, j) for p in parities for d in (0, 1) for j in range(joints)]
    steps = np.zeros((len(colours), lay.interior, 2, joints))
    for c, (p, d, j) in enumerate(colours):
        steps[c, (np.arange(1, lay.interior + 1) % 2) == p, d, j] = 1.0
    states = [_states(lay, x + 1j * _STEP * s.ravel()) for s in steps]
    stacked = [np.concatenate([s[n] for s in states]) for n in range(4)]
    rate = torques_and_rates(robot, *stacked)[1].imag / _STEP
    jerk = stacked[3].imag / _STEP
    root = np.sqrt(lay.weights)[:, :, None]
    rate = rate.reshape(len(colours), pieces, nodes, joints) * root
    jerk = jerk.reshape(len(colours), pieces, nodes, joints) * (np.sqrt(mu) * root)
    half = pieces * nodes * joints
    out = np.zeros((2 * half, x.size))
    rows = np.arange(half).reshape(pieces, nodes * joints)
    for c, (p, d, j) in enumerate(colours):
        knot = np.arange(pieces) + ((np.arange(pieces) % 2) != p)  # the end of each interval with this parity
        ok = (knot >= 1) & (knot <= lay.interior)
        cols = ((knot[ok] - 1) * 2 + d) * joints + j
        out[rows[ok], cols[:, None]] = rate[c, ok].reshape(ok.sum(), -1)
        out[half + rows[ok], cols[:, None]] = jerk[c, ok].reshape(ok.sum(), -1)
    return out


def _costs(robot: RobotModel, lay: _Layout, x: np.ndarray) -> tuple[float, float]:
    """``(1/2 int |dtau/dt|^2, 1/2 int |theta'''|^2)`` on this layout's nodes."""
    q, qd, qdd, qddd = _states(lay, x)
    rate = torques_and_rates(robot, q, qd, qdd, qddd)[1]
    w = lay.weights.reshape(-1, 1)
    return float(0.5 * np.sum(w * rate**2)), float(0.5 * np.sum(w * qddd**2))


def _solve(robot: RobotModel, lay: _Layout, mu: float, x0: np.ndarray, max_iterations: int,
           tolerance: float) -> tuple[np.ndarray, int, int]:
    """Least squares from ``x0``: the solution, Jacobians evaluated (iterations) and residual evaluations."""
    from scipy.optimize import least_squares

    with np.errstate(over="raise", invalid="raise"):
        try:
            fit = least_squares(lambda x: _residual(robot, lay, mu, x), x0,
                                jac=lambda x: _jacobian(robot, lay, mu, x), method="lm", x_scale="jac",
                                ftol=tolerance, xtol=tolerance, gtol=tolerance, max_nfev=max_iterations)
        except FloatingPointError:
            raise NumericalError("torque change: the torques overflowed during the iteration (the trajectory "
                                 "diverged); raise the jerk weight rho", keyword="rho") from None
    if fit.status <= 0:
        raise NumericalError(f"torque change: no convergence in {max_iterations} evaluations (first-order "
                             f"optimality {fit.optimality:.3g}); raise max_iterations or the jerk weight rho",
                             keyword="max_iterations")
    return fit.x, int(fit.njev or 0), int(fit.nfev)


def _converged_quadrature(robot: RobotModel, lay: _Layout, mu: float, x: np.ndarray) -> tuple[_Layout, float]:
    """The layout with twice the nodes, and the objective's relative change between the two."""
    finer = _layout(lay.times, lay.values, lay.ends, 2 * lay.basis.shape[1])
    a, b = _costs(robot, lay, x), _costs(robot, finer, x)
    coarse, fine = a[0] + mu * a[1], b[0] + mu * b[1]
    return finer, abs(coarse - fine) / max(abs(fine), 1e-300)


def _dense(lay: _Layout, x: np.ndarray) -> np.ndarray:
    """Positions at 32 points per interval and at the knots, for comparing trajectories."""
    grid = _layout(lay.times, lay.values, lay.ends, 32)
    return np.concatenate((_states(grid, x)[0], lay.values))


def _perturbed(lay: _Layout, x0: np.ndarray, rng: np.random.Generator, size: float) -> np.ndarray:
    """The start with each knot velocity and acceleration moved by ``size`` times its joint's largest, at random."""
    start = x0.reshape(lay.interior, 2, lay.values.shape[1])
    span = np.abs(start).max(axis=0)
    # a joint at rest at every knot still gets moved, by the scale of its travel
    travel = np.ptp(lay.values, axis=0) / (lay.times[-1] - lay.times[0]) * lay.scale
    span = np.maximum(span, np.stack((travel, travel)))
    return (start + size * span * rng.standard_normal(start.shape)).ravel()


def _accurate_costs(robot: RobotModel, lay: _Layout, x: np.ndarray) -> tuple[float, float, _Layout]:
    """Both costs with enough nodes that doubling them changes neither by more than the tolerance."""
    a = _costs(robot, lay, x)
    while lay.basis.shape[1] < _MAX_NODES:
        lay = _layout(lay.times, lay.values, lay.ends, 2 * lay.basis.shape[1])
        b = _costs(robot, lay, x)
        if abs(a[0] - b[0]) <= _QUADRATURE_RTOL * max(b[0], 1e-300):
            return b[0], b[1], lay
        a = b
    raise NumericalError(f"torque change: the torque-rate integral has not converged with {_MAX_NODES} Gauss nodes "
                         "per knot interval (the motion is too fast or too wild for its intervals)")


@dataclass(frozen=True, eq=False)
class TorqueChange:
    """A minimum torque-change trajectory through the knots, and what its solve found.

    Calling it, ``tc(t, nu)``, gives the ``nu``-th derivative at times ``t``
    [s], shape (len(t), J), like the other continuous forms (the knot values
    exact at the knot times).

    Attributes
    ----------
    spline : scipy.interpolate.PPoly
        The piecewise quintic, positions (J columns); ``spline.derivative(n)`` its derivatives.
    breakpoints : ndarray, shape (L,)
        The knot times [s].
    knot_values : ndarray, shape (L, J)
        The knots [rad or m], met exactly.
    knot_velocities, knot_accelerations : ndarray, shape (L, J)
        Its derivatives at the knots (the unknowns, and the fixed ends).
    torque_rate_cost, jerk_cost : float
        ``1/2 int |dtau/dt|^2 dt`` [N^2 m^2/s] and ``1/2 int |theta'''|^2 dt`` [rad^2/s^5] of the result.
    quintic_torque_rate_cost, quintic_jerk_cost : float
        The same of the minimum-jerk quintic spline (the start).
    rho, mu : float
        The jerk weight asked for, and ``mu = rho C_tau / C_jerk`` it became.
    objective : float
        ``torque_rate_cost + mu jerk_cost`` of the result.
    iterations : int
        Gauss-Newton iterations (Jacobians) of the best start.
    evaluations : int
        Residual evaluations of every start.
    start_objectives : tuple of float
        The objective each start reached (the quintic's first).
    spread, spread_per_joint : float, ndarray (J,)
        Largest ``|theta_start - theta_best|`` over the trajectory between
        the best start and any other [rad or m]; 0 with one start.
    deviation : ndarray, shape (J,)
        Largest ``|theta - theta_quintic|`` per joint [rad or m].
    nodes : int
        Gauss-Legendre nodes per knot interval of the final solve (the costs use twice as many).
    """

    spline: Any
    breakpoints: np.ndarray
    knot_values: np.ndarray
    knot_velocities: np.ndarray
    knot_accelerations: np.ndarray
    torque_rate_cost: float
    jerk_cost: float
    quintic_torque_rate_cost: float
    quintic_jerk_cost: float
    rho: float
    mu: float
    objective: float
    iterations: int
    evaluations: int
    start_objectives: tuple[float, ...]
    spread: float
    spread_per_joint: np.ndarray
    deviation: np.ndarray
    nodes: int

    @property
    def reduction(self) -> float:
        """``1 - torque_rate_cost / quintic_torque_rate_cost``: the share of the torque change removed."""
        return 1.0 - self.torque_rate_cost / self.quintic_torque_rate_cost if self.quintic_torque_rate_cost else 0.0

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = self.spline(t, nu)
        if nu == 0:
            exact_at_knots(out, t, self.breakpoints, self.knot_values)
        return out


def _counts(restarts: int, nodes: int, perturbation: float, max_iterations: int) -> None:
    for name, value, least in (("restarts", restarts, 0), ("nodes", nodes, 4), ("max_iterations", max_iterations, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise InputError(f"{name}: expected a whole number >= {least}, got {value!r:.40}", keyword=name)
    if not (np.isfinite(perturbation) and perturbation >= 0):
        raise InputError(f"perturbation: expected a finite number >= 0, got {perturbation!r:.40}",
                         keyword="perturbation")


def _inputs(robot: RobotModel, times, values, start, end, rho: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    width = len(robot.joints)
    if times.ndim != 1 or times.size < 2 or not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise InputError(f"times: expected at least 2 finite, increasing knot times [s], got shape {times.shape}",
                         keyword="times")
    if values.shape != (times.size, width) or not np.all(np.isfinite(values)):
        raise InputError(f"values: expected finite knots of shape ({times.size}, {width}) (one column per joint: "
                         f"{', '.join(robot.names)}), got shape {values.shape}", keyword="values")
    if not (np.isfinite(rho) and rho >= 0):
        raise InputError(f"rho: the jerk weight must be a finite number >= 0, got {rho!r}", keyword="rho")
    ends = np.zeros((2, 2, width))
    for k, (name, state) in enumerate((("start", start), ("end", end))):
        if state is None:
            continue
        try:
            ends[k] = np.array([np.asarray(state[0], dtype=float), np.asarray(state[1], dtype=float)])
        except (TypeError, ValueError, IndexError):
            raise InputError(f"{name}: expected (velocity, acceleration), each {width} numbers, got "
                             f"{state!r:.60}", keyword=name) from None
        if not np.all(np.isfinite(ends[k])):
            raise InputError(f"{name}: velocity and acceleration must be finite", keyword=name)
    return times, values, ends


def _ppoly(lay: _Layout, x: np.ndarray):
    from scipy.interpolate import PPoly

    vel, acc = _knot_derivatives(lay, x)
    h = lay.h[:, None]
    data = np.stack((lay.values[:-1], h * vel[:-1], h**2 * acc[:-1],
                     lay.values[1:], h * vel[1:], h**2 * acc[1:]), axis=1)
    mono = np.einsum("ke,pej->kpj", _HERMITE, data) / lay.h[None, :, None] ** np.arange(6)[:, None, None]
    mono[0] = lay.values[:-1]  # the knot values exactly, not their round trip through the basis
    return PPoly(mono[::-1].copy(), lay.times), vel, acc


def _best_of_starts(robot: RobotModel, lay: _Layout, mu: float, x0: np.ndarray, restarts: int, seed: int,
                    perturbation: float, limits: tuple[int, float]) -> tuple[_Layout, list, int]:
    """Solve from the quintic (refining the quadrature until it has converged), then from perturbed starts.

    Returns the final layout, ``(objective, x, iterations)`` per start, and the residual evaluations.
    """
    x, iterations, evaluations = _solve(robot, lay, mu, x0, *limits)
    while True:
        finer, gap = _converged_quadrature(robot, lay, mu, x)
        if gap <= _QUADRATURE_RTOL or lay.basis.shape[1] >= _MAX_NODES:
            break
        lay = finer
        x, more, count = _solve(robot, lay, mu, x, *limits)
        iterations, evaluations = iterations + more, evaluations + count

    def objective(x_: np.ndarray) -> float:
        rate, jerk = _costs(robot, lay, x_)
        return rate + mu * jerk

    found = [(objective(x), x, iterations)]
    rng = np.random.default_rng(seed)
    for _ in range(restarts):
        xr, its, count = _solve(robot, lay, mu, _perturbed(lay, x0, rng, perturbation), *limits)
        evaluations += count
        found.append((objective(xr), xr, its))
    return lay, found, evaluations


def minimum_torque_change(robot: RobotModel, times: np.ndarray, values: np.ndarray, start: tuple | None = None,
                          end: tuple | None = None, rho: float = DEFAULT_RHO, restarts: int = 0, seed: int = 0,
                          *, perturbation: float = 0.5, nodes: int = GAUSS_NODES_TORQUE, max_iterations: int = 500,
                          tolerance: float = 1e-12) -> TorqueChange:
    """The trajectory through the knots of least torque change, regularized by jerk (module docstring).

    Parameters
    ----------
    robot : RobotModel
    times : ndarray, shape (L,)
        Knot times [s], increasing.
    values : ndarray, shape (L, J)
        Knots, columns in ``robot.names`` order, SI (rad or m): met exactly.
    start, end : (velocity, acceleration), optional
        End states, each two arrays (J,) [per s, per s^2]; default at rest.
    rho : float
        Jerk weight relative to the torque change at the minimum-jerk plan (>= 0).
        0 is allowed when asked for, but is ill-posed for a joint that barely
        changes any torque: its motion is then arbitrary.
    restarts : int
        Further starts after the quintic's, each the quintic's knot
        derivatives moved at random (``perturbation`` times each joint's
        largest); the best is kept and the spread between them reported.
    seed : int
        Seed of the perturbations.
    nodes : int
        Gauss-Legendre nodes per interval to start with; doubled until the
        objective agrees to 1e-9 with twice as many.
    max_iterations : int
        Residual evaluations allowed per start.
    tolerance : float
        Relative change of the objective, step and gradient that ends an iteration.

    Returns
    -------
    TorqueChange

    Raises
    ------
    InputError
        Bad times, values, end states or weight (naming the argument).
    NumericalError
        A start does not converge within ``max_iterations``, the iteration
        diverges, or the quadrature does not converge.

    Examples
    --------
    >>> from minjerk_cli.io.urdf_dynamics import read_robot_model
    >>> robot = read_robot_model("sample_knots/puma560_dynamics.urdf")
    >>> knots = np.radians([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [-50, 10, 50, -30, 10, 20]])
    >>> tc = minimum_torque_change(robot, np.array([0.0, 1.0, 2.0]), knots)
    >>> tc.torque_rate_cost < tc.quintic_torque_rate_cost, bool(np.allclose(tc(np.array([1.0])), knots[1]))
    (True, True)
    """
    _counts(restarts, nodes, perturbation, max_iterations)
    times, values, ends = _inputs(robot, times, values, start, end, rho)
    quintic = QuinticSpline(times, values, tuple(ends[0]), tuple(ends[1]))
    lay = _layout(times, values, ends, int(nodes))
    x0 = np.stack((quintic(times, 1)[1:-1] * lay.scale, quintic(times, 2)[1:-1] * lay.scale**2), axis=1).ravel()
    rate0, jerk0, _ = _accurate_costs(robot, lay, x0)
    mu = float(rho) * rate0 / jerk0 if jerk0 > 0 else 0.0
    if lay.interior == 0:
        found, evaluations = [(rate0 + mu * jerk0, x0, 0)], 0
    else:
        lay, found, evaluations = _best_of_starts(robot, lay, mu, x0, int(restarts), seed, perturbation,
                                                  (max_iterations, tolerance))
    best = min(range(len(found)), key=lambda k: found[k][0])
    x = found[best][1]
    rate, jerk, _ = _accurate_costs(robot, lay, x)
    dense = _dense(lay, x)
    spread = np.max([np.abs(_dense(lay, f[1]) - dense).max(axis=0) for f in found], axis=0)
    spline, vel, acc = _ppoly(lay, x)
    return TorqueChange(
        spline=spline, breakpoints=times, knot_values=values, knot_velocities=vel, knot_accelerations=acc,
        torque_rate_cost=rate, jerk_cost=jerk, quintic_torque_rate_cost=rate0, quintic_jerk_cost=jerk0,
        rho=float(rho), mu=mu, objective=rate + mu * jerk, iterations=found[best][2], evaluations=evaluations,
        start_objectives=tuple(f[0] for f in found), spread=float(spread.max()), spread_per_joint=spread,
        deviation=np.abs(dense - _dense(lay, x0)).max(axis=0), nodes=lay.basis.shape[1])


def torque_rate_cost(robot: RobotModel, rep: Continuous, nodes: int = GAUSS_NODES_TORQUE) -> np.ndarray:
    """``1/2 int dtau_j/dt^2 dt`` per joint of any continuous trajectory [N^2 m^2/s]: a plan's torque-change score.

    Gauss-Legendre on each interval between ``rep.breakpoints`` (inside
    them, so a jerk that jumps at a knot is no trouble), the nodes doubled
    until the total agrees to 1e-9 with twice as many.

    Parameters
    ----------
    robot : RobotModel
    rep : Continuous
        ``rep(t, nu)`` for ``nu = 0..3``, columns in ``robot.names`` order, SI
        (a :class:`QuinticSpline`, a :class:`TorqueChange`, ...).
    nodes : int
        Nodes per interval to start with.

    Returns
    -------
    ndarray, shape (J,)

    Raises
    ------
    NumericalError
        The integral has not converged with 128 nodes per interval.

    Examples
    --------
    >>> from minjerk_cli.io.urdf_dynamics import read_robot_model
    >>> robot = read_robot_model("sample_knots/puma560_dynamics.urdf")
    >>> plan = QuinticSpline(np.array([0.0, 2.0]), np.radians([[0, 0, 0, 0, 0, 0], [90, 0, 0, 0, 0, 0]]))
    >>> cost = torque_rate_cost(robot, plan)
    >>> cost.shape, bool(cost[0] > 0)
    ((6,), True)
    """
    edges = np.asarray(rep.breakpoints, dtype=float)
    half, middle = 0.5 * np.diff(edges), 0.5 * (edges[:-1] + edges[1:])

    def at(count: int) -> np.ndarray:
        s, w = np.polynomial.legendre.leggauss(count)
        t = (middle[:, None] + half[:, None] * s[None, :]).ravel()
        rate = torque_rate(robot, *(np.asarray(rep(t, nu)) for nu in range(4)))
        return 0.5 * np.einsum("g,gj->j", (half[:, None] * w[None, :]).ravel(), rate**2)

    count = max(int(nodes), 4)
    coarse = at(count)
    while count < _MAX_NODES:
        count *= 2
        fine = at(count)
        if abs(fine.sum() - coarse.sum()) <= _QUADRATURE_RTOL * max(fine.sum(), 1e-300):
            return fine
        coarse = fine
    raise NumericalError(f"torque change: the torque-rate integral has not converged with {_MAX_NODES} Gauss nodes "
                         "per knot interval (the motion is too fast or too wild for its intervals)")
