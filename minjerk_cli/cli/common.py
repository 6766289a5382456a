"""Shared pieces of the commands: error handling, consoles, tables, output folders.

Exit statuses: 0 success; 1 a check failed or a batch had failures; 2 bad
input (file, field, option); 3 numerical failure (divergence, lost accuracy).
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from minjerk_cli.errors import MinjerkError
from minjerk_cli.output.tables import compact as fmt

EXIT_FAILED = 1
#: Library arguments and the options of the commands that set them, for the hints in messages.
OPTION_FOR = {
    "sample_period": "--sample-period",
    "duration": "--duration",
    "knot_tolerance": "--tolerance",
    "method": "--solver",
    "output_period": "--output-period",
    "fit_duration": "--fit-duration",
}


def fail(message: str, code: int) -> None:
    """Print one line on stderr and exit with ``code``."""
    sys.stderr.write(f"minjerk: error: {message}\n")
    sys.stderr.flush()
    raise typer.Exit(code)


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Library warnings as one ``minjerk: warning:`` line each (no source lines, no paths)."""
    text = " ".join(str(message).split())
    sys.stderr.write(f"minjerk: warning: {category.__name__}: {text[:300]}\n")


def handle_errors(func: Callable) -> Callable:
    """Turn a MinjerkError into one line on stderr and its exit status."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any):
        import warnings

        try:
            with warnings.catch_warnings():
                warnings.showwarning = _one_line_warning
                return func(*args, **kwargs)
        except MinjerkError as exc:
            message = str(exc)
            flag = OPTION_FOR.get(exc.keyword or "")
            if flag and flag not in message:
                message += f" (option {flag})"
            fail(message, exc.exit_code)
        except MemoryError:
            fail("out of memory; use a larger sample period or fewer samples", 3)
        except OSError as exc:  # an output path that cannot be written, a vanished input
            fail(f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": "), 3)
        except KeyboardInterrupt:
            fail("interrupted", 130)

    return wrapper


def console(stderr: bool = False):
    """A rich console on stdout or stderr (rich is imported only when output is made)."""
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    # a pipe or a file gets a wide table instead of rich's 80-column default
    width = None if stream.isatty() else 132
    return Console(stderr=stderr, highlight=False, soft_wrap=False, width=width)


def warn(message: str) -> None:
    """One warning line on stderr."""
    sys.stderr.write(f"minjerk: warning: {message}\n")


def default_outdir(knots_path: Path) -> Path:
    """``minjerk-out/<knot file stem>/`` (the stem made a safe folder name)."""
    from minjerk_cli.output.folder import child_folder, safe_folder_name

    return child_folder(Path("minjerk-out"), safe_folder_name(knots_path.stem))


def metrics_table(title: str, score, joints: Sequence[str], units: str, violations: Sequence = ()):
    """Rich table of the per-joint figures of a Score; joints with a violated limit are marked ``!``."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    unit = units or "units"
    caption = (f"cost = 1/2 sum (jerk^2) h on the grid [{unit}²/s⁵]; knot errors [{unit}]; "
               f"end = largest |v|,|a|,|j| at t = 0 and T; peaks [{unit}/s, /s², /s³]")
    table = Table(title=escape(title), title_justify="left", caption=escape(caption), caption_justify="left",
                  box=box.SIMPLE_HEAD)
    continuous = score.cost_continuous is not None
    table.add_column("joint", no_wrap=True)
    table.add_column("cost", justify="right", no_wrap=True)
    if continuous:
        table.add_column("∫ cost", justify="right", no_wrap=True)
    for head in ("knot RMS", "knot max", "end", "peak v", "peak a", "peak j"):
        table.add_column(head, justify="right", no_wrap=True)
    marks = {(v.joint, v.quantity) for v in violations}
    for j, name in enumerate(joints):
        end = max(float(abs(score.endpoint[k][:, j]).max()) for k in ("velocity", "acceleration", "jerk"))

        def cell(quantity: str, value: float, name: str = name) -> str:
            text = fmt(value)
            return f"[bold red]{text} ![/]" if (name, quantity) in marks else text

        label = f"[bold red]{escape(name)} ![/]" if (name, "position") in marks else escape(name)
        row = [label, fmt(float(score.cost[j]))]
        if continuous:
            row.append(fmt(float(score.cost_continuous[j])))
        row += [
            fmt(float(score.knot_error_rms[j])), fmt(float(score.knot_error_max[j])), fmt(end),
            cell("velocity", float(score.peak["velocity"][j])), cell("acceleration", float(score.peak["acceleration"][j])),
            cell("jerk", float(score.peak["jerk"][j])),
        ]
        table.add_row(*row)
    return table


