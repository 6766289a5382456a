"""The arguments of a kept-limits solve, checked, and the bounds of each joint's program in scaled units.

:func:`check_problem` turns the arguments of
:func:`minjerk_cli.core.limits_qp.keep_limits` into a :class:`LimitProblem`
(raising :class:`~minjerk_cli.errors.InputError` with one line naming the
argument, the joint and the value), which then writes each joint's rows
(:meth:`LimitProblem.rows`) at any uniform stretch of the times.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from minjerk_cli.core.limits_qp_build import QUANTITIES, JointRows, Scaling, Structure, joint_rows
from minjerk_cli.errors import InputError, NumericalError

__all__ = ["LIMIT_NAMES", "MARGIN", "InfeasibleLimitsError", "LimitProblem", "check_problem"]

#: The keys of a limits mapping, in the order of :data:`QUANTITIES` (position as its two sides).
LIMIT_NAMES = ("position_min", "position_max", "velocity", "acceleration", "jerk")
#: Every bound is tightened by this fraction (position: of the knot span) so that rounding cannot carry the
#: result past it; far below any physical meaning.
MARGIN = 1e-10


class InfeasibleLimitsError(NumericalError):
    """No trajectory through the knots at these times keeps the limits.

    Attributes
    ----------
    joint : str
        The binding joint (the one that needs the largest stretch).
    quantity : str
        The binding quantity of that joint (``position``, ``velocity``, ``acceleration`` or ``jerk``).
    stretch : float
        The smallest uniform stretch of the knot times that is feasible; ``inf`` when none is.
    """

    def __init__(self, message: str, *, joint: str, quantity: str, stretch: float, keyword: str | None = "limits"):
        super().__init__(message, keyword=keyword)
        self.joint, self.quantity, self.stretch = joint, quantity, stretch


@dataclass(frozen=True, eq=False)
class LimitProblem:
    """Checked arguments: times (L,), values (L, J), limits (5 arrays (J,)), end states (2, J), bands."""

    times: np.ndarray
    values: np.ndarray
    limits: dict
    start: np.ndarray
    end: np.ndarray
    band: tuple | None
    joint_names: tuple
    scaling: Scaling

    @property
    def n_joints(self) -> int:
        return self.values.shape[1]

    @property
    def start_state(self) -> tuple:
        return self.start[0], self.start[1]

    @property
    def end_state(self) -> tuple:
        return self.end[0], self.end[1]

    @property
    def scaled_times(self) -> np.ndarray:
        return (self.times - self.scaling.origin) / self.scaling.period

    def limited(self, j: int, order: int) -> bool:
        """Whether joint ``j`` has a finite bound on derivative ``order`` (0: either position side)."""
        if order == 0:
            return bool(np.isfinite(self.limits["position_min"][j]) or np.isfinite(self.limits["position_max"][j]))
        return bool(np.isfinite(self.limits[QUANTITIES[order]][j]))

    def _needed(self, j: int) -> tuple[float, float]:
        """The lowest upper and highest lower position bound the knots allow (user units)."""
        ends = self.values[[0, -1], j]
        if self.band is None:
            return float(self.values[:, j].max()), float(self.values[:, j].min())
        lo, hi = self.band[0][:, j], self.band[1][:, j]
        return float(max(ends.max(), lo.max(initial=-np.inf))), float(min(ends.min(), hi.min(initial=np.inf)))

    def knots_in_range(self) -> bool:
        """True when every knot (or a point of every band) lies within the position range."""
        return all(self._needed(j)[0] <= self.limits["position_max"][j]
                   and self._needed(j)[1] >= self.limits["position_min"][j] for j in range(self.n_joints))

    def check_knots_in_range(self) -> None:
        """Raise :class:`InfeasibleLimitsError` for a knot no stretch of the times can bring into range."""
        for j in range(self.n_joints):
            top, bottom = self._needed(j)
            pmin, pmax = self.limits["position_min"][j], self.limits["position_max"][j]
            if top > pmax or bottom < pmin:
                value = top if top > pmax else bottom
                name = self.joint_names[j]
                raise InfeasibleLimitsError(
                    f"limits: joint {name}: a knot at {value:g} lies outside the position range "
                    f"[{pmin:g}, {pmax:g}]; no stretch of the times helps", joint=name, quantity="position",
                    stretch=np.inf)

    def rows(self, struct: Structure, j: int, stretch: float = 1.0, drop: int | None = None) -> JointRows:
        """Joint ``j``'s program at knot times stretched by ``stretch``, without limit ``drop`` if given."""
        sc = self.scaling
        c, s = sc.center[j], sc.span[j]
        top, bottom = self._needed(j)
        pmin, pmax = self.limits["position_min"][j], self.limits["position_max"][j]
        hi = max((pmax - c) / s - MARGIN, (top - c) / s) if np.isfinite(pmax) else np.inf
        lo = min((pmin - c) / s + MARGIN, (bottom - c) / s) if np.isfinite(pmin) else -np.inf
        bounds = [(lo, hi)]
        factor = [(stretch * sc.period) ** p / s for p in range(4)]
        for p, key in enumerate(QUANTITIES[1:], start=1):
            b = self.limits[key][j] * factor[p] * (1.0 - MARGIN)
            bounds.append((-b, b))
        if drop is not None:
            bounds[drop] = (-np.inf, np.inf)
        ends = np.array([self.start[0, j] * factor[1], self.start[1, j] * factor[2],
                         self.end[0, j] * factor[1], self.end[1, j] * factor[2]])
        band = None
        if self.band is not None:
            band = ((self.band[0][:, j] - c) / s, (self.band[1][:, j] - c) / s)
        return joint_rows(struct, (self.values[:, j] - c) / s, ends, bounds, band)


