"""The ``minjerk`` command-line tool: a thin Typer layer over the library.

Each command parses its options, calls one library function, hands the
result to the library's writers and renders a table; exit statuses live
here.  Heavy modules (numpy, scipy, matplotlib) are imported inside the
commands, so ``minjerk --help`` stays instant.
"""

from __future__ import annotations

import sys

from minjerk_cli.cli import check, compare, plan, report, resample, sweep  # noqa: F401  (each registers a command)
from minjerk_cli.cli.app import app

__all__ = ["app", "main"]


def main() -> None:
    """Run the tool (the console script starts in :func:`minjerk_cli._launch.main`, which calls this).

    Usage errors and interrupts are one line, like every other error.
    """
    try:
        status = app(prog_name="minjerk", standalone_mode=False)
    except KeyboardInterrupt:
        sys.stderr.write("minjerk: error: interrupted\n")
        sys.exit(130)
    except Exception as exc:
        # click's usage errors (typer vendors its own click): they carry a message and exit status 2
        if type(exc).__name__ == "Abort":
            sys.stderr.write("minjerk: error: interrupted\n")
            sys.exit(130)
        if type(exc).__name__ == "NoArgsIsHelpError":  # bare `minjerk`: the help itself
            sys.stdout.write(exc.format_message() + "\n")
            sys.exit(2)
        if hasattr(exc, "format_message") and getattr(exc, "exit_code", None) == 2:
            sys.stderr.write(f"minjerk: error: {' '.join(exc.format_message().split())}\n")
            sys.exit(2)
        raise
    sys.exit(status if isinstance(status, int) else 0)
