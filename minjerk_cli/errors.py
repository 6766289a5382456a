"""The project's exception types.

Every problem a user can fix raises :class:`InputError` (a ``ValueError``);
numerical trouble during a computation (divergence, non-convergence, lost
accuracy, a problem too large for this machine) raises
:class:`NumericalError`.  Both carry the exit status the command line uses,
and their message is one line that names the source, the field and the value.
"""

from __future__ import annotations

__all__ = ["MinjerkError", "InputError", "NumericalError"]


class MinjerkError(Exception):
    """Base class: a one-line, user-facing message and an exit status.

    Parameters
    ----------
    message : str
    keyword : str, optional
        The library argument the message is about (``sample_period``,
        ``knot_tolerance``, ...), so a front end can name its own option.
    """

    exit_code = 2

    def __init__(self, message: str, *, keyword: str | None = None):
        super().__init__(message)
        self.keyword = keyword

    @classmethod
    def at(cls, source: str, field: str, problem: str, *, keyword: str | None = None) -> MinjerkError:
        """Build the error for ``field`` of ``source`` ("file: field: problem")."""
        where = f"{source}: {field}" if field else source
        return cls(f"{where}: {problem}", keyword=keyword)


class InputError(MinjerkError, ValueError):
    """Bad input: a file, a field or an option the user has to change (exit 2)."""

    exit_code = 2


class NumericalError(MinjerkError):
    """The computation failed: divergence, non-convergence, lost accuracy (exit 3)."""

    exit_code = 3
