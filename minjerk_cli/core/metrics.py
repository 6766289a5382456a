"""The one scoring module every command uses.

All methods are scored the same way so comparisons are honest:

* **cost** [units^2/s^5]: the paper's metric, Eq. (20)'s stencil on the
  trajectory *sampled on the h grid*, ``1/2 sum_{i=1}^{N-1} (S_i/(2h^3))^2 h``.
  ``S_i`` is the sum of two consecutive third differences, so it is blind to
  an alternating ``(-1)^k`` component of the samples.
* **cost_controller** [units^2/s^5]: the jerk a controller executes when it
  steps through the samples, ``1/2 sum (Delta^3 theta_i / h^3)^2 h`` over
  every written sample with the rest extension at the ends (theta_k =
  theta_0 before the start and theta_N after the end, when the motion is at
  rest there), and **peak_jerk_controller** = ``max |Delta^3 theta_i| / h^3``.
  A zig-zag costs here what it costs the robot.
* **zigzag_max** [units]: the amplitude of the alternating component,
  ``max |Delta^6 theta| / 64`` (exact for a zig-zag of linearly varying
  amplitude, zero for any polynomial of degree <= 5).
* **cost_continuous**: for methods with a continuous form, the exact
  ``1/2 int theta'''^2 dt``.
* knot errors, end derivatives, peak |velocity|, |acceleration|, |jerk| (from
  the continuous form where there is one, otherwise from the differences of
  Eq. 19 on the rest-extended sequence), the position range and every
  violation of the joint limits.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from minjerk_cli.core.extrema import certificate
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.core.sweep import Scan, differences
from minjerk_cli.core.violations import find_violations
from minjerk_cli.model.score import DERIVATIVES, Score, Violation

if TYPE_CHECKING:
    from minjerk_cli.model.limits import JointLimits
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.model.result import Continuous, Result

__all__ = ["continuous_derivatives", "differences", "score", "score_samples", "violations"]


#: Smallest square for which sqrt(x * x) == |x| is exact (the smallest normal double).
_SQUARE_EXACT = np.finfo(float).tiny


def _third_differences(samples: np.ndarray, rest: bool) -> np.ndarray:
    """``Delta^3 theta_i`` over the samples, extended at rest by three samples at each end when ``rest``.

    As three first differences, like the scoring sweep.
    """
    ext = np.concatenate([samples[:1]] * 3 + [samples] + [samples[-1:]] * 3, axis=0) if rest else samples
    return np.diff(ext, n=3, axis=0)


class _TimesOf:
    """A problem's sample times, indexed like :attr:`Problem.times` but computed for the indices asked."""

    def __init__(self, problem: Problem):
        self.problem = problem

    def __getitem__(self, index):
        return self.problem.time_at(index)


def continuous_derivatives(rep: Continuous, times: np.ndarray) -> dict[str, np.ndarray]:
    """Velocity, acceleration and jerk of a continuous form at ``times``, each (len, K)."""
    return {name: np.asarray(rep(times, order)) for name, order in DERIVATIVES}


def violations(times: np.ndarray, samples: np.ndarray, derivatives: dict[str, np.ndarray],
               limits: JointLimits | None, columns: tuple[str, ...], *,
               peaks: dict[str, tuple[np.ndarray, np.ndarray]] | None = None) -> list[Violation]:
    """Every limit a trajectory breaks, with its intervals (limits per joint, repeated over a batch's columns).

    Parameters
    ----------
    times : ndarray, shape (N+1,)
    samples : ndarray, shape (N+1, K)
    derivatives : dict of str -> ndarray (N+1, K)
    limits : JointLimits or None
    columns : tuple of str, length K
        The joint name of every column.
    peaks : dict, optional
        Precomputed ``quantity -> (peak, time)`` per column.

    Returns
    -------
    list of Violation
        See :func:`minjerk_cli.core.violations.find_violations`.
    """
    return find_violations(times, samples, derivatives, limits, columns, peaks=peaks)


