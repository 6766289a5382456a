"""The shortest knot times within the limits: sequential quadratic programming with banded derivatives.

For :mod:`minjerk_cli.core.retime` (objective ``"time"``).  Over the
log-durations ``x`` minimize ``log T`` subject to ``r_c(x) <= 1`` for every
peak candidate ``c`` of a limited joint (:mod:`minjerk_cli.core.retime_candidates`).
Because every ratio is homogeneous of degree -1 in the durations, any shape
is made feasible by one factor, and the merit of a shape is the duration
that factor gives, ``F(x) = log T(x) + log max_c r_c(x)``: exact, with no
penalty weight to tune.

Each iteration

* takes the candidates within a margin of the worst as the working set,
  with their exact gradients (one banded solve of the spline's state system
  for a set of coloured directions: a knot time moves the spline only a few
  intervals away, so directions ``2 b + 1`` knots apart do not mix);
* takes the Hessian of the Lagrangian from differences of its exact
  gradient (one adjoint solve each) along the same kind of colouring;
* solves the quadratic program (:mod:`minjerk_cli.core.retime_qp`) within a
  box on the step, and searches along it on ``F`` (with a second-order
  correction where the curved limits turn the full step down).

Every part costs O(knots) per iteration but the n x n algebra (n = knots
- 1): the Hessian's eigenvalue clip and the quadratic programs' Cholesky
factorizations, dense, on one BLAS thread, about a third of the time at
500 knots.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.retime_candidates import Candidates
from minjerk_cli.core.retime_hermite import HermiteSpline
from minjerk_cli.core.retime_optimize import MIN_DURATION_FRACTION, one_blas_thread
from minjerk_cli.core.retime_qp import BandedRows, solve_qp
from minjerk_cli.errors import NumericalError

# the private names are the interface of this module to minjerk_cli.core.retime
__all__ = ["_optimize_time"]

#: Half-width, in knots, beyond which a duration's effect on the constraint gradients is dropped
#: (it decays about 2.3-fold per knot: 0.43^40 is 2e-15) and on the Lagrangian's Hessian (which
#: only steers the steps).
GRADIENT_BAND = 40
HESSIAN_BAND = 6
#: Relative step of the Hessian's differences of exact gradients.
_HESSIAN_STEP = 1e-6
#: Largest step in any log-duration (a factor e^2), and the first.
_MAX_BOX = 2.0
#: Smallest predicted decrease of log T worth another iteration.
_DONE = 1e-14
_MAX_ITERATIONS = 300
_ARMIJO = 1e-4


def _lse(x: np.ndarray) -> float:
    top = float(np.max(x))
    return top + math.log(float(np.sum(np.exp(x - top))))


def _softmax(x: np.ndarray) -> np.ndarray:
    e = np.exp(x - np.max(x))
    return e / np.sum(e)


@dataclass(frozen=True, eq=False)
class _Point:
    """The spline and its candidates at log-durations ``x``."""

    x: np.ndarray
    spline: HermiteSpline
    candidates: Candidates

    @property
    def worst(self) -> float:
        return float(np.max(self.candidates.ratio))

    @property
    def merit(self) -> float:
        """log of the duration of this shape once scaled onto the limits."""
        return _lse(self.x) + math.log(self.worst)


class _TimeProblem:
    def __init__(self, values: np.ndarray, inv_limit: np.ndarray):
        self.values, self.inv_limit = values, inv_limit

    def at(self, x: np.ndarray) -> _Point:
        spline = HermiteSpline(np.exp(x), self.values)
        return _Point(x, spline, Candidates(spline, self.inv_limit))

    def scaled(self, point: _Point) -> _Point:
        """The same shape scaled so that its worst ratio is 1."""
        return self.at(point.x + math.log(point.worst))


def _colouring(n: int, band: int) -> tuple[np.ndarray, int]:
    """Colour of each duration (durations of one colour are ``2 band + 1`` apart) and the number of colours."""
    count = min(n, 2 * band + 1)
    return np.arange(n) % count, count


def _constraint_rows(point: _Point, index: np.ndarray) -> BandedRows:
    """Exact gradients in x of the ratios ``index``, banded around each candidate's piece."""
    n = point.x.size
    colour, count = _colouring(n, GRADIENT_BAND)
    directions = np.zeros((n, count))
    directions[np.arange(n), colour] = point.spline.h  # dx = 1 on a colour is dh = h there
    along = point.candidates.jacobian(index, point.spline.state_sensitivity(directions), directions)
    # every colour once within the band: all of the durations when there are few
    half = n - 1 if count == n else GRADIENT_BAND
    piece = point.candidates.piece[index]
    columns = piece[:, None] + np.arange(-half, half + 1)[None, :]
    inside = (columns >= 0) & (columns < n)
    values = np.zeros(columns.shape)
    rows, slots = np.nonzero(inside)
    values[rows, slots] = along[rows, colour[columns[rows, slots]]]
    return BandedRows(values, piece, n)


