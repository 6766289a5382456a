"""The command line: bad input is refused cleanly, good input writes the documented outputs.

Every bad input must give exit status 2, exactly one line on stderr
(``minjerk: error: FILE: FIELD: what was expected``), no traceback, and no
output folder.  Most cases run in-process through Typer's CliRunner (fast);
the ones where the real process matters (streams, imports, entry points) run
``python -m minjerk_cli`` in a subprocess.
"""

from __future__ import annotations

import csv
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import PUMA, ROOT
from typer.testing import CliRunner

from minjerk_cli.cli import app
from minjerk_cli.io.config import defaults

JOINTS6 = [f"j{i}" for i in range(1, 7)]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------
# helpers


def invoke(args) -> object:
    """Run the CLI in-process; stdout and stderr are kept apart."""
    return CliRunner().invoke(app, [str(a) for a in args])


def assert_input_error(result, pattern: str, out: Path, status: int = 2) -> str:
    """Exit ``status`` (2), one ``minjerk: error:`` line matching ``pattern``, no traceback, nothing written.

    Works for a CliRunner result and a CompletedProcess.
    """
    code = getattr(result, "exit_code", None)
    if code is None:
        code = result.returncode
    stderr, stdout = result.stderr, result.stdout
    assert code == status, f"exit {code}\nstdout: {stdout}\nstderr: {stderr}"
    if hasattr(result, "exception"):  # CliRunner: only the clean exit, never an escaped exception
        assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in stderr and "Traceback" not in stdout
    lines = stderr.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{stderr}"
    assert lines[0].startswith("minjerk: error: "), lines[0]
    assert re.search(pattern, lines[0]), f"{pattern!r} not found in\n{lines[0]}"
    assert stdout == ""
    assert not out.exists(), f"{out} was created for a refused input"
    return lines[0]


def knot_text(joints="[a, b]", sample_period="0.1", timing="duration: 2.0",
              knots=("[0, 0]", "[10, 20]", "[5, 5]"), extra=()) -> str:
    """A YAML knot table; ``None`` leaves a field out."""
    lines = ["name: test table", "units: deg"]
    if joints is not None:
        lines.append(f"joints: {joints}")
    if sample_period is not None:
        lines.append(f"sample_period: {sample_period}")
    if timing:
        lines.append(timing)
    if knots is not None:
        lines.append("knots:")
        lines += [f"  - {row}" for row in knots]
    lines += list(extra)
    return "\n".join(lines) + "\n"


def read_csv(path_or_text) -> tuple[list[str], np.ndarray]:
    text = path_or_text.read_text() if isinstance(path_or_text, Path) else path_or_text
    head = text.splitlines()[0].split(",")
    return head, np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)


# ---------------------------------------------------------------------------
# bad knot tables


def test_the_baseline_table_plans(write_file, tmp_path):
    """The table every bad case below is derived from is itself fine."""
    path = write_file("k.yaml", knot_text())
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    head, data = read_csv(out / "trajectory.csv")
    assert head == ["time", "a", "b"]
    assert data.shape == (21, 3)
    np.testing.assert_allclose(data[[0, 10, 20], 1:], [[0, 0], [10, 20], [5, 5]], atol=1e-9)


