"""Torques along a plan, and the duration at which they stay within the effort limits.

With a dynamics model (``Knots.robot``: a URDF with link inertias) every plan
is scored by inverse dynamics at its samples (:mod:`minjerk_cli.core.dynamics`,
vectorized over samples) from the continuous form's exact derivatives where
there is one (else Eq. 19's differences), and its torque-change cost.  A
uniform stretch of time by ``lambda`` turns the torque into
``(tau - g) / lambda^2 + g``, so the stretch that brings every sample within
its effort limit is closed form (:func:`~minjerk_cli.core.dynamics.uniform_stretch_for_effort`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from minjerk_cli.core.dynamics import inverse_dynamics, uniform_stretch_for_effort
from minjerk_cli.core.torque_change import torque_rate_cost
from minjerk_cli.io.units import si_scale
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.torques import EffortInterval, TorqueScore

__all__ = ["effort_fit", "torque_score"]

#: Re-plans an effort fit may make after the closed-form stretch (a shape that changes with the duration).
_EFFORT_ROUNDS = 8


class _SI:
    """A continuous form in SI units (the dynamics' units)."""

    def __init__(self, rep, scale: float):
        self.rep, self.scale, self.breakpoints = rep, scale, rep.breakpoints

    def __call__(self, t, nu: int = 0):
        return np.asarray(self.rep(t, nu)) * self.scale


def _states(knots: Knots, times: np.ndarray, positions: np.ndarray, derivatives: dict, continuous) -> tuple:
    """q, qd, qdd at the samples in SI."""
    scale = si_scale(knots.units, source=knots.source)
    if continuous is not None:
        return tuple(np.asarray(continuous(times, nu)) * scale for nu in range(3))
    return positions * scale, derivatives["velocity"] * scale, derivatives["acceleration"] * scale


def _intervals(knots: Knots, times: np.ndarray, torques: np.ndarray, effort: np.ndarray) -> tuple:
    over = np.abs(torques) > effort
    found = []
    for j in np.flatnonzero(over.any(axis=0)):
        edges = np.diff(np.concatenate([[0], over[:, j].astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True):
            k = a + int(np.argmax(np.abs(torques[a:b + 1, j])))
            found.append(EffortInterval(knots.joints[j], float(times[a]), float(times[b]),
                                        float(abs(torques[k, j])), float(times[k]), float(effort[j])))
    return tuple(found)


def torque_score(knots: Knots, times: np.ndarray, positions: np.ndarray, derivatives: dict | None,
                 continuous=None) -> TorqueScore:
    """Inverse dynamics of a plan at its samples, its peaks against the effort limits, and 1/2 int tau'^2.

    Parameters
    ----------
    knots : Knots
        With ``robot``.
    times, positions : ndarray
        The samples [s], [units].
    derivatives : dict or None
        ``velocity`` and ``acceleration`` at the samples [units/s^k] (used without a continuous form).
    continuous : Continuous, optional
        The plan's continuous form.
    """
    robot = knots.robot
    q, qd, qdd = _states(knots, times, positions, derivatives, continuous)
    torques = inverse_dynamics(robot, q, qd, qdd)
    peak_at = np.argmax(np.abs(torques), axis=0)
    peak = np.abs(torques[peak_at, np.arange(torques.shape[1])])
    effort = robot.effort_limits()
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(effort) & (effort > 0), peak / effort, 0.0)
    rate = None
    if continuous is not None:
        rate = np.asarray(torque_rate_cost(robot, _SI(continuous, si_scale(knots.units, source=knots.source))))
    return TorqueScore(times=times, torques=torques, peak=peak, peak_time=times[peak_at], effort=effort,
                       ratio=ratio, torque_rate_cost=rate, violations=_intervals(knots, times, torques, effort))


def effort_fit(traj, make: Callable[[Knots], object], step: float, floor: float = 0.0) -> object:
    """The plan re-timed uniformly until its largest |torque| / effort is 1 on the duration grid.

    ``step`` is the duration grid [s]; the duration never goes below ``floor`` (what another limit set).
    A shape that changes with the duration (limits kept) is re-planned and re-stretched; the shortest
    plan found within the efforts is returned.
    """
    best = None
    for _ in range(_EFFORT_ROUNDS):
        knots = traj.knots
        factor = _factor(traj)
        if factor <= 1.0 and (best is None or knots.duration < best.knots.duration):
            best = traj
        target = max(floor, math.ceil(knots.duration * max(factor, 0.0) / step - 1e-9) * step)
        if target == knots.duration or (best is not None and target >= best.knots.duration and factor <= 1.0):
            break
        if best is not None and target >= best.knots.duration:
            break
        traj = make(knots.with_duration(seconds(target), anywhere=True))
    while best is None:  # still over an effort after the rounds: only slower from here
        traj = make(traj.knots.with_duration(seconds(traj.knots.duration + step), anywhere=True))
        best = traj if _factor(traj) <= 1.0 else None
    return best


def _factor(traj) -> float:
    """The uniform stretch that brings the plan's largest |torque| to its effort limit (closed form)."""
    knots = traj.knots
    q, qd, qdd = _states(knots, traj.times, traj.result.samples, traj.derivatives, traj.result.continuous)
    return uniform_stretch_for_effort(knots.robot, q, qd, qdd).factor
