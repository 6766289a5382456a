"""``minjerk compare``: the paper's Table 2 on one metric, and the quintic limits."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PUMA

from minjerk_cli.api.compare import compare
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.errors import InputError
from minjerk_cli.io.config import defaults
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.splines.quintic import QuinticSpline


@pytest.fixture(scope="module")
def puma_comparison():
    return compare(load_knots(PUMA), defaults(), "exact", trig=True, quintic=True)


def test_rows_use_one_metric(puma_comparison):
    c = puma_comparison
    assert c.methods == ["trig", "exact", "quintic"]
    for j, row in enumerate(c.rows):
        for m in c.methods:
            plan = c.plans[m]
            # the headline cost is the same discrete sum for every method, recomputed here
            assert row[m]["cost"] == pytest.approx(discrete_cost(plan.result.samples, plan.problem.h)[j])
        expected = 100 * (row["trig"]["cost"] - row["exact"]["cost"]) / row["trig"]["cost"]
        assert row["decrease_percent"] == pytest.approx(expected)
        paper = 100 * (row["trig"]["cost_continuous"] - row["exact"]["cost"]) / row["trig"]["cost_continuous"]
        assert row["decrease_percent_paper_metric"] == pytest.approx(paper)
        assert row["exact"]["cost_continuous"] is None
        assert row["exact"]["discrete_constraint_error_max"] < 1e-9
    assert c.average["trig"]["cost"] == pytest.approx(np.mean([r["trig"]["cost"] for r in c.rows]))
    assert c.average["decrease_percent"] == pytest.approx(np.mean([r["decrease_percent"] for r in c.rows]))


def test_splines_are_not_feasible_for_the_discrete_problem(puma_comparison):
    # they pass the knots but not the rest samples theta_1 = theta_2 = phi_1: that is why
    # their grid cost can be below the discrete optimum
    for row in puma_comparison.rows:
        for m in ("trig", "quintic"):
            assert row[m]["knot_error_max"] < 1e-9
            assert row[m]["discrete_constraint_error_max"] > 1e-3


def test_no_continuous_cost_below_the_quintic(puma_comparison):
    for row in puma_comparison.rows:
        assert row["trig"]["cost_continuous"] >= row["quintic"]["cost_continuous"] * (1 - 1e-12)


def test_a_baseline_is_required():
    with pytest.raises(InputError, match=r"choose a baseline: trig \(the paper.s\) and/or quintic"):
        compare(load_knots(PUMA), defaults(), "exact", trig=False, quintic=False)


def test_quintic_discrete_cost_tends_to_its_continuous_cost():
    table = load_knots(PUMA)
    spline = QuinticSpline(table.times, table.values)
    exact = continuous_cost(spline)
    gaps = []
    periods = (0.5, 0.1, 0.02, 0.005)
    for h in periods:
        problem = Problem.from_knots(load_knots(PUMA, sample_period=h))
        gaps.append(np.max(np.abs(discrete_cost(spline(problem.times), h) / exact - 1)))
    assert all(b < a for a, b in zip(gaps, gaps[1:], strict=False))
    # first order in h (the quintic's jerk jumps at the rest ends, which the stencil smears)
    assert all(g < 0.5 * h for g, h in zip(gaps, periods, strict=True))
    assert gaps[-1] < 2.5e-3


@pytest.mark.slow
def test_json_on_stdout_alone(minjerk, tmp_path):
    run = minjerk(["compare", PUMA, "--trig", "--solver", "network", "--format", "json"], tmp_path)
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["solver"] == "network" and data["baseline"] == "trig"
    assert {"joint", "trig", "network", "decrease_percent", "decrease_percent_paper_metric"} <= set(data["rows"][0])
    assert set(data["rows"][0]["trig"]) >= {"cost", "cost_continuous", "knot_error_max"}
    assert len(data["rows"]) == 6 and "average" in data
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_out_writes_csv_json_and_overlays(minjerk, tmp_path):
    out = tmp_path / "cmp"
    run = minjerk(["compare", PUMA, "--trig", "--quintic", "--solver", "exact", "--out", out, "--format", "csv"], tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout == (out / "compare.csv").read_text()
    header = run.stdout.splitlines()[0].split(",")
    assert header[:2] == ["joint", "trig_cost"] and "exact_cost" in header and "quintic_cost" in header
    assert len(run.stdout.splitlines()) == 1 + 6 + 1
    assert json.loads((out / "compare.json").read_text())["methods"] == ["trig", "exact", "quintic"]
    assert (out / "compare.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.slow
def test_unknown_format_is_refused(minjerk, tmp_path):
    run = minjerk(["compare", PUMA, "--trig", "--format", "xml"], tmp_path)
    assert run.returncode == 2
    assert "--format 'xml'" in run.stderr and "Traceback" not in run.stderr
