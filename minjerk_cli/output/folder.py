"""Output folders written as a unit: staged beside the target, locked, published last.

A plan writes several files (trajectory, report, plots) into one folder.  An
:class:`OutputFolder` makes that set behave like one file:

* the files are written into a private staging folder next to the target,
  so a failed, interrupted or killed run never mixes its files with the
  previous set;
* an exclusive lock keeps two runs from writing the same folder at once;
* publishing moves the staged files in with ``report.json`` last, so its
  presence marks a complete set, and removes only files an earlier run
  recorded (in ``.minjerk-manifest.json``) writing; anything else a user put
  there stays.

:func:`safe_folder_name` and :func:`child_folder` turn knot-file stems into
folder names that cannot leave their base folder, and :func:`publish_single`
gives a one-file command the same all-or-nothing write.
"""

from __future__ import annotations

import errno as _errno
import json
import os
import re
import shutil
import tempfile
import time
import unicodedata
import zlib
from collections.abc import Callable
from pathlib import Path

from minjerk_cli.errors import FolderBusyError, InputError, MinjerkError, OutputError
from minjerk_cli.output.files import atomic_open, atomic_write

try:
    import fcntl
except ImportError:  # not POSIX: folders are written unlocked
    fcntl = None

__all__ = [
    "MANIFEST_NAME",
    "MAX_NAME_BYTES",
    "OutputError",
    "OutputFolder",
    "check_target",
    "child_folder",
    "publish_single",
    "safe_folder_name",
]

#: The file in each output folder listing the files the last run wrote.
MANIFEST_NAME = ".minjerk-manifest.json"

#: Longest name :func:`safe_folder_name` returns, in UTF-8 bytes; the lock and
#: staging names add about 40 bytes and must stay under the usual 255.
MAX_NAME_BYTES = 96

_FALLBACK_NAME = "knots"
_KEEP_PUNCTUATION = frozenset("-_.+=,@~")
_WINDOWS_RESERVED = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(10)),
                               *(f"LPT{i}" for i in range(10))})
# tempfile's random part: 8 characters of [a-z0-9_]
_TMP_FILE = re.compile(r"^\.(?P<file>.+)\.[a-z0-9_]{8}\.tmp$")
_MANIFEST_FORMAT = 1
# errors of a filesystem without flock: write unlocked rather than not at all
_NO_LOCKING = {_errno.ENOLCK, _errno.EOPNOTSUPP, _errno.ENOTSUP, _errno.EINVAL, _errno.ENOSYS}
_POLL = 0.05


# ---------------------------------------------------------------------------
# names


def safe_folder_name(stem: str) -> str:
    """A folder name made from a file stem: always one safe path component.

    Letters and digits of any script and ``- _ . + = , @ ~`` are kept;
    every other character (separators, spaces, control and format
    characters, undecodable bytes) becomes ``_``.  Leading and trailing dots
    are dropped, so the name is never hidden, ``.`` or ``..``; a name with
    nothing meaningful left becomes ``knots``.  A name longer than
    :data:`MAX_NAME_BYTES` UTF-8 bytes is cut and ends in a hash of the whole
    stem.  Windows device names (``con``, ``nul``, ...) get a ``_`` prefix.

    Distinct stems may give the same name (``a b`` and ``a_b``; ``.x`` and
    ``x``): callers that make several folders must de-duplicate.

    Parameters
    ----------
    stem : str
        A file stem, e.g. ``Path(knots).stem``.

    Returns
    -------
    str
        A non-empty name without separators, control characters or a
        leading dot; the function is idempotent.

    Examples
    --------
    >>> safe_folder_name("puma560")
    'puma560'
    >>> safe_folder_name("my robot/arm")
    'my_robot_arm'
    >>> safe_folder_name(".."), safe_folder_name(".hidden"), safe_folder_name("\\x1b[31mred")
    ('knots', 'hidden', '__31mred')
    >>> len(safe_folder_name("x" * 1000).encode())
    96
    """
    text = unicodedata.normalize("NFC", str(stem))
    name = "".join(c if c.isalnum() or c in _KEEP_PUNCTUATION else "_" for c in text)
    name = name.strip(".")
    if not name.strip("._-"):
        return _FALLBACK_NAME
    if name.split(".")[0].upper() in _WINDOWS_RESERVED:
        name = "_" + name
    raw = name.encode("utf-8")
    if len(raw) > MAX_NAME_BYTES:
        tag = f"-{zlib.crc32(text.encode('utf-8', 'surrogatepass')):08x}"
        head = raw[: MAX_NAME_BYTES - len(tag)].decode("utf-8", "ignore").rstrip(".")
        name = head + tag
    return name


