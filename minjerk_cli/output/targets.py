"""Output paths: folder names that stay inside their base, target checks and one-file writes.

:func:`safe_folder_name` and :func:`child_folder` turn knot-file stems into
folder names that cannot leave their base folder, :func:`check_target` refuses
an output folder that cannot be one before any work, and
:func:`publish_single` gives a one-file command the all-or-nothing write an
:class:`~minjerk_cli.output.folder.OutputFolder` gives a set.
"""

from __future__ import annotations

import os
import unicodedata
import zlib
from collections.abc import Callable
from pathlib import Path

from minjerk_cli.errors import InputError, OutputError
from minjerk_cli.output.files import atomic_write

__all__ = [
    "MAX_NAME_BYTES",
    "check_target",
    "child_folder",
    "publish_single",
    "safe_folder_name",
]

#: Longest name :func:`safe_folder_name` returns, in UTF-8 bytes; the lock and
#: staging names add about 40 bytes and must stay under the usual 255.
MAX_NAME_BYTES = 96

_FALLBACK_NAME = "knots"
_KEEP_PUNCTUATION = frozenset("-_.+=,@~")
_WINDOWS_RESERVED = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(10)),
                               *(f"LPT{i}" for i in range(10))})


# ---------------------------------------------------------------------------
# names


def safe_folder_name(stem: str) -> str:
    """A folder name made from a file stem: always one safe path component.

    Letters and digits of any script and ``- _ . + = , @ ~`` are kept;
    every other character (separators, spaces, control and format
    characters, undecodable bytes) becomes ``_``.  Leading and trailing dots
    are dropped, so the name is never hidden, ``.`` or ``..``; a name with
    nothing meaningful left becomes ``knots``.  A name longer than
    :data:`MAX_NAME_BYTES` UTF-8 bytes is cut and ends in a hash of the whole
    stem.  Windows device names (``con``, ``nul``, ...) get a ``_`` prefix.

    Distinct stems may give the same name (``a b`` and ``a_b``; ``.x`` and
    ``x``): callers that make several folders must de-duplicate.

    Parameters
    ----------
    stem : str
        A file stem, e.g. ``Path(knots).stem``.

    Returns
    -------
    str
        A non-empty name without separators, control characters or a
        leading dot; the function is idempotent.

    Examples
    --------
    >>> safe_folder_name("puma560")
    'puma560'
    >>> safe_folder_name("my robot/arm")
    'my_robot_arm'
    >>> safe_folder_name(".."), safe_folder_name(".hidden"), safe_folder_name("\\x1b[31mred")
    ('knots', 'hidden', '__31mred')
    >>> len(safe_folder_name("x" * 1000).encode())
    96
    """
    text = unicodedata.normalize("NFC", str(stem))
    name = "".join(c if c.isalnum() or c in _KEEP_PUNCTUATION else "_" for c in text)
    name = name.strip(".")
    if not name.strip("._-"):
        return _FALLBACK_NAME
    if name.split(".")[0].upper() in _WINDOWS_RESERVED:
        name = "_" + name
    raw = name.encode("utf-8")
    if len(raw) > MAX_NAME_BYTES:
        tag = f"-{zlib.crc32(text.encode('utf-8', 'surrogatepass')):08x}"
        head = raw[: MAX_NAME_BYTES - len(tag)].decode("utf-8", "ignore").rstrip(".")
        name = head + tag
    return name


def _is_component(name: str) -> bool:
    return (isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\\" not in name
            and "\0" not in name and (os.altsep is None or os.altsep not in name))


def child_folder(base: Path, name: str) -> Path:
    """``base / name``, refused if ``name`` is not one component or leads outside ``base``.

    Parameters
    ----------
    base : Path
        The folder the child must stay in.
    name : str
        One path component, e.g. from :func:`safe_folder_name`.

    Returns
    -------
    Path
        ``base / name`` as given (not resolved).

    Raises
    ------
    InputError
        ``name`` is empty, ``.``, ``..``, holds a separator or NUL, or is an
        existing symlink that resolves outside ``base`` (exit status 2).

    Examples
    --------
    >>> from pathlib import Path
    >>> child_folder(Path("minjerk-out"), "puma")
    PosixPath('minjerk-out/puma')
    >>> child_folder(Path("minjerk-out"), "..")
    Traceback (most recent call last):
    ...
    minjerk_cli.errors.InputError: minjerk-out: '..' is not a folder name inside it
    """
    base = Path(base)
    refusal = InputError(f"{base}: {name!r} is not a folder name inside it")
    if not _is_component(name):
        raise refusal
    child = base / name
    inside = Path(os.path.realpath(base))
    if Path(os.path.realpath(child)).parent != inside:
        raise refusal
    return child


