"""The manifest of an output folder: the files the last run wrote there.

Publishing a new set removes the files the previous set had and the new one
lacks; the manifest, ``.minjerk-manifest.json``, is how a run knows which
those are, so that a file a user put in the folder is never among them.
"""

from __future__ import annotations

import json
from pathlib import Path

from minjerk_cli.output.files import atomic_open
from minjerk_cli.output.targets import _is_component

__all__ = [
    "MANIFEST_NAME",
    "read_manifest",
    "write_manifest",
]

#: The file in each output folder listing the files the last run wrote.
MANIFEST_NAME = ".minjerk-manifest.json"

_MANIFEST_FORMAT = 1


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
        with open(Path(folder) / MANIFEST_NAME, encoding="utf-8") as fh:
            data = json.load(fh)
        files = data["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    if not isinstance(files, list):
        return []
    # a hand-edited manifest must not reach outside the folder or the marker rules
    return [n for n in files if isinstance(n, str) and _is_component(n) and not n.startswith(".")]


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
