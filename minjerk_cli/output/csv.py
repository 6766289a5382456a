"""Trajectory CSV: ``time`` then one column per joint, one row per sample.

Every number is written as its *shortest round-trip* decimal text: parsing the
file back gives exactly the float64 that was written (the jerk of a 1 kHz
trajectory lives in the 8th digit of its samples, so ``minjerk report`` must
read back exactly what ``plan`` scored).  Times are written the same way, so
the caller passes grid times already rounded to what the user wrote.

The engine is polars (Rust CSV writer and parser; chosen by measurement, see
``bench/bench_csv.py``): about 0.3 s to write and to read 10^6 x 7 values,
against 5 s for ``%.17g`` formatting in Python.  Without polars, or when an
address-space limit (``ulimit -v``) leaves it too little room (polars aborts
the process on a failed allocation), the module falls back to Python's
``repr`` (also shortest round-trip, but ``1e-05`` where polars writes
``0.00001``) and a row loop: the same values, 15 to 40 times slower.

Reading validates before it parses: UTF-8 (a leading BOM is allowed), a
header row with unique, clean names and a ``time`` column.  The fast parser
either gives a complete, finite float64 table or the row loop reruns to name
the line and the value of the first bad cell.
"""

from __future__ import annotations

import array
import codecs
import csv as _csv
import io
import math
import os
import sys
import unicodedata
from pathlib import Path
from typing import IO

import numpy as np

from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.output.files import atomic_open
from minjerk_cli.resources import address_space_room

#: The CSV engine of the fast paths ("python" when polars is not installed; see :func:`_polars`).
ENGINE = "polars"
#: Rows formatted per write by the pure-Python paths: bounds the text buffer.
CHUNK_ROWS = 1 << 16
#: Rows per polars batch when writing to a stream without a byte buffer.
TEXT_CHUNK_ROWS = 1 << 13

UTF8_BOM = codecs.BOM_UTF8
#: Unicode categories refused in a column name: control, format (zero-width,
#: a stray BOM), surrogates, line and paragraph separators.
_REFUSED_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})


#: Address space polars takes beyond the data: its import (the library and its own allocator,
#: about 380 MB), then on the first CSV call its thread pool and their allocator arenas (measured
#: on top of the import: 380 MB with one thread, 590 MB with two, 880 MB with four).
ENGINE_IMPORT_RESERVE = 512 << 20
ENGINE_RESERVE_BASE = 256 << 20
ENGINE_RESERVE_PER_THREAD = 256 << 20


def _engine_threads(polars=None) -> int:
    """The threads polars runs (or will run: POLARS_MAX_THREADS, else the CPUs this process may use)."""
    if polars is not None:
        return polars.thread_pool_size()
    try:
        return max(1, int(os.environ.get("POLARS_MAX_THREADS", "")))
    except ValueError:
        return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _polars(need: int = 0):
    """The polars module, or ``None`` when it is not installed or may not have the room it needs.

    polars cannot report a failed allocation; it aborts the whole process (its
    allocator even does so while freeing).  So under an address-space limit
    (``ulimit -v``) the pure-Python paths are taken, and polars is not even
    imported, unless ``need`` bytes of data and the engine's reserve fit in
    what is left.
    """
    room = address_space_room()
    loaded = sys.modules.get("polars")
    if room is not None:
        reserve = need + ENGINE_RESERVE_BASE + ENGINE_RESERVE_PER_THREAD * _engine_threads(loaded)
        if room < reserve + (0 if loaded is not None else ENGINE_IMPORT_RESERVE):
            return None
    if loaded is not None:
        return loaded
    try:
        import polars
    except ImportError:  # pragma: no cover - polars is installed in the test environment
        return None
    return polars


def engine() -> str:
    """The engine the fast paths use: ``"polars"`` or ``"python"`` (for small data; see :func:`_polars`)."""
    return ENGINE if _polars() is not None else "python"


def header(joints: tuple[str, ...], derivatives: dict[str, np.ndarray] | None = None) -> list[str]:
    """Column names: time, joints, then ``<joint>_<derivative>`` columns."""
    cols = ["time", *joints]
    if derivatives:
        for name in derivatives:
            cols.extend(f"{j}_{name}" for j in joints)
    return cols


# ---------------------------------------------------------------------------
# writing