# ---------------------------------------------------------------------------
# target checks


def check_target(path: Path, *, link_ok: bool = False) -> None:
    """Refuse an output folder that cannot be one, before any work.

    Parameters
    ----------
    path : Path
        The output folder; it may be missing or empty.
    link_ok : bool
        Accept a symbolic link: for a folder minjerk only adds to (a batch's
        parent, the folder of a one-file output), never one whose files it
        replaces or deletes.

    Raises
    ------
    InputError
        ``path``, or the nearest existing folder above it, exists and is not a
        folder, or ``path`` names no folder (``/``) (exit status 2).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     check_target(Path(d) / "new" / "folder")  # missing is fine
    ...     _ = (Path(d) / "f").write_text("x")
    ...     try:
    ...         check_target(Path(d) / "f")
    ...     except InputError as exc:
    ...         print(str(exc).endswith("f: exists and is not a folder"))
    True
    """
    path = Path(path)
    if not _split(path)[1]:
        raise InputError(f"{path}: cannot be an output folder")
    if path.is_symlink() and not link_ok:
        # everything written and deleted would land where the link points, beside the user's own files
        raise InputError(f"{path}: is a symbolic link; give the folder it points to, {os.path.realpath(path)}",
                         keyword="out")
    for p in (path, *path.parents):
        if os.path.lexists(p):
            if not p.is_dir():
                where = "exists and is not a folder" if p == path else f"{p} exists and is not a folder"
                raise InputError(f"{path}: {where}")
            return


def _split(target: Path) -> tuple[Path, str]:
    """(parent, name) of ``target``, through the absolute path when the name is ``.`` or ``..``."""
    p = target if target.name not in ("", ".", "..") else Path(os.path.abspath(target))
    return p.parent, p.name


# ---------------------------------------------------------------------------
# one file


def publish_single(path: Path, write: Callable[[Path], None], *, same_as: Path | None = None) -> Path:
    """Write one output file all-or-nothing: ``write`` fills a temporary, which then replaces ``path``.

    Parameters
    ----------
    path : Path
        The output file (``--out``); its folder is created if missing.
    write : callable
        ``write(tmp)`` writes the complete file at ``tmp`` (same folder,
        already created with the mode a plain ``open`` would give).
    same_as : Path, optional
        An input the output must not overwrite.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        ``path`` is a folder, or the same file as ``same_as``
        (``X.csv: --out would overwrite the input``), exit status 2.
    OutputError
        An operating-system failure while writing (exit status 3); no
        temporary file is left and an existing ``path`` is unchanged.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = publish_single(Path(d) / "a.csv", lambda tmp: tmp.write_text("t\\n0\\n"))
    ...     out.read_text(), sorted(p.name for p in Path(d).iterdir())
    ('t\\n0\\n', ['a.csv'])
    """
    path = Path(path)
    if path.is_symlink():
        raise InputError(f"{path}: is a symbolic link; give the file it points to, {os.path.realpath(path)}",
                         keyword="out")
    if path.is_dir():
        raise InputError(f"{path}: is a folder; the output must be a file name", keyword="out")
    if os.path.lexists(path) and not path.is_file():
        raise InputError(f"{path}: exists and is not a regular file; the output must be a file name", keyword="out")
    if same_as is not None and path.exists() and Path(same_as).exists() and os.path.samefile(path, same_as):
        raise InputError(f"{path}: the output would overwrite the input", keyword="out")
    check_target(path.parent, link_ok=True)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError.from_os(path, exc) from exc
    atomic_write(path, write)
    return path
