"""Figures encoded in a forked child process while this process draws the others.

Drawing is pure Python and C++ under the GIL, so threads cannot share it
out; on a machine with a second CPU a child process forked after matplotlib
is imported can.  The child gets a copy of everything (the data, the loaded
modules, the fonts), encodes its figures as PNG bytes and sends them back
through a pipe with the warnings it raised; it writes none of the output
files.  This process writes every file itself and raises the child's warnings
again, so the output folder and what the user sees are the same whichever
process drew what.

The child only ever speeds things up: when it cannot be forked, fails, dies
or takes longer than :func:`_deadline`, its figures are drawn again here, so
the outcome (files or an error) is what drawing everything here would give.
It dies with this process (``PR_SET_PDEATHSIG``), and a Ctrl-C cannot fall
between the fork and the moment this process knows its child.  It is used on
Linux only (elsewhere there is no fork, or one that system frameworks do not
survive), with a second CPU, and only where the process has asked for it with
:func:`draw_beside`: the command line does, for its own process; a library
call never forks a process it does not own (a robot's node may not want a
copy of itself, or the page faults a fork costs it) unless told to.

A fork of a process whose polars thread pool is running can deadlock a child
that uses polars; this child never does (it draws and encodes), and the
deadline bounds what any other surprise could cost.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import select
import signal
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from minjerk_cli.resources import usable_cpus

__all__ = ["beside", "draw_beside", "platform_can_fork"]

#: Draw part of the figures in a forked child (where the platform allows it): off until asked for.
_ENABLED = False
#: The child is waited for at least this long once this process has drawn its share [s].
_MIN_WAIT = 5.0
_PR_SET_PDEATHSIG = 1

Encoded = list[tuple[Path, bytes]]


def draw_beside(enabled: bool) -> None:
    """Allow or forbid (the default) drawing figures in a forked child, for the rest of this process.

    Parameters
    ----------
    enabled : bool
        True: where the platform can (Linux, a second CPU), the plan's overview
        PNG is drawn in a forked child while the joint figures are drawn here;
        the files are the same byte for byte.
    """
    global _ENABLED
    _ENABLED = bool(enabled)


def platform_can_fork() -> bool:
    """Whether this platform and process could draw beside a forked child at all."""
    return sys.platform.startswith("linux") and hasattr(os, "fork") and usable_cpus() >= 2


def _can_fork() -> bool:
    return _ENABLED and platform_can_fork()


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
    child = None
    try:
        if _can_fork():
            with _sigint_blocked():  # a Ctrl-C is taken after `child` is known, not between
                child = _fork(theirs)
        start = time.monotonic()
        paths = mine()
        sent = _collect(child, _deadline(time.monotonic() - start)) if child else None
    except BaseException:
        if child:
            child.stop()
        raise
    if sent is None:  # no child, or nothing usable from it: the same figures, drawn here
        encoded = theirs()
    else:
        encoded, caught = sent
        for category, message, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
    return paths + [write(path, data) for path, data in encoded]


def _deadline(own: float) -> float:
    """When to give up on the child: a generous multiple of what this process's own share took."""
    return time.monotonic() + max(_MIN_WAIT, 10.0 * own)


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """Ctrl-C held back in this thread (delivered on exit) where the platform can."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class _Child:
    """A forked child and the read end of its pipe, each given up exactly once.

    A pid reaped is never signalled again (the number may belong to another
    process by then), and a descriptor closed is never closed again (the number
    may belong to another thread's file by then).
    """

    def __init__(self, pid: int, fd: int):
        self.pid, self.fd = pid, fd
        self.reaped = self.closed = False

    def wait(self) -> int | None:
        """Reap the child; its wait status, or None when it was reaped elsewhere."""
        try:
            return os.waitpid(self.pid, 0)[1]
        except ChildProcessError:
            return None
        finally:
            self.reaped = True

    def stop(self) -> None:
        """Kill and reap the child unless it is reaped; close the pipe unless it is closed."""
        if not self.reaped:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.wait()
        self.close()

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            os.close(self.fd)


def _fork(theirs: Callable[[], Encoded]) -> _Child | None:
    """Start the child, or None when it cannot be started."""
    try:
        read, write = os.pipe()
    except OSError:
        return None
    parent = os.getpid()
    try:
        with warnings.catch_warnings():
            # Python 3.12+ warns that a fork of a threaded process may deadlock in the
            # child; this child takes no lock another thread may hold (it draws and
            # encodes), and a child that hangs anyway is killed at the deadline
            warnings.filterwarnings("ignore", message=".*fork", category=DeprecationWarning)
            pid = os.fork()
    except OSError:
        os.close(read)
        os.close(write)
        return None
    if pid == 0:
        _child(theirs, parent, read, write)
    os.close(write)
    return _Child(pid, read)


def _child(theirs: Callable[[], Encoded], parent: int, read: int, write: int) -> None:
    """The child's whole life: encode, send, leave without running the parent's exit handlers."""
    status = 1
    try:
        os.close(read)
        _die_with(parent)
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it at once, as it ends the parent
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        with warnings.catch_warnings(record=True) as caught:
            encoded = theirs()
        notes = [(_picklable(w.category), str(w.message), w.filename, w.lineno) for w in caught]
        payload = memoryview(pickle.dumps((encoded, notes), protocol=pickle.HIGHEST_PROTOCOL))
        while payload:
            payload = payload[os.write(write, payload):]
        status = 0
    except BaseException:  # noqa: BLE001 - any failure: the parent draws these figures itself
        pass
    finally:
        os._exit(status)


def _die_with(parent: int) -> None:
    """Have the kernel kill this child when its parent dies, so no orphan keeps drawing (and the folder lock)."""
    libc = ctypes.CDLL(None)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request took hold
        os._exit(1)


def _picklable(category: type) -> type:
    try:
        pickle.dumps(category)
    except Exception:  # noqa: BLE001 - a warning class defined where pickle cannot find it
        return UserWarning
    return category


def _collect(child: _Child, deadline: float) -> tuple[Encoded, list] | None:
    """The child's PNGs and warnings, or None when it failed or missed the deadline (then it is stopped)."""
    chunks = []
    try:
        poll = select.poll()  # not select.select: it refuses descriptors numbered 1024 and above
        poll.register(child.fd, select.POLLIN)
        while True:
            left = deadline - time.monotonic()
            if left <= 0 or not poll.poll(left * 1000.0):
                return None
            chunk = os.read(child.fd, 1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
        status = child.wait()
        # reaped elsewhere (SIGCHLD ignored, say): a whole message is a finished child
        if status is not None and (not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0):
            return None
        encoded, caught = pickle.loads(b"".join(chunks))
        return [(Path(path), bytes(data)) for path, data in encoded], list(caught)
    except Exception:  # noqa: BLE001 - a truncated message, a failed read: draw them here
        return None
    finally:
        child.stop()
