"""What a run found out is shown as a result, not a warning; the defaults a new user expects."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from minjerk_cli.cli import app

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_knots"
PUMA = SAMPLES / "puma560.yaml"
LIMITED = SAMPLES / "puma560_limits.yaml"


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.parametrize("timing", [["--fit-duration"], ["--retime", "jerk"]], ids=["fit", "retime"])
def test_a_successful_fit_or_retime_prints_no_warning(tmp_path, timing):
    r = invoke(["plan", LIMITED, *timing, "--solver", "quintic", "--no-plots", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert "warning:" not in r.stderr and "warning:" not in r.stdout
    assert timing[0] in r.stdout  # the summary is under the table
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert ("fit_duration" if timing[0] == "--fit-duration" else "retime") in report


def test_with_out_dash_the_chosen_times_reach_stderr(tmp_path):
    r = invoke(["plan", PUMA, "--retime", "jerk", "--out", "-", "-q"])
    assert r.exit_code == 0, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("minjerk: --retime jerk: T = 35 s") and "times 0, " in line and "warning" not in line


def test_velocity_scale_on_a_velocity_bound_motion_doubles_the_duration(tmp_path):
    knots = tmp_path / "slow.yaml"
    knots.write_text("units: deg\njoints: [a]\nsample_period: 0.001\nduration: 1.0\nknots: [[0], [90]]\n"
                     "limits: {a: {velocity: 30}}\n", encoding="utf-8")
    durations = []
    for scale in ("1", "0.5"):
        out = tmp_path / f"o{scale}"
        r = invoke(["plan", knots, "--fit-duration", "--velocity-scale", scale, "--no-plots", "-q", "--out", out])
        assert r.exit_code == 0, r.stderr
        durations.append(json.loads((out / "report.json").read_text())["duration"])
    assert durations[1] == pytest.approx(2 * durations[0], rel=2e-3)


@pytest.mark.parametrize("scale", ["0", "1.5", "-1"])
def test_a_scale_outside_0_1_is_refused(tmp_path, scale):
    r = invoke(["plan", LIMITED, "--velocity-scale", scale, "--out", tmp_path / "o"])
    assert r.exit_code == 2 and "velocity_scale" in r.stderr and "(option --velocity-scale)" in r.stderr


def test_check_with_a_robot_description_checks_its_limits(tmp_path):
    out = tmp_path / "o"
    assert invoke(["plan", PUMA, "--no-plots", "-q", "--out", out]).exit_code == 0
    r = invoke(["check", out / "trajectory.csv", "--knots", PUMA, "--urdf", SAMPLES / "puma560.urdf"])
    assert r.exit_code in (0, 1), r.stderr
    assert "give at least one criterion" not in r.stderr
    assert "limit" in (r.stdout + r.stderr)


def test_compare_judges_the_exact_method_by_default(tmp_path):
    r = invoke(["compare", PUMA, "--trig", "--format", "json"])
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["solver"] == "exact"
