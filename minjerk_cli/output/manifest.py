"""The manifest of an output folder: the files the last run wrote there.

Publishing a new set removes the files the previous set had and the new one
lacks; the manifest, ``.minjerk-manifest.json``, is how a run knows which
those are, so that a file a user put in the folder is never among them.  A
manifest counts only when it is a regular file (never followed through a
link) that minjerk wrote, and only names of the kind minjerk writes
(:func:`is_output_name`) are taken from it.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path

from minjerk_cli.output.files import atomic_open
from minjerk_cli.output.targets import _is_component

__all__ = [
    "MANIFEST_NAME",
    "is_output_name",
    "read_manifest",
    "write_manifest",
]

#: The file in each output folder listing the files the last run wrote.
MANIFEST_NAME = ".minjerk-manifest.json"

_MANIFEST_FORMAT = 1
#: The files minjerk writes into an output folder (the plots are named after the joints).
_OUTPUT_NAMES = re.compile(r"(trajectory\.csv|torques\.csv|trajectory\.ros\.yaml|report\.json|knots_(fitted|retimed)\.yaml"
                           r"|(compare|sweep)\.(csv|json)|[^/\\]+\.png)")


def is_output_name(name: str) -> bool:
    """Whether minjerk writes files of this name: only such a file is ever replaced or deleted.

    Examples
    --------
    >>> [is_output_name(n) for n in ("report.json", "j3.png", "notes.txt", "../report.json")]
    [True, True, False, False]
    """
    return isinstance(name, str) and _is_component(name) and not name.startswith(".") \
        and _OUTPUT_NAMES.fullmatch(name) is not None


def read_manifest(folder: Path) -> list[str]:
    """File names the last run recorded in ``folder``; anything unreadable counts as none.

    Parameters
    ----------
    folder : Path
        An output folder.

    Returns
    -------
    list of str
        The recorded names that are one component without a leading dot;
        empty when the manifest is missing, unreadable or malformed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     before = read_manifest(Path(d))
    ...     write_manifest(Path(d), ["report.json", "trajectory.csv"])
    ...     before, read_manifest(Path(d))
    ([], ['report.json', 'trajectory.csv'])
    """
    try:
        fd = os.open(Path(folder) / MANIFEST_NAME, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | os.O_NONBLOCK)
    except OSError:
        return []
    try:
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                return []
            data = json.loads(fh.read(1 << 20).decode("utf-8"))
        if data.get("tool") != "minjerk" or data.get("format") != _MANIFEST_FORMAT:
            return []  # not ours: it decides nothing here
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return []
    if not isinstance(files, list):
        return []
    # a hand-edited manifest must not reach outside the folder, nor name what minjerk never writes
    return [n for n in files if is_output_name(n)]


def write_manifest(folder: Path, names: list[str]) -> None:
    """Record ``names`` as the files of ``folder``, atomically.

    Parameters
    ----------
    folder : Path
        An existing output folder.
    names : list of str
        The file names to record, in the order given.

    Raises
    ------
    OutputError
        An operating-system failure while writing (exit status 3).
    """
    with atomic_open(Path(folder) / MANIFEST_NAME) as fh:
        json.dump({"tool": "minjerk", "format": _MANIFEST_FORMAT, "files": names}, fh, indent=2)
        fh.write("\n")
