"""The core of ``minjerk compare``: the paper's Table 2 for any knot table, on one metric.

Every method is sampled on the knot file's grid and scored by the same
discrete jerk cost (:func:`minjerk_cli.metrics.discrete_cost`): those are
the headline columns.  The paper's own table mixes metrics -- the
trigonometric spline by its continuous integral, the network by the
discrete sum -- so that mixture is reported beside them
(``decrease_percent_paper_metric``) to reproduce the paper and show the
difference.  No printing, no CLI imports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from minjerk_cli.api.planner import plan
from minjerk_cli.errors import InputError
from minjerk_cli.model.knots import Knots
from minjerk_cli.model.score import DERIVATIVES, Score

__all__ = ["Comparison", "METRIC", "PAPER_METRIC", "compare"]

METRIC = "discrete jerk cost 1/2 sum (S_i/(2h^3))^2 h on the knot file's grid [units^2/s^5], every method"
PAPER_METRIC = ("the paper's mixture: the baseline by its continuous 1/2 integral of jerk^2, "
                "the solver by the discrete cost")


@dataclass(eq=False)
class Comparison:
    """Every method's plan of one knot table, and the Table 2 rows.

    Attributes
    ----------
    knots : Knots
    solver : str
        The method judged against the baseline.
    baseline : str
        ``"trig"`` (the paper's) or ``"quintic"``.
    plans : dict of str -> Trajectory
        Method name -> its plan, in column order (baseline first).
    rows : list of dict
        One per joint: every method's figures and the percent decreases.
    average : dict
    """

    knots: Knots
    solver: str
    baseline: str
    plans: dict
    rows: list[dict]
    average: dict

    @property
    def methods(self) -> list[str]:
        return list(self.plans)

    def to_dict(self) -> dict:
        return {
            "metric": METRIC,
            "paper_metric": PAPER_METRIC,
            "knots": self.knots.name,
            "units": self.knots.units,
            "sample_period": self.knots.sample_period,
            "solver": self.solver,
            "baseline": self.baseline,
            "methods": self.methods,
            "rows": self.rows,
            "average": self.average,
        }

    def flat_columns(self) -> list[str]:
        cols = ["joint"]
        for m in self.methods:
            cols += [f"{m}_{k}" for k in _METHOD_FIELDS]
        return cols + ["decrease_percent", "decrease_percent_paper_metric"]

    def flat_rows(self) -> list[list[Any]]:
        """Rows for CSV/Markdown: the joints, then the averages row."""
        out = []
        for row in [*self.rows, {"joint": "average", **self.average}]:
            cells: list[Any] = [row["joint"]]
            for m in self.methods:
                cells += [row[m].get(k) for k in _METHOD_FIELDS]
            cells += [row["decrease_percent"], row["decrease_percent_paper_metric"]]
            out.append(cells)
        return out


_METHOD_FIELDS = ("cost", "cost_controller", "cost_continuous", "peak_jerk_controller", "zigzag_max",
                  "knot_error_rms", "knot_error_max", "end_derivative_max", "discrete_constraint_error_max")


def _percent(before: float | None, after: float | None) -> float | None:
    if before is None or after is None or before == 0:
        return None
    return 100.0 * (before - after) / before


def _entry(score: Score, j: int, constraint_error: float) -> dict:
    endpoint = {name: [float(score.endpoint[name][0, j]), float(score.endpoint[name][1, j])] for name, _ in DERIVATIVES}
    return {
        "cost": float(score.cost[j]),
        "cost_controller": float(score.cost_controller[j]),
        "cost_continuous": None if score.cost_continuous is None else float(score.cost_continuous[j]),
        "peak_jerk_controller": float(score.peak_jerk_controller[j]),
        "zigzag_max": float(score.zigzag_max[j]),
        "knot_error_rms": float(score.knot_error_rms[j]),
        "knot_error_max": float(score.knot_error_max[j]),
        "endpoint": endpoint,
        "peak": {name: float(score.peak[name][j]) for name, _ in DERIVATIVES},
        "end_derivative_max": max(abs(x) for v in endpoint.values() for x in v),
        # the splines are not bound by Eq. (20)'s rest samples theta_1 = theta_2 = phi_1 (and at the
        # end), which is why their grid cost can undercut the discrete optimum: show how far off they are
        "discrete_constraint_error_max": constraint_error,
    }


def compare(
    knots: Knots,
    config: dict,
    solver: str = "network",
    *,
    trig: bool = True,
    quintic: bool = False,
    progress: Callable[..., None] | None = None,
) -> Comparison:
    """Plan with the baseline(s) and the solver, and build the Table 2 rows.

    Parameters
    ----------
    knots : Knots
    config : dict
        Validated configuration (used by the solver).
    solver : str
        The method judged (default the paper's network).
    trig, quintic : bool
        Which baselines to include; the first of trig, quintic is the one
        the percent decrease is measured against.
    progress : callable, optional
        Passed to the solver's plan.

    Returns
    -------
    Comparison
    """
    baselines = [name for name, on in (("trig", trig), ("quintic", quintic)) if on]
    if not baselines:
        raise InputError("compare: choose a baseline: trig (the paper's) and/or quintic", keyword="baseline")
    baseline = baselines[0]
    order = [baseline] + ([solver] if solver not in baselines else []) + baselines[1:]
    plans = {m: plan(knots, m, config=config, progress=progress if m == solver else None) for m in order}
    g_max = {}
    for m in order:
        p = plans[m].problem
        g_max[m] = np.max(np.abs(plans[m].result.samples[p.constraint_index] - p.constraint_values), axis=0)
    rows = []
    for j, name in enumerate(knots.joints):
        row: dict[str, Any] = {"joint": name}
        for m in order:
            row[m] = _entry(plans[m].score, j, float(g_max[m][j]))
        base, judged = row[baseline], row[solver]
        row["decrease_percent"] = _percent(base["cost"], judged["cost"])
        row["decrease_percent_paper_metric"] = _percent(base["cost_continuous"], judged["cost"])
        rows.append(row)
    average: dict[str, Any] = {}
    for m in order:
        average[m] = {}
        for k in _METHOD_FIELDS:
            vals = [r[m][k] for r in rows]
            average[m][k] = None if any(v is None for v in vals) else float(np.mean(vals))
    # the paper's averages row gives the mean of the per-joint percentages (19.2 for Table 2)
    for k in ("decrease_percent", "decrease_percent_paper_metric"):
        vals = [r[k] for r in rows]
        average[k] = None if any(v is None for v in vals) else float(np.mean(vals))
    return Comparison(knots=knots, solver=solver, baseline=baseline, plans=plans, rows=rows, average=average)
