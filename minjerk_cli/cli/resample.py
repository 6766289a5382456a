"""``minjerk resample``: a trajectory CSV at another (controller) rate."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

import minjerk_cli.cli.lib as lib
from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import handle_errors, read_trajectory_input
from minjerk_cli.errors import InputError


@app.command("resample")
@handle_errors
def resample_command(
    trajectory: Annotated[str, typer.Argument(metavar="TRAJ", help="Trajectory CSV (time + one column per joint); '-' reads stdin.", show_default=False)],
    period: Annotated[float, typer.Option("--period", "-p", metavar="SECONDS", help="Output sample period [s]; must divide the duration.", show_default=False)],
    out: Annotated[str, typer.Option("--out", "-o", metavar="PATH", help="Output CSV file; '-' (the default) writes to stdout.")] = "-",
    derivatives: Annotated[bool, typer.Option("--derivatives", help="Add velocity, acceleration and jerk columns.")] = False,
    timestamps: Annotated[str, typer.Option("--timestamps", metavar="HOW", help="For a CSV with unequal time steps: as-written (the samples were taken at these times) or nominal (they are evenly spaced and the times carry clock noise).")] = "as-written",
) -> None:
    """Resample a trajectory with a C4 quintic spline through its samples (method on stderr)."""
    import numpy as np

    lib.check_timestamps(timestamps)
    times, values, columns, source = read_trajectory_input(trajectory)
    if timestamps == "nominal":
        times = lib.nominal_times(times, source, "resample")
    else:
        lib.sample_period(times, source)
    keep = lib.trajectory_columns(columns)
    joints = tuple(columns[i] for i in keep)
    if not joints:
        raise InputError.at(source, "header", "no joint columns besides time")
    result = lib.resample(times, np.ascontiguousarray(values[:, keep]), period, option="--period")
    extra = result.derivatives if derivatives else None
    if out == "-":
        lib.write_rows(sys.stdout, result.times, result.samples, joints, extra)
    else:
        lib.publish_single(Path(out), lambda tmp: lib.write_trajectory(tmp, result.times, result.samples, joints, extra),
                       same_as=None if trajectory == "-" else Path(trajectory))
    sys.stderr.write(f"minjerk: resampled {times.size} -> {result.times.size} samples at {period:g} s: "
                     f"{result.method}\n")


