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

import numpy as np
import pytest

from minjerk_cli.output.plots import _beside, plot_plan
from minjerk_cli.output.plots._canvas import _write_png
from minjerk_cli.splines.quintic import QuinticSpline

JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
PUMA_KNOTS = np.array([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
                       [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
                       [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]], dtype=float)


def puma(samples: int) -> dict:
    """The quintic spline through the PUMA 560 knots of Simon (1993), Table 1, and its derivatives."""
    times = np.linspace(0.0, 35.0, samples)
    knot_times = np.arange(8) * 5.0
    spline = QuinticSpline(knot_times, PUMA_KNOTS)
    return {"times": times, "positions": spline(times),
            "derivatives": {q: spline(times, k) for k, q in enumerate(("velocity", "acceleration", "jerk"), start=1)},
            "knot_times": knot_times, "knot_values": PUMA_KNOTS}


forks = pytest.mark.skipif(not _beside.platform_can_fork(), reason="no fork here, or a single CPU: nothing is drawn beside")


@pytest.fixture(autouse=True)
def beside_on(monkeypatch):
    """Drawing beside, as the command line asks for it (a library call does not fork unless told to)."""
    monkeypatch.setattr(_beside, "_ENABLED", True)


def _pipes() -> set[str]:
    """The pipes this process holds open (``/proc/self/fd`` entries), empty where there is no /proc."""
    found = set()
    if os.path.isdir("/proc/self/fd"):
        for fd in os.listdir("/proc/self/fd"):
            try:
                target = os.readlink(f"/proc/self/fd/{fd}")
            except OSError:
                continue
            if target.startswith("pipe:"):
                found.add(f"{fd}:{target}")
    return found


@pytest.fixture
def children(monkeypatch):
    """The pids this test forks through ``_beside``; afterwards each is reaped and no descriptor is left open."""
    pids: list[int] = []
    real_fork = os.fork
    pipes = _pipes()

    def counting_fork():
        pid = real_fork()
        if pid:
            pids.append(pid)
        return pid

    monkeypatch.setattr(_beside.os, "fork", counting_fork)
    yield pids
    for pid in pids:
        with pytest.raises(ChildProcessError):  # reaped already: no zombie, no orphan
            os.waitpid(pid, os.WNOHANG)
    assert _pipes() <= pipes  # every pipe to a child closed (fonts the drawing opened may stay open)


def _png_set(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _recording_collect(monkeypatch) -> list:
    """What every wait on a child gave (None: it failed or hung, and its figures were drawn here)."""
    results = []
    real_collect = _beside._collect

    def recording_collect(child, deadline):
        results.append(real_collect(child, deadline))
        return results[-1]

    monkeypatch.setattr(_beside, "_collect", recording_collect)
    return results


@forks
def test_the_child_draws_the_overview_byte_for_byte_as_one_process_does(tmp_path, monkeypatch, children):
    data = puma(401)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    sent = _recording_collect(monkeypatch)
    two = plot_plan(tmp_path / "a", joints=JOINTS, units="deg", title="beside", **data)
    assert len(children) == 1 and len(sent) == 1 and sent[0] is not None  # the child's bytes, not a redraw
    monkeypatch.setattr(_beside, "_ENABLED", False)
    one = plot_plan(tmp_path / "b", joints=JOINTS, units="deg", title="beside", **data)
    assert len(children) == 1  # switched off: drawn here
    assert [p.name for p in two] == [p.name for p in one] == [f"joint_{j}.png" for j in JOINTS] + ["overview.png"]
    assert _png_set(tmp_path / "a") == _png_set(tmp_path / "b")


@forks
def test_the_childs_warnings_are_raised_here(tmp_path, children):
    import warnings

    def theirs():
        warnings.warn("Glyph 12354 missing from font(s) DejaVu Sans.", RuntimeWarning, stacklevel=1)
        return [(tmp_path / "theirs.png", b"x")]

    with pytest.warns(RuntimeWarning, match="Glyph 12354 missing"):
        _beside.beside(theirs, _mine(tmp_path), _write_png)
    assert len(children) == 1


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
def test_a_child_that_fails_is_drawn_again_here(tmp_path, misbehave, children):
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), misbehave), _mine(tmp_path), _write_png)
    assert paths == [tmp_path / "mine.png", tmp_path / "theirs.png"]
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.png", "theirs.png"]


@forks
def test_a_child_that_does_well_sends_its_bytes(tmp_path, children):
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), lambda: None), _mine(tmp_path), _write_png)
    assert paths == [tmp_path / "mine.png", tmp_path / "theirs.png"]
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the child"


@forks
def test_a_child_past_its_deadline_is_killed_and_its_figures_drawn_here(tmp_path, monkeypatch, children):
    monkeypatch.setattr(_beside, "_MIN_WAIT", 0.5)
    start = time.monotonic()
    paths = _beside.beside(_theirs(tmp_path, os.getpid(), lambda: time.sleep(60)), _mine(tmp_path), _write_png)
    assert time.monotonic() - start < 30
    assert (tmp_path / "theirs.png").read_bytes() == b"drawn by the parent"
    assert paths[-1] == tmp_path / "theirs.png"


