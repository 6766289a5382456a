"""Shared pieces of the commands: error handling, exit statuses, consoles, tables, output folders.

Exit statuses: 0 success; 1 a check failed or a batch had failures; 2 bad
input (file, field, option) or an output folder another run is writing; 3
numerical or resource trouble (divergence, lost accuracy, memory, a file
that cannot be written); 130 interrupted.  They are chosen here, from the
type of the library's exception (:func:`exit_status`).
"""

from __future__ import annotations

import errno
import functools
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from typer.exceptions import TyperException

import minjerk_cli.cli.lib as lib
from minjerk_cli.errors import FolderBusyError, InputError, MinjerkError
from minjerk_cli.output.tables import check_finite, printable, to_csv, to_markdown
from minjerk_cli.output.tables import compact as fmt
from minjerk_cli.solvers import get_solver, require

EXIT_FAILED = 1
EXIT_INPUT = 2
EXIT_NUMERICAL = 3
#: A discrete method whose controller cost exceeds its Eq. (20) cost by more than this is warned about.
CONTROLLER_EXCESS = 0.10
#: Library arguments and the options of the commands that set them, for the hints in messages.
OPTION_FOR = {
    "sample_period": "--sample-period",
    "duration": "--duration",
    "knot_tolerance": "--tolerance",
    "method": "--solver",
    "output_period": "--output-period",
    "fit_duration": "--fit-duration",
    "ros_scale": "--ros-scale",
    "out": "--out",
    "baseline": "--trig or --quintic",
    "retime": "--retime",
    "weight": "--weight",
    "joint_limits": "--joint-limits",
    "urdf": "--urdf",
    "joint": "--joint",
    "set_range": "--set-range",
    "sets": "--set",
    "period": "--period",
    "jobs": "--jobs",
    "velocity_scale": "--velocity-scale",
    "acceleration_scale": "--acceleration-scale",
    "allow_unconverged": "--allow-unconverged",
    "snap_times": "--snap-times",
    "waypoint_states": "--waypoint-states",
    "ros_points": "--ros-points",
    "limits": "--limits",
    "jerk_weight": "--jerk-weight",
    "timestamps": "--timestamps",
    "retime_shape": "--retime-shape",
}


#: Longest error or warning line (after ``minjerk: error: ``): the middle of a longer one is elided.
MESSAGE_LIMIT = 300
EXIT_INTERRUPTED = 130


def with_flag(message: str, keyword: str | None) -> str:
    """A library message with the command line's flag for the argument it names, when there is one."""
    flag = OPTION_FOR.get(keyword or "")
    return f"{message} (option {flag})" if flag and flag not in message else message


