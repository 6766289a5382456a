"""The ``minjerk`` command-line tool: a thin Typer layer over the library.

Each command parses its options, calls one library function, hands the
result to the library's writers and renders a table; exit statuses live
here.  Heavy modules (numpy, scipy, matplotlib) are imported inside the
commands, so ``minjerk --help`` stays instant.
"""

from __future__ import annotations

from minjerk_cli.cli import check, compare, plan, report, resample, sweep  # noqa: F401  (each registers a command)
from minjerk_cli.cli.app import app

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point."""
    app(prog_name="minjerk")
