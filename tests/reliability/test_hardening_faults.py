"""The command line's reliability contract, 5: faults: a full disk, kills, concurrent runs.

The contract (``docs/reliability.md`` lists every guarantee with the test that holds it):

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

The shared helpers (the CLI in a child process or in-process, the one-line check,
snapshots, leftovers, complete sets) are in ``hardening_helpers.py``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import PUMA
from hardening_helpers import (
    _env,
    assert_complete_set,
    assert_one_error,
    fill,
    invoke,
    leftovers,
    run,
    small_tmpfs,
    snapshot,
)

pytestmark = pytest.mark.slow  # every test here starts the real command line in child processes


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