def exit_status(error: type) -> int:
    """The exit status for an error of type ``error``: 2 for what the user can change or retry, else 3.

    Examples
    --------
    >>> from minjerk_cli.errors import FolderBusyError, InputError, OutputError
    >>> exit_status(InputError), exit_status(FolderBusyError), exit_status(OutputError), exit_status(MemoryError)
    (2, 2, 3, 3)
    """
    if issubclass(error, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    if issubclass(error, (InputError, FolderBusyError)):
        return EXIT_INPUT
    return EXIT_NUMERICAL


def fail(message: str, code: int) -> None:
    """Print one line on stderr and exit with ``code``.

    The message is made one terminal-safe line: a newline in a library's
    text, an escape sequence from a file name or a knot file's ``name`` is
    shown escaped, never acted on.
    """
    sys.stderr.write(f"minjerk: error: {printable(message, MESSAGE_LIMIT)}\n")
    sys.stderr.flush()
    raise typer.Exit(code)


def _warning_line(message, category) -> str:
    """A library warning as one ``minjerk: warning:`` line (no source lines, no paths)."""
    return f"minjerk: warning: {category.__name__}: {printable(message, 300)}\n"


def _subject(kwargs: dict) -> str | None:
    """The input file a command works on, to name it in a message that would otherwise name none."""
    for key in ("trajectory", "knots"):
        value = kwargs.get(key)
        if isinstance(value, (list, tuple)):
            value = value[0] if len(value) == 1 else None
        if value is not None:
            return "<stdin>" if str(value) == "-" else str(value)
    return None


def _named(subject: str | None, message: str) -> str:
    return f"{subject}: {message}" if subject and not message.startswith(f"{subject}:") else message


# OS errors that mean the output stream itself failed (a closed pipe, a full disk behind a redirection)
_STREAM_ERRNOS = frozenset({errno.EPIPE, errno.ENOSPC, errno.EIO, errno.EFBIG, errno.EDQUOT, errno.EBADF})


def _silence_stdout() -> None:
    """Point stdout at /dev/null after it failed, so the interpreter's final flush cannot fail again."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return  # not a real file (an in-process runner): nothing is flushed at exit
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        os.close(null)
    except OSError:
        pass


def handle_errors(func: Callable) -> Callable:
    """Turn every failure a user can meet into one line on stderr and its exit status.

    MinjerkError: its own status (2 input, 3 numerical, 3 output); MemoryError
    and arithmetic overflow: 3; an operating-system error: 3, naming the file
    (``<stdout>`` for a closed pipe or a full disk behind ``--out -``);
    Ctrl-C: 130; any other exception (a bug): 3, one line naming it (the
    traceback with ``MINJERK_TRACEBACK=1``).  An empty ``--out`` is refused
    (2) before any work, rather than silently meaning the default.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any):
        import warnings

        subject = _subject(kwargs)
        # Library warnings (numpy's "overflow encountered", ...) are held until the command ends:
        # a run that fails says so in its one error line, without the warnings that led there.
        held: list[str] = []

        def flush() -> None:
            if held:
                sys.stderr.write("".join(held))
                held.clear()

        try:
            if kwargs.get("out") == "":
                raise InputError("--out '': an empty path; give a file or folder name (or '-' for stdout)")
            with warnings.catch_warnings():
                warnings.showwarning = lambda message, category, *rest, **kw: held.append(
                    _warning_line(message, category))
                try:
                    result = func(*args, **kwargs)
                except typer.Exit:  # the command's own status (a failed check, a batch): its warnings count
                    flush()
                    raise
            flush()
            return result
        except MinjerkError as exc:
            fail(with_flag(str(exc), exc.keyword), exit_status(type(exc)))
        except MemoryError:
            fail(_named(subject, "out of memory; use a larger sample period or fewer samples"), EXIT_NUMERICAL)
        except ArithmeticError as exc:  # a float overflow Python raises instead of returning inf
            reason = " ".join(str(a) for a in exc.args if isinstance(a, str)) or type(exc).__name__
            what = "division by zero" if isinstance(exc, ZeroDivisionError) else "numerical overflow"
            fail(_named(subject, f"{what} ({reason}); the values or their derivatives are too large for double "
                                 "precision at this sample period"), EXIT_NUMERICAL)
        except OSError as exc:  # an output path that cannot be written, a vanished input
            reason = exc.strerror or str(exc) or type(exc).__name__
            if exc.filename is not None:
                fail(f"{exc.filename}: {reason}", EXIT_NUMERICAL)
            if isinstance(exc, BrokenPipeError) or exc.errno in _STREAM_ERRNOS or "os error" in reason:
                _silence_stdout()
                fail(f"<stdout>: cannot write: {reason}", EXIT_NUMERICAL)
            fail(_named(subject, reason), EXIT_NUMERICAL)
        except KeyboardInterrupt:
            fail("interrupted", EXIT_INTERRUPTED)
        except (typer.Exit, typer.Abort, TyperException):  # the command's own exit, click's usage errors
            raise
        except Exception as exc:
            # a bug: one line naming it rather than a traceback; MINJERK_TRACEBACK=1 shows the traceback
            if os.environ.get("MINJERK_TRACEBACK"):
                raise
            fail(_named(subject, f"internal error: {type(exc).__name__}: {exc} (MINJERK_TRACEBACK=1 shows where)"),
                 EXIT_NUMERICAL)

    return wrapper


def console(stderr: bool = False):
    """A rich console on stdout or stderr (rich is imported only when output is made)."""
    from rich.console import Console

    stream = sys.stderr if stderr else sys.stdout
    # a pipe, a file or a CI log gets the 80 columns a terminal would; a terminal its own width
    width = None if stream.isatty() else 80
    return Console(stderr=stderr, highlight=False, soft_wrap=False, width=width)


