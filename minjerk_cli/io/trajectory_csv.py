"""Reading a trajectory CSV (ours or another planner's): ``time`` then one column per joint.

Reading validates before it parses: UTF-8 (a leading BOM is allowed), a
header row with unique, clean names and a ``time`` column.  The fast parser
(:mod:`minjerk_cli.io.csv_engine`) either gives a complete, finite float64
table or the row loop reruns to name the line and the value of the first bad
cell.  Parsing the file back gives exactly the float64 values that were
written, so ``minjerk report`` reads what ``plan`` scored.
"""

from __future__ import annotations

import array
import codecs
import csv as _csv
import io
import math
import unicodedata
from pathlib import Path

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.csv_engine import polars_or_none
from minjerk_cli.io.files import read_bytes
from minjerk_cli.messages import brief

__all__ = ["read_trajectory_bytes", "read_trajectory_path"]

UTF8_BOM = codecs.BOM_UTF8
#: Unicode categories refused in a column name: control, format (zero-width,
#: a stray BOM), surrogates, line and paragraph separators.
_REFUSED_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})


def read_trajectory_path(path: str | Path, source: str | None = None):
    """Read a trajectory CSV file (see :func:`read_trajectory_bytes`); ``source`` defaults to ``path``."""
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
                                f"column {col} name {brief(name)} contains the control character U+{ord(bad):04X}")
        if name != name.strip():
            raise InputError.at(source, "header",
                                f"column {col} name {brief(name)} has leading or trailing whitespace; remove it")
        if name in seen:
            raise InputError.at(source, "header",
                                f"duplicate column name {brief(name)} (columns {seen[name]} and {col})")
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
    pl = polars_or_none(2 * (len(data) - start))  # the parsed columns and their numpy copies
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
    if polars_or_none(2 * (len(data) - body)) is None or data.find(b'"', body) >= 0:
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
    for row in _rows(reader, source, first_line):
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
            raise InputError.at(source, f"line {line}", f"non-numeric value {brief(bad)}") from None
        if not all(map(math.isfinite, numbers)):
            col, x = next((i, x) for i, x in enumerate(numbers) if not math.isfinite(x))
            raise InputError.at(source, f"line {line}, column {head[col]}", f"non-finite value {brief(x)}")
        values.extend(numbers)
    return np.frombuffer(values, dtype=np.float64).reshape(-1, width).copy()


def _rows(reader, source: str, first_line: int):
    """The reader's rows; a cell the csv module refuses (one over its field size limit) names its line."""
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except _csv.Error as exc:
            line = reader.line_num + first_line - 1
            raise InputError.at(source, f"line {line}", f"malformed CSV: {exc}; a cell of a trajectory CSV "
                                                        "holds one number") from None


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