def _array(raw, shape: tuple, name: str) -> np.ndarray:
    try:
        arr = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected numbers of shape {shape}, got {type(raw).__name__}", keyword=name) from None
    if arr.ndim == 0 and len(shape) == 1:
        arr = np.full(shape, float(arr))
    if arr.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got {arr.shape}", keyword=name)
    return arr


def _limits(raw, count: int, names: tuple) -> dict:
    get = raw.get if isinstance(raw, dict) else (lambda key, default=None: getattr(raw, key, default))
    if raw is None:
        get = lambda key, default=None: default  # noqa: E731
    elif not isinstance(raw, dict) and not hasattr(raw, "velocity"):
        raise InputError(f"limits: expected a mapping or a JointLimits with keys {', '.join(LIMIT_NAMES)}",
                         keyword="limits")
    if isinstance(raw, dict) and (unknown := sorted(set(raw) - set(LIMIT_NAMES))):
        raise InputError(f"limits: unknown key {unknown[0]!r}; known: {', '.join(LIMIT_NAMES)}", keyword="limits")
    out = {}
    for key in LIMIT_NAMES:
        value = get(key, None)
        none = -np.inf if key == "position_min" else np.inf
        arr = np.array([none if v is None else v for v in np.atleast_1d(np.asarray(value, dtype=object))]
                       if value is not None else [none], dtype=float)
        arr = _array(arr if arr.size != 1 else arr[0], (count,), f"limits.{key}")
        if np.isnan(arr).any():
            j = int(np.flatnonzero(np.isnan(arr))[0])
            raise InputError(f"limits.{key}: joint {names[j]}: NaN is not a limit; use inf for none", keyword="limits")
        if key in ("velocity", "acceleration", "jerk") and (bad := np.flatnonzero(~(arr > 0))).size:
            j = int(bad[0])
            raise InputError(f"limits.{key}: joint {names[j]}: must be positive, got {arr[j]:g}", keyword="limits")
        out[key] = arr
    if (bad := np.flatnonzero(out["position_min"] >= out["position_max"])).size:
        j = int(bad[0])
        raise InputError(f"limits.position: joint {names[j]}: min must be below max, got "
                         f"[{out['position_min'][j]:g}, {out['position_max'][j]:g}]", keyword="limits")
    return out


def check_problem(times, values, limits, start, end, lower, upper, joints, refine) -> LimitProblem:
    """The checked arguments of :func:`~minjerk_cli.core.limits_qp.keep_limits` (see there)."""
    t = np.array(times, dtype=float).reshape(-1) if np.ndim(times) <= 1 else None
    if t is None or t.size < 2 or not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise InputError("times: expected at least two finite, strictly increasing knot times [s]", keyword="times")
    y = np.array(values, dtype=float)
    y = y[:, None] if y.ndim == 1 else y
    if y.ndim != 2 or y.shape[0] != t.size or not np.isfinite(y).all():
        raise InputError(f"values: expected {t.size} rows of finite knot values (one per knot time), got shape "
                         f"{y.shape}", keyword="values")
    count = y.shape[1]
    names = tuple(joints) if joints is not None else tuple(f"j{j + 1}" for j in range(count))
    if len(names) != count:
        raise InputError(f"joints: {len(names)} names for {count} joints", keyword="joints")
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or not 1 <= refine <= 4096:
        raise InputError(f"refine: expected an integer in [1, 4096] (pieces per knot interval), got {refine!r}",
                         keyword="refine")
    states = []
    for name, state in (("start", start), ("end", end)):
        if state is None:
            states.append(np.zeros((2, count)))
            continue
        arr = np.array([_array(s, (count,), name) for s in state]) if len(state) == 2 else None
        if arr is None or not np.isfinite(arr).all():
            raise InputError(f"{name}: expected (velocity, acceleration), each {count} finite numbers", keyword=name)
        states.append(arr)
    band = None
    if (lower is None) != (upper is None):
        raise InputError("lower, upper: give both tolerance bands or neither", keyword="lower")
    if lower is not None:
        lo, hi = _array(lower, (t.size - 2, count), "lower"), _array(upper, (t.size - 2, count), "upper")
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()) or np.any(lo > hi):
            k, j = np.argwhere(~(lo <= hi) | ~np.isfinite(lo + hi))[0]
            raise InputError(f"lower, upper: knot {k + 2}, joint {names[j]}: band [{lo[k, j]:g}, {hi[k, j]:g}] "
                             "must be finite with lower <= upper", keyword="lower")
        band = (lo, hi)
    return LimitProblem(t, y, _limits(limits, count, names), states[0], states[1], band, names, Scaling.of(t, y))
