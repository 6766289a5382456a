"""The standing fuzz test, extended to the robot stack's formats: URDF, MoveIt limits, JointTrajectory.

Hypothesis writes URDFs (valid joints, one attribute broken, huge or
non-finite numbers, duplicate elements, random XML), MoveIt
``joint_limits.yaml`` files and ROS ``JointTrajectory`` messages, and drives
``minjerk plan`` with them through the real command line.  Every run keeps the
contract of ``tests/reliability/test_fuzz.py``: exit 0, 1, 2 or 3 and never a
traceback; on 2 or 3 exactly one ``minjerk: error:`` line of at most 300
characters and nothing written; otherwise no NaN or infinity in what was
written, and nothing written outside the output folder.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from minjerk_cli.cli import app

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"
JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
FUZZ = settings(max_examples=40 if os.environ.get("HYPOTHESIS_PROFILE") != "fuzz-long" else 1000, deadline=None,
                database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
NON_FINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)

NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", " ", "abc", "1e308", "-1e308", "1e-320", "0", "-0", "1" + "0" * 400, "0x10", "1_000"]),
)
NAME = st.one_of(st.sampled_from(JOINTS), st.text("abcxyz_-j0123456789", min_size=0, max_size=8))


def run_plan(tmp: Path, args: list) -> None:
    """Plan with ``args`` into ``tmp/out`` and hold the run to the contract."""
    out = tmp / "out"
    before = set(os.listdir(tmp))
    result = CliRunner().invoke(app, ["plan", *[str(a) for a in args], "--solver", "quintic", "--no-plots", "-q",
                                      "--out", str(out)])
    status = result.exit_code
    assert status in (0, 1, 2, 3), (status, result.stderr[-2000:])
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.stderr + result.stdout
    assert set(os.listdir(tmp)) - before <= {"out"}, "a file appeared outside the output folder"
    if status in (2, 3):
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("minjerk: error: "), result.stderr[-2000:]
        assert len(lines[0]) <= len("minjerk: error: ") + 300 and "internal error" not in lines[0], lines[0]
        assert "\x1b" not in lines[0]
        assert not out.exists(), "an error run wrote output"
        return
    for path in out.rglob("*"):
        if path.suffix in (".csv", ".json", ".yaml"):
            assert not NON_FINITE.search(path.read_text(encoding="utf-8")), path


# ---------------------------------------------------------------------------
# URDF


@st.composite
def urdf_joint(draw) -> str:
    name = draw(NAME)
    kind = draw(st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "hinge", ""]))
    attrs = {key: draw(NUMBER_TEXT) for key in draw(st.sets(st.sampled_from(["lower", "upper", "velocity", "effort"])))}
    limit = "<limit " + " ".join(f'{k}="{v}"' for k, v in attrs.items()) + "/>"
    limits = draw(st.sampled_from(["", limit, limit + limit]))
    return f'<joint name="{name}" type="{kind}">{limits}</joint>'


@st.composite
def urdf_text(draw) -> str:
    valid = [f'<joint name="{j}" type="revolute"><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>'
             for j in JOINTS]
    joints = draw(st.lists(urdf_joint(), max_size=6))
    body = "".join(draw(st.permutations(valid[: draw(st.integers(0, 6))] + joints)))
    return draw(st.sampled_from([
        f'<robot name="r">{body}</robot>',
        f'<?xml version="1.0"?><robot name="r">{body}</robot>',
        f"<robot>{body}",  # unterminated
        f'<!DOCTYPE r [<!ENTITY e "x">]><robot>{body}</robot>',
        f'<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="a"/>{body}</robot>',
        f"<model>{body}</model>",
    ]))


@FUZZ
@given(text=urdf_text())
def test_fuzz_urdf(text):
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        (tmp / "robot.urdf").write_text(text, encoding="utf-8")
        run_plan(tmp, [PUMA, "--urdf", tmp / "robot.urdf"])


# ---------------------------------------------------------------------------
# MoveIt joint_limits.yaml

MOVEIT_VALUE = st.one_of(st.booleans(), st.none(), st.floats(allow_nan=True, allow_infinity=True),
                         st.integers(-10**30, 10**30), st.text(max_size=6))
MOVEIT_KEY = st.sampled_from(["has_position_limits", "min_position", "max_position", "has_velocity_limits",
                              "max_velocity", "has_acceleration_limits", "max_acceleration", "has_jerk_limits",
                              "max_jerk", "has_effort_limits", "max_effort", "bogus"])


@FUZZ
@given(table=st.dictionaries(st.one_of(NAME, st.none(), st.integers()),
                             st.one_of(st.none(), st.dictionaries(MOVEIT_KEY, MOVEIT_VALUE, max_size=6),
                                       st.integers()), max_size=7),
       top=st.sampled_from(["joint_limits", "limits", None]))
def test_fuzz_moveit(table, top):
    doc = {top: table} if top else table
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        (tmp / "joint_limits.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
        run_plan(tmp, [PUMA, "--joint-limits", tmp / "joint_limits.yaml"])


# ---------------------------------------------------------------------------
# ROS JointTrajectory


@st.composite
def trajectory_doc(draw) -> dict:
    names = draw(st.lists(NAME, min_size=0, max_size=3))
    width = len(names)
    times = sorted(draw(st.lists(st.floats(0, 5), min_size=2, max_size=5, unique=True)))
    if draw(st.booleans()):
        times[0] = 0.0
    points = []
    for t in times:
        point = {"positions": draw(st.lists(st.floats(-10, 10), min_size=width, max_size=width)),
                 "time_from_start": {"sec": int(t), "nanosec": int(round((t - int(t)) * 1e9)) % 10**9}}
        for key in draw(st.sets(st.sampled_from(["velocities", "accelerations", "effort", "extra"]))):
            point[key] = draw(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=width + 1))
        if draw(st.integers(0, 9)) == 0:
            point["time_from_start"] = draw(st.sampled_from([{"secs": 1, "nsecs": 5}, {"sec": -1}, {"sec": 1.5},
                                                             {"nanosec": 2 * 10**9}, "1.0", None]))
        points.append(point)
    return {"joint_names": names, "points": points}


@FUZZ
@given(doc=trajectory_doc(), h=st.sampled_from(["0.01", "0.001", "0.5"]), trailer=st.sampled_from(["", "---\n"]))
def test_fuzz_joint_trajectory(doc, h, trailer):
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        path = tmp / "traj.yaml"
        path.write_text(yaml.safe_dump(doc) + trailer, encoding="utf-8")
        run_plan(tmp, [path, "--sample-period", h])


def test_the_strategies_reach_both_outcomes():
    """A valid description plans (exit 0) and a broken one is refused (exit 2): the checks above see both."""
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        good = "".join(f'<joint name="{j}" type="revolute"><limit lower="-3" upper="3" velocity="2"/></joint>'
                       for j in JOINTS)
        (tmp / "robot.urdf").write_text(f'<robot name="r">{good}</robot>', encoding="utf-8")
        ok = CliRunner().invoke(app, ["plan", str(PUMA), "--urdf", str(tmp / "robot.urdf"), "--limits", "report-only",
                                      "--no-plots", "-q", "--out", str(tmp / "o1")])
        assert ok.exit_code in (0, 1) and (tmp / "o1" / "report.json").is_file()
        (tmp / "bad.urdf").write_text('<robot><joint name="j1" type="revolute"><limit velocity="x"/></joint></robot>',
                                      encoding="utf-8")
        bad = CliRunner().invoke(app, ["plan", str(PUMA), "--urdf", str(tmp / "bad.urdf"), "--out", str(tmp / "o2")])
        assert bad.exit_code == 2 and "limit.velocity" in bad.stderr and not (tmp / "o2").exists()