def nowrap(text: str) -> str:
    """``text`` without spaces, so a table title wraps around it, not inside it ("h=0.5s")."""
    return text.replace(" ", "")


def warn(message: str) -> None:
    """One warning line on stderr, terminal-safe, the middle of a long one elided."""
    sys.stderr.write(f"minjerk: warning: {printable(message, MESSAGE_LIMIT)}\n")


def note(message: str) -> None:
    """One line on stderr about what a reader did (not a problem with the result), terminal-safe."""
    sys.stderr.write(f"minjerk: note: {printable(message, MESSAGE_LIMIT)}\n")


def controller_warnings(traj) -> list[str]:
    """A warning when the samples carry jerk Eq. (20) does not see (a zig-zag), naming the joints."""
    import numpy as np

    if not get_solver(traj.method).capabilities.discrete:
        return []
    score = traj.score
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(score.cost > 0, score.cost_controller / score.cost, 1.0)
    bad = np.flatnonzero(ratio > 1.0 + CONTROLLER_EXCESS)
    if not bad.size:
        return []
    worst = int(bad[np.argmax(ratio[bad])])
    names = ", ".join(traj.knots.joints[j] for j in bad)
    return [f"{names}: a controller stepping through these samples executes up to {ratio[worst]:.3g}x the jerk "
            f"cost Eq. 20 reports ({traj.knots.joints[worst]}: {float(score.cost_controller[worst]):.4g} vs "
            f"{float(score.cost[worst]):.4g}; its stencil cannot see a zig-zag); --solver quintic is smooth at any rate"]


def default_outdir(knots_path: Path) -> Path:
    """``minjerk-out/<knot file stem>/`` (the stem made a safe folder name)."""
    return lib.child_folder(Path("minjerk-out"), lib.safe_folder_name(knots_path.stem))


def metrics_table(title: str, score, joints: Sequence[str], units: str, violations: Sequence = (), footer: str = ""):
    """Rich table of the per-joint figures of a Score; joints with a violated limit are marked ``!``.

    ``footer`` (how the timing was chosen, say) opens the caption.

    Eight columns of at most seven characters: it fits 80 columns without cutting a number.
    """
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    title, units = printable(title), printable(units or "")
    unit = units or "units"
    continuous = score.cost_continuous is not None
    caption = ("ctrl cost = 1/2 sum (Δ³θ/h³)² h, the jerk a controller executes through the samples; "
               "Eq.20 = the paper's stencil; " + ("∫ = 1/2 ∫ jerk² dt" if continuous else "zig-zag = alternating "
               f"component [{unit}]") + f"; costs [{unit}²/s⁵], knot max [{unit}], peaks [{unit}/s, /s², /s³]")
    if footer:
        caption = f"{printable(footer)}\n{caption}"
    table = Table(title=escape(title), title_justify="left", caption=escape(caption), caption_justify="left",
                  box=box.SIMPLE_HEAD, pad_edge=False)
    heads = ["joint", "ctrl cost", "Eq.20", "∫ cost" if continuous else "zig-zag", "knot max", "peak v", "peak a",
             "peak j"]
    for i, head in enumerate(heads):
        table.add_column(head, justify="left" if i == 0 else "right", no_wrap=True)
    marks = {(v.joint, v.quantity) for v in violations}
    for j, name in enumerate(joints):
        def cell(quantity: str, value: float, name: str = name) -> str:
            text = fmt(value)
            return f"[bold red]{text}![/]" if (name, quantity) in marks else text

        label = f"[bold red]{escape(name)}![/]" if (name, "position") in marks else escape(name)
        third = score.cost_continuous[j] if continuous else score.zigzag_max[j]
        table.add_row(label, fmt(float(score.cost_controller[j])), fmt(float(score.cost[j])), fmt(float(third)),
                      fmt(float(score.knot_error_max[j])), cell("velocity", float(score.peak["velocity"][j])),
                      cell("acceleration", float(score.peak["acceleration"][j])),
                      cell("jerk", float(score.peak["jerk"][j])))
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
        raise InputError(f"--format {name!r}: expected one of {', '.join(allowed)}")