def _is_component(name: str) -> bool:
    return (isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\\" not in name
            and "\0" not in name and (os.altsep is None or os.altsep not in name))


def child_folder(base: Path, name: str) -> Path:
    """``base / name``, refused if ``name`` is not one component or leads outside ``base``.

    Parameters
    ----------
    base : Path
        The folder the child must stay in.
    name : str
        One path component, e.g. from :func:`safe_folder_name`.

    Returns
    -------
    Path
        ``base / name`` as given (not resolved).

    Raises
    ------
    InputError
        ``name`` is empty, ``.``, ``..``, holds a separator or NUL, or is an
        existing symlink that resolves outside ``base`` (exit status 2).

    Examples
    --------
    >>> from pathlib import Path
    >>> child_folder(Path("minjerk-out"), "puma")
    PosixPath('minjerk-out/puma')
    >>> child_folder(Path("minjerk-out"), "..")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: minjerk-out: '..' is not a folder name inside it
    """
    base = Path(base)
    refusal = InputError(f"{base}: {name!r} is not a folder name inside it")
    if not _is_component(name):
        raise refusal
    child = base / name
    inside = Path(os.path.realpath(base))
    if Path(os.path.realpath(child)).parent != inside:
        raise refusal
    return child


def _check_file_name(name: str) -> None:
    if not _is_component(name) or name.startswith("."):
        raise ValueError(f"{name!r}: an output file name is one component without a leading dot")


# ---------------------------------------------------------------------------
# target checks


def check_target(path: Path) -> None:
    """Refuse an output folder that cannot be one, before any work.

    Parameters
    ----------
    path : Path
        The output folder; it may be missing or empty.

    Raises
    ------
    InputError
        ``path``, or the nearest existing folder above it, exists and is not a
        folder, or ``path`` names no folder (``/``) (exit status 2).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     check_target(Path(d) / "new" / "folder")  # missing is fine
    ...     _ = (Path(d) / "f").write_text("x")
    ...     try:
    ...         check_target(Path(d) / "f")
    ...     except InputError as exc:
    ...         print(str(exc).endswith("f: exists and is not a folder"))
    True
    """
    path = Path(path)
    if not _split(path)[1]:
        raise InputError(f"{path}: cannot be an output folder")
    for p in (path, *path.parents):
        if os.path.lexists(p):
            if not p.is_dir():
                where = "exists and is not a folder" if p == path else f"{p} exists and is not a folder"
                raise InputError(f"{path}: {where}")
            return


def _split(target: Path) -> tuple[Path, str]:
    """(parent, name) of ``target``, through the absolute path when the name is ``.`` or ``..``."""
    p = target if target.name not in ("", ".", "..") else Path(os.path.abspath(target))
    return p.parent, p.name


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's process, or a name we should not touch
    return True


# ---------------------------------------------------------------------------
# the folder


