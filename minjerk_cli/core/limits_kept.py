"""The quintic with the joint limits kept for all t: :func:`~minjerk_cli.core.limits_qp.keep_limits` on a problem.

The quintic solver calls :func:`kept_form` when the table has limits and the
plan asks them kept (``limits.mode``: ``keep``, or ``auto``); what comes
back is the continuous form the solver samples, as the plain spline would be.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.limits_input import InfeasibleLimitsError
from minjerk_cli.core.limits_qp import KeptLimits, keep_limits
from minjerk_cli.errors import InputError
from minjerk_cli.model.problem import Problem
from minjerk_cli.splines.quintic import exact_at_knots

__all__ = ["KEEP_MARGIN", "KeptForm", "kept_form", "wants_kept"]

#: Velocity, acceleration and jerk are kept this fraction inside their limits, so that the derivatives
#: ``minjerk check`` estimates from the written samples (rounding and difference error at 1 kHz are
#: about 1e-9 of a limit the trajectory runs along) stay within them too.
KEEP_MARGIN = 1e-6


class KeptForm:
    """A kept-limits spline as a continuous form: ``rep(t, nu)``, ``breakpoints``, ``spline``.

    At a knot time the position is the knot value bit for bit (the program meets it to rounding).
    """

    def __init__(self, kept: KeptLimits, times: np.ndarray, values: np.ndarray):
        self.kept = kept
        self.spline = kept.spline
        # every piece boundary, so quadrature over the breakpoints is exact piece by piece
        self.breakpoints = np.unique(np.asarray(kept.spline.t, dtype=float))
        self.knot_times, self.values = times, values

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = self.spline(t, nu)
        if nu == 0:
            exact_at_knots(out, t, self.knot_times, self.values)
        return out


def wants_kept(problem: Problem, config: dict) -> bool:
    """True when the limits are to be kept: the table has some and ``limits.mode`` is not ``report-only``."""
    mode = config.get("limits", {}).get("mode", "auto")
    limits = problem.knots.limits
    if mode == "report-only" or limits is None or not limits.any():
        return False
    if problem.knots.states is not None:
        if mode == "keep":
            raise InputError(f"{problem.knots.source}: states: keeping the limits with waypoint states is not "
                             "supported; plan with limits='report-only', or waypoint_states='ignore'", keyword="limits")
        return False
    return True


def kept_form(problem: Problem, config: dict, values: np.ndarray, start, end) -> tuple[KeptForm, dict]:
    """The kept-limits form for every column of ``problem`` and what the report says of it.

    ``values`` are the knot values (L, K); with tolerance bands the
    interior knots may move inside them.
    """
    knots = problem.knots
    reps = problem.batch
    lim = knots.limits
    limits = {name: np.tile(getattr(lim, name), reps) for name in ("position_min", "position_max")}
    limits.update({name: np.tile(getattr(lim, name), reps) * (1.0 - KEEP_MARGIN)
                   for name in ("velocity", "acceleration", "jerk")})
    lower = upper = None
    if problem.tolerance is not None and knots.n_knots > 2:
        band = problem.tolerance[1:-1]
        lower, upper = values[1:-1] - band, values[1:-1] + band
    section = config.get("limits", {})
    try:
        kept = keep_limits(knots.times, values, limits, start, end, lower, upper,
                           refine=int(section.get("refine", 8)), solver=section.get("solver", "clarabel"),
                           joints=problem.column_names)
    except InfeasibleLimitsError as exc:  # the message names the table it is about
        raise InfeasibleLimitsError(f"{knots.source}: {exc}", joint=exc.joint, quantity=exc.quantity,
                                    stretch=exc.stretch, keyword=exc.keyword) from None
    form = KeptForm(kept, knots.times, kept(knots.times) if lower is not None else values)
    cert = kept.certificate
    details = {
        "limits": "kept for all t" + (" (the plain quintic already keeps them)" if kept.method == "quintic" else
                                      f" (quintic B-spline, {kept.refine} pieces per knot interval, {kept.solver})"),
        "limits_cost_unconstrained": kept.cost_quintic.tolist(),
        "limits_cost_kept": kept.cost.tolist(),
        "limits_cost_at_twice_the_pieces": None if kept.cost_fine is None else
        [float(c) if np.isfinite(c) else None for c in kept.cost_fine],
        "limits_active": [f"{problem.column_names[a.joint]} {a.quantity} {a.side} at t = {a.time:.6g} s"
                          for a in kept.active][:50],
        "limits_status": list(kept.status),
        "limits_worst_ratio": float(np.max(cert.ratio)) if cert.ratio.size else 0.0,
    }
    return form, details
