"""The command line's reliability contract, end to end through the real CLI.

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

``docs/reliability.md`` lists every guarantee with the test here that holds it.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS
from typer.testing import CliRunner

import minjerk_cli as mj
import minjerk_cli.api.compare
import minjerk_cli.api.sweep
import minjerk_cli.batch
import minjerk_cli.cli.report
from minjerk_cli.cli import app

PICK = SAMPLE_KNOTS / "pick_place_limits.yaml"
REST = SAMPLE_KNOTS / "rest_to_rest.yaml"

#: A 342-byte "billion laughs": nine levels of nine aliases, 9**9 strings once expanded.
BOMB = "\n".join(['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
                 + [f"{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]" for p, c in zip("abcdefgh", "bcdefghi", strict=True)]) + "\n"
#: The same bomb as one flow-style line, for a ``--set`` value.
BOMB_FLOW = "[" + ", ".join(["&a [lol,lol,lol,lol,lol,lol,lol,lol,lol]"]
                            + [f"&{c} [" + ",".join([f"*{p}"] * 9) + "]"
                               for p, c in zip("abcdefgh", "bcdefghi", strict=True)]) + "]"
#: Files a run must never create, leave behind or name: staging folders, temporaries, locks.
LEFTOVER = re.compile(r"\.staging-|\.tmp$|\.lock$")


def test_bomb_is_the_classic_342_bytes():
    assert len(BOMB.encode()) == 342


# ---------------------------------------------------------------------------
# helpers


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONUNBUFFERED"] = "1"
    env["COLUMNS"] = "132"
    return env


def run(args, cwd, *, timeout: float = 120.0, **kwargs) -> subprocess.CompletedProcess:
    """The real CLI in a child process (``python -m minjerk_cli``)."""
    kwargs.setdefault("capture_output", True)
    return subprocess.run([sys.executable, "-m", "minjerk_cli", *[str(a) for a in args]], cwd=str(cwd),
                          text=True, timeout=timeout, env=_env(), **kwargs)


def invoke(args, **kwargs):
    """The CLI in-process (fast); stdout and stderr kept apart."""
    return CliRunner().invoke(app, [str(a) for a in args], **kwargs)


def status(result) -> int:
    code = getattr(result, "exit_code", None)
    return result.returncode if code is None else code


def assert_one_error(result, code: int, pattern: str | None = None) -> str:
    """Exit ``code``, exactly one short ``minjerk: error:`` line on stderr, no traceback anywhere."""
    stderr, stdout = result.stderr, result.stdout
    assert status(result) == code, f"exit {status(result)}\nstdout: {stdout[-2000:]}\nstderr: {stderr[-2000:]}"
    if hasattr(result, "exception") and result.exception is not None:  # CliRunner: no escaped exception
        assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in stderr and "Traceback" not in stdout
    lines = stderr.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{stderr[-3000:]}"
    line = lines[0]
    assert line.startswith("minjerk: error: ") and len(line) <= 420, line
    assert "\x1b" not in line and ".staging-" not in line and not re.search(r"\.tmp\b", line), line
    if pattern is not None:
        assert re.search(pattern, line), line
    return line


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    """Every path under ``root`` with its size and modification time."""
    out = {}
    for path in sorted(root.rglob("*")):
        st = path.lstat()
        out[str(path.relative_to(root))] = (st.st_size if path.is_file() else -1, st.st_mtime_ns)
    return out


def leftovers(*folders: Path) -> list[str]:
    found = []
    for folder in folders:
        if folder.is_dir():
            found += [str(p) for p in folder.rglob("*") if LEFTOVER.search(p.name)]
    return found


def assert_complete_set(folder: Path) -> dict:
    """report.json present, the manifest lists exactly the files there, the CSV has every sample."""
    report = json.loads((folder / "report.json").read_text())
    manifest = json.loads((folder / ".minjerk-manifest.json").read_text())["files"]
    assert sorted(manifest) == sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    with open(folder / "trajectory.csv", encoding="utf-8") as fh:
        rows = sum(1 for _ in fh) - 1
    output = report.get("output") or {}
    assert rows in (report["samples"], output.get("samples")), (rows, report["samples"])
    return report


def write(path: Path, text: str | bytes) -> Path:
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def traj_csv(tmp_path) -> Path:
    """PUMA's exact plan as a trajectory CSV."""
    r = invoke(["plan", PUMA, "--solver", "exact", "--out", "-", "-q"])
    assert r.exit_code == 0, r.stderr
    return write(tmp_path / "puma.csv", r.stdout)


