"""Reading an input file: its bytes or UTF-8 text, or one line saying why not.

Every reader (knot files, robot descriptions, trajectory CSVs) opens its
file through :func:`read_bytes`, so a missing file, a folder and an
unreadable file are refused the same way everywhere.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from minjerk_cli.errors import InputError
from minjerk_cli.messages import brief

__all__ = ["read_bytes", "read_text"]


def read_bytes(path: str | Path, expected: str, source: str | None = None) -> bytes:
    """An input file's bytes, or an InputError naming it (``source``, default ``path``) and the reason.

    Only a regular file is read: a folder, a named pipe, a socket or a device
    is refused before a byte is read (a pipe with no writer would otherwise
    block forever), and the check is made on the opened file, so it cannot be
    swapped for another in between.

    Examples
    --------
    >>> import os, tempfile
    >>> fifo = os.path.join(tempfile.mkdtemp(), "knots.yaml")
    >>> os.mkfifo(fifo)
    >>> read_bytes(fifo, "a knot file", source="knots.yaml")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: knots.yaml: is a named pipe, not a regular file; expected a knot file
    """
    source = str(path) if source is None else source
    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise InputError(f"{brief(source)}: expected the path of {expected}, got {type(path).__name__}")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(f"{source}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{source}: is a folder, expected {expected}") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{source}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        if stat.S_ISDIR(mode):
            raise InputError(f"{source}: is a folder, expected {expected}")
        raise InputError(f"{source}: is {_kind(mode)}, not a regular file; expected {expected}")
    with os.fdopen(fd, "rb") as fh:
        try:
            return fh.read()
        except OSError as exc:
            raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return "not a file"


def read_text(path: str | Path, expected: str = "a knot file (.yaml, .yml or .csv)") -> str:
    """A UTF-8 input file's text (a leading BOM dropped), or an InputError naming the file and the reason."""
    data = read_bytes(path, expected)
    try:
        return data.decode("utf-8-sig")  # a spreadsheet's CSV may start with a BOM
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8") from None