def _header_line(names: list[str]) -> str:
    """The header row; a name with a comma, quote or line break is quoted (RFC 4180)."""
    def cell(name: str) -> str:
        if any(ch in name for ch in ',"\r\n'):
            return '"' + name.replace('"', '""') + '"'
        return name

    return ",".join(cell(n) for n in names) + "\n"


def _columns(times, samples, joints, derivatives) -> tuple[list[str], list[np.ndarray]]:
    """The header and the column blocks ``[times (K, 1), samples (K, J), derivatives...]``.

    No copies unless an input is not float64.
    """
    times = np.asarray(times, dtype=np.float64)
    samples = np.asarray(samples, dtype=np.float64)
    if times.ndim != 1:
        raise ValueError(f"times must be 1-D, got shape {times.shape}")
    if samples.ndim != 2 or samples.shape != (times.size, len(joints)):
        raise ValueError(f"samples must have shape ({times.size}, {len(joints)}), got {samples.shape}")
    blocks = [times[:, None], samples]
    for name, block in (derivatives or {}).items():
        block = np.asarray(block, dtype=np.float64)
        if block.shape != samples.shape:
            raise ValueError(f"derivative {name!r} must have shape {samples.shape}, got {block.shape}")
        blocks.append(block)
    return header(joints, derivatives), blocks


def _refuse_non_finite(destination: str, names: list[str], blocks: list[np.ndarray]) -> None:
    """NumericalError naming the first (by row, then column) non-finite value; before any write."""
    first = None  # (row, column index)
    col0 = 0
    for block in blocks:
        finite = np.isfinite(block)
        if not finite.all():
            row = int(np.argmin(finite.all(axis=1)))
            col = col0 + int(np.argmin(finite[row]))
            if first is None or row < first[0]:
                first = (row, col)
        col0 += block.shape[1]
    if first is None:
        return
    row, col = first
    value = float(np.concatenate([b[row] for b in blocks])[col])
    time = float(blocks[0][row, 0])
    raise NumericalError.at(destination, f"line {row + 2}, column {names[col]}",
                            f"non-finite value {value!r} at sample {row} (t = {time!r} s); nothing written")


def _frame(pl, blocks: list[np.ndarray]):
    """One polars column per CSV column (positional names: the header is written separately).

    One copy of the data: each strided numpy column becomes a contiguous polars column.
    """
    series = []
    for block in blocks:
        for j in range(block.shape[1]):
            series.append(pl.Series(f"c{len(series)}", block[:, j], dtype=pl.Float64))
    return pl.DataFrame(series)


def _python_lines(blocks: list[np.ndarray], start: int, stop: int) -> str:
    """Rows ``start:stop`` as CSV text via ``repr`` (shortest round-trip) — the no-polars path."""
    chunk = np.concatenate([b[start:stop] for b in blocks], axis=1)
    return "".join([",".join(map(repr, row)) + "\n" for row in chunk.tolist()])


def _table_bytes(blocks: list[np.ndarray]) -> int:
    """What the engine holds to write the blocks: one contiguous copy, and as much again for its buffers."""
    return 2 * sum(b.size for b in blocks) * 8


def _write_binary(fh: IO[bytes], names: list[str], blocks: list[np.ndarray]) -> None:
    fh.write(_header_line(names).encode("utf-8"))
    pl = _polars(_table_bytes(blocks))
    if pl is not None:
        # polars streams ~3.5 MB batches into fh.write: no full text buffer
        _frame(pl, blocks).write_csv(fh, include_header=False)
        return
    rows = blocks[0].shape[0]
    for start in range(0, rows, CHUNK_ROWS):
        fh.write(_python_lines(blocks, start, min(start + CHUNK_ROWS, rows)).encode("ascii"))


def _write_text(fh: IO[str], names: list[str], blocks: list[np.ndarray]) -> None:
    fh.write(_header_line(names))
    rows = blocks[0].shape[0]
    pl = _polars(_table_bytes(blocks))
    if pl is not None:
        frame = _frame(pl, blocks)
        for start in range(0, rows, TEXT_CHUNK_ROWS):
            fh.write(frame.slice(start, TEXT_CHUNK_ROWS).write_csv(include_header=False))
        return
    for start in range(0, rows, CHUNK_ROWS):
        fh.write(_python_lines(blocks, start, min(start + CHUNK_ROWS, rows)))