def read_trajectory_input(path: str):
    """Read a trajectory CSV from a file or, for ``-``, standard input.

    Returns ``(times, values, columns, source)``; bad input raises InputError
    (a closed or empty standard input, bytes that are not UTF-8 included).
    """
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        try:
            data = stream.read() if stream is not None else sys.stdin.read().encode("utf-8")
        except (OSError, ValueError, AttributeError):
            raise InputError("<stdin>: cannot read standard input (closed?); pipe a trajectory CSV into it") from None
        if not data.strip():
            raise InputError("<stdin>: standard input is empty; expected a trajectory CSV with a time column")
        return (*lib.read_trajectory_bytes(data, "<stdin>"), "<stdin>")
    return (*lib.read_trajectory_path(path, path), path)


# ---------------------------------------------------------------------------
# options and steps shared by the table commands (sweep, compare)

ConfigOption = Annotated[Optional[Path], typer.Option("--config", "-c", metavar="FILE", help="YAML config merged over the defaults (configs/default.yaml).")]
SetOption = Annotated[Optional[list[str]], typer.Option("--set", metavar="SECTION.KEY=VALUE", help="Override one config key: section.key=value (repeatable).")]
FormatOption = Annotated[str, typer.Option("--format", "-f", metavar="FORMAT", help="table (terminal), or csv | json | markdown alone on stdout.")]
SamplePeriodOption = Annotated[Optional[float], typer.Option("--sample-period", metavar="SECONDS", help="Override h [s] (required for CSV knot tables and ROS JointTrajectory files).")]
DurationOption = Annotated[Optional[float], typer.Option("--duration", metavar="SECONDS", help="Override T [s] for equally spaced knots.")]
UrdfOption = Annotated[Optional[Path], typer.Option("--urdf", metavar="FILE", help="Take joint limits (position, velocity) from this URDF; the knot file's own limits win.")]
JointLimitsOption = Annotated[Optional[Path], typer.Option("--joint-limits", metavar="FILE", help="Take joint limits (velocity, acceleration, jerk) from this MoveIt joint_limits.yaml; the knot file's own limits win.")]
VelocityScaleOption = Annotated[float, typer.Option("--velocity-scale", metavar="S", help="Scale every velocity limit by S in (0, 1], as MoveIt's velocity scaling factor.")]
AccelerationScaleOption = Annotated[float, typer.Option("--acceleration-scale", metavar="S", help="Scale every acceleration limit by S in (0, 1], as MoveIt's acceleration scaling factor.")]
SnapTimesOption = Annotated[bool, typer.Option("--snap-times", help="Move every knot to its nearest sample first (the discrete methods need knots on the grid); the largest shift is reported.")]
ToleranceOption = Annotated[Optional[float], typer.Option("--tolerance", metavar="X", help="Tolerance band +-X [units] on every interior knot, replacing the file's (for the tolerance and quintic solvers).")]


def load_table(knots: Path, sample_period: float | None, duration: float | None, tolerance: float | None,
               snap_times: bool = False):
    """The knot table with the command's overrides, optional band, and knots moved to their nearest samples."""
    table = lib.load_knots(knots, sample_period=sample_period, duration=duration)
    if snap_times:
        table, shifts = lib.snap_nearest(table)
        j = int(abs(shifts).argmax())
        note(f"--snap-times: knots moved to their nearest samples, at most {abs(shifts[j]) * 1e3:.4g} ms (knot {j + 1})")
    return table.with_tolerance(tolerance) if tolerance is not None else table


def plan_options(solver: str, tolerance: float | None) -> None:
    """Refuse an unknown method, or a band it cannot honour, before any work (the library's own check)."""
    get_solver(solver)
    if tolerance is not None:
        require(solver, "tolerance_bands")


def emit_table(fmt_name: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], data: dict, rich_table) -> None:
    """Write a table command's result: csv, json or markdown alone on stdout, else the rich table.

    The text is made (and every number checked finite) before anything is
    printed: a NaN or an infinity is exit 3 with nothing on stdout.
    """
    if fmt_name == "csv":
        sys.stdout.write(to_csv(columns, rows, "<stdout>"))
    elif fmt_name == "json":
        sys.stdout.write(lib.to_json(data, source="<stdout>"))
    elif fmt_name == "markdown":
        sys.stdout.write(to_markdown(columns, rows, destination="<stdout>"))
    else:
        check_finite(columns, rows, "<stdout>")
        console().print(rich_table())
