"""Atomic file writing: a temporary name in the target folder, then a rename.

A reader (or a crashed run) never sees a half-written file: the data goes to
``.<name>.<random>.tmp`` next to the target and replaces it with
:func:`os.replace` only once it is complete.  The file then has the mode a
plain :func:`open` would have given it, any operating-system failure while
writing becomes an :class:`OutputError` (exit status 3) naming the file, and
JSON output refuses non-finite numbers instead of hiding them.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from minjerk_cli.errors import MinjerkError, NumericalError, OutputError

__all__ = [
    "atomic_open",
    "atomic_write",
    "default_file_mode",
    "to_json",
    "write_json",
    "write_text",
]


# ---------------------------------------------------------------------------
# file modes

_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    """The process umask, without changing it when the kernel can tell us."""
    try:
        # Linux >= 4.7 reports it; reading it leaves the process-global value alone
        with open("/proc/self/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    # Set-and-restore is the only portable query; the lock keeps our own callers from
    # seeing each other's 0, but another thread creating a file in this instant would
    # get mode 0o666 (only reachable where /proc is missing).
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def default_file_mode(path: str | Path | None = None) -> int:
    """The permission bits a plain ``open(path, "w")`` would leave on ``path``.

    An existing file keeps its permission bits; a new one gets
    ``0o666 & ~umask``.

    Parameters
    ----------
    path : str or Path, optional
        The file about to be written; ``None`` gives the mode of a new file.

    Returns
    -------
    int
        Permission bits (no file type, no setuid/setgid/sticky bits).

    Examples
    --------
    >>> import os
    >>> old = os.umask(0o027)
    >>> oct(default_file_mode())
    '0o640'
    >>> _ = os.umask(old)
    """
    if path is not None:
        try:
            return os.stat(path).st_mode & 0o777
        except OSError:
            pass
    return 0o666 & ~_umask()


# ---------------------------------------------------------------------------
# atomic writes


def _concerns(exc: OSError, *paths: str | Path) -> bool:
    """Whether ``exc`` is about writing one of ``paths`` (a bare write error names no file)."""
    if exc.filename is None:
        return True
    return os.fspath(exc.filename) in {os.fspath(p) for p in paths}


@contextmanager
def _temporary_beside(path: Path) -> Iterator[tuple[int, str]]:
    """A temporary file (descriptor, name) beside ``path`` that replaces it when the block exits cleanly.

    The file has the mode :func:`default_file_mode` gives.  On any exception
    it is removed, and an operating-system error about it or ``path``
    becomes an :class:`OutputError` naming ``path``.
    """
    file_mode = default_file_mode(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError.from_os(path, exc) from exc
    try:
        try:
            os.fchmod(fd, file_mode)
        except BaseException:
            os.close(fd)
            raise
        yield fd, tmp
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError) and _concerns(exc, tmp, path):
            raise OutputError.from_os(path, exc) from exc
        raise


@contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file that becomes ``path`` when the block exits cleanly.

    Parameters
    ----------
    path : str or Path
        The file to write; its folder must exist.
    mode : str
        ``"w"`` (UTF-8 text, newlines untranslated) or ``"wb"``.

    Yields
    ------
    file object
        Writes go to ``.<name>.<random>.tmp`` beside ``path``.

    Raises
    ------
    OutputError
        Any operating-system failure while creating, writing, closing or
        renaming the file (exit status 3); the temporary file is removed.

    Notes
    -----
    The file gets the permission bits :func:`default_file_mode` gives (those
    of the file it replaces, else ``0o666 & ~umask``) rather than
    :func:`tempfile.mkstemp`'s private 0600.  Nothing is fsync'ed: the rename
    protects readers and crashed runs, not a power cut.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with atomic_open(Path(d) / "a.txt") as fh:
    ...         _ = fh.write("hello\\n")
    ...     (Path(d) / "a.txt").read_text(), sorted(p.name for p in Path(d).iterdir())
    ('hello\\n', ['a.txt'])
    """
    with _temporary_beside(Path(path)) as (fd, _):
        try:
            text = "b" not in mode
            fh = os.fdopen(fd, mode, encoding="utf-8" if text else None, newline="" if text else None)
        except BaseException:
            os.close(fd)
            raise
        with fh:
            yield fh


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> None:
    """Have ``write(tmp)`` fill a temporary file that becomes ``path`` when it returns.

    For writers that take a path rather than a stream.  Errors are those of
    :func:`atomic_open`; a project error whose message names the temporary
    file is made to name ``path``, the file the user knows.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     atomic_write(Path(d) / "a.txt", lambda tmp: tmp.write_text("hi\\n"))
    ...     (Path(d) / "a.txt").read_text(), sorted(p.name for p in Path(d).iterdir())
    ('hi\\n', ['a.txt'])
    """
    path = Path(path)
    tmp = None
    try:
        with _temporary_beside(path) as (fd, tmp):
            os.close(fd)
            write(Path(tmp))
    except MinjerkError as exc:
        if tmp is not None and exc.args and isinstance(exc.args[0], str):
            exc.args = (exc.args[0].replace(tmp, str(path)), *exc.args[1:])
            if isinstance(exc, OutputError) and exc.path == tmp:
                exc.path = str(path)
        raise


