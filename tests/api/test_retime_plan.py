"""Choosing the knot times through the planner: `minjerk plan --retime`, `mj.retime`, knots_retimed.yaml."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS

import minjerk_cli as mj
from minjerk_cli.cli import app
from minjerk_cli.splines.quintic import QuinticSpline

LIMITED = SAMPLE_KNOTS / "puma560_limits.yaml"


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def plan_cli(tmp_path, name, *args):
    out = tmp_path / name
    r = invoke(["plan", *args, "--out", out, "--no-plots", "-q"])
    assert r.exit_code == 0, r.output
    return out, json.loads((out / "report.json").read_text())


def within_limits_at(knots: mj.Knots, period: float) -> bool:
    """An independent check: the quintic's derivatives sampled at ``period`` against the limits."""
    spline = QuinticSpline(knots.times, knots.values)
    t = np.arange(int(round(knots.duration / period)) + 1) * period
    for name, order in (("velocity", 1), ("acceleration", 2), ("jerk", 3)):
        peak = np.abs(spline(t, order)).max(axis=0)
        if np.any(peak > getattr(knots.limits, name) * (1 + 1e-9)):
            return False
    return True


def test_retime_jerk_lowers_the_puma_cost_by_30_percent(tmp_path):
    out, report = plan_cli(tmp_path, "jerk", PUMA, "--retime", "jerk")
    r = report["retime"]
    assert r["objective"] == "jerk" and report["duration"] == 35.0
    assert r["jerk_cost"] <= 0.70 * r["baseline_jerk_cost"]
    total = sum(j["cost_continuous"] for j in report["joints"])
    assert total == pytest.approx(r["jerk_cost"], rel=1e-9)
    assert set(r) >= {"objective", "times", "duration", "baseline_duration", "jerk_cost", "baseline_jerk_cost",
                      "iterations", "seconds"}
    assert (out / "knots_retimed.yaml").exists()


def test_retime_time_beats_fit_duration_and_passes_check_at_1khz(tmp_path):
    # the min-jerk shape's times (the shape-free ones: tests/api/test_retime_shape_free.py)
    fast, fast_report = plan_cli(tmp_path, "time", LIMITED, "--retime", "time", "--retime-shape", "min-jerk")
    # the min-jerk shape stretched onto the limits: what retime compares with
    _, fit_report = plan_cli(tmp_path, "fit", LIMITED, "--fit-duration", "--limits", "report-only")
    assert fast_report["duration"] <= 0.65 * fit_report["duration"]
    assert fast_report["retime"]["baseline_duration"] == fit_report["duration"]
    assert fast_report["violations"] == []
    r = invoke(["check", fast / "trajectory.csv", "--knots", fast / "knots_retimed.yaml", "--limits"])
    assert r.exit_code == 0, r.output
    assert within_limits_at(mj.load_knots(fast / "knots_retimed.yaml"), 0.001)


def test_knots_retimed_replanned_without_retime_reproduce_the_trajectory(tmp_path):
    out, _ = plan_cli(tmp_path, "jerk", PUMA, "--retime", "jerk")
    again, _ = plan_cli(tmp_path, "again", out / "knots_retimed.yaml")
    assert (out / "trajectory.csv").read_bytes() == (again / "trajectory.csv").read_bytes()


def random_table(seed: int, n_knots: int = 20, joints: int = 6, h: float = 0.001) -> mj.Knots:
    rng = np.random.default_rng(seed)
    values = np.cumsum(rng.uniform(-40, 40, (n_knots, joints)), axis=0)
    times = np.arange(n_knots) * 2.0
    limits = {f"j{j + 1}": {"velocity": 120.0, "acceleration": 250.0, "jerk": 1200.0} for j in range(joints)}
    return mj.Knots(times=times, values=values, sample_period=h, limits=limits)


@pytest.mark.slow
def test_twenty_random_knots_retime_time_beats_uniform_scaling():
    table = random_table(0)
    fit = mj.plan(table, fit_duration=True, limits="report-only")
    fast = mj.plan(table, retime="time", retime_shape="min-jerk")
    assert fast.knots.duration <= 0.80 * fit.knots.duration
    assert fast.retimed.baseline_duration == fit.knots.duration
    assert fast.violations == [] and fit.violations == []
    assert within_limits_at(fast.knots, 0.001)
    # deterministic, and the same optimum from other starting times
    again = mj.retime(table, "time", shape="min-jerk")
    np.testing.assert_array_equal(again.times, fast.knots.times)
    rng = np.random.default_rng(3)
    other = table.with_times(np.concatenate([[0.0], np.cumsum(rng.uniform(1.0, 3.0, 19))]).round(3))
    assert mj.retime(other, "time", shape="min-jerk").duration == pytest.approx(fast.knots.duration, rel=1e-6,
                                                                                 abs=2e-3)


