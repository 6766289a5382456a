"""Output files and folders: modes, refusals, OS errors, locking, staging and publishing."""

from __future__ import annotations

import errno
import json
import math
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import threading
import time
import unicodedata
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from minjerk_cli.cli.common import exit_status
from minjerk_cli.errors import FolderBusyError, InputError, MinjerkError, NumericalError, OutputError
from minjerk_cli.output import files
from minjerk_cli.output import folder as folder_module
from minjerk_cli.output import lock as lock_module
from minjerk_cli.output import manifest as manifest_module
from minjerk_cli.output import targets as targets_module
from minjerk_cli.output.files import atomic_open, to_json, write_json, write_text
from minjerk_cli.output.folder import (
    MANIFEST_NAME,
    MAX_NAME_BYTES,
    STAGING_MARK,
    STAGING_SIGNATURE,
    OutputFolder,
    check_target,
    child_folder,
    publish_single,
    safe_folder_name,
)
from minjerk_cli.output.lock import SIGNATURE

ROOT = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------
# helpers


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file in ``folder`` (hidden ones included) with its bytes."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def manifest(folder: Path) -> list[str]:
    return json.loads((folder / MANIFEST_NAME).read_text())["files"]


def write_set(target: Path, contents: dict[str, str], **kwargs) -> OutputFolder:
    with OutputFolder(target, **kwargs) as out:
        for name, text in contents.items():
            write_text(out.path(name), text)
    return out


def leftovers(*folders: Path) -> list[str]:
    """Staging folders, lock files and temporaries in ``folders``."""
    found = []
    for f in folders:
        if f.is_dir():
            found += [p.name for p in f.iterdir()
                      if ".staging-" in p.name or p.name.endswith((".lock", ".tmp"))]
    return found


@pytest.fixture
def umask():
    """Set the umask for one test, restoring it afterwards."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda mask: os.umask(mask)
    os.umask(old)


CHILD = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from minjerk_cli.output.files import atomic_open, write_text
    from minjerk_cli.output.folder import OutputFolder

    target, mode = Path(sys.argv[1]), sys.argv[2]
    if mode == "write":  # stay inside the block, writing a big file
        with OutputFolder(target) as out:
            write_text(out.path("trajectory.csv"), "half-done\\n")
            with atomic_open(out.path("joint_1.png"), "wb") as fh:
                print("ready", flush=True)
                for _ in range(3000):
                    fh.write(b"x" * 65536)
                    fh.flush()
                    time.sleep(0.01)
                time.sleep(600)
    elif mode == "publish":  # stop in the middle of publishing
        real = os.replace
        def replace(src, dst):
            real(src, dst)
            if Path(dst) == target / "trajectory.csv":
                print("ready", flush=True)
                time.sleep(600)
        os.replace = replace
        with OutputFolder(target) as out:
            for name in ("joint_2.png", "trajectory.csv", "report.json"):
                write_text(out.path(name), "crashed run\\n")
    elif mode == "hold":  # hold the folder until a file appears
        release = Path(sys.argv[3])
        with OutputFolder(target) as out:
            write_text(out.path("report.json"), "held\\n")
            print("ready", flush=True)
            while not release.exists():
                time.sleep(0.01)
""")


