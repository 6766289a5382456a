"""Plain-text tables (CSV and Markdown) of report rows, for ``sweep`` and ``compare``.

A table is a list of column names and a list of rows (one value per column);
numbers are written in full precision in CSV and compactly in Markdown.  A
NaN or an infinity is refused (:class:`~minjerk_cli.errors.NumericalError`,
naming the destination, the row and the column), never written as text a
reader would take for a number.  :func:`printable` makes any text safe to put
in a terminal table or a one-line message.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from typing import Any

from minjerk_cli.errors import NumericalError

__all__ = ["INTERVAL_COLUMNS", "check_finite", "compact", "interval_rows", "printable", "to_csv", "to_markdown"]

_LIMITED = ("position", "velocity", "acceleration", "jerk")
#: The columns of :func:`interval_rows`.
INTERVAL_COLUMNS = ("joint", "quantity", "limit", "from [s]", "to [s]", "worst", "at [s]")


def printable(text: Any, limit: int | None = None) -> str:
    """``text`` as one terminal-safe line: whitespace runs become one space, unprintable characters escapes.

    An escape sequence (``\\x1b[31m``), a bell or a bidi override in a knot
    file's name or a path shows as its ``repr`` escape instead of acting on
    the terminal.  Beyond ``limit`` characters the middle is elided.

    Examples
    --------
    >>> printable("red \\x1b[31mtext\\nnext")
    'red \\\\x1b[31mtext next'
    >>> printable("x" * 50, limit=11)
    'xxxxx…xxxxx'
    """
    text = str(text)
    if limit is not None and len(text) > 4 * limit:
        # escaping only lengthens: cut first so a huge text costs O(limit)
        text = text[: 2 * limit] + "…" + text[-2 * limit:]
    if not text.isprintable():
        text = " ".join(text.split()) if any(c in text for c in "\n\r\t\v\f") else text
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    if limit is not None and len(text) > limit:
        keep = (limit - 1) // 2
        text = f"{text[:keep]}…{text[len(text) - (limit - 1 - keep):]}"
    return text


def interval_rows(violations: Sequence[Any], limit: int | None = None) -> tuple[list[list[Any]], int]:
    """One row per interval beyond a limit (:data:`INTERVAL_COLUMNS`), in the violations' order.

    ``violations`` are :class:`~minjerk_cli.model.score.Violation` objects;
    without intervals (a violation made by hand) the worst sample stands for
    its own.  Returns the rows (at most ``limit``) and how many there are in all.

    Examples
    --------
    >>> from minjerk_cli.model.score import Interval, Violation
    >>> two = (Interval(0.3, 0.5, 3.0, 0.4), Interval(1.0, 1.1, 2.5, 1.1))
    >>> v = Violation("j1", "velocity", 3.0, 2.0, 0.4, 0, two, 2)
    >>> interval_rows([v])
    ([['j1', 'velocity', 2.0, 0.3, 0.5, 3.0, 0.4], ['j1', 'velocity', 2.0, 1.0, 1.1, 2.5, 1.1]], 2)
    """
    rows: list[list[Any]] = []
    total = 0
    for v in violations:
        if v.quantity not in _LIMITED:  # a marker (an output grid that could not be made), not a limit
            continue
        spans = ([(i.start, i.end, i.peak, i.time) for i in getattr(v, "intervals", ())]
                 or [(v.time, v.time, v.peak, v.time)])
        total += max(getattr(v, "interval_count", 0), len(spans))
        for start, end, peak, time in spans:
            if limit is None or len(rows) < limit:
                rows.append([v.joint, v.quantity, v.limit, start, end, peak, time])
    return rows, total


def check_finite(columns: Sequence[str], rows: Sequence[Sequence[Any]], destination: str | None = None) -> None:
    """Refuse a table holding a NaN or an infinity, naming the row and column.

    Raises
    ------
    NumericalError
        ``destination: row 3 (joint j1), column cost is inf`` (exit status 3).
    """
    for r, row in enumerate(rows):
        for c, value in enumerate(row):
            if value is None or isinstance(value, (bool, str)):
                continue
            try:
                number = float(value)
            except (TypeError, ValueError, OverflowError):
                continue
            if not math.isfinite(number):
                kind = "nan" if number != number else ("inf" if number > 0 else "-inf")
                label = next((f" ({printable(v, 40)})" for v in row if isinstance(v, str)), "")
                column = printable(columns[c], 60) if c < len(columns) else str(c + 1)
                where = f"row {r + 1}{label}, column {column} is {kind}"
                raise NumericalError(f"{destination}: {where}" if destination else where)


def _cell(value: Any, precise: bool) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value) if precise else compact(value)
    return str(value)


def compact(value: float, digits: int = 4) -> str:
    """A short human form of a number: 4 significant digits, exponent when tiny or huge."""
    if value != value:
        return "-"
    mag = abs(value)
    if mag != 0 and (mag >= 1e5 or mag < 1e-3):
        return f"{value:.1e}"
    return f"{value:.{digits}g}"


def to_csv(columns: Sequence[str], rows: Sequence[Sequence[Any]], destination: str | None = None) -> str:
    """CSV text with a header row; floats round-trip exactly.

    Raises
    ------
    NumericalError
        A NaN or an infinity in ``rows`` (see :func:`check_finite`); no text is made.
    """
    check_finite(columns, rows, destination)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(v, precise=True) for v in row])
    return buf.getvalue()


def to_markdown(columns: Sequence[str], rows: Sequence[Sequence[Any]], right: Sequence[bool] | None = None,
                destination: str | None = None) -> str:
    """A GitHub Markdown table; ``right`` marks right-aligned (numeric) columns.

    Raises
    ------
    NumericalError
        A NaN or an infinity in ``rows`` (see :func:`check_finite`).
    """
    check_finite(columns, rows, destination)
    right = right if right is not None else [i > 0 for i in range(len(columns))]
    esc = [printable(c).replace("|", "\\|") for c in columns]
    lines = ["| " + " | ".join(esc) + " |",
             "|" + "|".join("---:" if r else ":---" for r in right) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(printable(_cell(v, precise=False)).replace("|", "\\|") for v in row) + " |")
    return "\n".join(lines) + "\n"
