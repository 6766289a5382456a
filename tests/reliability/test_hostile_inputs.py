"""Inputs that are not what a planner expects: every one ends in one short line and exit 2 or 3.

Each case was once a hang, a raw exception or an "internal error"; each is made
at test time under ``tmp_path`` (named pipes, oversized fields, hostile
numbers) and driven through the real command line or the Python API.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.cli import app

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"
MESSAGE_LIMIT = 300


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def run(args, cwd, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "minjerk_cli", *[str(a) for a in args]], cwd=str(cwd),
                          capture_output=True, text=True, timeout=timeout)


def one_line(result, code: int, pattern: str) -> str:
    """Exit ``code`` and exactly one ``minjerk: error:`` line of at most 300 characters matching ``pattern``."""
    status = getattr(result, "exit_code", None)
    status = result.returncode if status is None else status
    assert status == code, result.stderr[-2000:]
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: error: "), result.stderr[-2000:]
    message = lines[0].removeprefix("minjerk: error: ")
    assert len(message) <= MESSAGE_LIMIT and "internal error" not in message and "Traceback" not in result.stderr
    assert re.search(pattern, message), message
    return message


def knot_file(tmp_path: Path, name: str = "k.yaml", **extra: str) -> Path:
    text = PUMA.read_text(encoding="utf-8") + "".join(f"{k}: {v}\n" for k, v in extra.items())
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------
# inputs that are not regular files: refused at once, never read


@pytest.mark.slow
@pytest.mark.parametrize("where", ["knot file", "--urdf", "urdf: in the knot file"])
def test_a_named_pipe_as_an_input_is_refused_within_seconds(tmp_path, where):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    args = {"knot file": ["plan", fifo],
            "--urdf": ["plan", PUMA, "--urdf", fifo],
            "urdf: in the knot file": ["plan", knot_file(tmp_path, urdf="pipe.yaml")]}[where]
    # a blocking open would hang until the timeout kills the child (TimeoutExpired fails the test)
    result = run([*args, "--out", tmp_path / "out", "-q"], tmp_path, timeout=30)
    one_line(result, 2, r"pipe\.yaml: is a named pipe, not a regular file")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_named_pipe_in_a_parallel_batch_fails_alone(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name in ("a", "b"):
        shutil.copy(PUMA, inputs / f"{name}.yaml")
    os.mkfifo(inputs / "c.yaml")
    # the pipe's member fails at once; a blocking open would hang the batch until the timeout
    result = run(["plan", inputs / "a.yaml", inputs / "b.yaml", inputs / "c.yaml", "--solver", "exact",
                  "--no-plots", "--jobs", "2", "--out", tmp_path / "out", "-q"], tmp_path, timeout=60)
    assert result.returncode == 1, result.stderr
    assert re.search(r"c\.yaml: is a named pipe, not a regular file", result.stderr), result.stderr
    for name in ("a", "b"):
        assert (tmp_path / "out" / name / "report.json").is_file()
    assert not (tmp_path / "out" / "c").exists()


def test_the_library_refuses_paths_that_are_not_paths(tmp_path):
    for bad in (12345, b"sample_knots/puma560.yaml", None):
        with pytest.raises(mj.InputError, match=r"expected the path of a knot file"):
            mj.load_knots(bad)
    fifo = tmp_path / "k.yaml"
    os.mkfifo(fifo)
    with pytest.raises(mj.InputError, match=r"is a named pipe, not a regular file"):
        mj.load_knots(fifo)


# ---------------------------------------------------------------------------
# the Python API raises only the project's errors, and allocates nothing large before refusing


@pytest.fixture(scope="module")
def traj():
    return mj.plan(mj.load_knots(PUMA))


@pytest.mark.parametrize("t", [1j, "soon", [[0.5, 1.0]], np.array([0.5, np.nan])], ids=["complex", "text", "2-d",
                                                                                         "nan"])
def test_evaluating_at_times_that_are_not_times(traj, t):
    with pytest.raises(mj.InputError, match=r"^t: expected finite"):
        traj(t)


def test_evaluating_at_more_times_than_memory_holds_is_refused_first(traj):
    with pytest.raises(mj.NumericalError, match=r"^t: 10,000,000,000 times need about .* GiB"):
        traj(np.broadcast_to(0.5, (10**10,)))


def test_a_batch_larger_than_memory_is_refused_before_it_is_checked():
    k = mj.Knots(times=[0, 1, 2], values=[[0, 1], [2, 3], [4, 5]], sample_period=0.1)
    with pytest.raises(mj.NumericalError, match=r"plan at most [\d,]+ tables at once"):
        mj.plan(k, "exact", values=np.broadcast_to(0.0, (10**9, 3, 2)))


@pytest.mark.parametrize("outdir", [42, "", None])
def test_write_refuses_what_is_not_a_folder_path(traj, outdir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(mj.InputError, match=r"^outdir: expected a folder path"):
        mj.write(traj, outdir, plots=False)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# values no plan can use: one line naming the input


def urdf_with(tmp_path: Path, joint: str) -> Path:
    path = tmp_path / "arm.urdf"
    path.write_text(f'<robot name="arm">{joint}</robot>', encoding="utf-8")
    return path


@pytest.mark.parametrize("joint, pattern", [
    ('<joint name="j1" type="revolute"><limit velocity="1' + "0" * 5000 + '" effort="1"/></joint>',
     r"arm\.urdf: joint j1: limit\.velocity: expected a finite number"),
    ('<joint name="j1" type="revolute"><limit effort="1" velocity="1"/></joint>',
     r"arm\.urdf: joint j1: limit: lower and upper are lower and upper missing \(the URDF default is 0\)"),
    ('<joint name="j1" type="revolute"><limit lower="-1e308" upper="1" velocity="1"/></joint>',
     r"arm\.urdf: joint j1: position limit -1e\+308 \(SI\) is beyond double precision"),
    ('<joint name="j1" type="revolute"><limit lower="-1" upper="1"/><limit lower="-2" upper="2"/></joint>',
     r"arm\.urdf: joint j1: has 2 <limit> elements"),
], ids=["5000 digits", "no range", "overflow", "two limits"])
def test_a_urdf_value_no_plan_can_use(tmp_path, joint, pattern):
    urdf = urdf_with(tmp_path, joint)
    one_line(invoke(["plan", PUMA, "--urdf", urdf, "--out", tmp_path / "o", "-q"]), 2, pattern)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("body, pattern", [
    ("joint_limits:\n  j1: {has_velocity_limits: true, max_velocity: 1" + "0" * 5000 + "}\n",
     r"joint_limits\.j1\.max_velocity: number '1000.*….*' \(5001 chars\) is too long"),
    ("joint_limits:\n  j1:\n", r"joint_limits\.j1: is empty"),
    ("joint_limits:\n  ~: {has_velocity_limits: true, max_velocity: 1}\n", r"None is not a joint name"),
], ids=["5000 digits", "null joint", "null name"])
def test_a_moveit_value_no_plan_can_use(tmp_path, body, pattern):
    path = tmp_path / "joint_limits.yaml"
    path.write_text(body, encoding="utf-8")
    one_line(invoke(["plan", PUMA, "--joint-limits", path, "--out", tmp_path / "o", "-q"]), 2, pattern)


@pytest.mark.parametrize("setting, pattern", [
    ("network.max_time=1e308", r"--set: network\.max_time: must be <= 1e\+12"),
    ("annealing.perturbation=1e308", r"--set: annealing\.perturbation: must be <= 1e\+06"),
    ("soft.knot_weight=1e308", r"--set: soft\.knot_weight: must be <= 1e\+12"),
])
def test_settings_beyond_what_a_run_can_hold(tmp_path, setting, pattern):
    one_line(invoke(["plan", PUMA, "--solver", "soft", "--set", setting, "--out", tmp_path / "o", "-q"]), 2, pattern)


def test_a_sweep_range_too_long_says_so(tmp_path):
    one_line(invoke(["sweep", PUMA, "--solver", "soft", "--set-range", "soft.knot_weight=0.001:1e9:0.001",
                     "--out", tmp_path / "o"]), 2, r"999999999999 values; at most 1000")


def test_a_joint_name_too_long_for_a_file_name(tmp_path):
    path = tmp_path / "k.yaml"
    path.write_text(PUMA.read_text(encoding="utf-8").replace("[j1, j2,", f"[{'j' * 300}, j2,"), encoding="utf-8")
    one_line(invoke(["plan", path, "--out", tmp_path / "o", "-q"]), 2, r"is 300 characters long; use at most 100")


def test_a_csv_cell_larger_than_the_csv_module_takes(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text('time,j1\n0,1\n0.5,"' + "x" * 200_000 + '"\n', encoding="utf-8")
    for command in (["check", path, "--knots", PUMA, "--max-knot-error", "1"], ["report", path, "--knots", PUMA],
                    ["resample", path, "--period", "0.1"]):
        one_line(invoke(command), 2, r"t\.csv: line 3: malformed CSV: field larger than field limit")


@pytest.mark.parametrize("limit", ["1e-300", "1e300"])
@pytest.mark.parametrize("timing", [["--fit-duration"], ["--retime", "time"]], ids=["fit", "retime"])
def test_limits_not_of_the_motions_scale(tmp_path, limit, timing):
    path = knot_file(tmp_path, limits=f"{{j1: {{velocity: {limit}}}, j2: {{jerk: {limit}}}}}")
    one_line(invoke(["plan", path, *timing, "--out", tmp_path / "o", "-q"]), 2,
             r"k\.yaml: limits: keeping them would take [\d.e+-]+ times the knots' duration; check the limits")
    assert not (tmp_path / "o").exists()


def test_every_error_is_short_whatever_it_quotes():
    err = mj.InputError("x" * 10_000)
    assert len(str(err)) <= MESSAGE_LIMIT and "…" in str(err)
    assert str(mj.InputError("a\nb\x1b[31m")) == "a\\nb\\x1b[31m"


@pytest.mark.parametrize("named", ["/etc/passwd", "../outside.urdf"])
def test_a_knot_file_cannot_quote_files_outside_its_folder(tmp_path, named):
    (tmp_path / "outside.urdf").write_text('<robot><joint name="j1" type="revolute"><limit lower="secret" '
                                           'upper="1"/></joint></robot>')
    inner = tmp_path / "inner"
    inner.mkdir()
    path = knot_file(inner, urdf=named)
    message = one_line(invoke(["plan", path, "--out", tmp_path / "o", "-q"]), 2,
                       r"k\.yaml: urdf: .* is not a usable urdf file \(it is outside the knot file's folder, so its "
                       r"contents are not quoted")
    assert "secret" not in message and "root:" not in message


def test_a_description_outside_the_knot_files_folder_is_read(tmp_path):
    shutil.copy(ROOT / "sample_knots" / "puma560.urdf", tmp_path / "robot.urdf")
    inner = tmp_path / "inner"
    inner.mkdir()
    path = knot_file(inner, urdf="../robot.urdf")
    assert mj.load_knots(path).limit_sources["j1"]["velocity"].endswith("robot.urdf")


def test_a_pipe_in_a_folder_batch_is_a_failed_member_not_skipped(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PUMA, inputs / "a.yaml")
    os.mkfifo(inputs / "b.yaml")
    result = run(["plan", inputs, "--solver", "exact", "--no-plots", "--out", tmp_path / "out", "-q"], tmp_path)
    assert result.returncode == 1 and "b.yaml: is a named pipe" in result.stderr
    assert (tmp_path / "out" / "a" / "report.json").is_file()