BAD_TABLES = {
    "ragged_short_row": (
        dict(knots=("[0, 0]", "[10]", "[5, 5]")),
        r"knots\[1\]: has 1 values but the table has 2 joints; every row needs one value per joint"),
    "ragged_long_row": (
        dict(knots=("[0, 0]", "[10, 20, 30]", "[5, 5]")),
        r"knots\[1\]: has 3 values but the table has 2 joints"),
    "row_not_a_list": (
        dict(knots=("[0, 0]", "7", "[5, 5]")),
        r"knots\[1\]: expected a list of 2 numbers, got 7"),
    "non_numeric_value": (
        dict(knots=("[0, 0]", "[10, abc]", "[5, 5]")),
        r"knots\[1\]\[1\]: expected a number, got 'abc'"),
    "null_value": (
        dict(knots=("[0, 0]", "[10, null]", "[5, 5]")),
        r"knots\[1\]\[1\]: expected a number, got None"),
    "nan_value": (
        dict(knots=("[0, 0]", "[.nan, 20]", "[5, 5]")),
        r"knots\[1\]\[0\]: expected a finite number, got nan"),
    "infinite_value": (
        dict(knots=("[0, 0]", "[10, 20]", "[5, .inf]")),
        r"knots\[2\]\[1\]: expected a finite number, got inf"),
    "negative_infinite_value": (
        dict(knots=("[0, 0]", "[10, -.inf]", "[5, 5]")),
        r"knots\[1\]\[1\]: expected a finite number, got -inf"),
    "huge_integer_value": (
        dict(knots=("[0, 0]", "[10, 1" + "0" * 400 + "]", "[5, 5]")),
        # a 401-digit value is elided in the middle: an error line stays short
        r"knots\[1\]\[1\]: expected a finite number, got 10{10,}…0{10,}$"),
    "one_knot": (
        dict(knots=("[0, 0]",)),
        r"knots: needs at least 2 knots \(start and end\), got 1"),
    "no_knots_field": (
        dict(knots=None),
        r"knots: expected a list of rows \(one per knot\), got None"),
    "empty_joint_list": (
        dict(joints="[]"),
        r"joints: expected a non-empty list of joint names, got \[\]"),
    "no_joints_field": (
        dict(joints=None),
        r"joints: expected a non-empty list of joint names, got None"),
    "duplicate_joint": (
        dict(joints="[a, a]"),
        r"joints: joint name 'a' appears more than once"),
    "more_joint_names_than_columns": (
        dict(joints="[a, b, c]"),
        r"knots\[0\]: has 2 values but the table has 3 joints"),
    "fewer_joint_names_than_columns": (
        dict(joints="[a]"),
        r"knots\[0\]: has 2 values but the table has 1 joints"),
    "zero_sample_period": (
        dict(sample_period="0"),
        r"sample_period: must be positive, got 0$"),
    "negative_sample_period": (
        dict(sample_period="-0.1"),
        r"sample_period: must be positive, got -0\.1$"),
    "nan_sample_period": (
        dict(sample_period=".nan"),
        r"sample_period: expected a finite number, got nan$"),
    "infinite_sample_period": (
        dict(sample_period=".inf"),
        r"sample_period: expected a finite number, got inf$"),
    "text_sample_period": (
        dict(sample_period="fast"),
        r"sample_period: expected a number, got 'fast'$"),
    "missing_sample_period": (
        dict(sample_period=None),
        r"sample_period: missing: give the controller period h in seconds"),
    "sample_period_too_fine_for_an_index": (
        dict(sample_period="1.0e-18", timing="duration: 100.0"),
        r"sample_period: h = 1e-18 s gives 1e\+20 samples over T = 100 s, more than .*; "
        r"use a larger sample_period"),
    "denormal_sample_period": (
        dict(sample_period="1.0e-320", timing="times: [0, 50.0, 100.0]"),
        r"sample_period: h = \S+ s gives inf samples .*use a larger sample_period"),
    "zero_duration": (
        dict(timing="duration: 0"),
        r"duration: must be positive, got 0$"),
    "negative_duration": (
        dict(timing="duration: -2.0"),
        r"duration: must be positive, got -2\.0$"),
    "infinite_duration": (
        dict(timing="duration: .inf"),
        r"duration: expected a finite number, got inf$"),
    "no_duration_or_times": (
        dict(timing=""),
        r"duration: missing: give the duration T in seconds \(knots equally spaced\) or explicit times"),
    "duration_and_times": (
        dict(timing="duration: 2.0\ntimes: [0, 1.0, 2.0]"),
        r"duration: give either duration \(equal spacing\) or times, not both"),
    "knots_closer_than_three_samples": (
        dict(timing="times: [0, 1.0, 1.2, 2.0]", knots=("[0, 0]", "[10, 20]", "[5, 5]", "[1, 1]")),
        r"times: knots 2 and 3 \(t = 1 s and 1\.2 s\) are 2 sample\(s\) apart at h = 0\.1 s; "
        r"knots must be at least 3 samples \(0\.3 s\) apart"),
    "equal_spacing_closer_than_three_samples": (
        dict(timing="duration: 0.4"),
        r"duration: knots 1 and 2 \(t = 0 s and 0\.2 s\) are 2 sample\(s\) apart at h = 0\.1 s; "
        r"knots must be at least 3 samples"),
    "two_knots_closer_than_five_samples": (
        dict(timing="duration: 0.4", knots=("[0, 0]", "[10, 20]")),
        r"duration: a two-knot table needs at least 5 samples between its knots .*got 4 at h = 0\.1 s; "
        r"use a duration of at least 0\.5 s"),
    "times_not_increasing": (
        dict(timing="times: [0, 1.0, 0.8, 2.0]", knots=("[0, 0]", "[10, 20]", "[5, 5]", "[1, 1]")),
        r"times\[2\]: knot times must increase: knot 3 at t = 0\.8 s is not after knot 2 at t = 1 s"),
    "times_repeated": (
        dict(timing="times: [0, 1.0, 1.0]"),
        r"times\[2\]: knot times must increase: knot 3 at t = 1 s is not after knot 2 at t = 1 s"),
    "times_not_starting_at_zero": (
        dict(timing="times: [0.5, 1.0, 2.0]"),
        r"times\[0\]: the first knot must be at t = 0, got 0\.5"),
    "times_count_mismatch": (
        dict(timing="times: [0, 2.0]"),
        r"times: has 2 entries but there are 3 knots"),
    "times_non_numeric": (
        dict(timing="times: [0, soon, 2.0]"),
        r"times\[1\]: expected a number, got 'soon'"),
    "times_off_the_grid": (
        dict(timing="times: [0, 1.55, 2.0]"),
        r"times\[1\]: knot 2 at t = 1\.55 s is not on the h = 0\.1 s grid \(nearest samples 1\.5, 1\.6\); the "
        r"exact method needs knots on it \(snap_times moves them; quintic, trig, torque-change take any time\) "
        r"\(option --snap-times\)$"),
    "unknown_top_level_key": (
        dict(extra=("colour: red",)),
        r"colour: unknown field; known fields: name, description, units, joints, sample_period, "
        r"duration, times, knots"),
}


