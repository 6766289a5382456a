"""The console script's entry point: the command-line tool, loaded so that even an early Ctrl-C is one line.

Loading the CLI (typer, rich, the commands) takes a noticeable fraction of a
second; an interrupt in that time would otherwise end in a traceback.
"""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> None:
    """Load the command-line tool and run it (see :func:`minjerk_cli.cli.main`)."""
    try:
        from minjerk_cli.cli import main as run
    except KeyboardInterrupt:
        sys.stderr.write("minjerk: error: interrupted\n")
        sys.exit(130)
    run()