# ---------------------------------------------------------------------------
# JSON


def _where(keys: list) -> str:
    """``joints[2].cost`` from the keys and indices leading to a value (``joints[2] (j3).cost`` for a named entry)."""
    out = ""
    for k in keys:
        if isinstance(k, tuple):
            out += f"[{k[0]}] ({k[1]})"
        else:
            out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out or "the value"


def _nonfinite(value: float) -> str:
    return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")


def _refuse(source: str | None, keys: list, value: float) -> NumericalError:
    where = f"{_where(keys)} is {_nonfinite(value)}"
    if any(isinstance(k, tuple) for k in keys):  # a named entry (a joint): a figure of the user's data
        where += (", not a number" if math.isnan(value) else ", beyond double precision") + \
            " (values too large for their units? rescale them)"
    return NumericalError(f"{source}: {where}" if source else where)


def _jsonable(value: Any, keys: list, source: str | None) -> Any:
    # ``keys`` is one shared stack, so the path text is built only for an error
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            keys.append(str(k))
            out[str(k)] = _jsonable(v, keys, source)
            keys.pop()
        return out
    if isinstance(value, (list, tuple)):
        out = []
        for i, v in enumerate(value):
            named = isinstance(v, dict) and isinstance(v.get("name"), str)
            keys.append((i, v["name"]) if named else i)
            out.append(_jsonable(v, keys, source))
            keys.pop()
        return out
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f":
            bad = ~np.isfinite(value)
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                keys.extend(index)
                raise _refuse(source, keys, float(value[index]))
        if value.dtype.kind in "biuf":
            return value.tolist()  # all finite: no per-element walk for large arrays
        return _jsonable(value.tolist(), keys, source)
    if isinstance(value, (np.floating, float)):
        value = float(value)
        if not math.isfinite(value):
            raise _refuse(source, keys, value)
        return value
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def to_json(data: dict, source: str | None = None) -> str:
    """Strict JSON text, indented; a NaN or infinity is refused, not hidden.

    Parameters
    ----------
    data : dict
        Plain values, numpy scalars and arrays; ``None`` becomes ``null``.
    source : str, optional
        The file name to put in front of the message, e.g. ``"report.json"``.

    Returns
    -------
    str
        The JSON text with a final newline.

    Raises
    ------
    NumericalError
        A value is NaN or infinite (exit status 3); the message gives its key
        path, e.g. ``report.json: joints[2].cost is inf``.

    Examples
    --------
    >>> print(to_json({"a": 1.5, "b": None}), end="")
    {
      "a": 1.5,
      "b": null
    }
    >>> to_json({"joints": [{}, {}, {"cost": float("inf")}]}, source="report.json")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.NumericalError: report.json: joints[2].cost is inf
    """
    return json.dumps(_jsonable(data, [], source), indent=2, allow_nan=False) + "\n"


def write_json(path: str | Path, data: dict, *, source: str | None = None) -> None:
    """Write ``data`` as JSON atomically (see :func:`to_json` and :func:`atomic_open`).

    ``source`` names the file in a refusal message and defaults to ``path``;
    a refused value leaves no file behind.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_json(Path(d) / "r.json", {"x": 1})
    ...     (Path(d) / "r.json").read_text()
    '{\\n  "x": 1\\n}\\n'
    """
    text = to_json(data, source=str(path) if source is None else source)  # refuse before creating anything
    with atomic_open(path) as fh:
        fh.write(text)


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` atomically (see :func:`atomic_open`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_text(Path(d) / "a.txt", "hi")
    ...     (Path(d) / "a.txt").read_text()
    'hi'
    """
    with atomic_open(path) as fh:
        fh.write(text)
