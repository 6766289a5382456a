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
from minjerk_cli.output.tables import printable


@app.command("report")
@handle_errors
def report_command(
    trajectory: Annotated[str, typer.Argument(metavar="TRAJ", help="Trajectory CSV (time + one column per joint); '-' reads stdin.", show_default=False)],
    knots: Annotated[Path, typer.Option("--knots", "-k", metavar="KNOTS", help="The knot table the trajectory should pass.", show_default=False)],
    urdf: UrdfOption = None,
    joint_limits: JointLimitsOption = None,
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
    traj = lib.assess(times, values, columns, knots, source, urdf=urdf, joint_limits=joint_limits)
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
    # the title and the units come from the user's files: shown escaped, never as terminal controls
    console().print(metrics_table(printable(f"{source} against {knots}: {traj.times.size} samples at "
                                            f"h = {table.sample_period:g} s"),
                                  traj.score, table.joints, printable(table.units), traj.violations))
