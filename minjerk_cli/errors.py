"""The project's exception types: every failure a user can meet is one of them.

Every problem a user can fix raises :class:`InputError` (a ``ValueError``);
numerical trouble during a computation (divergence, non-convergence, lost
accuracy, a problem too large for this machine) raises
:class:`NumericalError`; an output that cannot be written raises
:class:`OutputError`, and an output folder another run is writing raises
:class:`FolderBusyError`.  Their message is one line that names the source,
the field and the value.  The exit statuses of the command line are the CLI's
business (:mod:`minjerk_cli.cli.common`), not these classes'.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from minjerk_cli.messages import MESSAGE_LIMIT, clip

__all__ = ["FolderBusyError", "InputError", "MinjerkError", "NumericalError", "OutputError"]


class MinjerkError(Exception):
    """Base class: a one-line, user-facing message of at most 300 characters.

    Parameters
    ----------
    message : str
    keyword : str, optional
        The library argument the message is about (``sample_period``,
        ``knot_tolerance``, ...), so a front end can name its own option.
    """

    def __init__(self, message: str, *, keyword: str | None = None):
        # one terminal-safe line whatever the input quoted in it: escaped, the middle of a long one elided
        super().__init__(clip(str(message), MESSAGE_LIMIT))
        self.keyword = keyword

    def __reduce__(self):
        # a batch worker's error crosses a process pool with its keyword
        return _rebuild, (type(self), str(self), self.__dict__.copy())

    @classmethod
    def at(cls, source: str, field: str, problem: str, *, keyword: str | None = None) -> MinjerkError:
        """Build the error for ``field`` of ``source`` ("file: field: problem")."""
        where = f"{source}: {field}" if field else source
        return cls(f"{where}: {problem}", keyword=keyword)


def _rebuild(cls: type, message: str, state: dict) -> MinjerkError:
    err = cls.__new__(cls)
    Exception.__init__(err, message)
    err.__dict__.update(state)
    return err


class InputError(MinjerkError, ValueError):
    """Bad input: a file, a field or an argument the user has to change."""


class NumericalError(MinjerkError):
    """The computation failed: divergence, non-convergence, lost accuracy, too large for this process."""


class OutputError(MinjerkError):
    """An output file could not be written (disk full, read-only, no permission).

    The message is one line naming the file and the operating system's reason,
    e.g. ``minjerk-out/puma/trajectory.csv: cannot write: No space left on device``.

    Parameters
    ----------
    message : str
        The one-line message.
    path : str or Path, optional
        The file concerned, kept as :attr:`path`.
    errno : int, optional
        The operating system's error number, kept as :attr:`errno`.

    Examples
    --------
    >>> import errno, os
    >>> err = OutputError.from_os("out/a.csv", OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    >>> str(err), err.errno == errno.ENOSPC
    ('out/a.csv: cannot write: No space left on device', True)
    """

    def __init__(self, message: str, *, path: str | Path | None = None, errno: int | None = None,
                 **kwargs: Any) -> None:
        super().__init__(message, **kwargs)  # the base's own keywords (``keyword``) pass through
        self.path = None if path is None else str(path)
        self.errno = errno

    @classmethod
    def from_os(cls, path: str | Path, exc: OSError, action: str = "cannot write") -> OutputError:
        """The error for ``exc`` raised while writing ``path`` ("path: cannot write: reason")."""
        reason = exc.strerror or str(exc) or type(exc).__name__
        return cls(f"{path}: {action}: {reason}", path=path, errno=exc.errno)


class FolderBusyError(OutputError):
    """Another run holds the output folder's lock: try again when it has finished."""