@pytest.mark.parametrize("case", list(BAD_TABLES), ids=list(BAD_TABLES))
def test_bad_knot_table(case, write_file, tmp_path):
    overrides, pattern = BAD_TABLES[case]
    path = write_file("k.yaml", knot_text(**overrides))
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--no-plots", "--out", out])
    assert_input_error(r, rf"^minjerk: error: {re.escape(str(path))}: {pattern}", out)


def test_not_a_mapping(write_file, tmp_path):
    path = write_file("k.yaml", "- [0, 0]\n- [1, 1]\n")
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--out", out])
    assert_input_error(r, rf"{re.escape(str(path))}: expected a mapping with keys joints, sample_period", out)


def test_unknown_knot_file_type(write_file, tmp_path):
    path = write_file("k.txt", knot_text())
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--out", out])
    assert_input_error(r, rf"{re.escape(str(path))}: unknown knot file type '\.txt'; use \.yaml, \.yml or \.csv", out)


# ---------------------------------------------------------------------------
# the real process: missing file, invalid YAML, oversize problem, unknown solver


@pytest.mark.slow
def test_missing_file_subprocess(minjerk, tmp_path):
    out = tmp_path / "out"
    r = minjerk(["plan", "no_such_knots.yaml", "--out", out], cwd=tmp_path)
    assert_input_error(r, r"^minjerk: error: no_such_knots\.yaml: file not found$", out)


@pytest.mark.slow
def test_invalid_yaml_subprocess(minjerk, write_file, tmp_path):
    write_file("broken.yaml", "joints: [a, b\nknots: : :\n")
    out = tmp_path / "out"
    r = minjerk(["plan", "broken.yaml", "--solver", "exact", "--out", out], cwd=tmp_path)
    assert_input_error(r, r"^minjerk: error: broken\.yaml: invalid YAML: line 2, column \d+: (did not find )?expected ',' or ']'", out)


def test_invalid_yaml_control_character(write_file, tmp_path):
    path = write_file("k.yaml", "joints: [a]\x07\n")
    out = tmp_path / "out"
    r = invoke(["plan", path, "--out", out])
    assert_input_error(r, rf"{re.escape(str(path))}: invalid YAML: line \d+, column \d+: unacceptable character '\\x07'", out)


@pytest.mark.slow
def test_problem_too_large_for_memory_is_refused_before_allocating(minjerk, write_file, tmp_path):
    write_file("huge.yaml", knot_text(sample_period="1.0e-9", timing="duration: 1000.0"))
    out = tmp_path / "out"
    r = minjerk(["plan", "huge.yaml", "--solver", "exact", "--no-plots", "--out", out], cwd=tmp_path)
    # a refusal after allocating 10^12 x 2 samples could not have happened (the time: bench/bench_refusals.py)
    assert_input_error(
        r,
        r"^minjerk: error: huge\.yaml: sample_period: h = 1e-09 s gives 1,000,000,000,001 samples x 2 joints, "
        r"about [\d.]+ GiB of working memory, but this process can use [\d.]+ GiB; use h >= [\d.e+-]+ s",
        out, status=3,
    )


