"""``minjerk report``: score any trajectory CSV with the same metrics as ``plan``."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

import minjerk_cli.cli.lib as lib
from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import (
    JointLimitsOption,
    UrdfOption,
    check_format,
    console,
    handle_errors,
    metrics_table,
    read_trajectory_input,
)
from minjerk_cli.errors import InputError
from minjerk_cli.output.tables import INTERVAL_COLUMNS, interval_rows, printable
from minjerk_cli.output.tables import compact as fmt

__all__ = ["INTERVALS_SHOWN", "interval_table", "report_command"]

#: Intervals the terminal table shows; report.json lists them all.
INTERVALS_SHOWN = 40


def interval_table(violations, units: str = ""):
    """Rich table of every interval beyond a limit (joint, quantity, limit, from, to, worst, at), or None.

    Examples
    --------
    >>> from minjerk_cli.model.score import Interval, Violation
    >>> t = interval_table([Violation("j1", "velocity", 3.0, 2.0, 0.4, 0, (Interval(0.3, 0.5, 3.0, 0.4),), 1)], "deg")
    >>> t.row_count, [c.header for c in t.columns][:3]
    (1, ['joint', 'quantity', 'limit'])
    """
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    rows, total = interval_rows(violations, INTERVALS_SHOWN)
    if not rows:
        return None
    more = f"; the first {len(rows)} shown, report.json lists them all" if total > len(rows) else ""
    unit = printable(units) or "units"
    table = Table(title=escape(f"limits broken: {total} interval{'s' if total != 1 else ''}{more}"),
                  title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False,
                  caption=escape(f"from, to: the first and last sample beyond the limit; "
                                 f"worst [{unit}, /s, /s², /s³]"),
                  caption_justify="left")
    for i, head in enumerate(INTERVAL_COLUMNS):
        table.add_column(escape(head), justify="left" if i < 2 else "right", no_wrap=True)
    for joint, quantity, limit, start, end, peak, time in rows:
        table.add_row(escape(printable(joint, 24)), quantity, fmt(limit), f"{start:g}", f"{end:g}", fmt(peak),
                      f"{time:g}")
    return table


@app.command("report")
@handle_errors
def report_command(
    trajectory: Annotated[str, typer.Argument(metavar="TRAJ", help="Trajectory CSV (time + one column per joint); '-' reads stdin.", show_default=False)],
    knots: Annotated[Path, typer.Option("--knots", "-k", metavar="KNOTS", help="The knot table the trajectory should pass.", show_default=False)],
    urdf: UrdfOption = None,
    joint_limits: JointLimitsOption = None,
    timestamps: Annotated[str, typer.Option("--timestamps", metavar="HOW", help="For a CSV with unequal time steps: as-written (the samples were taken at these times) or nominal (they are evenly spaced and the times carry clock noise).")] = "as-written",
    fmt_name: Annotated[str, typer.Option("--format", "-f", metavar="FORMAT", help="table, or json (the report alone on stdout).")] = "table",
    out: Annotated[Optional[str], typer.Option("--out", "-o", metavar="PATH", help="Also write the JSON report to this file.")] = None,
) -> None:
    """Score a trajectory CSV against knots: jerk cost, knot errors, end derivatives, peaks, limits."""
    check_format(fmt_name, ("table", "json"))
    if out is not None:
        # --out must not replace any input: the knot file and robot descriptions as well as the trajectory
        for given in (knots, urdf, joint_limits):
            if given is not None and Path(out).exists() and Path(given).exists() and os.path.samefile(out, given):
                raise InputError(f"{out}: the output would overwrite the input", keyword="out")
    times, values, columns, source = read_trajectory_input(trajectory)
    traj = lib.assess(times, values, columns, knots, source, urdf=urdf, joint_limits=joint_limits,
                      timestamps=timestamps)
    # a figure that is not finite is refused (exit 3) naming where it would have gone
    shown = str(out) if out is not None else "<stdout>" if fmt_name == "json" else source
    text = lib.to_json(lib.report(traj), source=shown)
    if out is not None:
        lib.publish_single(Path(out), lambda tmp: tmp.write_text(text, encoding="utf-8"),
                       same_as=None if trajectory == "-" else Path(trajectory))
    if fmt_name == "json":
        sys.stdout.write(text)
        return
    table = traj.knots
    grid = traj.diagnostics.details.get("time_grid")
    if grid is None or grid["uniform"]:
        where = f"at h = {table.sample_period:g} s"
    elif grid["timestamps"] == "nominal":
        where = f"taken as evenly spaced at h = {table.sample_period:g} s (timestamp jitter {grid['jitter']:.3g} s)"
    else:
        where = f"with unequal steps (median {grid['median_step']:.6g} s, jitter {grid['jitter']:.3g} s)"
    # the title and the units come from the user's files: shown escaped, never as terminal controls
    shown = console()
    shown.print(metrics_table(printable(f"{source} against {knots}: {traj.times.size} samples {where}"),
                              traj.score, table.joints, printable(table.units), traj.violations))
    intervals = interval_table(traj.violations, table.units)
    if intervals is not None:
        shown.print(intervals)
