"""The command line with other tools' data: off-grid times, waypoint states, partial descriptions, batches."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from minjerk_cli.cli.app import app
from minjerk_cli.io import units
from minjerk_cli.output.manifest import MANIFEST_NAME

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_knots"
OFF_GRID_ROS = SAMPLES / "moveit_parameterized_ros.yaml"


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def test_off_grid_times_plan_with_the_default_method_at_1_khz(tmp_path):
    r = invoke(["plan", OFF_GRID_ROS, "--sample-period", "0.001", "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert "warning" not in r.stderr
    assert (tmp_path / "o" / "trajectory.csv").read_text().count("\n") == 5002  # header + 5001 samples


def test_the_exact_method_refuses_them_with_a_hint_and_snap_times_plans_them(tmp_path):
    r = invoke(["plan", OFF_GRID_ROS, "--sample-period", "0.001", "--solver", "exact", "--no-plots", "--out",
                tmp_path / "refused"])
    assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1
    assert re.search(r"the exact method needs knots on it \(snap_times moves them; quintic, trig, torque-change take "
                     r"any time\) \(option --snap-times\)$", r.stderr.strip())
    assert not (tmp_path / "refused").exists()
    r = invoke(["plan", OFF_GRID_ROS, "--sample-period", "0.001", "--solver", "exact", "--snap-times", "--no-plots",
                "--out", tmp_path / "snapped"])
    assert r.exit_code == 0, r.stderr
    assert "--snap-times: knots moved to their nearest samples, at most 0.3333 ms (knot 2)" in " ".join(r.stdout.split())
    notes = [line for line in r.stderr.splitlines() if line.startswith("minjerk: note: ")]
    assert len(notes) == 1 and "the exact method cannot meet them" in notes[0]


def test_waypoint_states_ignore_says_so_in_one_line(tmp_path):
    r = invoke(["plan", OFF_GRID_ROS, "--sample-period", "0.001", "--waypoint-states", "ignore", "--no-plots", "-q",
                "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: note: ") and "are not used, as asked" in lines[0]


def test_a_description_that_names_only_some_joints_says_which_got_no_limits(tmp_path):
    urdf = tmp_path / "three.urdf"
    text = (SAMPLES / "puma560.urdf").read_text()
    # keep the joints j1..j3 only
    kept = re.sub(r'<joint name="j[456]".*?</joint>', "", text, flags=re.S)
    assert kept != text
    urdf.write_text(kept)
    r = invoke(["plan", SAMPLES / "puma560.yaml", "--urdf", urdf, "--limits", "report-only", "--no-plots", "-q",
                "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    notes = [line for line in r.stderr.splitlines() if line.startswith("minjerk: note: ")]
    assert len(notes) == 1
    assert re.search(r"three\.urdf: no limits for joints j4, j5, j6 \(not described there\); those joints are "
                     r"planned without limits$", notes[0])


@pytest.mark.slow
def test_a_quiet_batch_still_names_the_members_that_break_a_limit(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(SAMPLES / "rest_to_rest.yaml", inputs / "fine.yaml")
    text = (SAMPLES / "pick_place_limits.yaml").read_text()
    (inputs / "fast.yaml").write_text(text)
    r = invoke(["plan", inputs, "--limits", "report-only", "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    warned = [line for line in r.stderr.splitlines() if "limit violation" in line]
    assert len(warned) == 1 and "fast.yaml" in warned[0] and "fine.yaml" not in r.stderr


def test_the_table_title_keeps_the_name_as_written(tmp_path):
    path = tmp_path / "lower_case_name.yaml"
    path.write_text("name: pick-and-place, lower case\njoints: [a]\nsample_period: 0.1\nduration: 1\n"
                    "knots: [[0], [1]]\n")
    r = invoke(["plan", path, "--no-plots", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert r.stdout.lstrip().startswith("pick-and-place, lower case: quintic solver")
    r = invoke(["compare", path, "--quintic"])
    assert r.stdout.lstrip().startswith("pick-and-place, lower case:")


def test_the_readme_lists_every_unit_spelling_and_the_hidden_manifest():
    readme = (ROOT / "README.md").read_text()
    formats = readme[readme.index("## Formats"):]
    for spelling in units._UNITS:
        base = re.sub(r"s$", "", spelling)
        assert f"`{spelling}`" in formats or f"`{base}(s)`" in formats, spelling
    assert f"`{MANIFEST_NAME}`" in formats


@pytest.mark.slow
def test_controller_jerk_doc_compares_like_with_like(tmp_path):
    exact = tmp_path / "exact05"
    resampled = tmp_path / "ex4"
    assert invoke(["plan", SAMPLES / "puma560.yaml", "--solver", "exact", "--no-plots", "-q", "--out", exact]).exit_code == 0
    assert invoke(["plan", SAMPLES / "puma560.yaml", "--solver", "exact", "--output-period", "0.004", "--no-plots",
                   "-q", "--out", resampled]).exit_code == 0
    own = json.loads((exact / "report.json").read_text())["joints"][2]
    r = invoke(["report", resampled / "trajectory.csv", "--knots", SAMPLES / "puma560.yaml", "--format", "json"])
    at_4ms = json.loads(r.stdout)["joints"][2]
    doc = " ".join((ROOT / "docs" / "controller_jerk.md").read_text().split())
    assert f"{at_4ms['peak_jerk_controller']:.1f} deg/s³" in doc  # 108.3
    assert f"the {own['peak_jerk_controller']:.1f} a controller stepping through its own 0.5 s samples" in doc  # 43.3
    assert f"reports {own['peak']['jerk']:.2f} there" in doc  # Eq. 19's 21.65, named as what it is
    ratio = at_4ms["peak_jerk_controller"] / own["peak_jerk_controller"]
    assert f"{ratio:.1f} times the" in doc


@pytest.mark.parametrize("command", [["compare", "--trig"], ["sweep", "--set-range", "soft.knot_weight=1,2",
                                                              "--solver", "soft", "--no-plots"]])
def test_compare_and_sweep_take_the_snap_times_their_refusal_names(command, tmp_path):
    path = tmp_path / "off.yaml"
    path.write_text("joints: [a]\nsample_period: 0.01\ntimes: [0, 0.505, 1.0]\nknots: [[0], [1], [0]]\n")
    name, *rest = command
    out = ["--out", tmp_path / "o"] if name == "sweep" else []
    r = invoke([name, path, *rest, *out])
    assert r.exit_code == 2 and "(option --snap-times)" in r.stderr
    r = invoke([name, path, *rest, *out, "--snap-times"])
    assert r.exit_code == 0, r.stderr
    assert "minjerk: note: --snap-times: knots moved to their nearest samples, at most 5 ms (knot 2)" in r.stderr
