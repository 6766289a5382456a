"""Figures drawn in a forked child beside the parent (``minjerk_cli.output.plots._beside``).

The child only speeds things up: whatever happens to it (it fails, is killed,
hangs), the files and their bytes are those of drawing everything in one
process, and no child is left behind.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from test_plots import JOINTS, puma

from minjerk_cli.output.plots import _beside, plot_plan
from minjerk_cli.output.plots._canvas import _write_png

forks = pytest.mark.skipif(not _beside._can_fork(), reason="no fork here, or a single CPU: nothing is drawn beside")


def _no_children_left() -> bool:
    """No child of this process is running or waiting to be reaped."""
    try:
        os.waitpid(-1, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def _png_set(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@forks
def test_the_child_draws_the_overview_byte_for_byte_as_one_process_does(tmp_path, monkeypatch):
    data = puma(401)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    forked = []
    real_fork = os.fork

    def counting_fork():
        pid = real_fork()
        if pid:
            forked.append(pid)
        return pid

    monkeypatch.setattr(_beside.os, "fork", counting_fork)
    two = plot_plan(tmp_path / "a", joints=JOINTS, units="deg", title="beside", **data)
    assert len(forked) == 1
    monkeypatch.setattr(_beside, "FORK_PLOTS", False)
    one = plot_plan(tmp_path / "b", joints=JOINTS, units="deg", title="beside", **data)
    assert len(forked) == 1  # switched off: drawn here
    assert [p.name for p in two] == [p.name for p in one] == [f"joint_{j}.png" for j in JOINTS] + ["overview.png"]
    assert _png_set(tmp_path / "a") == _png_set(tmp_path / "b")
    assert _no_children_left()


def _theirs(tmp_path: Path, parent: int, misbehave):
    def theirs():
        if os.getpid() != parent:
            misbehave()
        return [(tmp_path / "theirs.png", b"drawn by " + (b"the parent" if os.getpid() == parent else b"the child"))]
    return theirs


def _mine(tmp_path: Path):
    def mine():
        return [_write_png(tmp_path / "mine.png", b"mine")]
    return mine


def _exit_badly():
    os._exit(7)


def _raise():
    raise MemoryError("in the child")


def _kill_self():
    os.kill(os.getpid(), signal.SIGKILL)


@forks
@pytest.mark.parametrize("misbehave", [_exit_badly, _raise, _kill_self], ids=["exit 7", "raises", "killed"])
def test_a_child_that_fails_is_drawn_again_here(tmp_path, misbehave):
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), misbehave), _mine(tmp_path), _write_png)
    assert paths == [tmp_path / "mine.png", tmp_path / "theirs.png"]
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.png", "theirs.png"]
    assert _no_children_left()


@forks
def test_a_child_that_does_well_sends_its_bytes(tmp_path):
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), lambda: None), _mine(tmp_path), _write_png)
    assert paths == [tmp_path / "mine.png", tmp_path / "theirs.png"]
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the child"
    assert _no_children_left()


@forks
def test_a_child_past_its_deadline_is_killed_and_its_figures_drawn_here(tmp_path, monkeypatch):
    monkeypatch.setattr(_beside, "_MIN_WAIT", 0.5)
    start = time.monotonic()
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), lambda: time.sleep(60)), _mine(tmp_path), _write_png)
    assert time.monotonic() - start < 30
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert paths[-1] == tmp_path / "theirs.png"
    assert _no_children_left()


@forks
def test_a_failure_here_stops_the_child_and_is_raised(tmp_path):
    def mine():
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        _beside.beside(_theirs(tmp_path, os.getpid(), lambda: time.sleep(60)), mine, _write_png)
    assert _no_children_left()
    assert list(tmp_path.iterdir()) == []


def test_without_fork_everything_is_drawn_here(tmp_path, monkeypatch):
    monkeypatch.setattr(_beside, "FORK_PLOTS", False)
    monkeypatch.setattr(_beside.os, "fork", lambda: pytest.fail("forked although switched off"))
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), _exit_badly), _mine(tmp_path), _write_png)
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert paths == [tmp_path / "mine.png", tmp_path / "theirs.png"]


def test_a_fork_that_fails_draws_everything_here(tmp_path, monkeypatch):
    def no_fork():
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(_beside, "_can_fork", lambda: True)
    monkeypatch.setattr(_beside.os, "fork", no_fork)
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), _exit_badly), _mine(tmp_path), _write_png)
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert len(paths) == 2