def _is_binary(fh) -> bool:
    return isinstance(fh, (io.RawIOBase, io.BufferedIOBase)) or "b" in str(getattr(fh, "mode", ""))


def _stream_name(fh) -> str:
    name = getattr(fh, "name", None)
    return name if isinstance(name, str) and name else "<stdout>"


def write_rows(fh: IO[str], times: np.ndarray, samples: np.ndarray, joints: tuple[str, ...],
               derivatives: dict[str, np.ndarray] | None = None, *, destination: str | None = None) -> None:
    """Write the CSV to an open stream (``sys.stdout`` for ``--out -``).

    A text stream with a byte buffer (``sys.stdout``, ``io.TextIOWrapper``) is flushed and
    the rows go to its buffer as bytes; other text streams get text; binary streams bytes.

    Parameters
    ----------
    times : ndarray, shape (N+1,)
        [s].
    samples : ndarray, shape (N+1, J)
        [units].
    derivatives : dict of str -> ndarray (N+1, J), optional
        Extra column groups (velocity, acceleration, jerk).
    destination : str, optional
        Name for messages; default the stream's name, else ``"<stdout>"``.

    Raises
    ------
    NumericalError
        A non-finite value (naming the destination, line and column); nothing is written.
    """
    names, blocks = _columns(times, samples, joints, derivatives)
    _refuse_non_finite(destination or _stream_name(fh), names, blocks)
    if _is_binary(fh):
        _write_binary(fh, names, blocks)
        return
    buffer = getattr(fh, "buffer", None)
    if buffer is not None:
        fh.flush()
        _write_binary(buffer, names, blocks)
        buffer.flush()
    else:
        _write_text(fh, names, blocks)


def write_trajectory(path: str | Path, times: np.ndarray, samples: np.ndarray, joints: tuple[str, ...],
                     derivatives: dict[str, np.ndarray] | None = None, *, destination: str | None = None) -> None:
    """Write the trajectory CSV atomically to ``path`` (via :func:`~minjerk_cli.output.files.atomic_open`).

    ``destination`` names the file in messages (default ``path``): the real name when
    ``path`` is itself a staging file.

    Raises
    ------
    NumericalError
        A non-finite value; checked before the file (or its temporary) is created.
    """
    names, blocks = _columns(times, samples, joints, derivatives)
    _refuse_non_finite(destination or str(path), names, blocks)
    with atomic_open(path, "wb") as fh:
        _write_binary(fh, names, blocks)


# ---------------------------------------------------------------------------
# reading


def read_trajectory(fh: IO[str], source: str):
    """Read a trajectory CSV (ours or another planner's) from an open stream.

    A UTF-8 text stream with a byte buffer is read as bytes, so the checks of
    :func:`read_trajectory_bytes` (UTF-8 with its byte offset) apply unchanged.

    Returns
    -------
    times : ndarray, shape (K,)
    values : ndarray, shape (K, J)
    joints : tuple of str

    Raises
    ------
    InputError
        See :func:`read_trajectory_bytes`.
    """
    return read_trajectory_bytes(_stream_bytes(fh, source), source)


def read_trajectory_path(path: str | Path, source: str | None = None):
    """Read a trajectory CSV file (see :func:`read_trajectory_bytes`); ``source`` defaults to ``path``."""
    from minjerk_cli.knots import read_bytes

    source = str(path) if source is None else source
    return read_trajectory_bytes(read_bytes(path, "a trajectory CSV", source), source)


def read_trajectory_bytes(data: bytes, source: str):
    """Parse a trajectory CSV held in memory.

    The header row is required: a ``time`` column and one name per column
    (unique, no leading/trailing whitespace or control characters).  Every cell
    must be a finite number; blank lines are skipped.

    Returns
    -------
    times : ndarray, shape (K,)
    values : ndarray, shape (K, J)
        Both writable, C-contiguous float64.
    joints : tuple of str
        The other columns, in file order.

    Raises
    ------
    InputError
        One line naming the source and, where it applies, the line, column and value: bytes
        that are not UTF-8, an empty input, no header row, a bad or duplicate column name, no
        time column, a ragged row, a non-numeric or non-finite cell, fewer than 2 rows.
    """
    if not isinstance(data, bytes):
        data = bytes(data)
    start = len(UTF8_BOM) if data.startswith(UTF8_BOM) else 0
    _check_utf8(data, source)
    end_of_header = data.find(b"\n", start)
    if end_of_header < 0:
        end_of_header = len(data)
    head = _parse_header(data, start, end_of_header, source)
    body = end_of_header + 1
    columns = _engine_columns(data, body, head, source) if body < len(data) else [np.empty(0)] * len(head)
    if columns is None:
        columns = _located_columns(data, body, head, source)
    rows = columns[0].size
    if rows < 2:
        raise InputError(f"{source}: needs at least 2 rows of samples, got {rows}")
    t = head.index("time")
    keep = [i for i in range(len(head)) if i != t]
    times = np.array(columns[t], dtype=np.float64)  # a writable copy (polars' arrays are read-only)
    values = np.empty((rows, len(keep)))
    for j, i in enumerate(keep):
        values[:, j] = columns[i]
    return times, values, tuple(head[i] for i in keep)


