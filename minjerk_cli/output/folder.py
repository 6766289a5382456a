"""Output folders written as a unit: staged beside the target, locked, published last.

A plan writes several files (trajectory, report, plots) into one folder.  An
:class:`OutputFolder` makes that set behave like one file:

* the files are written into a private staging folder next to the target,
  so a failed, interrupted or killed run never mixes its files with the
  previous set;
* an exclusive lock (:mod:`minjerk_cli.output.lock`) keeps two runs from
  writing the same folder at once;
* publishing moves the staged files in with ``report.json`` last, so its
  presence marks a complete set, and removes only files an earlier run
  recorded (in ``.minjerk-manifest.json``, :mod:`minjerk_cli.output.manifest`)
  writing; anything else a user put there stays.

The folder names and target checks (:func:`safe_folder_name`,
:func:`child_folder`, :func:`check_target`) and the one-file
:func:`publish_single` live in :mod:`minjerk_cli.output.targets`; they are
importable from here too, as is :data:`MANIFEST_NAME`.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

from minjerk_cli.errors import InputError, MinjerkError, OutputError
from minjerk_cli.output.lock import acquire_lock, pid_alive, release_lock
from minjerk_cli.output.manifest import MANIFEST_NAME, is_output_name, read_manifest, write_manifest
from minjerk_cli.output.targets import (
    MAX_NAME_BYTES,
    _is_component,
    _split,
    check_target,
    child_folder,
    publish_single,
    safe_folder_name,
)

__all__ = [
    "MANIFEST_NAME",
    "MAX_NAME_BYTES",
    "OutputError",
    "OutputFolder",
    "STAGING_MARK",
    "STAGING_SIGNATURE",
    "check_target",
    "child_folder",
    "publish_single",
    "safe_folder_name",
]

# tempfile's random part: 8 characters of [a-z0-9_]
_TMP_FILE = re.compile(r"^\.(?P<file>.+)\.[a-z0-9_]{8}\.tmp$")


def _check_file_name(name: str) -> None:
    if not _is_component(name) or name.startswith("."):
        raise ValueError(f"{name!r}: an output file name is one component without a leading dot")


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
    that hold minjerk's mark, or are empty, or hold only a mark cut short; and
    ``atomic_open`` temporaries ``.<file>.<random>.tmp`` in the target)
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
            made = None
            try:
                made = tempfile.mkdtemp(prefix=f".{self._name}.staging-{os.getpid()}-", dir=self._home)
                # the mark that lets a later run tell a killed run's staging from a folder of the user's
                (Path(made) / STAGING_MARK).write_bytes(STAGING_SIGNATURE)
            except BaseException as exc:  # an OSError, or Ctrl-C before the mark is whole
                if made is not None:
                    shutil.rmtree(made, ignore_errors=True)  # ours, and not marked: no later run could tell
                if isinstance(exc, OSError):
                    raise OutputError.from_os(self.target, exc, "cannot create a staging folder") from exc
                raise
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
            previous = read_manifest(self.target)
            _refuse_foreign(self.target, names, previous)
            gone = sorted(set(previous) - set(names))
            if previous or names:
                write_manifest(self.target, sorted(set(previous) | set(names)))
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
                if _is_regular(current):  # a link, a pipe or a folder in its place is not what was recorded
                    os.unlink(current)
            write_manifest(self.target, names)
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
        self._lock_fd, self._locked = acquire_lock(self._lock_path, self.target, self.lock_timeout)

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        release_lock(self._lock_path, self._lock_fd, self._locked)
        self._lock_fd, self._locked = None, False

    def _close(self) -> None:
        staging, self._staging = self._staging, None
        try:
            if staging is not None:
                shutil.rmtree(staging, ignore_errors=True)
        finally:
            self._unlock()

    def _remove_leftovers(self) -> None:
        """Delete what killed runs left: marked staging folders, temporaries of minjerk's own files."""
        stale = re.compile(rf"^\.{re.escape(self._name)}\.staging-(?P<pid>\d+)-[a-z0-9_]+$")
        for home in {self._parent, self.target}:
            try:
                entries = list(os.scandir(home))
            except OSError:
                continue
            for e in entries:
                m = stale.match(e.name)
                if not (m and e.is_dir(follow_symlinks=False) and (self._locked or not pid_alive(int(m["pid"])))):
                    continue
                if _is_staging(e.path) or _half_marked(e.path):
                    shutil.rmtree(e.path, ignore_errors=True)
                else:
                    # a run killed before it marked its staging folder left it empty; only an empty one goes
                    with contextlib.suppress(OSError):
                        os.rmdir(e.path)
        try:
            entries = list(os.scandir(self.target))
        except OSError:
            return
        for e in entries:
            m = _TMP_FILE.match(e.name)
            # only a temporary of a file minjerk writes: a user's ".thesis.docx.abcdefgh.tmp" stays
            if m and (is_output_name(m["file"]) or m["file"] == MANIFEST_NAME) and e.is_file(follow_symlinks=False):
                try:
                    os.unlink(e.path)
                except OSError:
                    pass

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


#: The file every staging folder holds from its creation, and what it says.
STAGING_MARK = ".minjerk-staging"
STAGING_SIGNATURE = b"minjerk staging folder\n"


def _mark(path: str) -> bytes | None:
    """The bytes of ``path``'s regular mark file (at most one more than the signature), or None."""
    mark = os.path.join(path, STAGING_MARK)
    try:
        if not stat.S_ISREG(os.lstat(mark).st_mode):
            return None
        with open(mark, "rb") as fh:
            return fh.read(len(STAGING_SIGNATURE) + 1)
    except OSError:
        return None


def _is_staging(path: str) -> bool:
    """Whether ``path`` is a staging folder minjerk made (it holds the regular mark file minjerk wrote)."""
    return _mark(path) == STAGING_SIGNATURE


def _half_marked(path: str) -> bool:
    """Whether ``path`` holds nothing but a mark file cut short (a run killed while writing it)."""
    mark = _mark(path)
    try:
        alone = [e.name for e in os.scandir(path)] == [STAGING_MARK]
    except OSError:
        return False
    return alone and mark is not None and STAGING_SIGNATURE.startswith(mark)


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _refuse_foreign(target: Path, names: list[str], previous: list[str]) -> None:
    """Refuse to replace a file in ``target`` that no earlier run of minjerk recorded there."""
    recorded = set(previous)
    foreign = [n for n in names if n not in recorded and os.path.lexists(target / n)]
    if foreign:
        raise InputError(f"{target / foreign[0]}: exists and was not written by minjerk; move it, or choose "
                         "another output folder", keyword="out")