def _lagrangian_hessian(problem: _TimeProblem, point: _Point, index: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Hessian in x of ``log T + sum weight r[index]``, positive definite (eigenvalues clipped from below)."""
    n = point.x.size
    sm = _softmax(point.x)
    hess = np.diag(sm) - np.outer(sm, sm)  # of log T, exactly
    if index.size:
        colour, count = _colouring(n, HESSIAN_BAND)
        everyone = np.arange(index.size)
        chosen = Candidates.following(point.spline, problem.inv_limit, point.candidates, index)
        base = chosen.pull_back(everyone, weight) * point.spline.h
        curvature = np.zeros((n, n))
        near = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :]) <= (n if count == n else HESSIAN_BAND)
        for c in range(count):
            spline = HermiteSpline(np.exp(point.x + _HESSIAN_STEP * (colour == c)), problem.values)
            trial = Candidates.following(spline, problem.inv_limit, chosen, everyone)
            change = (trial.pull_back(everyone, weight) * spline.h - base) / _HESSIAN_STEP
            # row i of colour c's column: the one duration of colour c within the band of i
            cols = (colour == c)[None, :] & near
            curvature[cols] = np.broadcast_to(change[:, None], (n, n))[cols]
        hess += 0.5 * (curvature + curvature.T)
    values, vectors = np.linalg.eigh(hess)
    floor = 1e-10 + 1e-7 * float(np.max(np.abs(values)))
    return (vectors * np.maximum(values, floor)) @ vectors.T


@dataclass
class _State:
    """What the iterations carry: the multipliers of the last step, its length and the box."""

    index: np.ndarray
    weight: np.ndarray
    step: float = 1.0
    box: float = 1.0


def _step(problem: _TimeProblem, point: _Point, state: _State, bounds: tuple[float, float, float]):
    """The quadratic program's step at ``point``: (p, predicted decrease of F, working set, rows, multipliers)."""
    cand = point.candidates
    margin = min(0.5, 2.0 * state.step + 0.02)
    working = np.flatnonzero(~cand.repeat & (cand.ratio >= point.worst * (1.0 - margin)))
    rows = _constraint_rows(point, working)
    hess = _lagrangian_hessian(problem, point, state.index, state.weight)
    g = _softmax(point.x)
    top, lower, floor = bounds
    x = point.x
    lo = np.maximum(-state.box, np.maximum(lower, floor + _lse(x)) - x)
    hi = np.minimum(state.box, top - x)
    qp = solve_qp(hess, g, rows, point.worst - cand.ratio[working], lo, hi)
    predicted = -float(g @ qp.p + 0.5 * qp.p @ hess @ qp.p)
    return qp.p, predicted, working, rows, qp.z


def _search(problem: _TimeProblem, point: _Point, p, predicted, working, rows, z):
    """Backtracking on F along p, with one second-order correction; the accepted point and step, or None."""
    alpha = 1.0
    for attempt in range(40):
        trial = problem.at(point.x + alpha * p)
        if trial.merit <= point.merit - _ARMIJO * alpha * predicted:
            return trial, alpha
        if attempt == 0:
            active = z > 1e-8 * max(float(np.max(z, initial=0.0)), 1e-300)
            if np.any(active):
                dense = rows.dense()[active]
                linear = point.candidates.ratio[working[active]] + dense @ p
                excess = trial.candidates.ratio[working[active]] - linear
                correction = np.linalg.lstsq(dense, -excess, rcond=None)[0]
                fixed = problem.at(point.x + p + correction)
                if fixed.merit <= point.merit - _ARMIJO * predicted:
                    return fixed, 1.0
        alpha *= 0.5
    return None, 0.0


def _optimize_time(start: np.ndarray, values: np.ndarray, inv_limit: np.ndarray) -> tuple[np.ndarray, int]:
    """Durations of least total within the limits, from feasible ``start``; exactly on the limits."""
    problem = _TimeProblem(values, inv_limit)
    n = start.size
    with one_blas_thread():
        point = problem.scaled(problem.at(np.log(start)))
        top = _lse(np.log(start))
        # every feasible duration is below the start's; a tiny interval makes the spline singular
        bounds = (top, top - math.log(1e6 * n), math.log(MIN_DURATION_FRACTION / n))
        state = _State(np.zeros(0, dtype=int), np.zeros(0))
        iterations = 0
        while iterations < _MAX_ITERATIONS:
            iterations += 1
            p, predicted, working, rows, z = _step(problem, point, state, bounds)
            if not predicted > _DONE:
                break
            found, alpha = _search(problem, point, p, predicted, working, rows, z)
            if found is None:
                break
            size = alpha * float(np.max(np.abs(p)))
            if alpha == 1.0 and float(np.max(np.abs(p))) >= 0.99 * state.box:
                state.box = min(2.0 * state.box, _MAX_BOX)
            elif alpha < 1.0:
                state.box = max(size, 1e-6)
            keep = z > 0.0
            state.index, state.weight, state.step = working[keep], z[keep], size
            point = problem.scaled(found)
    durations = np.exp(point.x)
    if not np.all(np.isfinite(durations)):
        raise NumericalError("retime time: the optimizer diverged")
    return durations, iterations
