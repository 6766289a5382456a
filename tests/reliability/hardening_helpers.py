"""What the hardening tests (``test_hardening_*.py``) share.

The real CLI in a child process (:func:`run`) or in-process (:func:`invoke`),
the one-line error contract (:func:`assert_one_error`), snapshots of a folder,
leftover staging folders and temporaries, a complete published set, a small
tmpfs, and the huge knot tables and planner patches of the numbers tests.
The ``traj_csv`` fixture (PUMA's exact plan as a trajectory CSV) is in
``tests/conftest.py``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

import minjerk_cli.api.compare
import minjerk_cli.api.sweep
import minjerk_cli.batch
from minjerk_cli.cli import app

#: Files a run must never create, leave behind or name: staging folders, temporaries, locks.
LEFTOVER = re.compile(r"\.staging-|\.tmp$|\.lock$")
#: The smallest valid knot file, for the YAML and error-line tests to spoil.
BASE_KNOTS = "joints: [a]\nsample_period: 0.1\nduration: 1.0\nknots: [[0], [1]]\n"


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

def _huge_knots(tmp_path: Path, h: float) -> Path:
    return write(tmp_path / "big.yaml", f"joints: [a, b]\nsample_period: {h!r}\nduration: {10 * h!r}\n"
                                        "knots: [[0, 0], [1e100, -1e100], [-1e100, 1e100]]\n")


def _raise(exc):
    def boom(*args, **kwargs):
        raise exc

    return boom


def _patch_plan(monkeypatch, replacement) -> None:
    """Make every caller of the planner (the batch runner, compare, sweep) call ``replacement``."""
    for module in (minjerk_cli.batch, minjerk_cli.api.compare, minjerk_cli.api.sweep):
        monkeypatch.setattr(module, "plan", replacement)