def peak_rss_run(cmd: list[str], cwd: Path, timeout: float = 60) -> tuple[subprocess.CompletedProcess, float, float]:
    """Run ``cmd`` from a fresh Python that reports the child's peak RSS [MB] and wall time [s]."""
    probe = textwrap.dedent("""
        import json, resource, subprocess, sys, time
        t = time.perf_counter()
        r = subprocess.run(json.loads(sys.argv[1]), capture_output=True, text=True)
        wall = time.perf_counter() - t
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(json.dumps({"rc": r.returncode, "out": r.stdout, "err": r.stderr, "rss": rss, "wall": wall}))
    """)
    p = subprocess.run([sys.executable, "-c", probe, json.dumps(cmd)], cwd=str(cwd), capture_output=True,
                       text=True, timeout=timeout, env=_env())
    data = json.loads(p.stdout)
    return subprocess.CompletedProcess(cmd, data["rc"], data["out"], data["err"]), data["rss"], data["wall"]


@contextlib.contextmanager
def small_tmpfs(path: Path, size: str = "256k"):
    """A tmpfs of ``size`` mounted at ``path`` (skips the test where mounting is not allowed)."""
    path.mkdir()
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                           capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError) as exc:
        pytest.skip(f"cannot mount a tmpfs: {exc}")
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {r.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True, timeout=30)


def fill(folder: Path, leave: int = 0) -> None:
    """Fill the filesystem of ``folder`` up to ``leave`` bytes."""
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    with open(folder / "filler", "wb") as fh:
        with contextlib.suppress(OSError):
            fh.write(b"\0" * max(0, free - leave))


# ---------------------------------------------------------------------------
# 1. never outside the output folder


@pytest.mark.parametrize("how", ["files", "folder", "default-out"])
def test_a_member_named_dotdot_plans_inside_out(tmp_path, how):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PICK, inputs / "...yaml")  # its stem is ".."
    shutil.copy(PUMA, inputs / "puma.yaml")
    out = tmp_path / "out"
    out.mkdir()
    # user files beside --out and inside it, named like files a plan writes
    user = {}
    for folder in (tmp_path, out):
        for name in ("energy.png", "joint_x.png", "knots_fitted.yaml", "report.json"):
            user[folder / name] = write(folder / name, f"user file {name}\n").read_bytes()
    args = {"files": [inputs / "...yaml", inputs / "puma.yaml", "--out", out],
            "folder": [inputs, "--out", out],
            "default-out": [inputs]}[how]
    before = set(p.name for p in tmp_path.iterdir())
    r = run(["plan", *args, "--solver", "exact", "--fit-duration", "-q"], tmp_path)
    base = tmp_path / "minjerk-out" if how == "default-out" else out
    # pick-and-place fits its limits; PUMA has none to fit: it fails, the batch goes on
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert "puma.yaml: limits: fitting the duration needs joint limits" in r.stderr
    assert_complete_set(base / "knots")
    assert (base / "knots" / "knots_fitted.yaml").is_file() and (base / "knots" / "overview.png").is_file()
    assert sorted(p.name for p in base.iterdir() if p.is_dir()) == ["knots"]
    for path, content in user.items():
        assert path.read_bytes() == content, path
    assert set(p.name for p in tmp_path.iterdir()) - before <= {"minjerk-out"}
    assert not leftovers(tmp_path)


