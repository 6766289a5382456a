"""Figures encoded in a forked child process while this process draws the others.

Drawing is pure Python and C++ under the GIL, so threads cannot share it
out; on a machine with a second CPU a child process forked after matplotlib
is imported can.  The child gets a copy of everything (the data, the loaded
modules, the fonts), encodes its figures as PNG bytes and sends them back
through a pipe; it never touches the file system.  This process writes every
file itself, so the output folder is the same whichever process drew what.

The child only ever speeds things up: when it cannot be forked, fails, dies
or takes longer than :func:`_deadline`, its figures are drawn again here, so
the outcome (files or an error) is what drawing everything here would give.
It is not used where fork is unsafe (macOS, Windows: no fork, or a fork that
system frameworks do not survive) or where there is a single CPU.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

from minjerk_cli.resources import usable_cpus

__all__ = ["FORK_PLOTS", "beside"]

#: Draw part of the figures in a forked child where the platform allows it.
#: False draws everything in the calling process.
FORK_PLOTS = True
#: The child is waited for at least this long once this process has drawn its share [s].
_MIN_WAIT = 20.0

Encoded = list[tuple[Path, bytes]]


def _can_fork() -> bool:
    return FORK_PLOTS and sys.platform.startswith("linux") and hasattr(os, "fork") and usable_cpus() >= 2


def beside(theirs: Callable[[], Encoded], mine: Callable[[], list[Path]],
           write: Callable[[Path, bytes], Path]) -> list[Path]:
    """Run ``theirs`` in a forked child while ``mine`` runs here; write the child's PNGs with ``write``.

    Parameters
    ----------
    theirs : callable
        Draws and encodes figures; returns ``[(path, png bytes), ...]``.
    mine : callable
        Draws and writes figures here; returns their paths.
    write : callable
        ``write(path, data)`` writes one of ``theirs``'s PNGs and returns its path.

    Returns
    -------
    list of Path
        ``mine``'s paths, then ``theirs``'s, in their order.
    """
    child = _fork(theirs) if _can_fork() else None
    try:
        start = time.monotonic()
        paths = mine()
        encoded = _collect(child, _deadline(time.monotonic() - start)) if child else None
    except BaseException:
        if child:
            _stop(child)
        raise
    if encoded is None:  # no child, or nothing usable from it: the same figures, drawn here
        encoded = theirs()
    return paths + [write(path, data) for path, data in encoded]


def _deadline(own: float) -> float:
    """When to give up on the child: a generous multiple of what this process's own share took."""
    return time.monotonic() + max(_MIN_WAIT, 10.0 * own)


def _fork(theirs: Callable[[], Encoded]) -> tuple[int, int] | None:
    """Start the child; ``(pid, read end of its pipe)``, or None when it cannot be started."""
    try:
        read, write = os.pipe()
    except OSError:
        return None
    try:
        with warnings.catch_warnings():
            # Python 3.12+ warns that a fork of a threaded process may deadlock in the
            # child; this child takes no lock another thread may hold (it draws and
            # encodes), and a child that hangs anyway is killed at the deadline
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
    except OSError:
        os.close(read)
        os.close(write)
        return None
    if pid == 0:
        _child(theirs, read, write)
    os.close(write)
    return pid, read


def _child(theirs: Callable[[], Encoded], read: int, write: int) -> None:
    """The child's whole life: encode, send, leave without running the parent's exit handlers."""
    status = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it at once, as it ends the parent
        os.close(read)
        payload = pickle.dumps(theirs(), protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(payload)
        while view:
            view = view[os.write(write, view):]
        status = 0
    except BaseException:  # noqa: BLE001 - any failure: the parent draws these figures itself
        pass
    finally:
        os._exit(status)


def _collect(child: tuple[int, int], deadline: float) -> Encoded | None:
    """The child's PNGs, or None when it failed or missed the deadline (then it is stopped)."""
    pid, read = child
    chunks = []
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([read], [], [], left)[0]:
                _stop(child)
                return None
            chunk = os.read(read, 1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    except OSError:
        _stop(child)
        return None
    os.close(read)
    _, status = os.waitpid(pid, 0)
    if not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0:
        return None
    try:
        encoded = pickle.loads(b"".join(chunks))
    except Exception:  # noqa: BLE001 - a truncated message: draw them here
        return None
    return [(Path(path), bytes(data)) for path, data in encoded]


def _stop(child: tuple[int, int]) -> None:
    """Kill the child and reap it; close its pipe."""
    pid, read = child
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass
    try:
        os.close(read)
    except OSError:
        pass