def score_samples(
    problem: Problem,
    samples: np.ndarray,
    continuous: Continuous | None = None,
    derivatives: dict[str, np.ndarray] | None = None,
    *,
    targets: np.ndarray | None = None,
) -> Score:
    """Score a sampled trajectory against the problem's knots and limits.

    Parameters
    ----------
    problem : Problem
    samples : ndarray, shape (N+1, K)
    continuous : Continuous, optional
        When given, the peaks (exact, from its pieces' roots when it is piecewise polynomial) and
        ``cost_continuous`` come from it.
    derivatives : dict, optional
        Precomputed :func:`differences` or :func:`continuous_derivatives`.
    targets : ndarray, shape (L, K), optional
        Knot values to measure the errors against (default the problem's).

    Examples
    --------
    >>> import numpy as np, minjerk_cli as mj
    >>> from minjerk_cli.model.problem import Problem
    >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.001)
    >>> s = score_samples(Problem.from_knots(k), mj.plan(k, method="quintic").positions)
    >>> bool(s.knot_error_max[0] < 1e-12), bool(abs(s.cost_controller[0] / 360 - 1) < 0.01)
    (True, True)
    """
    h = problem.h
    # a piecewise polynomial's peaks are exact from the roots on its pieces: no derivative arrays on the grid
    cert = certificate(continuous) if derivatives is None and continuous is not None else None
    if cert is None and derivatives is None and continuous is not None:
        derivatives = continuous_derivatives(continuous, problem.times)
    times = _TimesOf(problem)  # the few times a peak or a violation needs, not all N+1
    values = problem.values if targets is None else targets
    errors = samples[problem.knot_index] - values
    k = samples.shape[1]
    with np.errstate(over="ignore"):
        scan = Scan(samples, h, rest=problem.knots.at_rest, derivatives=derivatives)
        if continuous is not None:
            ends = np.array([0.0, float(times[-1])])
            endpoint = {name: np.asarray(continuous(ends, order)) for name, order in DERIVATIVES}
        else:
            endpoint = scan.endpoints()
        peaks = scan.peaks(times) if cert is None else {name: (cert.peak[name], cert.peak_time[name])
                                                         for name, _ in DERIVATIVES}
        scale = 1.0 / h**3
        cost_controller = 0.5 * h * scale**2 * scan.figure("d3_sum")
        peak_ctrl = _controller_peak(scan, samples, problem.knots.at_rest, scale)
        hi6, lo6 = scan.figure("d6_hi"), scan.figure("d6_lo")
        zigzag = np.where(-lo6 > hi6, -lo6, hi6) / 64.0 if scan.count_d6 else np.zeros(k)
        cost = 0.5 * h * scan.figure("s_sum") / (2.0 * h**3) ** 2
        pos_hi, pos_lo = scan.figure("pos_hi"), scan.figure("pos_lo")
    return Score(
        cost=cost,
        cost_controller=cost_controller,
        peak_jerk_controller=peak_ctrl,
        zigzag_max=zigzag,
        cost_continuous=continuous_cost(continuous) if continuous is not None else None,
        knot_errors=errors,
        knot_error_rms=np.sqrt(np.mean(errors**2, axis=0)),
        knot_error_max=np.max(np.abs(errors), axis=0),
        endpoint=endpoint,
        peak={k: v[0] for k, v in peaks.items()},
        peak_time={k: v[1] for k, v in peaks.items()},
        position_min=pos_lo,
        position_max=pos_hi,
        span=problem.values.max(axis=0) - problem.values.min(axis=0),
        derivatives_from="continuous" if continuous is not None else "differences",
        violations=find_violations(times, samples, derivatives, problem.knots.limits, problem.column_names, peaks=peaks,
                                   extrema=(pos_hi, pos_lo) if cert is None else _between(cert, pos_hi, pos_lo),
                                   derive=partial(_derive, problem, samples, continuous)),
        make_certificate=None if continuous is None else partial(_known, cert) if cert else partial(certificate, continuous),
    )


def _controller_peak(scan, samples: np.ndarray, rest: bool, scale: float) -> np.ndarray:
    """Largest |third difference| / h^3 per column, from the scan's largest square where that is exact."""
    max_d3sq = scan.figure("d3_max")
    if not scan.count_d3:
        return np.zeros(samples.shape[1])
    if np.all((max_d3sq >= _SQUARE_EXACT) & (max_d3sq < np.inf)):
        # sqrt(fl(x * x)) == |x| for every double whose square is normal and finite
        return np.sqrt(max_d3sq) * scale
    return np.abs(_third_differences(samples, rest)).max(axis=0) * scale


def _between(cert, pos_hi: np.ndarray, pos_lo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The position extremes for the limit check: the certificate's where it exceeds the samples' by more
    than its own outward rounding (a knot exactly on a bound is on it, not beyond)."""
    slack = 1e-9 * np.maximum(1.0, np.maximum(np.abs(pos_hi), np.abs(pos_lo)))
    hi = np.where(cert.position_max > pos_hi + slack, cert.position_max, pos_hi)
    lo = np.where(cert.position_min < pos_lo - slack, cert.position_min, pos_lo)
    return hi, lo


def _known(cert):
    return cert


def _derive(problem: Problem, samples: np.ndarray, continuous: Continuous | None, cols: np.ndarray) -> dict:
    """The derivatives of some columns on the grid, for the intervals of a limit they break."""
    if continuous is None:
        return differences(samples[:, cols], problem.h)
    return {name: np.asarray(continuous(problem.times, order))[:, cols] for name, order in DERIVATIVES}


def score(result: Result, derivatives: dict[str, np.ndarray] | None = None) -> Score:
    """Score a solver result (see :func:`score_samples`)."""
    return score_samples(result.problem, result.samples, result.continuous, derivatives)
