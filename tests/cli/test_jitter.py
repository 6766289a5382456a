"""Logged trajectories as they come: timestamp jitter and uneven steps in ``check``, ``report``, ``resample``.

A 1 kHz log with 1e-7 s of jitter on its timestamps, and a CSV sampled at
steps of 1 and 2 ms, are scored at their own times (derivatives by the
difference formulas of the actual steps), with the jitter in the report;
only times that do not increase are refused.  A uniform CSV is scored
exactly as before.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import PUMA
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.api.assess import assess
from minjerk_cli.cli import app
from minjerk_cli.core import metrics
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.io.trajectory_csv import read_trajectory_path
from minjerk_cli.model.problem import Problem


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def write_csv(path: Path, times: np.ndarray, values: np.ndarray, joints) -> Path:
    lines = ["time," + ",".join(joints)]
    lines += [",".join(repr(float(x)) for x in (t, *row)) for t, row in zip(times, values, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def puma_1khz():
    table = load_knots(PUMA, sample_period=0.001)
    return table, mj.plan(table)


@pytest.fixture(scope="module")
def jittered(puma_1khz, tmp_path_factory) -> Path:
    """The 1 kHz PUMA plan logged at times with up to 1e-7 s of jitter (the positions at those times)."""
    table, traj = puma_1khz
    t = traj.times + np.random.default_rng(21).uniform(-1e-7, 1e-7, traj.times.size)
    t[0] = 0.0
    return write_csv(tmp_path_factory.mktemp("jitter") / "logged.csv", t, traj(t), table.joints)


@pytest.fixture(scope="module")
def uneven(puma_1khz, tmp_path_factory) -> Path:
    """The plan sampled at steps of 1 and 2 ms, alternately."""
    table, traj = puma_1khz
    t = np.round(np.concatenate([[0.0], np.cumsum(np.tile([0.001, 0.002], 11666))]), 12)
    t = np.concatenate([t, [34.999, 35.0]])  # the last two steps of 1 ms
    return write_csv(tmp_path_factory.mktemp("uneven") / "uneven.csv", t, traj(t), table.joints)


def test_a_jittered_1khz_log_passes_check_max_knot_error(jittered):
    r = invoke(["check", jittered, "--knots", PUMA, "--max-knot-error", "1e-9"])
    assert r.exit_code == 0, r.output
    assert r.stdout == f"ok {jittered}: knot error <= 1e-09\n"


def test_the_jitter_is_in_the_report(jittered, puma_1khz, tmp_path):
    out = tmp_path / "r.json"
    r = invoke(["report", jittered, "--knots", PUMA, "--out", out])
    assert r.exit_code == 0, r.output
    assert "unequal steps (median 0.001 s, jitter" in " ".join(r.stdout.split())
    report = json.loads(out.read_text())
    grid = report["time_grid"]
    assert grid["uniform"] is False and 1e-7 < grid["jitter"] <= 2e-7
    assert grid["median_step"] == pytest.approx(0.001, abs=2e-7) == report["sample_period"]
    assert grid["smallest_step"] < 0.001 < grid["largest_step"]
    assert "time_grid" not in report["solver_info"] and report["samples"] == 35001
    # the figures are the plan's: its samples, at their own times
    _, traj = puma_1khz
    grid_score = metrics.score_samples(traj.problem, traj.positions)
    for j, joint in enumerate(report["joints"]):
        assert joint["knot_error_max"] < 1e-9
        for q in ("velocity", "acceleration", "jerk"):
            assert joint["peak"][q] == pytest.approx(grid_score.peak[q][j], rel=1e-5)
        assert joint["cost_controller"] == pytest.approx(grid_score.cost_controller[j], rel=1e-5)


def test_a_jittered_log_resamples(jittered, puma_1khz, tmp_path):
    _, traj = puma_1khz
    out = tmp_path / "r.csv"
    r = invoke(["resample", jittered, "--period", "0.002", "--derivatives", "--out", out])
    assert r.exit_code == 0, r.output
    assert "input steps unequal: median 0.001 s, jitter" in r.stderr
    times, values, columns = read_trajectory_path(out)
    np.testing.assert_array_equal(times, np.round(np.arange(17501) * 0.002, 12))
    _, logged, _ = read_trajectory_path(jittered)
    np.testing.assert_array_equal(values[[0, -1], :6], logged[[0, -1]])  # the ends are the logged ends, exactly
    np.testing.assert_allclose(values[:, :6], traj(times), rtol=0, atol=1e-9)
    np.testing.assert_allclose(values[:, 6:12], traj(times, 1), rtol=0, atol=1e-6)


def test_uneven_steps_give_the_analytic_derivatives(uneven, puma_1khz):
    """Steps of 1 and 2 ms: the peaks are those of the plan's own derivatives, to the formulas' error."""
    _, traj = puma_1khz
    r = invoke(["report", uneven, "--knots", PUMA, "--format", "json"])
    assert r.exit_code == 0, r.output
    report = json.loads(r.stdout)
    times, _, _ = read_trajectory_path(uneven)
    assert report["time_grid"]["median_step"] == pytest.approx(0.001, rel=1e-6)
    assert report["time_grid"]["jitter"] == pytest.approx(0.001, rel=1e-6)  # 2 ms against the median 1 ms
    # second order for the velocity, first for the acceleration (the error is 1/3 step change x jerk)
    bound = {"velocity": 1e-6, "acceleration": 1e-3}
    for j, joint in enumerate(report["joints"]):
        assert joint["knot_error_max"] < 1e-9
        for order, q in enumerate(("velocity", "acceleration"), start=1):
            exact = np.abs(traj(times, order)[:, j]).max()
            assert abs(joint["peak"][q] - exact) <= bound[q] * exact, (joint["name"], q)


def test_uneven_steps_resample_onto_the_controller_grid(uneven, puma_1khz):
    _, traj = puma_1khz
    r = invoke(["resample", uneven, "--period", "0.001"])
    assert r.exit_code == 0, r.output
    rows = np.loadtxt(r.stdout.splitlines()[1:], delimiter=",")
    assert rows.shape == (35001, 7)
    np.testing.assert_allclose(rows[:, 1:], traj(rows[:, 0]), rtol=0, atol=1e-9)


def test_assess_keeps_the_csvs_own_times(uneven):
    times, values, columns = read_trajectory_path(uneven)
    traj = assess(times, values, columns, PUMA, str(uneven))
    np.testing.assert_array_equal(traj.times, times)
    assert traj.positions.shape == (times.size, 6) and traj.score.derivatives_from == "differences"


@pytest.mark.parametrize("text, row, after, before", [
    ("time,j1\n0,0\n0.5,1\n0.5,2\n1.0,3\n", 4, "0.5", "0.5"),
    ("time,j1\n0,0\n0.001,1\n0.0020000001,2\n0.0019999999,3\n0.004,4\n", 5, "0.0019999999", "0.0020000001"),
])
@pytest.mark.parametrize("command", ["check", "report", "resample"])
def test_only_times_that_do_not_increase_are_refused(tmp_path, text, row, after, before, command):
    path = tmp_path / "t.csv"
    path.write_text(text)
    args = {"check": ["--knots", PUMA, "--max-knot-error", "1"], "report": ["--knots", PUMA],
            "resample": ["--period", "0.5"]}[command]
    r = invoke([command, path, *args])
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0] == (f"minjerk: error: {path}: time: must increase: row {row} has t = {after} s after "
                        f"t = {before} s")


def test_a_uniform_csv_is_scored_exactly_as_before(tmp_path):
    """Equal steps take the Eq. (19) sweep, bit for bit: the figures of score_samples on the same grid."""
    r = invoke(["plan", PUMA, "--solver", "exact", "--out", "-", "-q"])
    assert r.exit_code == 0, r.output
    path = tmp_path / "exact.csv"
    path.write_text(r.stdout)
    times, values, columns = read_trajectory_path(path)
    traj = assess(times, values, columns, PUMA, str(path))
    problem = Problem.from_knots(load_knots(PUMA, sample_period=0.5, default_duration=35.0))
    want = metrics.score_samples(problem, np.ascontiguousarray(values))
    for name in ("cost", "cost_controller", "peak_jerk_controller", "zigzag_max", "knot_errors", "position_min",
                 "position_max"):
        np.testing.assert_array_equal(getattr(traj.score, name), getattr(want, name), err_msg=name)
    for q in want.peak:
        np.testing.assert_array_equal(traj.score.peak[q], want.peak[q])
        np.testing.assert_array_equal(traj.score.peak_time[q], want.peak_time[q])
    report = mj.report(traj)
    assert report["time_grid"]["uniform"] is True and report["sample_period"] == 0.5
    assert report["derivatives_from"] == "differences"


def test_noisy_stamps_on_even_samples_are_scored_on_the_nominal_grid(puma_1khz, tmp_path):
    """A controller samples evenly and a logger stamps the times with noise: --timestamps nominal."""
    table, traj = puma_1khz
    t = traj.times + np.random.default_rng(22).uniform(-1e-7, 1e-7, traj.times.size)
    t[0] = 0.0
    path = write_csv(tmp_path / "stamped.csv", t, traj.positions, table.joints)
    r = invoke(["report", path, "--knots", PUMA, "--format", "json", "--timestamps", "nominal"])
    assert r.exit_code == 0, r.output
    nominal = json.loads(r.stdout)
    assert nominal["time_grid"]["timestamps"] == "nominal" and nominal["sample_period"] == 0.001
    # exactly the figures of the samples on the grid
    times, values, columns = read_trajectory_path(path)
    want = mj.report(assess(np.round(np.arange(times.size) * 0.001, 12), values, columns, PUMA, "grid"))
    assert nominal["joints"] == want["joints"]
    r = invoke(["check", path, "--knots", PUMA, "--max-knot-error", "1e-9", "--timestamps", "nominal"])
    assert r.exit_code == 0, r.output
    # taken as written, the clock's noise is differentiated: a jerk hundreds of times the plan's
    r = invoke(["report", path, "--knots", PUMA, "--format", "json"])
    as_written = json.loads(r.stdout)
    assert as_written["joints"][2]["peak"]["jerk"] > 100 * nominal["joints"][2]["peak"]["jerk"]


def test_nominal_refuses_times_that_are_not_even_samples(uneven):
    r = invoke(["check", uneven, "--knots", PUMA, "--max-knot-error", "1", "--timestamps", "nominal"])
    assert r.exit_code == 2
    assert "evenly spaced samples at h = " in r.stderr and "as-written" in r.stderr


def test_resample_takes_noisy_stamps_on_even_samples_as_the_nominal_grid(puma_1khz, tmp_path):
    """resample --timestamps nominal: the samples of an even grid whose stamps carry noise are resampled as
    what they are, so the result equals resampling the samples on their grid; as written, the noise bends it."""
    table, traj = puma_1khz
    t = traj.times + np.random.default_rng(23).uniform(-1e-7, 1e-7, traj.times.size)
    t[0] = 0.0
    stamped = write_csv(tmp_path / "stamped.csv", t, traj.positions, table.joints)
    even = write_csv(tmp_path / "even.csv", traj.times, traj.positions, table.joints)
    outs = {}
    for name, path, extra in (("nominal", stamped, ["--timestamps", "nominal"]), ("even", even, []),
                              ("as-written", stamped, [])):
        outs[name] = tmp_path / f"{name}_2ms.csv"
        r = invoke(["resample", path, "--period", "0.002", "--out", outs[name], *extra])
        assert r.exit_code == 0, r.output
    nominal, even_out, written = (read_trajectory_path(outs[n])[1] for n in ("nominal", "even", "as-written"))
    np.testing.assert_array_equal(nominal, even_out)
    assert np.abs(written - even_out).max() > 1e-6  # the clock's noise, taken as the sampling times
    r = invoke(["resample", stamped, "--period", "0.002", "--timestamps", "sometimes"])
    assert r.exit_code == 2 and r.stderr.count("\n") == 1
    assert "timestamps: expected one of as-written, nominal, got 'sometimes'" in r.stderr


def test_resample_nominal_refuses_times_that_are_not_even_samples(uneven, tmp_path):
    out = tmp_path / "r.csv"
    r = invoke(["resample", uneven, "--period", "0.002", "--timestamps", "nominal", "--out", out])
    assert r.exit_code == 2 and not out.exists()
    assert "evenly spaced samples at h = " in r.stderr and "resample them at the times as written" in r.stderr


@pytest.mark.parametrize("command", ["resample", "check", "report"])
def test_near_duplicate_stamps_are_refused_as_written_and_taken_nominal(command, puma_1khz, tmp_path):
    """Two stamps a hair apart would put the values' noise over a tiny step into every derivative: refused in
    one line naming both rows, unless the samples are taken as evenly spaced."""
    table, traj = puma_1khz
    t = traj.times.copy()
    t[101] = t[100] + 1e-9  # a logger that stamped one sample twice, nearly
    path = write_csv(tmp_path / "dup.csv", t, traj.positions, table.joints)
    args = {"resample": ["resample", path, "--period", "0.002", "--out", tmp_path / "r.csv"],
            "check": ["check", path, "--knots", PUMA, "--max-knot-error", "1"],
            "report": ["report", path, "--knots", PUMA, "--format", "json"]}[command]
    r = invoke(args)
    assert r.exit_code == 2 and r.stderr.count("\n") == 1, r.output
    assert "dup.csv: time: rows 102 and 103 (t = 0.1 s and 0.100000001 s) are 1e-09 s apart" in r.stderr
    assert "(timestamps 'nominal')" in r.stderr and not (tmp_path / "r.csv").exists()
    r = invoke([*args, "--timestamps", "nominal"])
    assert r.exit_code == 0, r.output
