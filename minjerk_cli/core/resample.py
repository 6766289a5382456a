"""Controller-rate output: a planned (or any) trajectory on another uniform time grid.

Methods with a continuous form (quintic, trig) are evaluated directly at the
new times.  Sampled trajectories (network, exact, tolerance, soft, or a CSV
from another planner) are interpolated with a C4 quintic spline through
every sample (scipy.interpolate.make_interp_spline, k = 5): with zero end
velocity and acceleration when the trajectory is at rest at both ends (as
every minjerk plan is), otherwise with scipy's not-a-knot ends.  The input
samples need not be evenly spaced: a logged trajectory's timestamp jitter
(or any increasing times) is interpolated at the times as given, and a
duration within :data:`JITTER_SLACK` of an output period of a whole number
of periods counts as that number.  No printing, no CLI imports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.nonuniform import time_steps
from minjerk_cli.errors import InputError
from minjerk_cli.model.problem import clean_times
from minjerk_cli.model.score import DERIVATIVES

__all__ = ["GRID_RTOL", "JITTER_SLACK", "MAX_OUTPUT_SAMPLES", "REST_RTOL", "Resampled", "SampleSpline",
           "output_times", "resample"]

#: Relative tolerance for a duration being a whole number of output periods.
GRID_RTOL = 1e-9
#: Most output samples we will allocate (about 8 GB at 6 joints with derivatives).
MAX_OUTPUT_SAMPLES = 50_000_000
#: For input samples with unequal steps: how far, in output periods (and at most the input's
#: jitter), the start may be from 0 and the duration from a whole number of periods.
JITTER_SLACK = 0.01


@dataclass(eq=False)
class Resampled:
    """A trajectory on an output grid.

    Attributes
    ----------
    times : ndarray, shape (K,)
        [s], ``0, p, 2p, ..., T``.
    samples : ndarray, shape (K, J)
        [units].
    derivatives : dict of str -> ndarray (K, J)
        Velocity, acceleration and jerk from the same continuous form.
    method : str
        How the values were obtained (for the report).
    """

    times: np.ndarray
    samples: np.ndarray
    derivatives: dict[str, np.ndarray]
    method: str
    period: float


def output_times(start: float, stop: float, period: float, option: str = "output_period",
                 slack: float = 0.0) -> np.ndarray:
    """``start, start + p, ..., stop``; ``stop - start`` must be a whole number of periods (within ``slack`` [s]).

    Examples
    --------
    >>> output_times(0.0, 0.003, 0.001).tolist()
    [0.0, 0.001, 0.002, 0.003]
    >>> output_times(0.0, 0.0030000001, 0.001, slack=2e-7).tolist()
    [0.0, 0.001, 0.002, 0.003]
    """
    if not (np.isfinite(period) and period > 0):
        raise InputError(f"{option}: must be a positive number of seconds, got {period!r}")
    span = stop - start
    count = span / period
    whole = round(count)
    if whole < 1 or abs(count - whole) > max(GRID_RTOL * max(1.0, count), slack / period):
        # the controller period is fixed: suggest durations that are whole numbers of it
        below, above = max(1, int(np.floor(count))), int(np.ceil(count))
        hint = " or ".join(f"{float(f'{k * period:.12g}'):g} s" for k in sorted({below, above}))
        raise InputError(f"{option} {period:g}: the duration {span:g} s is {count:.6g} periods, not a whole "
                         f"number; plan a duration of {hint} (a whole number of periods)",
                         keyword=option if option.isidentifier() else None)
    if whole + 1 > MAX_OUTPUT_SAMPLES:
        raise InputError(f"{option} {period:g}: {whole + 1} output samples; at most {MAX_OUTPUT_SAMPLES}")

    return clean_times(start + period * np.arange(whole + 1))


#: Samples 1, 2 (and N-2, N-1) within this of the end value, relative to the value scale,
#: count as at rest: the network meets its constraints to its tolerance, not to rounding.
REST_RTOL = 1e-7


def _at_rest(samples: np.ndarray) -> bool:
    if samples.shape[0] < 6:
        return False
    scale = max(1.0, float(np.max(np.abs(samples))))
    tol = REST_RTOL * scale
    return bool(np.all(np.abs(samples[1:3] - samples[0]) <= tol) and np.all(np.abs(samples[-3:-1] - samples[-1]) <= tol))


class SampleSpline:
    """C4 quintic spline through every sample of a trajectory.

    Parameters
    ----------
    times : ndarray, shape (K,)
        Increasing sample times [s].
    samples : ndarray, shape (K, J)
        [units].
    """

    def __init__(self, times: np.ndarray, samples: np.ndarray, rest: bool | None = None):
        from scipy.interpolate import make_interp_spline

        times = np.asarray(times, dtype=float)
        samples = np.asarray(samples, dtype=float)
        if times.size < 6:
            raise InputError(f"resampling needs at least 6 samples for a quintic spline, got {times.size}")
        self.rest = _at_rest(samples) if rest is None else rest
        # Fit unit-scale columns and scale back on evaluation: the spline's derivative
        # coefficients are differences divided by knot spacings, which overflow (and then
        # give inf - inf = nan) for values near 1e305 long before the derivatives themselves do.
        self.scale = _column_scale(samples)
        zero = np.zeros(samples.shape[1:])
        bc = ([(1, zero), (2, zero)], [(1, zero), (2, zero)]) if self.rest else None
        self.spline = make_interp_spline(times, samples / self.scale, k=5, bc_type=bc)
        self.breakpoints = times
        self.description = ("C4 quintic spline through the samples (make_interp_spline k=5, "
                            + ("zero end velocity and acceleration)" if self.rest else "not-a-knot ends)"))

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        with np.errstate(over="ignore"):  # a derivative beyond double range is inf, refused by every writer
            return self.spline(np.asarray(t, dtype=float), nu) * self.scale


def _column_scale(samples: np.ndarray) -> np.ndarray:
    """The largest magnitude of each column (1 for an all-zero column): the spline is fitted to samples / scale."""
    scale = np.max(np.abs(samples), axis=0) if samples.shape[0] else np.ones(samples.shape[1:])
    return np.where((scale > 0) & np.isfinite(scale), scale, 1.0)


def resample(times: np.ndarray, samples: np.ndarray, period: float, continuous=None,
             what: str | None = None, option: str = "period", rest: bool | None = None) -> Resampled:
    """A trajectory on the grid ``0, p, ..., T``.

    Parameters
    ----------
    times : ndarray, shape (N+1,)
        Planned sample times [s].
    samples : ndarray, shape (N+1, J)
        [units].
    period : float
        Output period p [s].
    continuous : Continuous, optional
        The method's continuous form; used instead of interpolation.
    what : str, optional
        Name of the continuous form, for the report.
    rest : bool, optional
        The trajectory is at rest at both ends (zero end velocity and
        acceleration for the interpolating spline); detected when ``None``.

    Returns
    -------
    Resampled
    """
    start, slack, unequal = float(times[0]), 0.0, None
    if continuous is None and len(times) >= 2 and np.all(np.diff(times) > 0):
        steps = time_steps(np.asarray(times, dtype=float))
        if not steps.uniform:
            slack = min(steps.jitter, JITTER_SLACK * float(period))
            start = 0.0 if abs(start) <= slack else start
            unequal = f"; input steps unequal: median {steps.median:.6g} s, jitter {steps.jitter:.3g} s"
    out_t = output_times(start, float(times[-1]), float(period), option, slack)
    if continuous is not None:
        rep, method = continuous, f"continuous form of the {what or 'method'} evaluated at the output times"
    else:
        rep = SampleSpline(times, samples, rest)
        method = rep.description
    values = np.asarray(rep(out_t, 0))
    derivs = {name: np.asarray(rep(out_t, order)) for name, order in DERIVATIVES}
    if continuous is None:
        # output times that are planned sample times keep the planned values exactly (the
        # spline interpolates them up to rounding): knots and ends stay bit-exact
        h = float(times[1] - times[0])
        index = np.rint((out_t - times[0]) / h).astype(np.int64)
        shared = (np.abs(index * h + times[0] - out_t) <= 1e-9 * h) & (index >= 0) & (index < times.size)
        if np.allclose(np.diff(times), h, rtol=1e-9, atol=0):
            values[shared] = samples[index[shared]]
        elif unequal is not None:
            method += unequal
            at = np.clip(np.searchsorted(times, out_t), 0, len(times) - 1)
            hit = np.asarray(times)[at] == out_t
            # the first and the last sample are the ends, however their timestamps jitter
            hit[[0, -1]], at[[0, -1]] = True, [0, len(times) - 1]
            values[hit] = samples[at[hit]]
    return Resampled(times=out_t, samples=values, derivatives=derivs, method=method, period=float(period))
