"""The command line's reliability contract, 3: readers.

The contract (``docs/reliability.md`` lists every guarantee with the test that holds it):

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

The shared helpers (the CLI in a child process or in-process, the one-line check,
snapshots, leftovers, complete sets) are in ``hardening_helpers.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import PUMA
from hardening_helpers import _env, assert_one_error, invoke, run, write


def closed_stdin() -> None:
    os.close(0)


@pytest.mark.slow
@pytest.mark.parametrize("command", ["check", "report", "resample"])
def test_trajectory_readers_refuse_bad_bytes_and_missing_input(tmp_path, traj_csv, command):
    extra = {"check": ["--knots", PUMA, "--max-knot-error", "1"], "report": ["--knots", PUMA],
             "resample": ["--period", "0.25", "--out", tmp_path / "r.csv"]}[command]
    bad = traj_csv.read_bytes().replace(b"\n1.0,", b"\n1.0\xff,", 1)
    bad_csv = write(tmp_path / "bad.csv", bad)
    assert_one_error(run([command, bad_csv, *extra], tmp_path), 2, r"bad\.csv: line \d+: not UTF-8: byte 0xff")
    p = subprocess.run([sys.executable, "-m", "minjerk_cli", command, "-", *map(str, extra)], input=bad,
                       capture_output=True, cwd=tmp_path, timeout=60, env=_env())
    result = subprocess.CompletedProcess(p.args, p.returncode, p.stdout.decode(), p.stderr.decode())
    assert_one_error(result, 2, r"<stdin>: line \d+: not UTF-8: byte 0xff")
    assert_one_error(run([command, "-", *extra], tmp_path, stdin=subprocess.DEVNULL), 2,
                     r"<stdin>: standard input is empty")
    assert_one_error(run([command, "-", *extra], tmp_path, input=" \n\n"), 2, r"<stdin>: standard input is empty")
    assert_one_error(run([command, "-", *extra], tmp_path, preexec_fn=closed_stdin), 2,
                     r"<stdin>: cannot read standard input \(closed\?\)")
    assert not (tmp_path / "r.csv").exists()


def test_a_headerless_csv_knot_table_is_refused(tmp_path):
    knots = write(tmp_path / "k.csv", "0,0\n1,1\n2,0\n")
    assert_one_error(invoke(["plan", knots, "--sample-period", "0.1", "--duration", "2", "--out", tmp_path / "o"]), 2,
                     r"k\.csv: header: no header row: the first line is numbers")
    assert not (tmp_path / "o").exists()


def _traj_with(header: list[str]) -> str:
    lines = [",".join(header)]
    for t in np.arange(21) * 0.1:
        lines.append(",".join([repr(float(round(t, 12)))] + ["0.0"] * (len(header) - 1)))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("header, pattern", [
    (["time", " a ", "b"], r"column 2 name ' a ' has leading or trailing whitespace"),
    (["time", "a\x1b[31m", "b"], r"column 2 name 'a\\x1b\[31m' contains the control character U\+001B"),
    (["time", "a", "a_velocity"], r"no column for joint 'b'"),
    (["time", "a", "a"], r"duplicate column name 'a'"),
], ids=["spaces", "escape", "derivative-collision", "duplicate"])
def test_bad_trajectory_column_names_are_input_errors_not_check_failures(tmp_path, header, pattern):
    knots = write(tmp_path / "k.yaml", "joints: [a, b]\nsample_period: 0.1\nduration: 2.0\nknots: [[0, 0], [0, 0]]\n")
    traj = write(tmp_path / "t.csv", _traj_with(header))
    assert_one_error(invoke(["check", traj, "--knots", knots, "--max-knot-error", "1"]), 2, pattern)


@pytest.mark.parametrize("joints, pattern", [
    ("[' a ', b]", r"joint name ' a ' has leading or trailing white space"),
    ('["a\\e[31m", b]', r"joint name 'a\\x1b\[31m' contains a control character"),
    ("[a, a_velocity]", r"joint name 'a_velocity' is the derivative column of joint 'a'"),
], ids=["spaces", "escape", "derivative-collision"])
def test_bad_knot_joint_names_are_refused(tmp_path, joints, pattern):
    knots = write(tmp_path / "k.yaml", f"joints: {joints}\nsample_period: 0.1\nduration: 2.0\nknots: [[0,0],[1,1]]\n")
    assert_one_error(invoke(["plan", knots, "--out", tmp_path / "o"]), 2, pattern)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("header, pattern", [
    ("time,a\x1b[31m,b", r"joint name 'a\\x1b\[31m' contains a control character"),
    ("time,a\x07,b", r"joint name 'a\\x07' contains a control character"),
    ("time,a,a_velocity", r"joint name 'a_velocity' is the derivative column of joint 'a'"),
], ids=["escape", "bell", "derivative-collision"])
def test_bad_csv_knot_headers_are_refused(tmp_path, header, pattern):
    knots = write(tmp_path / "k.csv", f"{header}\n0,0,0\n2,1,1\n")
    assert_one_error(invoke(["plan", knots, "--sample-period", "0.1", "--out", tmp_path / "o"]), 2, pattern)
    assert not (tmp_path / "o").exists()


def test_csv_knot_header_cells_are_stripped_so_no_space_reaches_an_output(tmp_path):
    # "time, a, b" is ordinary CSV; the names are the stripped cells (a trajectory CSV refuses them instead)
    knots = write(tmp_path / "k.csv", "time, a ,b\n0,0,0\n2,1,1\n")
    r = invoke(["plan", knots, "--sample-period", "0.1", "--out", "-", "-q"])
    assert r.exit_code == 0, r.stderr
    assert r.stdout.splitlines()[0] == "time,a,b"