def test_time_jerk_weight_trades_duration_for_jerk():
    table = mj.load_knots(LIMITED)
    quick = mj.plan(table, retime="time-jerk", weight=1.0).retimed
    calm = mj.plan(table, retime="time-jerk", weight=0.5).retimed
    assert quick.duration <= calm.duration and quick.jerk_cost >= calm.jerk_cost
    assert quick.duration == pytest.approx(mj.retime(table, "time", shape="min-jerk").duration, rel=1e-3)


@pytest.mark.parametrize("args, pattern", [
    (["--retime", "fast"], r"objective: 'fast' is not one of 'jerk', 'time', 'time-jerk' \(option --retime\)$"),
    (["--retime", "time"], r"limits: retime 'time' needs velocity, acceleration or jerk limits"),
    (["--weight", "0.5"], r"weight: only for retime='time-jerk'"),
    (["--retime", "jerk", "--fit-duration"], r"retime: choosing the knot times already sets the duration"),
    (["--retime", "time-jerk", "--weight", "2"], r"weight: 2\.0 is outside \[0, 1\]"),
])
def test_retime_refusals_are_one_line(args, pattern, tmp_path):
    out = tmp_path / "o"
    r = invoke(["plan", PUMA, *args, "--out", out])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: error: "), r.output
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert not out.exists()


def test_grid_methods_plan_the_snapped_times_and_report_the_cost_of_snapping(tmp_path):
    _, report = plan_cli(tmp_path, "exact", PUMA, "--retime", "jerk", "--solver", "exact")
    r = report["retime"]
    index = np.array(r["times"]) / 0.5
    np.testing.assert_allclose(index, np.rint(index), atol=1e-9)
    assert r["snap_jerk_cost_change"] == pytest.approx(r["jerk_cost"] - r["optimum_jerk_cost"])
    assert report["knot_times"] == r["times"]


def test_retime_time_with_an_output_period_meets_both_grids():
    table = mj.load_knots(LIMITED)
    traj = mj.plan(table, retime="time", output_period=0.01)
    assert traj.violations == [] and traj.output_violations == []
    count = traj.knots.duration / 0.01
    assert abs(count - round(count)) < 1e-9


def test_retime_time_on_a_coarse_grid_stretches_until_feasible():
    """The snapped shape may break a limit by a little: the end is stretched at least a step each round."""
    table = mj.load_knots(LIMITED, sample_period=0.2)
    traj = mj.plan(table, retime="time")
    assert traj.violations == []
    assert traj.knots.duration < mj.plan(table, fit_duration=True).knots.duration


def test_retime_time_with_generous_limits_gives_the_shortest_grid_motion():
    table = mj.Knots(times=[0, 1, 2, 3], values=[[0.0], [1.0], [2.0], [3.0]], sample_period=0.01,
                     limits={"j1": {"velocity": 1e4, "acceleration": 1e6, "jerk": 1e8}})
    assert mj.retime(table, "time", shape="min-jerk").times.tolist() == [0.0, 0.03, 0.06, 0.09]


@pytest.mark.parametrize("name, output_period", [("puma560_limits.yaml", None), ("puma560_limits.yaml", 0.01),
                                                 ("pick_place_limits.yaml", None)])
def test_retime_baseline_is_what_fit_duration_gives_the_min_jerk_shape(name, output_period):
    """docs/retime.md: the baseline of "time" and "time-jerk" is --fit-duration --limits report-only, to the bit."""
    table = mj.load_knots(SAMPLE_KNOTS / name)
    fit = mj.plan(table, fit_duration=True, limits="report-only", output_period=output_period)
    for objective, weight in (("time", None), ("time-jerk", 0.5)):
        info = mj.plan(table, retime=objective, weight=weight, output_period=output_period).retimed
        assert info.baseline_duration == fit.knots.duration
        assert info.duration <= info.baseline_duration


def banded(table: mj.Knots, planned: mj.Trajectory) -> bool:
    """Every interior knot the plan passes inside its band (independently of the library's own check)."""
    got = planned(planned.knots.times[1:-1])
    return bool(np.all(np.abs(got - table.values[1:-1]) <= table.tolerance[1:-1] * (1 + 1e-9) + 1e-9))


@pytest.mark.parametrize("method", ["quintic", "tolerance"])
def test_retime_time_respects_tolerance_bands(method):
    """With bands the plan moves the knots inside them, and its peaks move too: the times still keep the limits."""
    exact = mj.load_knots(LIMITED)
    table = exact.with_tolerance(5.0)
    # the times chosen for the spline through the knot values are too short for the bands' trajectory
    too_fast = mj.plan(table.with_times(mj.plan(exact, retime="time").knots.times), method=method,
                       limits="report-only")
    assert too_fast.violations
    traj = mj.plan(table, method=method, retime="time", limits="report-only")
    assert traj.violations == []
    assert traj.knots.duration <= traj.retimed.baseline_duration
    if method == "quintic":
        assert banded(table, traj)
