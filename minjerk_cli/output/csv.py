"""Writing a trajectory CSV: ``time`` then one column per joint, one row per sample.

Every number is written as its *shortest round-trip* decimal text: parsing the
file back gives exactly the float64 that was written (the jerk of a 1 kHz
trajectory lives in the 8th digit of its samples, so ``minjerk report`` must
read back exactly what ``plan`` scored).  Times are written the same way, so
the caller passes grid times already rounded to what the user wrote.

The engine is polars (:mod:`minjerk_cli.io.csv_engine`), an order of magnitude
faster than ``%.17g`` formatting in Python (docs/performance.md).  Without it
the module falls back to Python's ``repr`` (also shortest round-trip, but
``1e-05`` where polars writes ``0.00001``) and a row loop: the same values,
15 to 40 times slower.  The reader is :mod:`minjerk_cli.io.trajectory_csv`.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import IO

import numpy as np

from minjerk_cli.errors import NumericalError
from minjerk_cli.io.csv_engine import polars_or_none
from minjerk_cli.output.files import atomic_open

__all__ = ["header", "write_rows", "write_trajectory"]

#: Rows formatted per write by the pure-Python paths: bounds the text buffer.
CHUNK_ROWS = 1 << 16
#: Rows per polars batch when writing to a stream without a byte buffer.
TEXT_CHUNK_ROWS = 1 << 13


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
    pl = polars_or_none(_table_bytes(blocks))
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
    pl = polars_or_none(_table_bytes(blocks))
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