def _stream_bytes(fh, source: str) -> bytes:
    """The stream's content as UTF-8 bytes (raw bytes where the stream is UTF-8 over a buffer)."""
    if _is_binary(fh):
        return fh.read()
    buffer = getattr(fh, "buffer", None)
    if buffer is not None and _utf8_encoding(fh) and _at_start(fh):
        return buffer.read()
    try:
        text = fh.read()
    except UnicodeDecodeError as exc:
        raise InputError(f"{source}: not UTF-8: byte 0x{exc.object[exc.start]:02x} ({exc.reason}); "
                         f"save the file as UTF-8") from None
    if isinstance(text, bytes):
        return text
    try:
        return text.encode("utf-8")
    except UnicodeEncodeError as exc:  # lone surrogates (surrogateescape-decoded bytes)
        line = text.count("\n", 0, exc.start) + 1
        raise InputError.at(source, f"line {line}",
                            f"not UTF-8: undecodable character {text[exc.start]!r}; save the file as UTF-8") from None


def _utf8_encoding(fh) -> bool:
    try:
        return codecs.lookup(fh.encoding).name in ("utf-8", "utf-8-sig", "ascii")
    except (AttributeError, LookupError, TypeError):
        return False


def _at_start(fh) -> bool:
    """Nothing has been read from the text layer yet (so its buffer holds the whole content)."""
    try:
        if fh.seekable():
            return fh.tell() == 0
    except (OSError, ValueError):
        return False
    return isinstance(fh, io.TextIOWrapper)  # a pipe (stdin): read by us alone


def _check_utf8(data: bytes, source: str) -> None:
    if data.isascii():  # the common case, a fast scan without a copy
        return
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError.at(source, f"line {line}",
                            f"not UTF-8: byte 0x{data[exc.start]:02x} at byte offset {exc.start}; "
                            f"save the file as UTF-8") from None


def _parse_header(data: bytes, start: int, stop: int, source: str) -> list[str]:
    line = data[start:stop].decode("utf-8")
    if line.endswith("\r"):
        line = line[:-1]  # CRLF line ends
    if not line.strip():
        if not data[start:].strip():
            raise InputError(f"{source}: empty CSV; expected a header with a time column")
        raise InputError.at(source, "line 1", "is blank; expected a header with a time column and the joint names")
    if "\r" in line:
        raise InputError.at(source, "header", "a bare carriage return (CR) in line 1; use LF or CRLF line ends")
    try:
        head = next(_csv.reader([line], strict=True))
    except _csv.Error as exc:
        raise InputError.at(source, "header", f"malformed CSV: {exc}") from None
    if all(_is_float(c) for c in head):
        raise InputError(f"{source}: no header row: the first line is numbers; "
                         f"add a header with a time column and the joint names")
    seen: dict[str, int] = {}
    for col, name in enumerate(head, start=1):
        if not name:
            raise InputError.at(source, "header", f"column {col} has no name")
        bad = next((ch for ch in name if unicodedata.category(ch) in _REFUSED_CATEGORIES), None)
        if bad is not None:
            raise InputError.at(source, "header",
                                f"column {col} name {name!r} contains the control character U+{ord(bad):04X}")
        if name != name.strip():
            raise InputError.at(source, "header",
                                f"column {col} name {name!r} has leading or trailing whitespace; remove it")
        if name in seen:
            raise InputError.at(source, "header",
                                f"duplicate column name {name!r} (columns {seen[name]} and {col})")
        seen[name] = col
    if "time" not in head:
        raise InputError.at(source, "header", f"no 'time' column (columns: {', '.join(head)})")
    return head


