"""``mj.plan_many``: a batch from the library, its request checked before any member runs."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.cli import app

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"


def test_one_path_is_one_member_not_its_characters(tmp_path):
    got = mj.plan_many(str(PUMA), tmp_path / "o", method="exact", write_options={"plots": False})
    assert [o.ok for o in got] == [True] and (tmp_path / "o" / "puma560" / "report.json").is_file()


@pytest.mark.parametrize("kwargs, pattern", [
    ({"files": [5]}, r"^files: expected knot file paths"),
    ({"load": 5}, r"^load: expected a mapping of keywords, got int"),
    ({"load": {"sample_perod": 0.1}}, r"^load: unknown keyword 'sample_perod'; accepted: .*sample_period"),
    ({"write_options": {"plot": False}}, r"^write_options: unknown keyword 'plot'"),
    ({"jobs": 0}, r"^jobs: expected a whole number of processes >= 1"),
    ({"out": ""}, r"^out: expected a folder path"),
])
def test_a_request_no_member_could_run_is_refused_at_once(tmp_path, kwargs, pattern):
    args = {"files": [PUMA], "out": tmp_path / "o", **kwargs}
    with pytest.raises(mj.InputError, match=pattern):
        mj.plan_many(**args)
    assert not (tmp_path / "o").exists()


def test_what_cannot_reach_a_worker_process_is_refused(tmp_path):
    with pytest.raises(mj.InputError, match=r"cannot be sent to a worker process"):
        mj.plan_many([PUMA, PUMA], tmp_path / "o", jobs=2, config={"fn": lambda: None})


@pytest.mark.slow
def test_a_script_without_a_main_guard_is_told_so(tmp_path):
    script = tmp_path / "batch.py"
    script.write_text(
        "import minjerk_cli as mj\n"
        f"got = mj.plan_many([{str(PUMA)!r}, {str(PUMA)!r}], {str(tmp_path / 'o')!r}, jobs=2, method='exact',\n"
        "                   write_options={'plots': False})\n"
        "print(sorted({o.ok for o in got}), [o.message for o in got if not o.ok][:1])\n", encoding="utf-8")
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    # each worker, importing the script to start, is refused with the remedy; the batch reports its members failed
    assert 'put the call under `if __name__ == "__main__":`' in r.stderr
    assert "[False]" in r.stdout and "the worker process planning it exited" in r.stdout


def test_a_batch_member_error_names_the_flag(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PUMA, inputs / "a.yaml")
    shutil.copy(ROOT / "sample_knots" / "puma560_ros.yaml", inputs / "b.yaml")
    r = CliRunner().invoke(app, ["plan", str(inputs), "--solver", "exact", "--no-plots", "-q",
                                 "--out", str(tmp_path / "o")])
    assert r.exit_code == 1
    assert "b.yaml: sample_period: a ROS JointTrajectory carries no controller period; give one " \
           "(option --sample-period)" in r.stderr


def test_a_symlinked_batch_folder_is_fine_since_minjerk_only_adds_to_it(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "mine.txt").write_text("keep")
    os.symlink(real, tmp_path / "link")
    got = mj.plan_many([PUMA], tmp_path / "link", method="exact", write_options={"plots": False})
    assert got[0].ok and (real / "puma560" / "report.json").is_file() and (real / "mine.txt").read_text() == "keep"


def test_a_batch_worker_scores_on_one_thread_and_draws_alone(monkeypatch):
    """The workers of --jobs N already share out the CPUs: none of them adds threads or a drawing child."""
    import signal

    from minjerk_cli import batch
    from minjerk_cli.core import sweep
    from minjerk_cli.output.plots import _beside

    monkeypatch.setattr(sweep, "SWEEP_THREADS", 4)
    monkeypatch.setattr(_beside, "_ENABLED", True)
    previous = signal.getsignal(signal.SIGINT)
    try:
        batch._worker_init()
        assert sweep.SWEEP_THREADS == 1 and sweep._threads(10_000) == 1
        assert not _beside._can_fork()
    finally:
        signal.signal(signal.SIGINT, previous)
