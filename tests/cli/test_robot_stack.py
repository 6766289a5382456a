"""The robot stack's language end to end: ROS units out, JointTrajectory in, limits from URDF and MoveIt, file modes."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import PUMA, SAMPLE_KNOTS

URDF = SAMPLE_KNOTS / "puma560.urdf"
MOVEIT = SAMPLE_KNOTS / "puma560_joint_limits.yaml"
ROS_PUMA = SAMPLE_KNOTS / "puma560_ros.yaml"
DEG = math.pi / 180


def run(args, cwd, umask: int | None = None):
    def preexec():
        if umask is not None:
            os.umask(umask)

    return subprocess.run([sys.executable, "-m", "minjerk_cli", *map(str, args)], cwd=str(cwd), capture_output=True,
                          text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"}, preexec_fn=preexec)


def csv_data(path):
    return np.loadtxt(path, delimiter=",", skiprows=1)


def ros_points(path):
    doc = yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    pts = doc["points"]
    return (np.array([p["positions"] for p in pts]), np.array([p["velocities"] for p in pts]),
            np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in pts]))


def one_line_error(r, pattern, status=2):
    assert r.returncode == status, (r.returncode, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: error: ") and "Traceback" not in r.stderr, r.stderr
    assert re.search(pattern, lines[0]), lines[0]


# ---------------------------------------------------------------------------
# ROS out, in SI units


@pytest.mark.slow
def test_ros_output_is_in_radians_for_a_table_in_degrees(tmp_path):
    out = tmp_path / "o"
    r = run(["plan", PUMA, "--format", "ros", "--derivatives", "--no-plots", "-q", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    data = csv_data(out / "trajectory.csv")
    pos, vel, t = ros_points(out / "trajectory.ros.yaml")
    np.testing.assert_allclose(pos, data[:, 1:7] * DEG, rtol=1e-12, atol=0)
    np.testing.assert_allclose(vel, data[:, 7:13] * DEG, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(t, data[:, 0], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_ros_output_of_a_table_in_mm_is_in_metres(tmp_path):
    knots = tmp_path / "stage.yaml"
    knots.write_text(yaml.safe_dump({"units": "mm", "joints": ["x", "z"], "sample_period": 0.01, "duration": 1.0,
                                     "knots": [[0, 0], [120, -30], [250, 10]]}))
    out = tmp_path / "o"
    r = run(["plan", knots, "--format", "ros", "--no-plots", "-q", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    pos, _, _ = ros_points(out / "trajectory.ros.yaml")
    np.testing.assert_allclose(pos, csv_data(out / "trajectory.csv")[:, 1:] * 1e-3, rtol=1e-12, atol=0)


@pytest.mark.slow
def test_ros_output_of_unknown_units_needs_a_scale(tmp_path):
    knots = tmp_path / "counts.yaml"
    knots.write_text(yaml.safe_dump({"units": "encoder counts", "joints": ["a"], "sample_period": 0.01,
                                     "duration": 1.0, "knots": [[0], [4096]]}))
    out = tmp_path / "o"
    r = run(["plan", knots, "--format", "ros", "--out", out], tmp_path)
    one_line_error(r, r"units: 'encoder counts' has no known factor to SI \(deg, rad, m, mm and their spellings\); "
                      r"give ros_scale.* \(option --ros-scale\)$")
    assert not out.exists()
    r = run(["plan", knots, "--format", "ros", "--ros-scale", "0.001", "--no-plots", "-q", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    pos, _, _ = ros_points(out / "trajectory.ros.yaml")
    np.testing.assert_allclose(pos[-1], [4.096], rtol=1e-12)


# ---------------------------------------------------------------------------
# ROS in


def ros_variant(tmp_path, ros1: bool, header: bool) -> object:
    doc = yaml.safe_load(ROS_PUMA.read_text().split("\n---")[0])
    if not header:
        doc.pop("header", None)
    if ros1:
        for p in doc["points"]:
            t = p.pop("time_from_start")
            p["time_from_start"] = {"secs": t["sec"], "nsecs": t["nanosec"]}
    path = tmp_path / f"ros_{int(ros1)}{int(header)}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("ros1, header", [(False, True), (True, True), (True, False)],
                         ids=["ros2", "ros1", "ros1-no-header"])
def test_joint_trajectory_in_plans_like_the_knot_file(ros1, header, tmp_path):
    path = ros_variant(tmp_path, ros1, header) if (ros1 or not header) else ROS_PUMA
    out_ros, out_deg = tmp_path / "from_ros", tmp_path / "from_deg"
    r = run(["plan", path, "--sample-period", "0.5", "--no-plots", "-q", "--out", out_ros], tmp_path)
    assert r.returncode == 0, r.stderr
    assert run(["plan", PUMA, "--no-plots", "-q", "--out", out_deg], tmp_path).returncode == 0
    rad, deg = csv_data(out_ros / "trajectory.csv"), csv_data(out_deg / "trajectory.csv")
    np.testing.assert_array_equal(rad[:, 0], deg[:, 0])
    np.testing.assert_allclose(rad[:, 1:], deg[:, 1:] * DEG, rtol=1e-12, atol=1e-12)
    assert json.loads((out_ros / "report.json").read_text())["units"] == "rad"


@pytest.mark.slow
def test_joint_trajectory_needs_a_sample_period(tmp_path):
    out = tmp_path / "o"
    r = run(["plan", ROS_PUMA, "--out", out], tmp_path)
    one_line_error(r, r"puma560_ros\.yaml: sample_period: a ROS JointTrajectory carries no controller period; give "
                      r"one \(option --sample-period\)$")
    assert not out.exists()


@pytest.mark.slow
def test_joint_trajectory_off_the_grid_gets_the_grid_hint(tmp_path):
    # interior knots may be anywhere for the quintic, but the output grid ends at the end time
    r = run(["plan", ROS_PUMA, "--sample-period", "0.3", "--out", tmp_path / "o"], tmp_path)
    one_line_error(r, r"times\[7\]: the last knot at t = 35 s is not on the sample grid of h = 0\.3 s \(116\.667 "
                      r"samples\): the output ends at the end time, so use a multiple of h, e\.g\. 34\.8 or 35\.1$")


@pytest.mark.slow
def test_joint_trajectory_end_velocities_become_boundary_states(tmp_path):
    doc = yaml.safe_load(ROS_PUMA.read_text().split("\n---")[0])
    doc["points"][0]["velocities"] = [0.1, 0, 0, 0, 0, -0.2]
    path = tmp_path / "moving.yaml"
    path.write_text(yaml.safe_dump(doc))
    import minjerk_cli as mj

    traj = mj.plan(mj.load_knots(path, sample_period=0.5))
    np.testing.assert_allclose(traj(0.0, derivative=1), [0.1, 0, 0, 0, 0, -0.2], atol=1e-9)
    r = run(["plan", path, "--sample-period", "0.5", "--solver", "exact", "--out", tmp_path / "o"], tmp_path)
    one_line_error(r, r"the exact method plans only rest-to-rest motions; methods that honour start and end states: "
                      r"quintic")


# ---------------------------------------------------------------------------
# limits from the robot description


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    work = tmp_path_factory.mktemp("limits")
    out = work / "plan"
    # the PUMA's 35 s break these limits: planned and reported, as a check of the report (kept limits refuse them)
    r = run(["plan", PUMA, "--urdf", URDF, "--joint-limits", MOVEIT, "--limits", "report-only", "--no-plots", "-q",
             "--out", out], work)
    assert r.returncode == 0, r.stderr
    return work, out, json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_urdf_limits_are_converted_to_the_table_units(limited):
    _, _, report = limited
    v = report["limits"]["j1"]["velocity"]
    assert v == pytest.approx(0.35 * 180 / math.pi, rel=1e-12) and round(v, 2) == 20.05
    assert report["limit_sources"]["j1"]["velocity"] == str(URDF)
    assert report["limit_sources"]["j1"]["acceleration"] == str(MOVEIT)
    broken = {(v["joint"], v["quantity"]) for v in report["violations"]}
    assert ("j3", "velocity") in broken


@pytest.mark.slow
def test_check_limits_fails_naming_joint_quantity_time_and_value(limited):
    work, out, report = limited
    r = run(["check", out / "trajectory.csv", "--knots", PUMA, "--urdf", URDF, "--limits"], work)
    assert r.returncode == 1, r.stderr
    line = next(line for line in r.stdout.splitlines() if ": j3: velocity " in line)
    m = re.search(r"j3: velocity ([\d.]+) at t = ([\d.]+) s breaks the limit 20\.0535( over \S+ to \S+ s| in \d+ "
                  r"intervals: .*)$", line)
    assert m, line
    # check scores the CSV's samples (differences), plan the continuous form: the same peak, nearly
    j3 = next(v for v in report["violations"] if v["joint"] == "j3" and v["quantity"] == "velocity")
    assert float(m.group(1)) == pytest.approx(j3["peak"], rel=0.02) and float(m.group(2)) == pytest.approx(j3["time"], abs=0.5)


@pytest.mark.slow
def test_fit_duration_meets_the_description_limits(limited):
    work, _, _ = limited
    out = work / "fit"
    r = run(["plan", PUMA, "--urdf", URDF, "--joint-limits", MOVEIT, "--fit-duration", "--no-plots", "-q",
             "--out", out], work)
    assert r.returncode == 0, r.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["violations"] == [] and report["duration"] > 35
    r = run(["check", out / "trajectory.csv", "--knots", out / "knots_fitted.yaml", "--limits"], work)
    assert r.returncode == 0, r.stdout + r.stderr


def test_knot_file_may_name_its_description_and_its_own_limits_win(tmp_path):
    doc = yaml.safe_load(PUMA.read_text())
    doc["urdf"] = "robot.urdf"
    doc["limits"] = {"j1": {"velocity": 100}}
    (tmp_path / "robot.urdf").write_text(URDF.read_text())
    knots = tmp_path / "k.yaml"
    knots.write_text(yaml.safe_dump(doc))
    import minjerk_cli as mj

    table = mj.load_knots(knots)
    assert table.limits.velocity[0] == 100 and table.limit_sources["j1"]["velocity"] == "knot file"
    assert table.limits.velocity[2] == pytest.approx(0.35 / DEG)


@pytest.mark.slow
def test_a_description_naming_none_of_the_joints_is_refused(tmp_path):
    other = tmp_path / "other.urdf"
    other.write_text(URDF.read_text().replace('name="j', 'name="axis'))
    r = run(["plan", PUMA, "--urdf", other, "--out", tmp_path / "o"], tmp_path)
    one_line_error(r, r"other\.urdf: names none of the knot table's joints: the table has j1, .*; the file has axis1")
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------
# files like any other file


@pytest.mark.slow
@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600)])
def test_every_output_file_has_the_mode_open_would_give(umask, mode, tmp_path):
    out, fit = tmp_path / "o", tmp_path / "fit"
    r = run(["plan", PUMA, "--solver", "network", "--format", "ros", "--out", out, "-q"], tmp_path, umask=umask)
    assert r.returncode == 0, r.stderr
    r = run(["plan", PUMA, "--urdf", URDF, "--fit-duration", "--out", fit, "-q", "--no-plots"], tmp_path, umask=umask)
    assert r.returncode == 0, r.stderr
    files = [p for p in (*out.iterdir(), *fit.iterdir()) if not p.name.startswith(".")]
    assert {"trajectory.csv", "trajectory.ros.yaml", "report.json", "knots_fitted.yaml", "energy.png",
            "overview.png"} <= {p.name for p in files}
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == mode, (p.name, oct(p.stat().st_mode))