def test_a_single_dotdot_file_plans_into_a_sanitized_default_folder(tmp_path):
    shutil.copy(PUMA, tmp_path / "...yaml")
    write(tmp_path / "report.json", "mine\n")
    r = run(["plan", "...yaml", "--solver", "exact", "-q", "--no-plots"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert_complete_set(tmp_path / "minjerk-out" / "knots")
    assert (tmp_path / "report.json").read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["...yaml", "minjerk-out", "report.json"]


# ---------------------------------------------------------------------------
# 2. bounded YAML


@pytest.mark.parametrize("where", ["knot file", "--config", "--set"])
def test_alias_bomb_is_refused_fast_in_little_memory(tmp_path, where):
    bomb = write(tmp_path / "bomb.yaml", BOMB)
    out = tmp_path / "o"
    args = {"knot file": ["plan", bomb],
            "--config": ["plan", PUMA, "--config", bomb],
            "--set": ["plan", PUMA, "--set", f"network.step={BOMB_FLOW}"]}[where]
    r, rss, wall = peak_rss_run([sys.executable, "-m", "minjerk_cli", *map(str, args), "--out", str(out)], tmp_path)
    assert_one_error(r, 2, r"document too large: more than 1000000 nodes once aliases are expanded")
    assert wall < 2.0, wall
    assert rss < 300, rss
    assert not out.exists()


def test_an_alias_of_a_large_list_gives_a_short_line(tmp_path):
    big = "[" + ",".join(str(i) for i in range(50_000)) + "]"
    nested = "[" + ",".join(f"[{i}]" for i in range(50_000)) + "]"
    cases = [f"joints: [a]\nsample_period: 0.1\nknots: &big {big}\ntimes: *big\n",
             f"joints: [a]\nsample_period: 0.1\ndescription: &big {big}\ntimes: *big\nknots: [[0], [1]]\n",
             f"joints: [a]\nsample_period: 0.1\ntolerance: &big {nested}\ntimes: *big\nknots: *big\n"]
    for i, text in enumerate(cases):
        knots = write(tmp_path / f"k{i}.yaml", text)
        assert_one_error(invoke(["plan", knots, "--out", tmp_path / "o"]), 2)
    assert not (tmp_path / "o").exists()


BASE_KNOTS = "joints: [a]\nsample_period: 0.1\nduration: 1.0\nknots: [[0], [1]]\n"
#: Our depth limit, or newer libyaml's own one for flow nesting (PyYAML >= 6.0.4): one line either way.
DEEP = r"(?:nested deeper than 64 levels|exceeded maximum nesting depth)"


@pytest.mark.parametrize("text, pattern", [
    (BASE_KNOTS.replace("duration: 1.0", "duration: !!timestamp 45"), r"cannot read '45' as !!timestamp"),
    (BASE_KNOTS.replace("duration: 1.0", "duration: !!int abc"), r"cannot read 'abc' as !!int"),
    (BASE_KNOTS.replace("duration: 1.0", 'duration: !!float ""'), r"cannot read '' as !!float"),
    (BASE_KNOTS + "x: " + "[" * 3000 + "]" * 3000 + "\n", DEEP),
    (BASE_KNOTS + "x:\n" + "".join("  " * (i + 1) + "k:\n" for i in range(3000)), DEEP),
    (BASE_KNOTS + "duration: 2.0\n", r"duplicate key 'duration' \(first on line 3\)"),
], ids=["timestamp", "int", "float", "deep-flow", "deep-block", "duplicate-key"])
def test_bad_yaml_is_one_line(tmp_path, text, pattern):
    knots = write(tmp_path / "k.yaml", text)
    out = tmp_path / "o"
    assert_one_error(invoke(["plan", knots, "--out", out]), 2, pattern)
    config = write(tmp_path / "c.yaml", text.replace("joints: [a]", "network: {step: 0.005}"))
    assert_one_error(invoke(["plan", PUMA, "--config", config, "--out", out]), 2)
    assert not out.exists()


@pytest.mark.parametrize("value, pattern", [
    ("!!timestamp 45", r"cannot read '45' as !!timestamp"),
    ("!!int abc", r"cannot read 'abc' as !!int"),
    ('!!float ""', r"cannot read '' as !!float"),
    ("[" * 3000 + "]" * 3000, DEEP),
    ("{a: 1, a: 2}", r"duplicate key 'a'"),
], ids=["timestamp", "int", "float", "deep", "duplicate-key"])
def test_bad_set_values_are_one_line(tmp_path, value, pattern):
    out = tmp_path / "o"
    assert_one_error(invoke(["plan", PUMA, "--set", f"network.step={value}", "--out", out]), 2,
                     r"^minjerk: error: --set network\.step: invalid value: .*" + pattern)
    assert not out.exists()


def test_a_bomb_in_a_batch_fails_alone(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PUMA, inputs / "a.yaml")
    write(inputs / "b.yaml", BOMB)
    shutil.copy(REST, inputs / "c.yaml")
    for jobs in ("1", "2"):
        out = tmp_path / f"out{jobs}"
        r = run(["plan", inputs, "--solver", "exact", "--no-plots", "--out", out, "--jobs", jobs], tmp_path)
        assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
        assert re.search(r"^minjerk: error: .*b\.yaml: invalid YAML: .*document too large", r.stderr, re.M)
        assert "1 of 3 knot files failed" in r.stderr
        assert_complete_set(out / "a") and assert_complete_set(out / "c")
        assert not (out / "b").exists()


# ---------------------------------------------------------------------------
# 3. readers


def closed_stdin() -> None:
    os.close(0)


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


# ---------------------------------------------------------------------------
# 4. numbers


def _sine_csv(path: Path, amplitude: float, h: float = 0.1, n: int = 21) -> Path:
    t = np.arange(n) * h
    x = np.sin(t / (h * 10)) * amplitude
    return write(path, "time,a\n" + "".join(f"{float(round(a, 12))!r},{float(b)!r}\n" for a, b in zip(t, x, strict=True)))


@pytest.mark.parametrize("amplitude", [1e305, 1.7e308])
def test_resample_stays_finite_near_the_top_of_double_range(tmp_path, amplitude):
    src = _sine_csv(tmp_path / "huge.csv", amplitude)
    small = _sine_csv(tmp_path / "small.csv", 1.0)
    out = tmp_path / "r.csv"
    r = run(["resample", src, "--period", "0.05", "--derivatives", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.isfinite(data).all() and "nan" not in out.read_text() and "inf" not in out.read_text()
    r = run(["resample", small, "--period", "0.05", "--derivatives"], tmp_path)
    unit = np.loadtxt(r.stdout.splitlines(), delimiter=",", skiprows=1)
    # the spline is linear in the data: the huge trajectory is the unit one, scaled
    np.testing.assert_allclose(data[:, 1:] / amplitude, unit[:, 1:], rtol=1e-9, atol=1e-12)
    r = run(["resample", src, "--period", "0.05", "--derivatives"], tmp_path)
    assert r.returncode == 0 and "nan" not in r.stdout and "inf" not in r.stdout


def test_resample_derivatives_beyond_double_range_are_exit_3_nothing_written(tmp_path):
    src = _sine_csv(tmp_path / "huge.csv", 1e308, h=1e-3)
    out = tmp_path / "r.csv"
    line = assert_one_error(run(["resample", src, "--period", "0.0005", "--derivatives", "--out", out], tmp_path), 3,
                            r"r\.csv: line \d+, column a_(velocity|acceleration|jerk): non-finite value")
    assert "nothing written" in line and not out.exists() and not leftovers(tmp_path)
    r = run(["resample", src, "--period", "0.0005", "--derivatives"], tmp_path)
    assert_one_error(r, 3, r"<stdout>: line \d+, column a_\w+: non-finite value")
    assert r.stdout == ""


def _huge_knots(tmp_path: Path, h: float) -> Path:
    return write(tmp_path / "big.yaml", f"joints: [a, b]\nsample_period: {h!r}\nduration: {10 * h!r}\n"
                                        "knots: [[0, 0], [1e100, -1e100], [-1e100, 1e100]]\n")


def _no_non_finite_text(*paths: Path) -> None:
    for path in paths:
        for p in (path.rglob("*") if path.is_dir() else [path]):
            if p.is_file() and p.suffix in (".json", ".csv", ".yaml", ".md"):
                text = p.read_text().lower()
                assert not re.search(r"\b(nan|inf|infinity)\b", text), p


@pytest.mark.parametrize("h", [1e-18, 1e-20, 1e-30, 1e-60])
@pytest.mark.parametrize("solver", ["quintic", "exact", "trig", "soft"])
def test_plan_of_huge_knots_on_a_tiny_grid_is_finite_or_exit_3(tmp_path, h, solver):
    knots = _huge_knots(tmp_path, h)
    out = tmp_path / "o"
    r = invoke(["plan", knots, "--solver", solver, "--out", out, "-q", "--no-plots"])
    if r.exit_code == 0:
        assert_complete_set(out)
        _no_non_finite_text(out)
    else:
        assert_one_error(r, 3, r"big\.yaml: |o/report\.json: joints\[0\]\.\w+ is (inf|nan)")
        assert not out.exists()


def test_plan_to_stdout_of_huge_knots_never_shows_non_finite_figures(tmp_path):
    r = invoke(["plan", _huge_knots(tmp_path, 1e-20), "--solver", "quintic", "--out", "-"])
    if r.exit_code == 3:
        assert_one_error(r, 3, r"big\.yaml|<stdout>")
    else:
        assert r.exit_code == 0 and not re.search(r"\b(inf|nan)\b", r.stdout + r.stderr), r.stderr


@pytest.mark.parametrize("fmt", ["table", "csv", "json", "markdown"])
def test_compare_and_sweep_refuse_non_finite_figures_and_write_nothing(tmp_path, fmt):
    knots = _huge_knots(tmp_path, 1e-30)
    out = tmp_path / "c"
    r = invoke(["compare", knots, "--trig", "--quintic", "--solver", "exact", "--format", fmt, "--out", out,
                "--no-plots"])
    assert_one_error(r, 3, r"c/compare\.(csv|json): .* is inf")
    assert r.stdout == "" and not out.exists()
    r = invoke(["compare", knots, "--trig", "--solver", "exact", "--format", fmt])
    assert_one_error(r, 3, r"<stdout>: .* is inf")
    assert r.stdout == ""
    out = tmp_path / "s"
    r = invoke(["sweep", knots, "--solver", "soft", "--set-range", "soft.knot_weight=1,2", "--format", fmt,
                "--out", out, "--no-plots"])
    assert_one_error(r, 3, r"s/sweep\.(csv|json): .* is inf")
    assert r.stdout == "" and not out.exists() and not leftovers(tmp_path)


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_text_tables_refuse_non_finite_values(value):
    from minjerk_cli.errors import NumericalError
    from minjerk_cli.output.tables import to_csv, to_markdown

    rows = [["j1", 1.0, None, True], ["j2", np.float64(value), 2, False]]
    for writer in (to_csv, to_markdown):
        with pytest.raises(NumericalError, match=r"^sweep\.csv: row 2 \(j2\), column cost is -?(inf|nan)$"):
            writer(["joint", "cost", "n", "ok"], rows, destination="sweep.csv")
    assert to_csv(["joint", "cost"], [["j1", 1.5], ["j2", None]]) == "joint,cost\nj1,1.5\nj2,\n"


def _raise(exc):
    def boom(*args, **kwargs):
        raise exc

    return boom


def _patch_plan(monkeypatch, replacement) -> None:
    """Make every caller of the planner (the batch runner, compare, sweep) call ``replacement``."""
    for module in (minjerk_cli.batch, minjerk_cli.api.compare, minjerk_cli.api.sweep):
        monkeypatch.setattr(module, "plan", replacement)


@pytest.mark.parametrize("exc, pattern", [
    (MemoryError(), r"puma560\.yaml: out of memory"),
    (OverflowError(34, "Numerical result out of range"), r"puma560\.yaml: numerical overflow"),
    (FloatingPointError("overflow encountered"), r"puma560\.yaml: numerical overflow"),
], ids=["memory", "overflow", "floating-point"])
def test_memory_and_overflow_anywhere_are_exit_3_naming_the_file(tmp_path, monkeypatch, traj_csv, exc, pattern):
    out = tmp_path / "o"
    _patch_plan(monkeypatch, _raise(exc))
    assert_one_error(invoke(["plan", PUMA, "--out", out]), 3, pattern)
    assert_one_error(invoke(["compare", PUMA, "--trig"]), 3, pattern)
    assert_one_error(invoke(["sweep", PUMA, "--set-range", "soft.knot_weight=1,2", "--out", out]), 3, pattern)
    monkeypatch.setattr(minjerk_cli.cli.report, "assess", _raise(exc))
    assert_one_error(invoke(["report", traj_csv, "--knots", PUMA]), 3, r"puma\.csv: ")
    assert not out.exists()
    # a batch member: failed on its own line, the others complete
    monkeypatch.undo()
    import minjerk_cli.batch as cli_plan

    real = cli_plan.plan_file
    monkeypatch.setattr(cli_plan, "plan_file",
                        lambda knots, *a, **k: _raise(exc)() if knots.name == "b.yaml" else real(knots, *a, **k))
    shutil.copy(PUMA, tmp_path / "a.yaml")
    shutil.copy(PUMA, tmp_path / "b.yaml")
    r = invoke(["plan", tmp_path / "a.yaml", tmp_path / "b.yaml", "--solver", "exact", "--no-plots", "--out", out])
    assert r.exit_code == 1 and "Traceback" not in r.stderr
    assert re.search(r"^minjerk: error: .*b\.yaml: (out of memory|numerical overflow)", r.stderr, re.M), r.stderr
    assert_complete_set(out / "a")


def test_a_plan_too_large_for_ulimit_v_is_exit_3_one_line(tmp_path):
    out = tmp_path / "o"
    cmd = f"ulimit -v 1500000; exec {sys.executable} -m minjerk_cli plan {PUMA} --sample-period 1e-5 --solver exact " \
          f"--out {out} --no-plots"
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert_one_error(r, 3, r"puma560\.yaml: sample_period: .* GiB of working memory, but this process can use")
    assert not out.exists() and not leftovers(tmp_path)


def test_a_plan_that_just_fits_ulimit_v_never_aborts(tmp_path):
    """polars aborts the process when an allocation fails, so under a tight ``ulimit -v`` it is never loaded."""
    out = tmp_path / "o"
    cmd = f"ulimit -v 1500000; exec {sys.executable} -m minjerk_cli plan {PUMA} --sample-period 1.6e-5 " \
          f"--solver exact --out {out} --no-plots -q"
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert r.returncode in (0, 3), r.stderr[-500:]
    if r.returncode == 3:
        assert_one_error(r, 3)
        assert not out.exists()
        return
    assert_complete_set(out)
    # the file the Python writer made parses back to the plan's samples, bit for bit
    from minjerk_cli.io.trajectory_csv import read_trajectory_path

    times, values, joints = read_trajectory_path(out / "trajectory.csv")
    traj = mj.plan(mj.load_knots(PUMA, sample_period=1.6e-5), method="exact")
    assert np.array_equal(values, traj.positions) and np.array_equal(times, traj.times)
    # checking that 265 MB CSV in even less room: one line and exit 3, never an abort
    cmd = f"ulimit -v 1000000; exec {sys.executable} -m minjerk_cli check {out / 'trajectory.csv'} " \
          f"--knots {PUMA} --max-knot-error 1"
    for _ in range(3):  # the abort, when there was one, came one run in two
        r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                           env=_env())
        assert r.returncode in (0, 3), r.stderr[-500:]
        if r.returncode == 3:
            assert_one_error(r, 3, "out of memory")


def test_the_csv_engine_stands_aside_when_an_address_space_limit_leaves_it_no_room(monkeypatch):
    from minjerk_cli.io import csv_engine as csv_module
    from minjerk_cli.io.trajectory_csv import read_trajectory_bytes
    from minjerk_cli.output.csv import write_rows

    monkeypatch.setattr(csv_module, "address_space_room", lambda: None)
    assert csv_module.polars_or_none(1 << 40) is not None  # no limit: always the engine
    monkeypatch.setattr(csv_module, "address_space_room", lambda: 10 << 30)
    assert csv_module.polars_or_none(1 << 20) is not None
    assert csv_module.polars_or_none(10 << 30) is None  # the data alone would not fit
    monkeypatch.setattr(csv_module, "address_space_room", lambda: 600 << 20)
    assert csv_module.polars_or_none(0) is None  # nor the engine's threads
    rng = np.random.default_rng(3)
    times, samples = np.arange(500) * 0.001, rng.normal(size=(500, 2)) * 10.0 ** rng.integers(-8, 8, (500, 2))
    buf = io.BytesIO()
    write_rows(buf, times, samples, ("a", "b"))  # through the Python writer
    t, v, _ = read_trajectory_bytes(buf.getvalue(), "x.csv")  # and the Python reader
    assert np.array_equal(t, times) and np.array_equal(v, samples)


# ---------------------------------------------------------------------------
# 5. faults: a full disk, kills, concurrent runs


def test_a_full_disk_is_exit_3_naming_the_file_and_keeps_the_previous_set(tmp_path, traj_csv):
    with small_tmpfs(tmp_path / "disk") as disk:
        out = disk / "o"
        assert invoke(["plan", PUMA, "--solver", "exact", "--no-plots", "-q", "--out", out]).exit_code == 0
        previous = snapshot(out)
        r = invoke(["plan", PUMA, "--solver", "exact", "-q", "--out", out])  # the PNGs do not fit
        line = assert_one_error(r, 3, r"disk/o/[\w.]+: cannot write: No space left on device")
        assert ".staging" not in line and ".tmp" not in line
        assert snapshot(out) == previous and not leftovers(disk)
        assert_complete_set(out)
        shutil.rmtree(out)
        r = invoke(["plan", PUMA, "--solver", "exact", "-q", "--out", disk / "fresh"])
        assert_one_error(r, 3, r"No space left on device")
        assert not (disk / "fresh").exists() and not leftovers(disk)
        # the one-file and table commands, with the disk full
        fill(disk, leave=0)
        before = snapshot(disk)
        for args, name in ((["report", traj_csv, "--knots", PUMA, "--out", disk / "r.json"], r"r\.json"),
                           (["resample", traj_csv, "--period", "0.25", "--out", disk / "r.csv"], r"r\.csv"),
                           (["compare", PUMA, "--trig", "--solver", "exact", "--out", disk / "c"], r"c"),
                           (["sweep", PUMA, "--solver", "soft", "--set-range", "soft.knot_weight=1,2",
                             "--out", disk / "s"], r"s")):
            line = assert_one_error(invoke(args), 3, rf"disk/{name}\b.*: (cannot \w+: )?No space left on device")
            assert ".staging" not in line and ".tmp" not in line, line
            assert snapshot(disk) == before, args
            assert not leftovers(disk)


def _wait_for_staging(proc: subprocess.Popen, parent: Path, name: str, timeout: float = 60.0) -> bool:
    """Poll until the run's staging folder exists (True) or the run ends (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        with contextlib.suppress(OSError):
            if any(n.startswith(f".{name}.staging-") for n in os.listdir(parent)):
                return True
        time.sleep(0.002)
    return False


LARGE = ["plan", PUMA, "--solver", "exact", "--sample-period", "0.0002", "--no-plots", "-q", "--derivatives"]


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_a_killed_write_leaves_the_previous_set_and_a_clean_run_tidies(tmp_path, sig):
    out = tmp_path / "o"
    assert run([*LARGE[:5], "0.005", *LARGE[6:], "--out", out], tmp_path).returncode == 0
    previous = (out / "report.json").read_bytes()
    hits = 0
    for delay in (0.0, 0.15, 0.4):
        proc = subprocess.Popen([sys.executable, "-m", "minjerk_cli", *map(str, LARGE), "--out", str(out)],
                                cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
        writing = _wait_for_staging(proc, tmp_path, "o")
        time.sleep(delay)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
        if not writing or proc.returncode == 0:
            continue  # it finished first: nothing to check but the set below
        hits += 1
        if sig == signal.SIGKILL:
            assert proc.returncode == -signal.SIGKILL
        else:
            assert proc.returncode in (130, -signal.SIGINT), stderr
            assert "Traceback" not in stderr
            errors = [line for line in stderr.splitlines() if not line.startswith("minjerk: warning: ")]
            if errors:
                assert errors == ["minjerk: error: interrupted"], stderr
            else:  # the signal came as the finished run was exiting
                assert assert_complete_set(out)["samples"] == 175001
            assert not leftovers(tmp_path)  # an interrupted run removes its own staging folder
        # the previous complete set, or a set visibly incomplete (no report.json) mid-publish
        if (out / "report.json").exists():
            report = assert_complete_set(out)
            assert (out / "report.json").read_bytes() == previous or report["samples"] == 175001
    assert hits, "no signal arrived while the set was being written"
    r = run([*LARGE, "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    assert assert_complete_set(out)["samples"] == 175001
    assert not leftovers(tmp_path)


def test_a_folder_another_run_holds_is_exit_2_naming_it(tmp_path):
    from minjerk_cli.output.folder import OutputFolder

    out = tmp_path / "o"
    assert invoke(["plan", PUMA, "--solver", "exact", "--no-plots", "-q", "--out", out]).exit_code == 0
    before = snapshot(tmp_path)
    holder = OutputFolder(out).__enter__()  # this test is the other run: it holds the lock
    try:
        r = run(["plan", PUMA, "--solver", "exact", "--no-plots", "-q", "--out", out], tmp_path)
        assert_one_error(r, 2, r"/o: another minjerk run is writing this folder$")
    finally:
        holder.__exit__(RuntimeError, RuntimeError("abandon"), None)  # unlock without publishing
    assert snapshot(out) == {k[2:]: v for k, v in before.items() if k.startswith("o/")}


def test_concurrent_runs_into_one_folder_never_mix(tmp_path):
    out = tmp_path / "o"
    for solver, period in (("exact", "0.0005"), ("quintic", "0.001")):
        procs = [subprocess.Popen([sys.executable, "-m", "minjerk_cli", "plan", str(PUMA), "--solver", s,
                                   "--sample-period", p, "--no-plots", "-q", "--out", str(out)],
                                  cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
                 for s, p in ((solver, period), ("exact" if solver == "quintic" else "quintic", "0.0025"))]
        results = [(p.wait(timeout=120), p.stderr.read()) for p in procs]
        for p in procs:
            p.stdout.close()
            p.stderr.close()
        assert any(code == 0 for code, _ in results), results
        for code, err in results:
            assert "Traceback" not in err
            if code != 0:
                assert code == 2 and err.strip().endswith("another minjerk run is writing this folder"), err
        report = assert_complete_set(out)
        rows = len((out / "trajectory.csv").read_text().splitlines()) - 1
        assert rows == report["samples"]  # the CSV and the report are from the same run
        assert not leftovers(tmp_path)


# ---------------------------------------------------------------------------
# 6. batches survive their members


#: Loaded by every Python process of the test (the CLI, its fork server, its workers) through PYTHONPATH:
#: the members named "exits" and "killed" end the process planning them.
DYING = textwrap.dedent("""
    import os, signal
    import minjerk_cli.batch as cli_plan

    real = cli_plan.plan_file

    def plan_file(knots, *args, **kwargs):
        if knots.stem == "exits":
            os._exit(7)
        if knots.stem == "killed":
            os.kill(os.getpid(), signal.SIGKILL)
        return real(knots, *args, **kwargs)

    cli_plan.plan_file = plan_file
""")


def test_a_batch_survives_workers_that_die(tmp_path):
    hooks = tmp_path / "hooks"
    hooks.mkdir()
    write(hooks / "sitecustomize.py", DYING)
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name in ("a", "exits", "c", "killed", "e"):
        shutil.copy(PUMA, inputs / f"{name}.yaml")
    out = tmp_path / "out"
    env = dict(_env(), PYTHONPATH=os.pathsep.join([str(hooks), *filter(None, [os.environ.get("PYTHONPATH")])]))
    r = subprocess.run([sys.executable, "-m", "minjerk_cli", "plan", "in", "--solver", "exact", "--no-plots",
                        "--out", "out", "--jobs", "2"], cwd=tmp_path, capture_output=True, text=True, timeout=180,
                       env=env)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr + r.stdout and "BrokenProcessPool" not in r.stderr + r.stdout
    assert "minjerk: error: in/exits.yaml: the worker process planning it exited with status 7" in r.stderr
    assert "minjerk: error: in/killed.yaml: the worker process planning it was killed by SIGKILL" in r.stderr
    assert "2 of 5 knot files failed" in r.stderr
    rows = {line.split()[0]: line.split()[1] for line in r.stdout.splitlines() if line.strip().startswith("in/")}
    assert rows == {"in/a.yaml": "ok", "in/exits.yaml": "failed", "in/c.yaml": "ok", "in/killed.yaml": "failed",
                    "in/e.yaml": "ok"}
    for name in ("a", "c", "e"):
        assert_complete_set(out / name)
    assert not (out / "exits" / "report.json").exists() and not (out / "killed" / "report.json").exists()
    assert not leftovers(out)  # the re-runs removed what the dead workers left


def test_an_unexpected_exception_fails_its_member_only(tmp_path, monkeypatch):
    import minjerk_cli.batch as cli_plan

    real = cli_plan.plan_file

    def plan_file(knots, *args, **kwargs):
        if knots.stem == "b":
            raise TypeError("a bug")
        return real(knots, *args, **kwargs)

    monkeypatch.setattr(cli_plan, "plan_file", plan_file)
    for name in ("a", "b"):
        shutil.copy(PUMA, tmp_path / f"{name}.yaml")
    r = invoke(["plan", tmp_path / "a.yaml", tmp_path / "b.yaml", "--solver", "exact", "--no-plots",
                "--out", tmp_path / "o"])
    assert r.exit_code == 1, r.stderr
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert re.search(r"^minjerk: error: .*b\.yaml: unexpected TypeError: a bug$", r.stderr, re.M), r.stderr
    assert_complete_set(tmp_path / "o" / "a")


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_on_a_batch_is_exit_130_one_line(tmp_path, jobs):
    inputs = tmp_path / "in"
    inputs.mkdir()
    for i in range(6):
        shutil.copy(PUMA, inputs / f"p{i}.yaml")
    out = tmp_path / "out"
    args = ["plan", "in", "--solver", "exact", "--sample-period", "0.0002", "--no-plots", "--out", "out",
            "--jobs", jobs]
    proc = subprocess.Popen([sys.executable, "-m", "minjerk_cli", *args], cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    end = time.monotonic() + 60
    while proc.poll() is None and time.monotonic() < end and not (out.is_dir() and any(
            n.startswith(".p") for n in os.listdir(out))):
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C at a terminal does: the whole process group
    stdout, stderr = proc.communicate(timeout=120)
    # Python may end an interrupted run by SIGINT itself; a shell shows both as 130
    assert proc.returncode in (130, -signal.SIGINT), (proc.returncode, stderr)
    assert stderr == "minjerk: error: interrupted\n", stderr
    assert "Traceback" not in stdout
    r = run(args, tmp_path)  # a clean run afterwards: complete sets, nothing left over
    assert r.returncode == 0, r.stderr
    for i in range(6):
        assert_complete_set(out / f"p{i}")
    assert not leftovers(tmp_path)


# ---------------------------------------------------------------------------
# 7. smaller guarantees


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

    scripts = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]["scripts"]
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


def test_reliability_doc_names_only_tests_that_exist():
    """docs/reliability.md and the tests that hold its guarantees name each other both ways."""
    root = Path(__file__).resolve().parents[1]
    doc = (root / "docs" / "reliability.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(test_\w+)", doc))
    defined = set()
    for name in ("test_hardening.py", "test_fuzz.py"):
        defined |= set(re.findall(r"^def (test_\w+)", (root / "tests" / name).read_text(encoding="utf-8"), re.M))
    assert named <= defined, sorted(named - defined)
    missing = sorted(defined - named - {"test_reliability_doc_names_only_tests_that_exist"})
    assert not missing, missing
