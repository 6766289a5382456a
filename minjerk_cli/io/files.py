"""Reading an input file: its bytes or UTF-8 text, or one line saying why not.

Every reader (knot files, robot descriptions, trajectory CSVs) opens its
file through :func:`read_bytes`, so a missing file, a folder and an
unreadable file are refused the same way everywhere.
"""

from __future__ import annotations

from pathlib import Path

from minjerk_cli.errors import InputError

__all__ = ["read_bytes", "read_text"]


def read_bytes(path: str | Path, expected: str, source: str | None = None) -> bytes:
    """An input file's bytes, or an InputError naming it (``source``, default ``path``) and the reason."""
    source = str(path) if source is None else source
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"{source}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{source}: is a folder, expected {expected}") from None
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None


def read_text(path: Path, expected: str = "a knot file (.yaml, .yml or .csv)") -> str:
    """A UTF-8 input file's text (a leading BOM dropped), or an InputError naming the file and the reason."""
    data = read_bytes(path, expected)
    try:
        return data.decode("utf-8-sig")  # a spreadsheet's CSV may start with a BOM
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8") from None
