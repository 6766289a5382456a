"""The lock that keeps two runs from writing one output folder at once.

An :class:`~minjerk_cli.output.folder.OutputFolder` takes an exclusive
``flock`` on a lock file beside its target and deletes that file, while still
holding the lock, when it is done.  The lock file is never followed through a
symbolic link, and only a regular file that minjerk made (it carries
:data:`SIGNATURE`) is ever used or deleted.  Where ``flock`` is not supported the
folder is written unlocked rather than not at all, and :func:`pid_alive`
tells a killed run's leftovers from those of a run still writing.
"""

from __future__ import annotations

import contextlib
import errno as _errno
import os
import stat
import time
from pathlib import Path

from minjerk_cli.errors import FolderBusyError, OutputError

try:
    import fcntl
except ImportError:  # not POSIX: folders are written unlocked
    fcntl = None

__all__ = [
    "SIGNATURE",
    "acquire_lock",
    "pid_alive",
    "release_lock",
]

# errors of a filesystem without flock: write unlocked rather than not at all
_NO_LOCKING = {_errno.ENOLCK, _errno.EOPNOTSUPP, _errno.ENOTSUP, _errno.EINVAL, _errno.ENOSYS}
_POLL = 0.05
#: What a lock file holds: a file of that name without it is someone else's, and is left alone.
SIGNATURE = b"minjerk output-folder lock\n"
_OPEN_FLAGS = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


def acquire_lock(path: Path, target: Path, timeout: float) -> tuple[int, bool]:
    """Open the lock file ``path`` and lock it exclusively.

    Parameters
    ----------
    path : Path
        The lock file; created if missing.
    target : Path
        The output folder it guards, named in errors.
    timeout : float
        Seconds to wait for another run holding the lock; ``0`` does not
        wait, ``math.inf`` waits for ever.

    Returns
    -------
    tuple of (int, bool)
        The open descriptor, and whether it is locked (False where the
        filesystem cannot lock).

    Raises
    ------
    FolderBusyError
        Another run holds the lock past ``timeout`` (exit status 2).
    OutputError
        The lock file cannot be opened or locked (exit status 3).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     lock = Path(d) / ".puma.lock"
    ...     fd, locked = acquire_lock(lock, Path(d) / "puma", 0.0)
    ...     release_lock(lock, fd, locked)
    ...     sorted(p.name for p in Path(d).iterdir())
    []
    """
    deadline = time.monotonic() + timeout
    while True:
        fd = _open_own(path, target)
        try:
            if fcntl is None or not _wait_flock(fd, deadline, timeout, target):
                return fd, False
            # the holder before us deletes the file as it finishes: make sure we locked the current one
            if _still_at(path, fd):
                return fd, True
            os.close(fd)
        except BaseException:
            os.close(fd)
            raise


def _open_own(path: Path, target: Path) -> int:
    """The lock file, never through a link: made here with the signature, or an existing one that carries it."""
    try:
        fd = os.open(path, _OPEN_FLAGS | os.O_EXCL, 0o666)
    except FileExistsError:
        fd = None
    except OSError as exc:
        raise _lock_error(path, target, exc) from None
    if fd is not None:
        with contextlib.suppress(OSError):  # a full disk still takes an empty lock file, and so do we
            os.pwrite(fd, SIGNATURE, 0)
        return fd
    try:
        fd = os.open(path, _OPEN_FLAGS & ~os.O_CREAT)
    except FileNotFoundError:  # the holder removed it as we looked: make our own
        return _open_own(path, target)
    except OSError as exc:
        raise _lock_error(path, target, exc) from None
    try:
        _check_signed(fd, path, target)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _lock_error(path: Path, target: Path, exc: OSError) -> OutputError:
    if exc.errno == _errno.ELOOP:
        return OutputError(f"{path}: is a symbolic link where minjerk keeps the lock of {target}; remove it",
                           path=path)
    return OutputError.from_os(target, exc, "cannot lock")


def _check_signed(fd: int, path: Path, target: Path) -> None:
    """Refuse an existing lock path that is not a regular file carrying minjerk's signature."""
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        raise OutputError(f"{path}: is not a regular file, yet minjerk keeps the lock of {target} there; "
                          "remove it", path=path)
    for _ in range(20):  # another run may have made it an instant ago and be writing the signature
        head = os.pread(fd, len(SIGNATURE) + 1, 0)
        if head == SIGNATURE:
            return
        if head:
            break
        time.sleep(_POLL / 10)
    if os.fstat(fd).st_size == 0 and fcntl is not None:
        # an empty file that a run holds locked is that run's, made on a full disk
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
            fcntl.flock(fd, fcntl.LOCK_UN)
        except OSError:
            return
    raise OutputError(f"{path}: exists and is not minjerk's lock file; move it, or choose another output folder",
                      path=path)


def _still_at(path: Path, fd: int) -> bool:
    """Whether ``path`` (not followed) is still the file ``fd`` has open."""
    try:
        return os.path.samestat(os.fstat(fd), os.lstat(path))
    except FileNotFoundError:
        return False


def _wait_flock(fd: int, deadline: float, timeout: float, target: Path) -> bool:
    """Lock ``fd`` before ``deadline``; False when the filesystem cannot lock."""
    if timeout == float("inf"):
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
                raise FolderBusyError(f"{target}: another minjerk run is writing this folder",
                                      path=target) from None
            time.sleep(min(_POLL, left))
        except OSError as exc:
            if exc.errno in _NO_LOCKING:
                return False
            raise OutputError.from_os(target, exc, "cannot lock") from exc


def release_lock(path: Path, fd: int, locked: bool) -> None:
    """Close a descriptor :func:`acquire_lock` gave, deleting the lock file first if it was locked.

    Parameters
    ----------
    path : Path
        The lock file.
    fd : int
        Its descriptor.
    locked : bool
        Whether ``fd`` holds the lock; an unlocked file stays, since another
        run may be using it.
    """
    if locked and _still_at(path, fd):
        try:
            os.unlink(path)  # while still holding it; see acquire_lock
        except OSError:
            pass
    os.close(fd)


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` may still be running on this host.

    Parameters
    ----------
    pid : int
        A process id, e.g. from a staging folder's name.

    Returns
    -------
    bool
        False only when no such process exists; a process of another user,
        or a number no process can have, counts as alive.

    Examples
    --------
    >>> import os
    >>> pid_alive(os.getpid())
    True
    """
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's process, or a name we should not touch
    return True
