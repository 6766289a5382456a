"""The command line's reliability contract, 7: smaller guarantees.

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
import re
import shutil
import subprocess
import sys
import textwrap

import pytest
from conftest import PUMA, ROOT
from hardening_helpers import (
    BASE_KNOTS,
    _env,
    _huge_knots,
    _patch_plan,
    _raise,
    assert_one_error,
    invoke,
    run,
    snapshot,
    status,
    write,
)


def test_error_lines_elide_huge_numbers(tmp_path):
    digits = "1" * 300
    knots = write(tmp_path / "k.yaml", BASE_KNOTS.replace("duration: 1.0", f"duration: {digits}"))
    line = assert_one_error(invoke(["plan", knots, "--out", tmp_path / "o"]), 2)
    assert digits not in line
    line = assert_one_error(invoke(["plan", PUMA, "--solver", "network", "--set", f"network.step={digits}",
                                    "--out", tmp_path / "o"]), 2)
    assert digits not in line
    line = assert_one_error(invoke(["plan", PUMA, "--set", f"network.integrator={'x' * 5000}",
                                    "--out", tmp_path / "o"]), 2)
    assert len(line) < 420
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [
    ["plan", PUMA], ["compare", PUMA, "--trig"], ["sweep", PUMA, "--set-range", "soft.knot_weight=1,2"],
    ["report", "T", "--knots", PUMA], ["resample", "T", "--period", "0.25"],
], ids=["plan", "compare", "sweep", "report", "resample"])
def test_an_empty_out_is_refused(tmp_path, traj_csv, command):
    args = [traj_csv if a == "T" else a for a in command]
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        before = snapshot(tmp_path)
        assert_one_error(invoke([*args, "--out", ""]), 2, r"--out '': an empty path")
        assert snapshot(tmp_path) == before
    finally:
        os.chdir(cwd)


def test_one_file_commands_never_overwrite_their_input(tmp_path, traj_csv):
    original = traj_csv.read_bytes()
    knots = tmp_path / "k.yaml"
    shutil.copy(PUMA, knots)
    for args in (["report", traj_csv, "--knots", knots, "--out", traj_csv],
                 ["report", traj_csv, "--knots", knots, "--out", tmp_path / "." / traj_csv.name],
                 ["report", traj_csv, "--knots", knots, "--out", knots],
                 ["resample", traj_csv, "--period", "0.25", "--out", traj_csv]):
        assert_one_error(invoke(args), 2, r"the output would overwrite the input")
    assert traj_csv.read_bytes() == original and knots.read_bytes() == PUMA.read_bytes()


ESCAPES = "name: \"red \\e[31mALERT\\e[0m \\a [bold]x[/bold]\"\nunits: \"deg\\e[2J\"\n" \
          "joints: [a, b]\nsample_period: 0.1\nduration: 2.0\nknots: [[0, 0], [1, 1]]\n"


@pytest.mark.parametrize("command", [
    ["compare", "K", "--trig", "--solver", "exact"],
    ["compare", "K", "--trig", "--solver", "exact", "--format", "markdown"],
    ["sweep", "K", "--solver", "soft", "--set-range", "soft.knot_weight=1,2", "--out", "s", "--no-plots"],
    ["report", "T", "--knots", "K"],
    ["plan", "K", "--out", "E", "--solver", "exact", "--no-plots"],
    ["plan", "K", "--out", "o", "--no-plots"],
], ids=["compare", "compare-markdown", "sweep", "report", "plan-error", "plan-table"])
def test_escape_sequences_from_a_knot_file_never_reach_the_terminal(tmp_path, command):
    knots = write(tmp_path / "k.yaml", ESCAPES)
    r = invoke(["plan", knots, "--out", "-", "-q"])
    traj = write(tmp_path / "t.csv", r.stdout)
    blocker = write(tmp_path / "E", "a file where a folder should be")
    args = [knots if a == "K" else traj if a == "T" else tmp_path / a if a in ("s", "o") else blocker if a == "E"
            else a for a in command]
    r = invoke(args)
    assert "\x1b" not in r.stdout + r.stderr and "\a" not in r.stdout + r.stderr, (r.stdout + r.stderr)[:400]
    assert status(r) in (0, 2)


def test_an_escape_sequence_in_a_file_name_is_shown_escaped(tmp_path):
    name = tmp_path / "red\x1b[31m.yaml"
    line = assert_one_error(invoke(["plan", name, "--out", tmp_path / "o"]), 2)
    assert "red\\x1b[31m.yaml" in line
    shutil.copy(PUMA, tmp_path / "a.yaml")
    write(name, "joints: [a]\n")
    r = invoke(["plan", tmp_path / "a.yaml", name, "--solver", "exact", "--no-plots", "--out", tmp_path / "b"])
    assert r.exit_code == 1 and "\x1b" not in r.stdout + r.stderr


@pytest.mark.slow
def test_os_errors_on_stdout_are_exit_3_naming_it(tmp_path):
    # a closed pipe (`minjerk plan --out - | head -1`) and a full disk behind a redirection
    proc = subprocess.Popen([sys.executable, "-m", "minjerk_cli", "plan", str(PUMA), "--solver", "exact",
                             "--sample-period", "0.005", "--out", "-", "-q"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_env())
    proc.stdout.readline()
    proc.stdout.close()
    stderr = proc.communicate(timeout=60)[1].decode()
    result = subprocess.CompletedProcess(proc.args, proc.returncode, "", stderr)
    assert_one_error(result, 3, r"^minjerk: error: <stdout>: cannot write: Broken pipe")
    if os.path.exists("/dev/full"):
        with open("/dev/full", "w") as full:
            r = run(["compare", PUMA, "--trig", "--solver", "exact", "--format", "csv"], tmp_path, stdout=full,
                    stderr=subprocess.PIPE, capture_output=False)
        assert_one_error(subprocess.CompletedProcess(r.args, r.returncode, "", r.stderr), 3,
                         r"<stdout>: cannot write: No space left on device")


def test_numerical_exit_3_messages_name_the_file(tmp_path):
    knots = _huge_knots(tmp_path, 1e-60)
    for args in (["plan", knots, "--solver", "exact", "--out", tmp_path / "o"],
                 ["plan", knots, "--solver", "trig", "--out", tmp_path / "o"],
                 ["compare", knots, "--trig", "--solver", "exact"],
                 ["sweep", knots, "--solver", "soft", "--set-range", "soft.knot_weight=1,2", "--out", tmp_path / "s"]):
        assert_one_error(invoke(args), 3, r"big\.yaml: ")
    assert not (tmp_path / "o").exists() and not (tmp_path / "s").exists()


@pytest.mark.parametrize("args", [["plan", "--bogus", "k.yaml"], ["plan"], ["resample", "t.csv", "--period", "abc"]],
                         ids=["unknown-option", "missing-argument", "bad-number"])
def test_usage_errors_are_one_line(tmp_path, args):
    assert_one_error(run(args, tmp_path), 2)


@pytest.mark.parametrize("module", ["typer", "minjerk_cli.cli.plan"])
def test_ctrl_c_while_the_cli_loads_is_one_line(tmp_path, module):
    """An interrupt during the imports (stood in for by an import that raises it) is exit 130, one line."""
    script = textwrap.dedent(f"""
        import sys
        class Interrupt:
            def find_spec(self, name, path=None, target=None):
                if name == {module!r}:
                    raise KeyboardInterrupt
        sys.meta_path.insert(0, Interrupt())
        sys.argv = ["minjerk", "--version"]
        from minjerk_cli._launch import main
        main()
    """)
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                       timeout=60, env=_env())
    assert r.returncode == 130 and r.stdout == "" and r.stderr == "minjerk: error: interrupted\n", r.stderr
    # the console script and `python -m` both start there
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["minjerk"] == "minjerk_cli._launch:main"
    r = subprocess.run([sys.executable, "-m", "minjerk_cli", "--version"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=60, env=_env())
    assert r.returncode == 0 and r.stdout.startswith("minjerk ")


def test_check_never_prints_non_finite_figures(tmp_path, traj_csv):
    lines = traj_csv.read_text().splitlines()
    scaled = [lines[0]] + [",".join(c if i == 0 else repr(float(c) * 1e300) for i, c in enumerate(line.split(",")))
                           for line in lines[1:]]
    huge = write(tmp_path / "huge.csv", "\n".join(scaled) + "\n")
    r = invoke(["check", huge, "--knots", PUMA, "--max-cost", "1"])
    if r.exit_code == 3:
        assert_one_error(r, 3, r"huge\.csv")
    else:
        assert not re.search(r"\b(inf|nan)\b", r.stdout + r.stderr), r.stdout


def test_a_bug_is_one_line_unless_the_traceback_is_asked_for(tmp_path, monkeypatch):
    _patch_plan(monkeypatch, _raise(TypeError("a bug")))
    monkeypatch.delenv("MINJERK_TRACEBACK", raising=False)
    assert_one_error(invoke(["plan", PUMA, "--out", tmp_path / "o"]), 3,
                     r"puma560\.yaml: internal error: TypeError: a bug \(MINJERK_TRACEBACK=1 shows where\)$")
    monkeypatch.setenv("MINJERK_TRACEBACK", "1")
    r = invoke(["plan", PUMA, "--out", tmp_path / "o"])
    assert isinstance(r.exception, TypeError)
    assert not (tmp_path / "o").exists()