@contextmanager
def network_progress(enabled: bool) -> Iterator[Callable[..., None] | None]:
    """A rich progress bar on stderr for long network runs, or ``None``.

    The bar exists only when ``enabled`` (not ``--quiet``) and stderr is a
    terminal, so pipelines and CI logs never see control sequences.  The
    callback takes the keywords the network solver reports: ``time``,
    ``max_time``, ``restart`` (0 for the first run, 1 for the batched
    restarts) and ``restarts``.
    """
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    columns = (TextColumn("{task.description}"), BarColumn(),
               TextColumn("network time {task.fields[t]} / {task.total:g}"), TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        tasks: dict[int, Any] = {}

        def update(*, time: float, max_time: float, restart: int, restarts: int) -> None:
            if restart not in tasks:
                what = "network: first run" if restart == 0 else f"network: {restarts} annealing restarts (batched)"
                tasks[restart] = bar.add_task(what, total=max_time, t="0")
            bar.update(tasks[restart], completed=min(time, max_time), t=f"{time:.5g}")

        yield update


#: Output formats of the table commands (``sweep``, ``compare``).
FORMATS = ("table", "csv", "json", "markdown")


def check_format(name: str, allowed: Sequence[str] = FORMATS) -> None:
    """Refuse an unknown ``--format`` before any work."""
    if name not in allowed:
        from minjerk_cli.errors import InputError

        raise InputError(f"--format {name!r}: expected one of {', '.join(allowed)}")


def read_trajectory_input(path: str):
    """Read a trajectory CSV from a file or, for ``-``, standard input.

    Returns ``(times, values, columns, source)``; bad input raises InputError.
    """
    from minjerk_cli.errors import InputError
    from minjerk_cli.output.csv import read_trajectory

    if path == "-":
        import io

        stream = io.TextIOWrapper(sys.stdin.buffer, encoding="utf-8-sig") if hasattr(sys.stdin, "buffer") else sys.stdin
        return (*read_trajectory(stream, "<stdin>"), "<stdin>")
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            return (*read_trajectory(fh, path), path)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, expected a trajectory CSV") from None


# ---------------------------------------------------------------------------
# options and steps shared by the table commands (sweep, compare)

ConfigOption = Annotated[Optional[Path], typer.Option("--config", "-c", help="YAML config merged over the defaults.")]
SetOption = Annotated[Optional[list[str]], typer.Option("--set", help="Override one config key: section.key=value (repeatable).")]
FormatOption = Annotated[str, typer.Option("--format", "-f", help="table (terminal), or csv | json | markdown alone on stdout.")]
SamplePeriodOption = Annotated[Optional[float], typer.Option("--sample-period", help="Override h [s].")]
DurationOption = Annotated[Optional[float], typer.Option("--duration", help="Override T [s].")]
ToleranceOption = Annotated[Optional[float], typer.Option("--tolerance", help="Tolerance band +-X [units] on every interior knot (for the tolerance and quintic solvers).")]


def load_table(knots: Path, sample_period: float | None, duration: float | None, tolerance: float | None):
    """The knot table with the command's overrides and optional band."""
    from minjerk_cli.knots import load_knots

    table = load_knots(knots, sample_period=sample_period, duration=duration)
    return table.with_tolerance(tolerance) if tolerance is not None else table


def plan_options(solver: str, tolerance: float | None) -> None:
    """Refuse flag combinations a method cannot honour, naming the flags, before any work."""
    from minjerk_cli.errors import InputError
    from minjerk_cli.solvers import get_solver, methods_with

    spec = get_solver(solver)
    if tolerance is not None and not spec.capabilities.tolerance_bands:
        raise InputError(f"--tolerance: the {solver} solver does not use tolerance bands; "
                         f"use --solver {' or '.join(methods_with('tolerance_bands'))}")


def emit_table(fmt_name: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], data: dict, rich_table) -> None:
    """Write a table command's result: csv, json or markdown alone on stdout, else the rich table."""
    from minjerk_cli.output.files import to_json
    from minjerk_cli.output.tables import to_csv, to_markdown

    if fmt_name == "csv":
        sys.stdout.write(to_csv(columns, rows))
    elif fmt_name == "json":
        sys.stdout.write(to_json(data))
    elif fmt_name == "markdown":
        sys.stdout.write(to_markdown(columns, rows))
    else:
        console().print(rich_table())
