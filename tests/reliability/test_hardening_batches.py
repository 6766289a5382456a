"""The command line's reliability contract, 6: batches survive their members.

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
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import PUMA
from hardening_helpers import _env, assert_complete_set, invoke, leftovers, run, write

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


@pytest.mark.slow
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


@pytest.mark.slow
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