def test_problem_too_large_uses_the_machines_memory(monkeypatch, tmp_path):
    """The estimate compares with the memory available; a small machine refuses a fine grid of PUMA."""
    from minjerk_cli.api import planner as api

    monkeypatch.setattr(api, "available_memory", lambda: 1 << 30)
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", "--sample-period", "1e-5", "--no-plots", "--out", out])
    line = assert_input_error(
        r, r"sample_period: h = 1e-05 s gives 3,500,001 samples x 6 joints, about 1\.6 GiB of working memory, "
           r"but this process can use 1\.0 GiB; use h >= ([\d.e+-]+) s", out, status=3)
    suggested = float(re.search(r"use h >= ([\d.e+-]+) s", line).group(1))
    assert suggested > 1e-5


@pytest.mark.slow
def test_unknown_solver_subprocess(minjerk, tmp_path):
    out = tmp_path / "out"
    r = minjerk(["plan", PUMA, "--solver", "bogus", "--out", out], cwd=tmp_path)
    assert_input_error(r, r"^minjerk: error: method: unknown method 'bogus'; available: quintic, exact, network", out)


# ---------------------------------------------------------------------------
# T/((L-1)h) must be a whole number; the message suggests an h that works


@pytest.mark.parametrize("timing, knots, expect_m", [
    ("duration: 2.05", ("[0, 0]", "[10, 20]", "[5, 5]"), {10, 11}),
    ("duration: 0.25", ("[0, 0]", "[10, 20]", "[5, 5]"), {3}),  # M = 1 or 2 would break the 3-sample rule
    ("duration: 0.45", ("[0, 0]", "[10, 20]"), {5}),  # a two-knot table needs M >= 5
], ids=["M10.25", "M1.25", "two-knot-M4.5"])
def test_duration_off_the_grid_suggests_durations_at_this_h(timing, knots, expect_m, write_file, tmp_path):
    """The controller period is fixed: the hint is a duration that works at this h, not another h."""
    path = write_file("k.yaml", knot_text(timing=timing, knots=knots))
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--no-plots", "--out", out])
    line = assert_input_error(
        r, rf"{re.escape(str(path))}: duration: T/\(\(L-1\)h\) = .* samples per knot interval is not a whole "
           r"number; at h = 0\.1 s use a duration of ", out)
    suggestions = re.findall(r"([\d.e+-]+) s \(M = (\d+)\)", line)
    assert {int(m) for _, m in suggestions} == expect_m
    for t, m in suggestions:
        ok = tmp_path / f"ok_{m}"
        r = invoke(["plan", path, "--solver", "exact", "--no-plots", "-q", "--duration", t, "--out", ok])
        assert r.exit_code == 0, f"suggested duration {t} fails: {r.stderr}"
        _, data = read_csv(ok / "trajectory.csv")
        assert data.shape[0] == (len(knots) - 1) * int(m) + 1


# ---------------------------------------------------------------------------
# command-line overrides of the table