def _engine_columns(data: bytes, start: int, head: list[str], source: str, first_line: int = 2,
                    skip_header: bool = True) -> list[np.ndarray] | None:
    """The columns (K,) of ``data[start:]`` parsed by the engine, or ``None`` if irregular.

    Irregular: a parse error, a ragged row, an empty cell or a blank line inside the body —
    the row loop then names it.  A complete table maps row ``r`` to line ``first_line + r``,
    so a non-finite value is named here.  ``skip_header``: ``data`` starts with the header
    line (parsed from ``data`` itself, no copy of the body).
    """
    pl = _polars(2 * (len(data) - start))  # the parsed columns and their numpy copies
    if pl is None:
        return None
    width = len(head)
    end = len(data)
    while end > start and data[end - 1] in b" \t\r\n":  # trailing blank lines are not rows
        end -= 1
    if data[end:] not in (b"", b"\n", b"\r\n"):
        data = data[:end] + b"\n"
    schema = {f"c{i}": pl.Float64 for i in range(width)}
    try:
        frame = pl.read_csv(data, has_header=False, skip_rows=1 if skip_header else 0, schema=schema,
                            raise_if_empty=False)
    except Exception:  # any parse trouble: the row loop names it
        return None
    if frame.width != width or sum(frame.null_count().row(0)) != 0:
        return None
    columns = [frame.to_series(i).to_numpy() for i in range(width)]
    bad = [(int(np.argmin(finite)), i) for i, finite in enumerate(np.isfinite(c) for c in columns)
           if not finite.all()]
    if bad:
        row, col = min(bad)
        raise InputError.at(source, f"line {first_line + row}, column {head[col]}",
                            f"non-finite value {float(columns[col][row])!r}")
    return columns


#: Bytes per chunk when locating a bad line: the engine checks each chunk, the row loop
#: reads only a chunk the engine rejects.
LOCATE_CHUNK_BYTES = 1 << 22


def _located_columns(data: bytes, body: int, head: list[str], source: str) -> list[np.ndarray]:
    """Parse the body chunk by chunk of whole lines, raising the precise error of the first bad line.

    Without the engine, or when a quote could join lines into one record, the row loop reads
    the whole body.  Returns the columns when nothing is wrong after all (blank lines).
    """
    if _polars(2 * (len(data) - body)) is None or data.find(b'"', body) >= 0:
        table = _slow_table(data[body:].decode("utf-8"), head, source)
        return [table[:, i] for i in range(len(head))]
    parts: list[list[np.ndarray]] = []
    pos, line = body, 2
    while pos < len(data):
        end = data.find(b"\n", min(pos + LOCATE_CHUNK_BYTES, len(data)))
        end = len(data) if end < 0 else end + 1
        chunk = data[pos:end]
        columns = _engine_columns(chunk, 0, head, source, first_line=line, skip_header=False)
        if columns is None:
            table = _slow_table(chunk.decode("utf-8"), head, source, first_line=line)
            columns = [table[:, i] for i in range(len(head))]
        parts.append(columns)
        line += chunk.count(b"\n")
        pos = end
    return [np.concatenate([p[i] for p in parts]) if parts else np.empty(0) for i in range(len(head))]


def _slow_table(text: str, head: list[str], source: str, first_line: int = 2) -> np.ndarray:
    """The row loop: parse ``text`` (starting at line ``first_line``), naming the line and value
    of the first bad cell."""
    width = len(head)
    values = array.array("d")
    reader = _csv.reader(io.StringIO(text))
    for row in reader:
        line = reader.line_num + first_line - 1
        if len(row) <= 1 and not "".join(row).strip():
            continue  # a blank line
        if len(row) != width:
            raise InputError.at(source, f"line {line}",
                                f"has {len(row)} values but the header has {width} columns")
        try:
            numbers = [float(c) for c in row]
        except ValueError:
            bad = next(c for c in row if not _is_float(c))
            raise InputError.at(source, f"line {line}", f"non-numeric value {bad!r}") from None
        if not all(map(math.isfinite, numbers)):
            col, x = next((i, x) for i, x in enumerate(numbers) if not math.isfinite(x))
            raise InputError.at(source, f"line {line}, column {head[col]}", f"non-finite value {x!r}")
        values.extend(numbers)
    return np.frombuffer(values, dtype=np.float64).reshape(-1, width).copy()


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