@pytest.fixture
def child(tmp_path):
    """Start the helper process in a mode; waits for its "ready" line; killed at teardown."""
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    procs = []

    def start(*args):
        env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
        p = subprocess.Popen([sys.executable, str(script), *map(str, args)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env)
        procs.append(p)
        line = p.stdout.readline()
        assert line.strip() == "ready", p.stderr.read()
        return p

    yield start
    for p in procs:
        if p.poll() is None:
            p.kill()
        p.wait(10)
        p.stdout.close()
        p.stderr.close()


PREVIOUS = {"trajectory.csv": "t,q1\n0,0\n", "joint_1.png": "png-1\n", "energy.png": "energy\n",
            "report.json": '{"run": 0}\n'}


# ---------------------------------------------------------------------------
# module layout


def test_folder_still_offers_the_names_other_modules_import():
    """The folder's helpers live in their own modules; callers keep importing them from ``output.folder``."""
    assert all(hasattr(folder_module, name) for name in folder_module.__all__)
    for name in ("safe_folder_name", "child_folder", "check_target", "publish_single", "MAX_NAME_BYTES"):
        assert getattr(folder_module, name) is getattr(targets_module, name), name
    assert folder_module.MANIFEST_NAME is manifest_module.MANIFEST_NAME == ".minjerk-manifest.json"
    for module in (folder_module, lock_module, manifest_module, targets_module):
        assert sorted(module.__all__) == module.__all__, module.__name__


# ---------------------------------------------------------------------------
# file modes


@pytest.mark.parametrize("mask", [0o022, 0o077])
def test_atomic_files_get_the_mode_open_would_give(tmp_path, umask, mask):
    umask(mask)
    with open(tmp_path / "plain.txt", "w") as fh:
        fh.write("x")
    write_text(tmp_path / "atomic.txt", "x")
    with atomic_open(tmp_path / "atomic.bin", "wb") as fh:
        fh.write(b"x")
    publish_single(tmp_path / "single.csv", lambda p: p.write_text("x"))
    write_set(tmp_path / "set", {"report.json": "{}\n", "trajectory.csv": "x\n"})
    want = 0o666 & ~mask
    assert (tmp_path / "plain.txt").stat().st_mode & 0o777 == want
    for p in (tmp_path / "atomic.txt", tmp_path / "atomic.bin", tmp_path / "single.csv",
              tmp_path / "set" / "report.json", tmp_path / "set" / "trajectory.csv", tmp_path / "set" / MANIFEST_NAME):
        assert oct(p.stat().st_mode & 0o777) == oct(want), p


def test_replaced_file_keeps_its_mode_like_open(tmp_path, umask):
    umask(0o022)
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o600)
    write_text(target, "new")
    assert target.read_text() == "new" and target.stat().st_mode & 0o777 == 0o600


def test_umask_without_proc_is_still_right(monkeypatch, umask):
    def no_proc(*args, **kwargs):
        raise FileNotFoundError(errno.ENOENT, "No such file or directory", "/proc/self/status")

    monkeypatch.setattr(files, "open", no_proc, raising=False)
    umask(0o027)
    assert files.default_file_mode() == 0o640
    assert os.umask(0o027) == 0o027  # the fallback restored it


# ---------------------------------------------------------------------------
# JSON refusal


@pytest.mark.parametrize("value, text", [(math.inf, "inf"), (-math.inf, "-inf"), (math.nan, "nan"),
                                         (np.float32("inf"), "inf"), (np.float64("nan"), "nan")])
def test_to_json_refuses_non_finite_with_its_key_path(value, text):
    data = {"joints": [{"cost": 1.0}, {"cost": 2.0}, {"cost": value}]}
    with pytest.raises(NumericalError) as info:
        to_json(data, source="report.json")
    assert str(info.value) == f"report.json: joints[2].cost is {text}"
    assert exit_status(type(info.value)) == 3
    with pytest.raises(NumericalError, match=r"^joints\[2\]\.cost is"):
        to_json(data)


def test_to_json_refuses_inside_arrays_and_keeps_none():
    with pytest.raises(NumericalError, match=r"^r\.json: traces\.energy\[1\]\[0\] is nan$"):
        to_json({"traces": {"energy": np.array([[1.0, 2.0], [np.nan, 3.0]])}}, source="r.json")
    text = to_json({"a": None, "b": np.array([1.5, 2.0]), "c": np.int64(3), "d": np.bool_(True), "e": (1, 2.5)})
    assert json.loads(text) == {"a": None, "b": [1.5, 2.0], "c": 3, "d": True, "e": [1, 2.5]}


def test_write_json_refusal_names_the_file_and_leaves_nothing(tmp_path):
    with pytest.raises(NumericalError, match=r"report\.json: x is inf$"):
        write_json(tmp_path / "report.json", {"x": float("inf")})
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------
# OS errors