class OutputFolder:
    """Write a folder's files as one unit: locked, staged, published with the marker last.

    Parameters
    ----------
    target : Path
        The output folder; created on publish if missing.
    lock_timeout : float
        Seconds to wait for another run writing the same folder; ``0`` does
        not wait, ``math.inf`` waits for ever.
    marker : str
        The file whose presence marks a complete set, moved in last.

    Raises
    ------
    InputError
        On enter: ``target`` exists and is not a folder, or another run holds
        its lock past ``lock_timeout`` (exit status 2).
    OutputError
        An operating-system failure creating the lock, the staging folder or
        publishing (exit status 3); the message names the target's file.

    Notes
    -----
    *Enter* takes an exclusive ``flock`` on ``<parent>/.<name>.lock``,
    deletes what killed runs left (staging folders ``.<name>.staging-<pid>-<random>``
    and ``atomic_open`` temporaries ``.<file>.<random>.tmp`` in the target)
    and creates a fresh staging folder.  Writers write the paths
    :meth:`path` gives (or plain files directly in :attr:`staging`).

    *Publish* (on a clean exit of the ``with`` block, or called explicitly):

    1. record the union of the previous and the new file names in the
       manifest, so a crash from here on leaves no unrecorded file;
    2. delete the previous marker, so an interrupted publish leaves a set
       without ``report.json``, i.e. visibly incomplete;
    3. move the other staged files in (:func:`os.replace`);
    4. delete the files the previous manifest lists that this run did not
       write -- never any other file;
    5. write the manifest with this run's files, then move the marker in;
    6. remove the staging folder and the lock file, release the lock.

    On an exception in the block (``KeyboardInterrupt`` included) the staging
    folder is removed, the target is not touched and the lock is released;
    the exception propagates, with staging paths in its message replaced by
    the target's.  A SIGKILL leaves the staging folder and the lock file; the
    next run on the folder removes both.

    The staging folder is beside the target (same filesystem, so moves are
    renames); when the target is an existing folder on another filesystem
    than its parent (a mount point) or its parent is not writable, lock and
    staging go inside the target instead.  Where ``flock`` is not supported
    the folder is written unlocked and only staging folders of processes that
    no longer exist on this host are removed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from minjerk_cli.output.files import write_json, write_text
    >>> with tempfile.TemporaryDirectory() as d:
    ...     target = Path(d) / "puma"
    ...     with OutputFolder(target) as out:
    ...         write_text(out.path("trajectory.csv"), "t,q1\\n0,0\\n")
    ...         write_json(out.path("report.json"), {"ok": True})
    ...     sorted(p.name for p in target.iterdir()), sorted(p.name for p in Path(d).iterdir())
    (['.minjerk-manifest.json', 'report.json', 'trajectory.csv'], ['puma'])
    """

    def __init__(self, target: Path, *, lock_timeout: float = 0.0, marker: str = "report.json") -> None:
        _check_file_name(marker)
        self.target = Path(target)
        self.lock_timeout = float(lock_timeout)
        self.marker = marker
        self._parent, self._name = _split(self.target)
        self._home: Path | None = None
        self._lock_path: Path | None = None
        self._lock_fd: int | None = None
        self._locked = False
        self._staging: Path | None = None
        self._staging_name: Path | None = None
        self._published: list[str] | None = None

    # -- public -------------------------------------------------------------

    @property
    def staging(self) -> Path:
        """The folder being written (only while the block runs); put plain files directly in it."""
        if self._staging is None:
            raise RuntimeError(f"{self.target}: the output folder is not open")
        return self._staging

    @property
    def files(self) -> list[Path]:
        """The files the publish put into the target (empty before it)."""
        return [self.target / n for n in self._published or ()]

    def path(self, name: str) -> Path:
        """Where a writer writes file ``name`` of the set.

        Raises
        ------
        ValueError
            ``name`` holds a separator or starts with a dot.
        RuntimeError
            The folder is not open.
        """
        _check_file_name(name)
        return self.staging / name

    def __enter__(self) -> OutputFolder:
        if self._lock_fd is not None or self._published is not None:
            raise RuntimeError(f"{self.target}: an OutputFolder is entered once")
        check_target(self.target)
        try:
            self._parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError.from_os(self._parent, exc, "cannot create folder") from exc
        self._home = self._choose_home()
        self._lock()
        try:
            self._remove_leftovers()
            try:
                made = tempfile.mkdtemp(prefix=f".{self._name}.staging-{os.getpid()}-", dir=self._home)
            except OSError as exc:
                raise OutputError.from_os(self.target, exc, "cannot create a staging folder") from exc
            self._staging = self._staging_name = self._home / os.path.basename(made)
        except BaseException:
            self._unlock()
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc is None:
            if self._published is None and self._staging is not None:
                self.publish()
            return False
        self._close()
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            shown = self._shown(exc.filename) if exc.filename is not None else None
            if shown is not None:
                raise OutputError.from_os(shown, exc) from exc
        elif isinstance(exc, MinjerkError):
            self._rename_in(exc)
        return False

    def publish(self) -> list[Path]:
        """Move the staged files into the target (marker last) and close the folder.

        Returns
        -------
        list of Path
            The files now in the target from this run.
        """
        staging = self.staging
        current = staging
        try:
            names = sorted(e.name for e in os.scandir(staging) if e.is_file(follow_symlinks=False)
                           and _is_component(e.name) and not e.name.startswith("."))
            current = self.target
            self.target.mkdir(exist_ok=True)
            previous = self._previous_manifest()
            gone = sorted(set(previous) - set(names))
            if previous or names:
                self._write_manifest(sorted(set(previous) | set(names)))
            marker = self.target / self.marker
            if (self.marker in names or self.marker in previous) and os.path.lexists(marker):
                current = marker
                os.unlink(marker)
            for n in names:
                if n != self.marker:
                    current = self.target / n
                    os.replace(staging / n, current)
            for n in gone:
                current = self.target / n
                if os.path.lexists(current) and not current.is_dir():
                    os.unlink(current)
            self._write_manifest(names)
            if self.marker in names:
                current = marker
                os.replace(staging / self.marker, marker)
        except OSError as exc:
            raise OutputError.from_os(current, exc) from exc
        finally:
            self._close()
        self._published = names
        return self.files

    # -- internals ------------------------------------------------------------

    def _choose_home(self) -> Path:
        """Where lock and staging live: beside the target unless only inside it works."""
        try:
            if self.target.is_dir():
                if os.stat(self.target).st_dev != os.stat(self._parent).st_dev or not os.access(self._parent, os.W_OK):
                    return self.target
        except OSError:
            pass
        return self._parent

    def _lock(self) -> None:
        self._lock_path = self._home / f".{self._name}.lock"
        deadline = time.monotonic() + self.lock_timeout
        while True:
            try:
                fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
            except OSError as exc:
                raise OutputError.from_os(self.target, exc, "cannot lock") from exc
            try:
                if fcntl is None or not self._wait_flock(fd, deadline):
                    self._lock_fd, self._locked = fd, False
                    return
                # the holder before us deletes the file as it finishes: make sure we locked the current one
                try:
                    same = os.path.samestat(os.fstat(fd), os.stat(self._lock_path))
                except FileNotFoundError:
                    same = False
                if same:
                    self._lock_fd, self._locked = fd, True
                    return
                os.close(fd)
            except BaseException:
                os.close(fd)
                raise

    def _wait_flock(self, fd: int, deadline: float) -> bool:
        """Lock ``fd`` before ``deadline``; False when the filesystem cannot lock."""
        if self.lock_timeout == float("inf"):
            flags = fcntl.LOCK_EX
        else:
            flags = fcntl.LOCK_EX | fcntl.LOCK_NB
        while True:
            try:
                fcntl.flock(fd, flags)
                return True
            except BlockingIOError:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise FolderBusyError(f"{self.target}: another minjerk run is writing this folder",
                                          path=self.target) from None
                time.sleep(min(_POLL, left))
            except OSError as exc:
                if exc.errno in _NO_LOCKING:
                    return False
                raise OutputError.from_os(self.target, exc, "cannot lock") from exc

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        if self._locked:
            try:
                os.unlink(self._lock_path)  # while still holding it; see _lock
            except OSError:
                pass
        os.close(self._lock_fd)
        self._lock_fd, self._locked = None, False

    def _close(self) -> None:
        staging, self._staging = self._staging, None
        try:
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
        finally:
            self._unlock()

    def _remove_leftovers(self) -> None:
        stale = re.compile(rf"^\.{re.escape(self._name)}\.staging-(?P<pid>\d+)-[a-z0-9_]+$")
        for home in {self._parent, self.target}:
            try:
                entries = list(os.scandir(home))
            except OSError:
                continue
            for e in entries:
                m = stale.match(e.name)
                if m and e.is_dir(follow_symlinks=False) and (self._locked or not _pid_alive(int(m["pid"]))):
                    shutil.rmtree(e.path, ignore_errors=True)
        try:
            entries = list(os.scandir(self.target))
        except OSError:
            return
        for e in entries:
            if _TMP_FILE.match(e.name) and e.is_file(follow_symlinks=False):
                try:
                    os.unlink(e.path)
                except OSError:
                    pass

    def _previous_manifest(self) -> list[str]:
        """File names the last run recorded; anything unreadable counts as none."""
        try:
            with open(self.target / MANIFEST_NAME, encoding="utf-8") as fh:
                data = json.load(fh)
            files = data["files"]
        except (OSError, ValueError, KeyError, TypeError):
            return []
        if not isinstance(files, list):
            return []
        # a hand-edited manifest must not reach outside the folder or the marker rules
        return [n for n in files if isinstance(n, str) and _is_component(n) and not n.startswith(".")]

    def _write_manifest(self, names: list[str]) -> None:
        with atomic_open(self.target / MANIFEST_NAME) as fh:
            json.dump({"tool": "minjerk", "format": _MANIFEST_FORMAT, "files": names}, fh, indent=2)
            fh.write("\n")

    def _aliases(self) -> list[tuple[str, str]]:
        # kept after the staging folder is gone: errors are renamed on the way out
        staging = self._staging_name
        if staging is None:
            return []
        pairs = [(str(staging), str(self.target))]
        absolute = os.path.abspath(staging)
        if absolute != str(staging):
            pairs.append((absolute, os.path.abspath(self.target)))
        return pairs

    def _shown(self, filename) -> str | None:
        """The target's name for a file in the staging folder, None for any other file."""
        name = os.fspath(filename)
        for staged, shown in self._aliases():
            if name == staged or name.startswith(staged + os.sep):
                return shown + name[len(staged):]
        return None

    def _rename_in(self, exc: MinjerkError) -> None:
        if exc.args and isinstance(exc.args[0], str):
            text = exc.args[0]
            for staged, shown in self._aliases():
                text = text.replace(staged, shown)
            exc.args = (text, *exc.args[1:])
        if isinstance(exc, OutputError) and exc.path is not None:
            exc.path = self._shown(exc.path) or exc.path