@pytest.mark.parametrize("args, pattern", [
    (["--sample-period", "0"], r"sample_period \(override\): must be positive, got 0\.0 \(option --sample-period\)"),
    (["--sample-period", "-0.5"], r"sample_period \(override\): must be positive, got -0\.5 \(option --sample-period\)"),
    (["--sample-period", "nan"], r"sample_period \(override\): expected a finite number, got nan \(option --sample-period\)"),
    (["--sample-period", "inf"], r"sample_period \(override\): expected a finite number, got inf \(option --sample-period\)"),
    (["--duration", "-1"], r"duration \(override\): must be positive, got -1\.0 \(option --duration\)"),
    (["--duration", "36.1"], r"duration: T/\(\(L-1\)h\) = 36\.1/\(7\*0\.5\) = 10\.3143 samples per knot interval"),
], ids=["h0", "h-neg", "h-nan", "h-inf", "T-neg", "T-offgrid"])
def test_bad_override(args, pattern, tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", *args, "--out", out])
    assert_input_error(r, rf"{re.escape(str(PUMA))}: {pattern}", out)


def test_duration_override_refuses_explicit_times(tmp_path):
    """--duration sets T for equally spaced knots; it must not silently drop a file's explicit times."""
    path = ROOT / "sample_knots" / "unequal_spacing.yaml"
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--duration", "16", "--out", out])
    assert_input_error(r, rf"{re.escape(str(path))}: times: the file gives explicit knot times; drop the duration override", out)


# ---------------------------------------------------------------------------
# config errors on the command line


CONFIG_ERRORS = {
    "unknown_key_in_file": (
        "network:\n  stepp: 0.1\n", [],
        r"{cfg}: network\.stepp: unknown key; keys of network: integrator, step, constraint_weight"),
    "unknown_section_in_file": (
        "netwrk:\n  step: 0.1\n", [],
        r"{cfg}: netwrk: unknown section; known sections: exact, network, annealing, limits, torque_change, soft"),
    "bad_type_in_file": (
        "annealing:\n  restarts: many\n", [],
        r"{cfg}: annealing\.restarts: expected a number, got 'many'"),
    "section_not_a_mapping": (
        "network: 3\n", [],
        r"{cfg}: network: expected a mapping of keys, got 3"),
    "file_not_a_mapping": (
        "- network\n", [],
        r"{cfg}: expected a mapping of sections \(exact, network, annealing, limits, torque_change, soft\)"),
    "invalid_yaml_file": (
        "network: [\n", [],
        r"{cfg}: invalid YAML: line \d+, column \d+: "),
    "unknown_key_in_set": (
        None, ["--set", "network.stepp=1"],
        r"--set: network\.stepp: unknown key; keys of network: integrator, step,"),
    "unknown_section_in_set": (
        None, ["--set", "netwrk.step=1"],
        r"--set: netwrk: unknown section; known sections: exact, network, annealing, limits, torque_change, soft"),
    "set_without_value": (
        None, ["--set", "network.step"],
        r"--set 'network\.step': expected section\.key=value, e\.g\. network\.step=0\.001"),
    "set_float_not_a_number": (
        None, ["--set", "network.step=abc"],
        r"--set: network\.step: expected a number, got 'abc'"),
    "set_float_not_positive": (
        None, ["--set", "network.step=0"],
        r"--set: network\.step: must be positive, got 0"),
    "set_int_not_whole": (
        None, ["--set", "network.check_every=1.5"],
        r"--set: network\.check_every: expected a whole number, got 1\.5"),
    "set_int_below_minimum": (
        None, ["--set", "annealing.restarts=-1"],
        r"--set: annealing\.restarts: must be >= 0, got -1"),
    "set_bool_not_bool": (
        None, ["--set", "annealing.enabled=maybe"],
        r"--set: annealing\.enabled: expected true or false, got 'maybe'"),
    "set_choice_unknown": (
        None, ["--set", "network.init=foo"],
        r"--set: network\.init: unknown value 'foo'; expected one of trig, quintic, linear, zeros"),
    "set_weights_negative": (
        None, ["--set", "network.constraint_weight=[1, -2]"],
        r"--set: network\.constraint_weight: every weight must be positive"),
    "set_weights_text": (
        None, ["--set", "network.constraint_weight=[1, x]"],
        r"--set: network\.constraint_weight: expected a number, got 'x'"),
}


@pytest.mark.parametrize("case", list(CONFIG_ERRORS), ids=list(CONFIG_ERRORS))
def test_bad_config(case, write_file, tmp_path):
    text, args, pattern = CONFIG_ERRORS[case]
    cfg = None
    if text is not None:
        cfg = write_file("cfg.yaml", text)
        args = ["--config", cfg, *args]
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", *args, "--out", out])
    assert_input_error(r, "^minjerk: error: " + pattern.replace("{cfg}", re.escape(str(cfg))), out)


def test_missing_config_file(tmp_path):
    out = tmp_path / "out"
    cfg = tmp_path / "nope.yaml"
    r = invoke(["plan", PUMA, "--config", cfg, "--out", out])
    assert_input_error(r, rf"{re.escape(str(cfg))}: config file not found", out)


def test_config_with_control_character_is_one_line(write_file, tmp_path):
    cfg = write_file("cfg.yaml", "network:\n  step: 0.1\x07\n")
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--config", cfg, "--out", out])
    assert_input_error(r, rf"{re.escape(str(cfg))}: invalid YAML: line \d+, column \d+: unacceptable character '\\x07'", out)


# ---------------------------------------------------------------------------
# CSV knot tables


def test_csv_without_sample_period(write_file, tmp_path):
    path = write_file("k.csv", "a,b\n0,0\n10,20\n5,5\n")
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--duration", "2", "--out", out])
    assert_input_error(
        r, rf"{re.escape(str(path))}: sample_period: a CSV knot table carries no sample period; give one \(option --sample-period\)",
        out)


@pytest.mark.parametrize("text, args, pattern", [
    ("a,b\n0,0\n10,20\n5,5\n", ["--sample-period", "0.1"],
     r"duration: the table has no time column; give a duration \(option --duration\)"),
    ("time,a,b\n0,0,0\n1,10,20\n2,5,5\n", ["--sample-period", "0.1", "--duration", "2"],
     r"duration: the table has a time column; drop the duration override"),
    ("a,b\n0,0\n10\n5,5\n", ["--sample-period", "0.1", "--duration", "2"],
     r"line 3: has 1 values but the header has 2 columns"),
    ("a,b\n0,0\n10,abc\n5,5\n", ["--sample-period", "0.1", "--duration", "2"],
     r"line 3, column b: expected a number, got 'abc'"),
    ("a,b\n0,0\n10,nan\n5,5\n", ["--sample-period", "0.1", "--duration", "2"],
     r"line 3, column b: expected a finite number, got 'nan'"),
    ("a,b\n0,0\n", ["--sample-period", "0.1", "--duration", "2"],
     r"rows: needs at least 2 knots \(start and end\), got 1"),
    ("time\n0\n1\n", ["--sample-period", "0.1"],
     r"header: no joint columns"),
    ("a,,b\n0,0,0\n1,1,1\n", ["--sample-period", "0.1", "--duration", "2"],
     r"header: column 2 has no name"),
    ("time,a\n0,0\n1.05,1\n2,2\n", ["--sample-period", "0.1"],
     r"times\[1\]: knot 2 at t = 1\.05 s is not on the h = 0\.1 s grid \(nearest samples 1, 1\.1\); the exact "
     r"method needs knots on it"),
], ids=["no-duration", "time-and-duration", "ragged", "non-numeric", "nan", "one-row", "no-joints",
        "blank-header", "off-grid"])
def test_bad_csv(text, args, pattern, write_file, tmp_path):
    path = write_file("k.csv", text)
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", *args, "--out", out])
    assert_input_error(r, rf"^minjerk: error: {re.escape(str(path))}: {pattern}", out)


def test_csv_equally_spaced(write_file, tmp_path):
    path = write_file("k.csv", "shoulder, elbow\n0,0\n10,20\n5,5\n")
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--sample-period", "0.1", "--duration", "2",
                "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    head, data = read_csv(out / "trajectory.csv")
    assert head == ["time", "shoulder", "elbow"]
    assert data.shape == (21, 3)
    np.testing.assert_allclose(data[:, 0], np.arange(21) * 0.1, atol=1e-12)
    np.testing.assert_allclose(data[[0, 10, 20], 1:], [[0, 0], [10, 20], [5, 5]], atol=1e-9)
    report = json.loads((out / "report.json").read_text())
    assert [j["name"] for j in report["joints"]] == ["shoulder", "elbow"]
    assert report["knot_times"] == pytest.approx([0.0, 1.0, 2.0])


def test_csv_with_time_column(write_file, tmp_path):
    """Unequal explicit times from a time column (in any position), with a spreadsheet's BOM."""
    path = write_file("k.csv", "\ufeffa,Time,b\n0,0,0\n10,0.5,20\n5,1.6,5\n-5,2.0,0\n")
    out = tmp_path / "out"
    r = invoke(["plan", path, "--solver", "exact", "--sample-period", "0.1", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    head, data = read_csv(out / "trajectory.csv")
    assert head == ["time", "a", "b"]
    assert data.shape == (21, 3)
    np.testing.assert_allclose(data[[0, 5, 16, 20], 1:], [[0, 0], [10, 20], [5, 5], [-5, 0]], atol=1e-9)
    report = json.loads((out / "report.json").read_text())
    assert report["knot_times"] == pytest.approx([0.0, 0.5, 1.6, 2.0])


# ---------------------------------------------------------------------------
# outputs of a successful plan


@pytest.fixture(scope="module")
def exact_run(tmp_path_factory):
    """One real ``minjerk plan puma560.yaml --solver exact --out DIR`` with plots."""
    from conftest import run_minjerk

    cwd = tmp_path_factory.mktemp("exact")
    out = cwd / "result"
    proc = run_minjerk(["plan", PUMA, "--solver", "exact", "--out", out], cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return proc, out


@pytest.mark.slow
def test_exact_trajectory_csv(exact_run):
    _, out = exact_run
    head, data = read_csv(out / "trajectory.csv")
    assert head == ["time", *JOINTS6]
    assert data.shape == (71, 7)
    np.testing.assert_allclose(data[:, 0], np.arange(71) * 0.5, atol=1e-12)
    knots = np.array([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
                      [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
                      [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]], dtype=float)
    np.testing.assert_allclose(data[::10, 1:], knots, atol=1e-9)
    # rest at both ends (Eq. 20): three equal samples at each end
    np.testing.assert_array_equal(data[:3, 1:], np.tile(knots[0], (3, 1)))
    np.testing.assert_array_equal(data[-3:, 1:], np.tile(knots[-1], (3, 1)))


@pytest.mark.slow
def test_exact_report_json(exact_run):
    _, out = exact_run
    report = json.loads((out / "report.json").read_text())
    for key in ("solver", "units", "sample_period", "duration", "samples", "knots_file", "config", "joints",
                "solver_info"):
        assert key in report, key
    assert report["solver"] == "exact"
    assert report["units"] == "deg"
    assert report["sample_period"] == 0.5
    assert report["duration"] == 35.0
    assert report["samples"] == 71
    assert report["knots_file"] == str(PUMA)
    assert report["config"] == defaults()
    assert isinstance(report["solver_info"], dict)
    assert [j["name"] for j in report["joints"]] == JOINTS6
    for j in report["joints"]:
        for key in ("cost", "knot_error_rms", "knot_error_max"):
            assert isinstance(j[key], float) and np.isfinite(j[key]), (j["name"], key)
        assert j["cost"] > 0
        assert j["knot_error_max"] < 1e-9 and j["knot_error_rms"] <= j["knot_error_max"]
        assert set(j["endpoint"]) >= {"velocity", "acceleration", "jerk"}
        for key in ("velocity", "acceleration", "jerk"):
            start, end = j["endpoint"][key]  # [start, end]
            assert abs(start) < 1e-6 and abs(end) < 1e-6, (j["name"], key, start, end)
            assert j["peak"][key] > 0
    assert report["joints"][0]["cost"] == pytest.approx(137.0321488978, rel=1e-8)


@pytest.mark.slow
def test_exact_plots(exact_run):
    _, out = exact_run
    for name in [f"joint_{j}.png" for j in JOINTS6] + ["overview.png"]:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 1000, name
    assert not (out / "energy.png").exists()  # the exact solver has no network energy
    assert not list(out.glob(".*.tmp")), "a temporary file was left behind"


@pytest.mark.slow
def test_exact_table_on_stdout(exact_run):
    proc, out = exact_run
    assert "exact solver" in proc.stdout and "71 samples" in proc.stdout
    for j in JOINTS6:
        assert re.search(rf"^\s*{j}\s", proc.stdout, re.M), j
    # the discrete optimum zig-zags at h = 0.5 s: one warning line naming the joints and the quintic
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: warning: j1, j2, j3, j4, j5, j6: a controller"), lines
    assert "--solver quintic" in lines[0]


def test_derivatives_columns(tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", "--derivatives", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    head, data = read_csv(out / "trajectory.csv")
    expect = ["time", *JOINTS6] + [f"{j}_{d}" for d in ("velocity", "acceleration", "jerk") for j in JOINTS6]
    assert head == expect
    assert data.shape == (71, 25)
    velocity = data[:, 7:13]
    # the robot is at rest at both ends, and velocity is the slope of the positions
    np.testing.assert_allclose(velocity[[0, -1]], 0.0, atol=1e-9)
    slope = np.gradient(data[:, 1:7], 0.5, axis=0)
    assert np.max(np.abs(velocity[5:-5] - slope[5:-5])) < 0.05 * np.max(np.abs(velocity))
    assert list(out.glob("*.png")) == []


def test_no_plots_writes_no_png(tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", "--no-plots", "--out", out])
    assert r.exit_code == 0, r.stderr
    assert (out / "trajectory.csv").exists() and (out / "report.json").exists()
    assert sorted(p.name for p in out.rglob("*.png")) == []


@pytest.mark.slow
def test_out_dash_writes_only_csv_to_stdout(minjerk, exact_run, tmp_path):
    _, out = exact_run
    proc = minjerk(["plan", PUMA, "--solver", "exact", "--out", "-"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    head, data = read_csv(proc.stdout)
    ref_head, ref = read_csv(out / "trajectory.csv")
    assert head == ref_head
    np.testing.assert_array_equal(data, ref)
    assert proc.stdout == (out / "trajectory.csv").read_text()
    # the table goes to stderr, and nothing is written to disk
    assert "exact solver" in proc.stderr and "j1" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_config_and_set_reach_the_report(write_file, tmp_path):
    cfg = write_file("cfg.yaml", "network:\n  step: 0.001\nannealing:\n  restarts: 3\n")
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", "exact", "--config", cfg, "--set", "annealing.restarts=4",
                "--set", "exact.method=banded", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    config = json.loads((out / "report.json").read_text())["config"]
    expect = defaults()
    expect["network"]["step"] = 0.001
    expect["annealing"]["restarts"] = 4
    expect["exact"]["method"] = "banded"
    assert config == expect


# ---------------------------------------------------------------------------
# the network (default) solver and sweep


@pytest.mark.slow
def test_plan_network_solver(minjerk, tmp_path):
    out = tmp_path / "out"
    proc = minjerk(["plan", PUMA, "--solver", "network", "--out", out, "-q"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["solver"] == "network"
    assert report["solver_info"]["converged"] is True
    assert (out / "energy.png").read_bytes().startswith(PNG_MAGIC)
    assert (out / "overview.png").exists()
    for j in report["joints"]:
        assert j["knot_error_max"] < 1e-6


@pytest.mark.slow
def test_sweep_csv(minjerk, exact_run, tmp_path):
    _, exact_out = exact_run
    out = tmp_path / "out"
    proc = minjerk(["sweep", PUMA, "--set-range", "network.constraint_weight=0.2:1.4:0.4", "--joint", "j1",
                    "--format", "csv", "--out", out], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.reader(io.StringIO(proc.stdout)))  # stdout is the CSV alone
    assert rows[0] == ["value", "joint", "cost", "knot_error_rms", "knot_error_max", "converged"]
    body = rows[1:]
    assert len(body) == 4
    assert [float(r[0]) for r in body] == [0.2, 0.6, 1.0, 1.4]
    assert {r[1] for r in body} == {"j1"}
    assert {r[5] for r in body} == {"true"}
    exact_cost = json.loads((exact_out / "report.json").read_text())["joints"][0]["cost"]
    for r in body:
        assert float(r[2]) == pytest.approx(exact_cost, rel=1e-6)
        assert float(r[4]) < 1e-6
    assert (out / "sweep.csv").read_text() == proc.stdout
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["key"] == "network.constraint_weight"
    assert len(doc["rows"]) == 4
    assert (out / "sweep.png").read_bytes().startswith(PNG_MAGIC)


@pytest.mark.parametrize("args, pattern", [
    (["--set-range", "network.integrator=1:2:1"],
     r"--set-range network\.integrator: not a numeric key \(its default is 'rk4'\); only numbers can be swept"),
    (["--set-range", "annealing.enabled=0,1"],
     r"--set-range annealing\.enabled: not a numeric key"),
    (["--set-range", "network.stepp=1:2:1"],
     r"--set-range: network\.stepp: unknown key; keys of network:"),
    (["--set-range", "network.step=0.1:0.2"],
     r"--set-range 'network\.step=0\.1:0\.2': expected start:stop:step"),
    (["--set-range", "network.step=1:2:1", "--joint", "j9", "--solver", "exact"],
     r"joints: 'j9' is not a joint of .*puma560\.yaml; its joints are j1, j2, j3, j4, j5, j6 \(option --joint\)"),
    (["--set-range", "network.step=1:2:1", "--format", "xml"],
     r"--format 'xml': expected one of table, csv, json, markdown"),
], ids=["str-key", "bool-key", "unknown-key", "short-range", "unknown-joint", "bad-format"])
def test_sweep_bad_input(args, pattern, tmp_path):
    out = tmp_path / "out"
    r = invoke(["sweep", PUMA, *args, "--out", out])
    assert_input_error(r, "^minjerk: error: " + pattern, out)


@pytest.mark.slow
def test_sweep_non_numeric_key_subprocess(minjerk, tmp_path):
    out = tmp_path / "out"
    proc = minjerk(["sweep", PUMA, "--set-range", "network.integrator=rk4,stiff", "--out", out], cwd=tmp_path)
    assert_input_error(proc, r"^minjerk: error: --set-range network\.integrator: not a numeric key", out)


# ---------------------------------------------------------------------------
# help


def test_console_script_help(tmp_path):
    script = Path(sys.executable).with_name("minjerk")
    assert script.exists(), "the minjerk console script is not installed in this environment"
    proc = subprocess.run([str(script), "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "Usage: minjerk" in proc.stdout
    for command in ("plan", "sweep"):
        assert re.search(rf"^\W*{command}\b", proc.stdout, re.M), command


def test_module_help(minjerk, tmp_path):
    proc = minjerk(["--help"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Usage:" in proc.stdout and "plan" in proc.stdout


@pytest.mark.parametrize("command", ["plan", "sweep"])
def test_command_help(command):
    r = invoke([command, "--help"])
    assert r.exit_code == 0
    assert "--out" in r.stdout


@pytest.mark.parametrize("solver", ["quintic", "exact"])
def test_jerk_weight_is_refused_for_a_method_that_does_not_use_it(solver, tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--solver", solver, "--jerk-weight", "0.1", "--no-plots", "--out", out])
    assert_input_error(r, rf"--jerk-weight 0\.1: the weight of jerk in the torque-change objective; add --solver "
                          rf"torque-change \(the {solver} method does not use it\)", out)