class _FailingFile:
    """A file object whose writes fail like a full disk."""

    def __init__(self, fh):
        self._fh = fh

    def write(self, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()


def _inject(monkeypatch, where: str, code: int) -> None:
    error = OSError(code, os.strerror(code))
    if where == "write":
        real = os.fdopen
        monkeypatch.setattr(os, "fdopen", lambda *a, **k: _FailingFile(real(*a, **k)))
    elif where == "create":
        import tempfile

        def mkstemp(*a, **k):
            raise error
        monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    else:
        real_replace = os.replace

        def replace(src, dst):
            if not Path(dst).name.startswith("."):
                raise error
            real_replace(src, dst)
        monkeypatch.setattr(os, "replace", replace)


@pytest.mark.parametrize("where, code", [("write", errno.ENOSPC), ("create", errno.EROFS), ("rename", errno.EACCES)])
def test_os_error_becomes_output_error_naming_the_file(tmp_path, monkeypatch, where, code):
    _inject(monkeypatch, where, code)
    with pytest.raises(OutputError) as info:
        write_text(tmp_path / "trajectory.csv", "x\n")
    assert str(info.value) == f"{tmp_path / 'trajectory.csv'}: cannot write: {os.strerror(code)}"
    assert exit_status(type(info.value)) == 3 and isinstance(info.value, MinjerkError) and info.value.errno == code
    assert list(tmp_path.iterdir()) == []
    again = pickle.loads(pickle.dumps(info.value))  # crosses a batch's process pool intact
    assert (str(again), again.path, again.errno) == (str(info.value), info.value.path, code)


def test_enospc_inside_a_folder_names_the_target_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = Path("minjerk-out/puma")
    write_set(target, PREVIOUS)
    before = snapshot(target)
    real = os.fdopen
    with pytest.raises(OutputError) as info:
        with OutputFolder(target) as out:
            write_text(out.path("report.json"), "{}\n")
            monkeypatch.setattr(os, "fdopen", lambda *a, **k: _FailingFile(real(*a, **k)))
            write_text(out.path("trajectory.csv"), "x\n")
    assert str(info.value) == "minjerk-out/puma/trajectory.csv: cannot write: No space left on device"
    assert info.value.path == "minjerk-out/puma/trajectory.csv"
    assert snapshot(target) == before
    assert leftovers(target.parent, target) == []


def test_numerical_error_inside_a_folder_names_the_target_file(tmp_path):
    target = tmp_path / "puma"
    with pytest.raises(NumericalError) as info:
        with OutputFolder(target) as out:
            write_json(out.path("report.json"), {"joints": [{"cost": float("inf")}]})
    assert str(info.value) == f"{target / 'report.json'}: joints[0].cost is inf"
    assert not target.exists() and leftovers(tmp_path) == []


@pytest.fixture
def small_tmpfs(tmp_path):
    """A 128 KiB tmpfs (needs root); skipped where mounting is not allowed."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=128k", "tmpfs", str(mnt)],
                              capture_output=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        pytest.skip("mount is not available")
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.decode(errors='replace').strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=10)


def test_real_disk_full(small_tmpfs):
    target = small_tmpfs / "puma"
    write_set(target, PREVIOUS)
    before = snapshot(target)
    with pytest.raises(OutputError) as info:
        with OutputFolder(target) as out:
            write_text(out.path("report.json"), "{}\n")
            with atomic_open(out.path("joint_1.png"), "wb") as fh:
                for _ in range(64):
                    fh.write(b"x" * 16384)
    assert str(info.value) == f"{target / 'joint_1.png'}: cannot write: No space left on device"
    assert snapshot(target) == before
    assert sorted(p.name for p in small_tmpfs.iterdir()) == ["puma"]


def test_mount_point_target_is_staged_inside_it(small_tmpfs):
    # staging beside a mount point would be on another filesystem: renames would fail
    write_set(small_tmpfs, {"trajectory.csv": "x\n", "report.json": "{}\n"})
    assert sorted(p.name for p in small_tmpfs.iterdir()) == [MANIFEST_NAME, "report.json", "trajectory.csv"]
    assert leftovers(small_tmpfs.parent) == []


# ---------------------------------------------------------------------------
# names

AWKWARD_CHARS = st.sampled_from(list("./\\\x00\x1b\n\t :*?\"<>|é日\u202e\u0301\udcff～／-_~"))
AWKWARD = st.one_of(AWKWARD_CHARS, st.sampled_from(["..", "con", "NUL", "\x1b[31m"]))
STEMS = st.one_of(
    st.text(),
    st.text(alphabet=AWKWARD_CHARS, max_size=30),
    st.lists(st.one_of(AWKWARD, st.text(max_size=5)), max_size=20).map("".join),
    st.text(min_size=90, max_size=400),
    st.sampled_from(["", ".", "..", "...", "/", "a/../..", "\x1b[31m", ".hidden", "-", "_", "..__..", "é" * 200]),
)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(stem=STEMS)
def test_safe_folder_name_is_one_component_inside_base(tmp_path_factory, stem):
    name = safe_folder_name(stem)
    assert name and name not in (".", "..") and not name.startswith(".")
    assert "/" not in name and "\\" not in name and "\x00" not in name
    assert not any(unicodedata.category(c).startswith("C") for c in name)
    assert len(name.encode("utf-8")) <= MAX_NAME_BYTES
    assert Path(name).parts == (name,)
    assert safe_folder_name(name) == name
    base = tmp_path_factory.getbasetemp()
    child = child_folder(base, name)
    assert child == base / name and child.resolve().parent == base.resolve()


@settings(max_examples=60, deadline=None)
@given(stem=STEMS)
def test_safe_folder_names_are_accepted_by_the_filesystem(tmp_path_factory, stem):
    base = tmp_path_factory.getbasetemp() / "names"
    base.mkdir(exist_ok=True)
    name = safe_folder_name(stem)
    (base / name).mkdir(exist_ok=True)
    assert (base / name).is_dir() and (base / name).parent == base
    write_set(base / name, {"report.json": "{}\n"})  # its lock and staging names fit too


def test_safe_folder_name_examples():
    assert safe_folder_name("puma560") == "puma560"
    assert safe_folder_name("..") == safe_folder_name("") == safe_folder_name("._.") == "knots"
    assert safe_folder_name("my arm") == safe_folder_name("my_arm")  # documented collision
    long = [safe_folder_name("a" * 300 + s) for s in "xy"]
    assert long[0] != long[1] and all(len(n) == MAX_NAME_BYTES for n in long)
    assert safe_folder_name("con") == "_con"


@pytest.mark.parametrize("name", ["", ".", "..", "a/b", "/etc", "a\\b", "x\x00"])
def test_child_folder_refuses_non_components(tmp_path, name):
    with pytest.raises(InputError):
        child_folder(tmp_path, name)


def test_child_folder_refuses_a_symlink_leading_out(tmp_path):
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "link").symlink_to(tmp_path)
    with pytest.raises(InputError):
        child_folder(tmp_path / "base", "link")


@pytest.mark.parametrize("name", ["a/b", ".hidden", "..", "", MANIFEST_NAME])
def test_path_refuses_bad_file_names(tmp_path, name):
    with OutputFolder(tmp_path / "out") as out:
        with pytest.raises(ValueError):
            out.path(name)


# ---------------------------------------------------------------------------
# targets


def test_check_target(tmp_path):
    check_target(tmp_path / "missing" / "deeper")
    (tmp_path / "empty").mkdir()
    check_target(tmp_path / "empty")
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"file: exists and is not a folder$") as info:
        check_target(tmp_path / "file")
    assert exit_status(type(info.value)) == 2
    with pytest.raises(InputError, match="is not a folder"):
        check_target(tmp_path / "file" / "sub")


def test_file_target_is_refused_before_any_work(tmp_path):
    (tmp_path / "puma").write_text("mine")
    with pytest.raises(InputError, match=r"puma: exists and is not a folder"):
        OutputFolder(tmp_path / "puma").__enter__()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["puma"]


@pytest.mark.parametrize("state", ["missing", "missing parent", "empty"])
def test_new_or_empty_target(tmp_path, state):
    target = tmp_path / "a" / "puma" if state == "missing parent" else tmp_path / "puma"
    if state == "empty":
        target.mkdir()
    out = write_set(target, {"report.json": "{}\n", "trajectory.csv": "x\n"})
    assert sorted(p.name for p in target.iterdir()) == [MANIFEST_NAME, "report.json", "trajectory.csv"]
    assert out.files == [target / "report.json", target / "trajectory.csv"]
    assert manifest(target) == ["report.json", "trajectory.csv"]
    assert leftovers(target.parent) == []


def test_current_folder_as_target(tmp_path, monkeypatch):
    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    write_set(Path("."), {"report.json": "{}\n"})
    assert sorted(p.name for p in (tmp_path / "here").iterdir()) == [MANIFEST_NAME, "report.json"]
    assert leftovers(tmp_path) == []


# ---------------------------------------------------------------------------
# publishing


def test_publish_replaces_removes_recorded_and_keeps_the_users_files(tmp_path):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    (target / "notes.txt").write_text("mine")
    (target / "overview.png").write_text("my own plot")  # output-like name, never recorded
    write_set(target, {"trajectory.csv": "new\n", "report.json": '{"run": 1}\n', "joint_1.png": "png-new\n"})
    assert snapshot(target) == {
        MANIFEST_NAME: (target / MANIFEST_NAME).read_bytes(), "joint_1.png": b"png-new\n",
        "notes.txt": b"mine", "overview.png": b"my own plot", "report.json": b'{"run": 1}\n',
        "trajectory.csv": b"new\n"}
    assert manifest(target) == ["joint_1.png", "report.json", "trajectory.csv"]  # energy.png was ours: gone
    assert leftovers(tmp_path, target) == []


def test_publish_order_marker_removed_first_and_moved_last(tmp_path, monkeypatch):
    target = tmp_path / "puma"
    write_set(target, {"a.png": "1", "b.png": "1", "report.json": "1"})
    events, seen = [], {}
    real_replace, real_unlink = os.replace, os.unlink

    def replace(src, dst):
        if Path(dst).parent == target:
            events.append(("replace", Path(dst).name))
        real_replace(src, dst)

    def unlink(path, *a, **k):
        if Path(path).parent == target:
            events.append(("unlink", Path(path).name))
            if Path(path).name == "report.json":
                seen["manifest"] = manifest(target)
        real_unlink(path, *a, **k)

    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(os, "unlink", unlink)
    write_set(target, {"report.json": "2", "a.png": "2", "c.png": "2"})
    assert events == [("replace", MANIFEST_NAME), ("unlink", "report.json"), ("replace", "a.png"),
                      ("replace", "c.png"), ("unlink", "b.png"), ("replace", MANIFEST_NAME),
                      ("replace", "report.json")]
    assert seen["manifest"] == ["a.png", "b.png", "c.png", "report.json"]  # intent: old and new
    assert manifest(target) == ["a.png", "c.png", "report.json"]


def test_explicit_publish(tmp_path):
    target = tmp_path / "puma"
    with OutputFolder(target) as out:
        write_text(out.path("report.json"), "{}")
        assert out.publish() == [target / "report.json"]
        with pytest.raises(RuntimeError):
            out.path("late.csv")
    assert (target / "report.json").read_text() == "{}" and leftovers(tmp_path) == []


def test_tampered_manifest_cannot_delete_outside(tmp_path):
    target = tmp_path / "puma"
    write_set(target, {"report.json": "{}"})
    (tmp_path / "victim.txt").write_text("keep")
    (target / ".hidden").write_text("keep")
    (target / "notes.txt").write_text("keep")
    (target / MANIFEST_NAME).write_text(json.dumps({"tool": "minjerk", "format": 1, "files": [
        "../victim.txt", str(tmp_path / "victim.txt"), ".hidden", "notes.txt", "report.json"]}))
    write_set(target, {"report.json": "{}"})
    assert (tmp_path / "victim.txt").read_text() == "keep" and (target / ".hidden").read_text() == "keep"
    assert (target / "notes.txt").read_text() == "keep"  # a name minjerk never writes
    (target / MANIFEST_NAME).write_text("not json")
    with pytest.raises(InputError, match=r"report\.json: exists and was not written by minjerk"):
        write_set(target, {"trajectory.csv": "x", "report.json": "{}"})
    assert (target / "report.json").exists() and not (target / "trajectory.csv").exists()  # nothing deleted


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_exception_leaves_the_previous_set_byte_identical(tmp_path, exc):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    before = snapshot(target)
    with pytest.raises(type(exc)):
        with OutputFolder(target) as out:
            write_text(out.path("trajectory.csv"), "new\n")
            write_text(out.path("report.json"), "new\n")
            raise exc
    assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["puma"]
    write_set(target, {"report.json": "again"})  # lock released


def test_leftovers_of_killed_runs_are_removed(tmp_path):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    stale = tmp_path / ".puma.staging-999999999-abc_1234"
    stale.mkdir()
    (stale / STAGING_MARK).write_bytes(STAGING_SIGNATURE)  # as every staging folder starts
    (stale / "trajectory.csv").write_text("old staged")
    unmarked = tmp_path / ".puma.staging-999999998-user_dir"  # named like one, not made by minjerk
    unmarked.mkdir()
    (unmarked / "thesis.tex").write_text("mine")
    killed_early = tmp_path / ".puma.staging-999999997-abcdefgh"  # killed before its mark: empty
    killed_early.mkdir()
    killed_marking = tmp_path / ".puma.staging-999999996-abcdefgh"  # killed while writing its mark
    killed_marking.mkdir()
    (killed_marking / STAGING_MARK).write_bytes(STAGING_SIGNATURE[:5])
    half_and_mine = tmp_path / ".puma.staging-999999995-abcdefgh"  # a cut-short mark beside a user's file
    half_and_mine.mkdir()
    (half_and_mine / STAGING_MARK).write_bytes(b"")
    (half_and_mine / "notes.txt").write_text("mine")
    not_ours = tmp_path / ".puma.staging-999999994-abcdefgh"  # a mark file minjerk did not write
    not_ours.mkdir()
    (not_ours / STAGING_MARK).write_bytes(b"something else")
    (tmp_path / ".puma.lock").write_bytes(SIGNATURE)  # a killed run's lock
    (target / ".trajectory.csv.k3j_x9z0.tmp").write_text("half")
    (target / ".notes").write_text("mine")
    other = tmp_path / ".puma.staging-1-x.staging-2-abcdefgh"  # belongs to a folder named "puma.staging-1-x"
    other.mkdir()
    write_set(target, PREVIOUS)
    assert not stale.exists() and not (target / ".trajectory.csv.k3j_x9z0.tmp").exists()
    assert (target / ".notes").exists() and other.exists()
    assert (unmarked / "thesis.tex").read_text() == "mine" and not killed_early.exists()
    assert not killed_marking.exists()
    assert (half_and_mine / "notes.txt").read_text() == "mine" and (not_ours / STAGING_MARK).exists()
    assert not (tmp_path / ".puma.lock").exists()


# ---------------------------------------------------------------------------
# killed, interrupted and concurrent runs


def test_sigkill_mid_write_then_a_clean_run(tmp_path, child):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    before = snapshot(target)
    p = child(target, "write")
    time.sleep(0.1)
    p.send_signal(signal.SIGKILL)
    p.wait(10)
    assert any(".staging-" in n for n in leftovers(tmp_path))  # what a killed run leaves
    assert snapshot(target) == before
    write_set(target, {"trajectory.csv": "clean\n", "report.json": "{}\n"})
    assert leftovers(tmp_path, target) == []
    assert sorted(p.name for p in target.iterdir()) == [MANIFEST_NAME, "report.json", "trajectory.csv"]


def test_sigkill_mid_publish_then_a_clean_run(tmp_path, child):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    p = child(target, "publish")
    assert not (target / "report.json").exists()  # a mixed set is visibly incomplete
    p.send_signal(signal.SIGKILL)
    p.wait(10)
    write_set(target, {"trajectory.csv": "clean\n", "joint_1.png": "png\n", "report.json": "{}\n"})
    # joint_2.png of the killed run was recorded before it was moved in, so it is gone too
    assert sorted(p.name for p in target.iterdir()) == [MANIFEST_NAME, "joint_1.png", "report.json",
                                                         "trajectory.csv"]
    assert leftovers(tmp_path, target) == []


def test_sigint_cleans_up_on_the_way_out(tmp_path, child):
    target = tmp_path / "puma"
    write_set(target, PREVIOUS)
    before = snapshot(target)
    p = child(target, "write")
    p.send_signal(signal.SIGINT)
    assert p.wait(10) != 0
    assert "KeyboardInterrupt" in p.stderr.read()
    assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["child.py", "puma"]


@pytest.mark.slow
def test_second_run_is_refused_while_the_first_writes(tmp_path, child):
    target = tmp_path / "minjerk-out" / "puma"
    release = tmp_path / "release"
    p = child(target, "hold", release)
    with pytest.raises(FolderBusyError) as info:
        OutputFolder(target).__enter__()
    assert str(info.value) == f"{target}: another minjerk run is writing this folder"
    assert exit_status(type(info.value)) == 2
    start = time.monotonic()
    with pytest.raises(FolderBusyError):
        OutputFolder(target, lock_timeout=0.3).__enter__()
    assert time.monotonic() - start >= 0.3
    threading.Timer(0.3, release.touch).start()
    start = time.monotonic()
    write_set(target, {"report.json": "second\n"}, lock_timeout=20)
    assert time.monotonic() - start >= 0.2
    assert p.wait(10) == 0
    assert (target / "report.json").read_text() == "second\n"
    assert leftovers(target.parent, target) == []


def test_two_folders_in_one_process_exclude_each_other(tmp_path):
    target = tmp_path / "puma"
    with OutputFolder(target) as out:
        write_text(out.path("report.json"), "1")
        with pytest.raises(FolderBusyError, match="another minjerk run"):
            OutputFolder(target).__enter__()
    with OutputFolder(target):
        pass


# ---------------------------------------------------------------------------
# one-file commands


def test_publish_single_writes_and_refuses_the_input(tmp_path):
    src = tmp_path / "traj.csv"
    src.write_text("input")
    with pytest.raises(InputError) as info:
        publish_single(src, lambda p: p.write_text("x"), same_as=src)
    assert str(info.value) == f"{src}: the output would overwrite the input" and exit_status(type(info.value)) == 2
    (tmp_path / "alias.csv").symlink_to(src)
    with pytest.raises(InputError, match="alias.csv: is a symbolic link; give the file it points to"):
        publish_single(tmp_path / "alias.csv", lambda p: p.write_text("x"), same_as=src)
    assert (tmp_path / "alias.csv").is_symlink() and src.read_text() == "input"
    out = publish_single(tmp_path / "sub" / "X.csv", lambda p: write_text(p, "t\n"), same_as=src)
    assert out.read_text() == "t\n" and src.read_text() == "input"
    with pytest.raises(InputError, match="is a folder"):
        publish_single(tmp_path / "sub", lambda p: None)


def test_publish_single_failure_keeps_the_old_file(tmp_path, monkeypatch):
    out = tmp_path / "X.json"
    out.write_text("old")

    def broken(p):
        p.write_text("partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        publish_single(out, broken)
    real = os.fdopen
    monkeypatch.setattr(os, "fdopen", lambda *a, **k: _FailingFile(real(*a, **k)))
    with pytest.raises(OutputError) as info:
        publish_single(out, lambda p: write_text(p, "new"))
    assert str(info.value) == f"{out}: cannot write: No space left on device"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["X.json"] and out.read_text() == "old"
