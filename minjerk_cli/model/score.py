"""The score of a trajectory as data: per-joint figures and the limits it breaks.

:func:`minjerk_cli.core.metrics.score_samples` computes a :class:`Score`; the
report, the tables and the checks read it.  Arrays have one entry per column
(per joint, or per joint of every table of a batch).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from functools import partial

import numpy as np

__all__ = ["DERIVATIVES", "MAX_INTERVALS", "SCALING", "Certificate", "Interval", "Score", "Violation"]

#: Derivative names and orders used throughout (reports, CSV, limits).
DERIVATIVES = (("velocity", 1), ("acceleration", 2), ("jerk", 3))
#: The derivative quantities a limit can bound, with the power of 1/T they scale with.
SCALING = {"velocity": 1, "acceleration": 2, "jerk": 3}


#: Most intervals a violation keeps (in time order); ``Violation.interval_count`` counts them all.
MAX_INTERVALS = 1000


@dataclass(frozen=True)
class Interval:
    """One stretch of samples beyond a limit.

    Attributes
    ----------
    start, end : float
        The first and the last sample beyond the limit [s] (equal for a single sample).
    peak : float
        The extreme value in the stretch (position) or its largest magnitude [units/s^k].
    time : float
        When the peak is reached [s].
    """

    start: float
    end: float
    peak: float
    time: float


@dataclass(frozen=True)
class Violation:
    """One joint limit a trajectory breaks: its worst sample and every stretch beyond it.

    Attributes
    ----------
    joint : str
    quantity : {"position", "velocity", "acceleration", "jerk"}
    peak : float
        The extreme value beyond the range (position) or the largest magnitude [units/s^k].
    limit : float
        The bound it crosses.
    time : float
        When [s].
    column : int
        Column of the trajectory (the joint, for one table).
    intervals : tuple of Interval
        Every stretch of samples beyond the limit, in time order (at most
        :data:`MAX_INTERVALS`); one of them holds ``peak``.
    interval_count : int
        How many stretches there are (more than ``len(intervals)`` only when capped).
    """

    joint: str
    quantity: str
    peak: float
    limit: float
    time: float
    column: int
    intervals: tuple[Interval, ...] = ()
    interval_count: int = 0


@dataclass(eq=False)
class Certificate:
    """Exact extrema of a piecewise-polynomial trajectory, per column (arrays of shape (K,)).

    Each figure is the largest value of the continuous trajectory found from
    the roots of the next derivative on every polynomial piece, rounded up by
    a bound on the rounding of its evaluation: no time in [0, T] has a larger one.

    Attributes
    ----------
    position_min, position_max : ndarray
        [units]; ``position_min`` is rounded down.
    position_min_time, position_max_time : ndarray
        [s].
    peak : dict of str -> ndarray
        Largest |velocity|, |acceleration|, |jerk| [units/s^k].
    peak_time : dict of str -> ndarray
        [s].
    pieces : int
        Polynomial pieces examined.
    method : str
        How the extrema were found, in words (for the report).
    """

    position_min: np.ndarray
    position_max: np.ndarray
    position_min_time: np.ndarray
    position_max_time: np.ndarray
    peak: dict[str, np.ndarray]
    peak_time: dict[str, np.ndarray]
    pieces: int
    method: str

    def take(self, columns: np.ndarray) -> Certificate:
        """The extrema of some columns (one table of a batch)."""
        columns = np.asarray(columns)
        arrays = {name: getattr(self, name)[columns]
                  for name in ("position_min", "position_max", "position_min_time", "position_max_time")}
        return replace(self, **arrays, peak={k: v[columns] for k, v in self.peak.items()},
                       peak_time={k: v[columns] for k, v in self.peak_time.items()})


@dataclass(eq=False)
class Score:
    """Per-column figures of one trajectory (arrays of shape (K,) unless noted).

    Attributes
    ----------
    cost : ndarray
        Eq. (20)'s discrete jerk cost on the h grid [units^2/s^5].
    cost_controller : ndarray
        The jerk cost a controller stepping through the samples executes [units^2/s^5].
    peak_jerk_controller : ndarray
        Largest ``|Delta^3 theta| / h^3`` [units/s^3].
    zigzag_max : ndarray
        Largest alternating component of the samples [units].
    cost_continuous : ndarray or None
        Exact continuous cost, for methods with a continuous form.
    knot_errors : ndarray, shape (L, K)
        Trajectory minus knot value at each knot [units].
    knot_error_rms, knot_error_max : ndarray
        RMS and max |error| over all knots.
    endpoint : dict of str -> ndarray, shape (2, K)
        Velocity, acceleration, jerk at t = 0 and t = T.
    peak : dict of str -> ndarray
        Largest |velocity|, |acceleration|, |jerk| over the samples.
    peak_time : dict of str -> ndarray
        Sample time of each peak [s].
    position_min, position_max : ndarray
        Range of the samples [units].
    span : ndarray
        Range of the knot values [units] (the scale of relative figures).
    derivatives_from : str
        ``"continuous"`` or ``"differences"``.
    violations : list of Violation
        Joint limits broken on the sample grid.
    make_certificate : callable or None
        Makes :attr:`certificate` on first use (for a trajectory with a
        piecewise-polynomial form; the scoring supplies it).
    """

    cost: np.ndarray
    cost_controller: np.ndarray
    peak_jerk_controller: np.ndarray
    zigzag_max: np.ndarray
    cost_continuous: np.ndarray | None
    knot_errors: np.ndarray
    knot_error_rms: np.ndarray
    knot_error_max: np.ndarray
    endpoint: dict[str, np.ndarray]
    peak: dict[str, np.ndarray]
    peak_time: dict[str, np.ndarray]
    position_min: np.ndarray
    position_max: np.ndarray
    span: np.ndarray
    derivatives_from: str
    violations: list[Violation] = field(default_factory=list)
    make_certificate: Callable[[], Certificate | None] | None = field(default=None, repr=False)

    @property
    def certificate(self) -> Certificate | None:
        """The exact extrema of the continuous trajectory (:class:`Certificate`), or None without a polynomial form."""
        if self.make_certificate is None:
            return None
        if not hasattr(self, "_certificate"):
            self._certificate = self.make_certificate()
        return self._certificate

    def take(self, columns: np.ndarray, names: tuple[str, ...] | None = None) -> Score:
        """The figures of some columns (one table of a batch), renumbered from 0."""
        columns = np.asarray(columns)
        first = int(columns[0])

        def pick(value):
            if isinstance(value, np.ndarray):
                return value[..., columns]
            if isinstance(value, dict):
                return {k: v[..., columns] for k, v in value.items()}
            return value

        kept = [v for v in self.violations if v.column in set(columns.tolist())]
        out = {f.name: pick(getattr(self, f.name)) for f in fields(self) if f.name not in _OWN}
        maker = None if self.make_certificate is None else partial(_taken, self, columns)
        return Score(**out, violations=[replace(v, column=v.column - first) for v in kept], make_certificate=maker)

    def batched(self, batch: int) -> Score:
        """The figures with the column axis split into (B, J) and B first (a batch's view)."""

        def split(value):
            if isinstance(value, np.ndarray):
                shaped = value.reshape(value.shape[:-1] + (batch, -1))
                return np.moveaxis(shaped, -2, 0)
            if isinstance(value, dict):
                return {k: split(v) for k, v in value.items()}
            return value

        out = {f.name: split(getattr(self, f.name)) for f in fields(self) if f.name not in _OWN}
        return Score(**out, violations=list(self.violations))


#: Fields :meth:`Score.take` and :meth:`Score.batched` do not slice as arrays.
_OWN = ("violations", "make_certificate")


def _taken(score: Score, columns: np.ndarray) -> Certificate | None:
    """The certificate of some columns, from the whole score's (computed once for all)."""
    whole = score.certificate
    return None if whole is None else whole.take(columns)