# ---------------------------------------------------------------------------
# one file


def publish_single(path: Path, write: Callable[[Path], None], *, same_as: Path | None = None) -> Path:
    """Write one output file all-or-nothing: ``write`` fills a temporary, which then replaces ``path``.

    Parameters
    ----------
    path : Path
        The output file (``--out``); its folder is created if missing.
    write : callable
        ``write(tmp)`` writes the complete file at ``tmp`` (same folder,
        already created with the mode a plain ``open`` would give).
    same_as : Path, optional
        An input the output must not overwrite.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        ``path`` is a folder, or the same file as ``same_as``
        (``X.csv: --out would overwrite the input``), exit status 2.
    OutputError
        An operating-system failure while writing (exit status 3); no
        temporary file is left and an existing ``path`` is unchanged.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = publish_single(Path(d) / "a.csv", lambda tmp: tmp.write_text("t\\n0\\n"))
    ...     out.read_text(), sorted(p.name for p in Path(d).iterdir())
    ('t\\n0\\n', ['a.csv'])
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; the output must be a file name", keyword="out")
    if same_as is not None and path.exists() and Path(same_as).exists() and os.path.samefile(path, same_as):
        raise InputError(f"{path}: the output would overwrite the input", keyword="out")
    check_target(path.parent)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError.from_os(path, exc) from exc
    atomic_write(path, write)
    return path