@forks
def test_a_failure_here_stops_the_child_and_is_raised(tmp_path, children):
    def mine():
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        _beside.beside(_theirs(tmp_path, os.getpid(), lambda: time.sleep(60)), mine, _write_png)
    assert list(tmp_path.iterdir()) == []


def test_without_fork_everything_is_drawn_here(tmp_path, monkeypatch):
    monkeypatch.setattr(_beside, "_ENABLED", False)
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


@forks
def test_the_child_draws_beside_a_running_polars_thread_pool(tmp_path, monkeypatch, children):
    """A fork of a process whose polars pool runs can deadlock a child that uses polars; this child never
    does (it draws and encodes), so it completes, and its bytes are used, not redrawn here."""
    polars = pytest.importorskip("polars")
    polars.DataFrame({"a": list(range(100_000))}).write_csv(tmp_path / "warm.csv")  # the pool is up
    assert polars.thread_pool_size() >= 1
    results = _recording_collect(monkeypatch)
    (tmp_path / "out").mkdir()
    plot_plan(tmp_path / "out", joints=JOINTS, units="deg", title="beside polars", **puma(201))
    assert len(results) == 1 and results[0] is not None, "the child failed or hung: its figure was redrawn here"
    assert (tmp_path / "out" / "overview.png").read_bytes().startswith(b"\x89PNG")


@forks
@pytest.mark.slow
def test_a_child_dies_with_its_parent(tmp_path):
    """A parent killed outright (SIGKILL: no handler runs) takes its child along: no orphan keeps drawing."""
    import subprocess
    import sys
    import textwrap

    pid_file = tmp_path / "child.pid"
    script = textwrap.dedent(f"""
        import os, time
        from pathlib import Path
        from minjerk_cli.output.plots import _beside
        from minjerk_cli.output.plots._canvas import _write_png
        real_fork = os.fork
        def fork():
            pid = real_fork()
            if pid:
                Path({str(pid_file)!r}).write_text(str(pid))
            return pid
        _beside.os.fork = fork
        _beside.draw_beside(True)
        def theirs():
            time.sleep(120)
            return []
        def mine():
            time.sleep(120)
            return []
        _beside.beside(theirs, mine, _write_png)
    """)
    parent = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.monotonic() + 60
        while not pid_file.exists() or not pid_file.read_text():
            assert time.monotonic() < deadline and parent.poll() is None, "the parent never forked"
            time.sleep(0.05)
        child = int(pid_file.read_text())
    finally:
        parent.kill()
        parent.wait()
    deadline = time.monotonic() + 10
    while _alive(child):
        assert time.monotonic() < deadline, f"child {child} outlived its parent"
        time.sleep(0.05)


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for a reaper)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


COUNT_FORKS = """
import os, sys
forks = []
real_fork = os.fork
def fork():
    pid = real_fork()
    if pid:
        forks.append(pid)
    return pid
os.fork = fork
"""


def _forks_of(tmp_path: Path, code: str) -> int:
    import subprocess
    import sys

    script = COUNT_FORKS + code + "\nprint('forks', len(forks))\n"
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert run.returncode == 0, run.stderr
    return int(run.stdout.split("forks")[-1])


@forks
@pytest.mark.slow
def test_a_library_call_forks_nothing_unless_told_to(tmp_path):
    """``mj.write`` in someone else's process (a robot's node) never forks it by default; told to, it does."""
    plan = """
import minjerk_cli as mj
from minjerk_cli.output.plots import draw_beside
k = mj.Knots(times=[0, 1, 2], values=[[0.0], [1.0], [0.5]], sample_period=0.01)
{switch}
mj.write(mj.plan(k), "out", plots=True)
"""
    assert _forks_of(tmp_path, plan.format(switch="")) == 0
    assert (tmp_path / "out" / "overview.png").is_file()
    assert _forks_of(tmp_path, plan.format(switch="draw_beside(True)").replace('"out"', '"out2"')) == 1
    assert (tmp_path / "out2" / "overview.png").is_file()


@forks
@pytest.mark.slow
def test_the_command_line_draws_beside_in_its_own_process(tmp_path):
    cli = """
import sys
from minjerk_cli.cli import main
sys.argv = ["minjerk", "plan", {knots!r}, "-q", "-o", "out"{extra}]
try:
    main()
except SystemExit as exc:
    assert not exc.code, exc.code
"""
    knots = str(Path(__file__).resolve().parents[2] / "sample_knots" / "puma560.yaml")
    assert _forks_of(tmp_path, cli.format(knots=knots, extra="")) == 1
    assert len(list((tmp_path / "out").glob("*.png"))) == 7
    assert _forks_of(tmp_path, cli.format(knots=knots, extra=', "--no-plots", "-o", "out2"')) == 0
