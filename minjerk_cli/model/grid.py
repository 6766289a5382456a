"""The time grid: samples ``k h`` from the first knot to the last, and the knots on it.

Simon (1993), section 3: the discrete problem needs its knots on the ``h``
grid (Eq. 16), at least three samples apart, so that the end conditions of
Eq. (20) and the knot constraints never fall on the same sample.  A method
with a continuous form (the splines) takes interior knots at any time; for
every method the output grid starts at the first knot (t = 0) with step
``h`` and its last sample is the end time, so the last knot must be a whole
number of samples.  Times on the grid are kept at 12 significant digits so
that reports and durations read as the user wrote them; times off it are
kept as given.
"""

from __future__ import annotations

import math

import numpy as np

from minjerk_cli.errors import InputError

__all__ = [
    "GRID_RTOL",
    "MAX_SAMPLES",
    "MIN_KNOT_SPACING",
    "MIN_TWO_KNOT_SAMPLES",
    "check_spacing",
    "finish_times",
    "grid_indices",
    "grid_issue",
    "grid_times",
    "seconds",
]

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


def _check_sample_count(samples: float, h: float, duration: float, source: str) -> None:
    """Refuse a grid whose sample count no index can hold (``samples`` may be inf)."""
    if not samples <= MAX_SAMPLES:
        raise InputError.at(
            source, "sample_period",
            f"h = {h:g} s gives {samples:.3g} samples over T = {duration:g} s, more than the "
            f"{MAX_SAMPLES:.3g} a sample index can hold (and far more than memory); use a larger sample_period",
        )


def grid_indices(times: np.ndarray, h: float, source: str, fieldname: str) -> np.ndarray:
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


def check_spacing(index: np.ndarray, times: np.ndarray | None, h: float, source: str, fieldname: str) -> None:
    """Refuse knots too few samples apart; ``times`` (default ``index h``) only name them in the message."""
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
        pair = grid_times(index[j:j + 2], h) if times is None else times[j:j + 2]
        raise InputError.at(
            source, fieldname,
            f"knots {j + 1} and {j + 2} (t = {pair[0]:g} s and {pair[1]:g} s) are "
            f"{int(gaps[j])} sample(s) apart at h = {h:g} s; knots must be at least "
            f"{MIN_KNOT_SPACING} samples ({MIN_KNOT_SPACING * h:g} s) apart",
        )


def grid_issue(times: np.ndarray, h: float, source: str, fieldname: str) -> InputError | None:
    """Why the knot times do not suit the discrete problem (off the grid, too close), or None.

    Examples
    --------
    >>> grid_issue(np.array([0.0, 0.5, 1.0]), 0.1, "t.yaml", "times") is None
    True
    >>> str(grid_issue(np.array([0.0, 0.55, 1.0]), 0.1, "t.yaml", "times")).split(";")[0]
    't.yaml: times[1]: knot 2 at t = 0.55 s is not on the sample grid of h = 0.1 s (5.5 samples)'
    """
    try:
        index = grid_indices(times, h, source, fieldname)
        check_spacing(index, None, h, source, fieldname)
    except InputError as exc:
        return exc
    return None


#: Knots closer than this fraction of a sample (or of the duration, if shorter) give a spline whose
#: derivatives between them exceed anything a robot or double precision can use.
MIN_GAP_SAMPLES = 1e-3


def _check_gaps(times: np.ndarray, h: float, source: str) -> None:
    """Refuse knots so close that no usable trajectory passes through both."""
    least = MIN_GAP_SAMPLES * min(h, float(times[-1]))
    gaps = np.diff(times)
    if (gaps < least).any():
        j = int(np.argmax(gaps < least))
        raise InputError.at(
            source, f"times[{j + 1}]",
            f"knots {j + 1} and {j + 2} (t = {times[j]:.15g} s and {times[j + 1]:.15g} s) are {gaps[j]:.3g} s apart; "
            f"knots this close give no usable trajectory: merge them or move them at least {least:.3g} s apart",
        )


def _end_on_grid(times: np.ndarray, h: float, source: str) -> float:
    """The end time on the grid (the last sample), or an InputError saying what would be."""
    with np.errstate(over="ignore"):  # a denormal h: the count is inf, refused next
        ratio = float(times[-1] / h)
    _check_sample_count(abs(ratio), h, abs(float(times[-1])), source)
    index = np.rint(ratio)
    if abs(ratio - index) > GRID_RTOL * max(1.0, abs(ratio)):
        raise InputError.at(
            source, f"times[{times.size - 1}]",
            f"the last knot at t = {times[-1]:g} s is not on the sample grid of h = {h:g} s ({ratio:.6g} "
            f"samples): the output ends at the end time, so use a multiple of h, e.g. "
            f"{seconds(np.floor(ratio) * h):g} or {seconds(np.ceil(ratio) * h):g}",
        )
    return float(grid_times(np.array([index]), h)[0])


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


def finish_times(
    times: np.ndarray | None, duration: float | None, n_knots: int, h: float, source: str,
) -> np.ndarray:
    """The knot times of a table: equally spaced on the grid (``duration``) or the given ``times``.

    Given times must start at 0 and increase, and the last must be on the
    grid; on the grid and spaced for the discrete problem they come back as
    grid times, otherwise as given (the end on the grid).
    """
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
        end = _end_on_grid(times, h, source)
        _check_gaps(times, h, source)
        if grid_issue(times, h, source, "times") is not None:
            anywhere = np.array(times, dtype=float)
            anywhere[0], anywhere[-1] = 0.0, end
            return anywhere
    fieldname = "times" if duration is None else "duration"
    index = grid_indices(times, h, source, fieldname)
    on_grid = grid_times(index, h)
    check_spacing(index, on_grid, h, source, fieldname)
    return on_grid
