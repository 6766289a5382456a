"""``minjerk plan``: knots in, trajectory CSV, report, plots and a table out.

One knot file plans into its folder; several files (or a folder of them)
form a batch (:func:`minjerk_cli.batch.plan_many`): each plans into its own
folder under ``--out``, optionally in a process pool, a bad file is reported
and the others still complete.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

import minjerk_cli.cli.lib as lib
from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import (
    EXIT_FAILED,
    EXIT_NUMERICAL,
    MESSAGE_LIMIT,
    AccelerationScaleOption,
    ConfigOption,
    DurationOption,
    JointLimitsOption,
    SamplePeriodOption,
    SetOption,
    SnapTimesOption,
    ToleranceOption,
    UrdfOption,
    VelocityScaleOption,
    console,
    controller_warnings,
    default_outdir,
    fmt,
    handle_errors,
    metrics_table,
    network_progress,
    note,
    nowrap,
    plan_options,
    warn,
    with_flag,
)
from minjerk_cli.cli.report import interval_table
from minjerk_cli.errors import InputError
from minjerk_cli.output.tables import printable

TRAJECTORY_FORMATS = ("csv", "ros")

WaypointStatesOption = Annotated[Optional[str], typer.Option("--waypoint-states", metavar="keep|ignore", help="A ROS JointTrajectory's interior velocities/accelerations: meet them (keep; the default when every point gives them) or not (ignore).")]
RetimeShapeOption = Annotated[Optional[str], typer.Option("--retime-shape", metavar="free|min-jerk", help="With --retime time: free (the shortest times any trajectory within the limits allows; the default where the limits are kept, up to 16 knots) or min-jerk (the shortest for the min-jerk shape; the default otherwise).")]
JerkWeightOption = Annotated[Optional[float], typer.Option("--jerk-weight", metavar="RHO", help="With --solver torque-change: the weight rho of jerk against torque change (default 0.01; 0 only when asked: ill-posed, see docs/dynamics.md).")]
LimitsModeOption = Annotated[Optional[str], typer.Option("--limits", metavar="keep|report-only", help="keep: plan the least jerk within the joint limits for all t (the default where the method can: quintic); report-only: plan, then report violations.")]
RosPointsOption = Annotated[str, typer.Option("--ros-points", metavar="samples|knots", help="With --format ros: one point per sample, or one per knot with exact velocities and accelerations (a quintic-interpolating controller plays back the plan exactly).")]


@app.command("plan")
@handle_errors
def plan_command(
    knots: Annotated[list[Path], typer.Argument(metavar="KNOTS...", help="Knot table(s): .yaml/.yml (see README) or .csv, or folders of them.", show_default=False)],
    solver: Annotated[str, typer.Option("--solver", "-s", metavar="METHOD", help="quintic (the continuous optimum, for robots), exact (the paper's discrete problem), network (the paper's method), trig, tolerance, soft.")] = "quintic",
    config_file: ConfigOption = None,
    sets: SetOption = None,
    out: Annotated[Optional[str], typer.Option("--out", "-o", metavar="PATH", help="Output folder (default minjerk-out/<knot file stem>/; for a batch, the parent of one folder per file); '-' writes the trajectory to stdout and everything else to stderr.")] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
    derivatives: Annotated[bool, typer.Option("--derivatives", help="Add velocity, acceleration and jerk columns to the CSV.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table, no progress bar.")] = False,
    sample_period: SamplePeriodOption = None,
    duration: DurationOption = None,
    units: Annotated[Optional[str], typer.Option("--units", metavar="UNITS", help="Override the unit label.")] = None,
    tolerance: ToleranceOption = None,
    output_period: Annotated[Optional[float], typer.Option("--output-period", metavar="SECONDS", help="Write the trajectory at this period [s] (controller rate).")] = None,
    fit_duration: Annotated[bool, typer.Option("--fit-duration", help="Plan with the shortest duration on the grid that meets the knot file's limits.")] = False,
    retime: Annotated[Optional[str], typer.Option("--retime", metavar="OBJECTIVE", help="Choose the knot times first: jerk (least jerk at the same duration), time (the shortest duration within the joint limits) or time-jerk (weighted by --weight); writes knots_retimed.yaml.")] = None,
    weight: Annotated[Optional[float], typer.Option("--weight", metavar="W", help="With --retime time-jerk: the weight of time against jerk, 0 to 1.")] = None,
    urdf: UrdfOption = None,
    joint_limits: JointLimitsOption = None,
    velocity_scale: VelocityScaleOption = 1.0,
    acceleration_scale: AccelerationScaleOption = 1.0,
    ros_scale: Annotated[Optional[float], typer.Option("--ros-scale", metavar="FACTOR", help="The factor from the knot file's units to SI, for units other than deg, rad, mm, m (with --format ros, --urdf or --joint-limits).")] = None,
    fmt_name: Annotated[str, typer.Option("--format", "-f", metavar="FORMAT", help="csv, or ros: also write trajectory.ros.yaml (trajectory_msgs/JointTrajectory).")] = "csv",
    jobs: Annotated[int, typer.Option("--jobs", "-j", metavar="N", min=1, help="Batch: plan this many files in parallel processes.")] = 1,
    allow_unconverged: Annotated[bool, typer.Option("--allow-unconverged", help="Exit 0 even when an iterative method (the network) stops before converging (its outputs are written and marked either way).")] = False,
    snap_times: SnapTimesOption = False,
    waypoint_states: WaypointStatesOption = None,
    ros_points: RosPointsOption = "samples",
    limits_mode: LimitsModeOption = None,
    jerk_weight: JerkWeightOption = None,
    retime_shape: RetimeShapeOption = None,
) -> None:
    """Plan minimum-jerk trajectories through the knots and write CSV, report.json and PNGs."""
    if fmt_name not in TRAJECTORY_FORMATS:
        raise InputError(f"--format {fmt_name!r}: expected one of {', '.join(TRAJECTORY_FORMATS)}")
    if ros_points != "samples" and fmt_name != "ros":
        raise InputError(f"--ros-points {ros_points}: the points of trajectory.ros.yaml; add --format ros")
    config = lib.load_config(config_file, sets or (), sets_name="--set")
    plan_options(solver, tolerance)  # an unknown method or a flag it cannot honour fails before any work
    if jerk_weight is not None and solver != "torque-change":
        raise InputError(f"--jerk-weight {jerk_weight:g}: the weight of jerk in the torque-change objective; add "
                         f"--solver torque-change (the {solver} method does not use it)")
    load = dict(sample_period=sample_period, duration=duration, units=units, urdf=urdf, joint_limits=joint_limits,
                velocity_scale=velocity_scale, acceleration_scale=acceleration_scale, ros_scale=ros_scale,
                waypoint_states=waypoint_states)
    write = dict(plots=plots, ros=fmt_name == "ros", derivatives=derivatives, ros_scale=ros_scale,
                 ros_points=ros_points)
    planning = dict(method=solver, config=config, knot_tolerance=tolerance, output_period=output_period,
                    fit_duration=fit_duration, retime=retime, weight=weight, snap_times=snap_times,
                    limits=limits_mode, retime_shape=retime_shape,
                    **({} if jerk_weight is None else {"jerk_weight": jerk_weight}))
    if plots:  # this process is the command's own: its overview may be drawn in a forked child
        lib.draw_beside(True)
    files = lib.expand_inputs(knots)
    if len(files) > 1 or any(p.is_dir() for p in knots):
        if out == "-":
            raise InputError("--out -: a batch cannot write to stdout; give a folder")
        base = Path(out) if out else Path("minjerk-out")
        outcomes = lib.plan_many(files, base, jobs=jobs, load=load, write_options=write,
                             allow_unconverged=allow_unconverged, **planning)
        raise typer.Exit(_report_batch(outcomes, solver, base, quiet))

    path = files[0]
    to_stdout = out == "-"
    outdir = None if to_stdout else (Path(out) if out else default_outdir(path))
    if outdir is not None:
        lib.check_target(outdir)
    with network_progress(not quiet) as progress:
        traj = lib.plan_file(path, outdir, load=load, write_options=write, progress=progress, **planning)
    if to_stdout:
        lib.to_json(lib.report(traj), source="<stdout>")  # a non-finite figure fails before anything is written
        lib.write_stream(traj, sys.stdout, ros=write["ros"], derivatives=derivatives, ros_scale=ros_scale,
                         ros_points=ros_points)
        sys.stdout.flush()
    _show(traj, solver, outdir, quiet)
    if traj.diagnostics.converged is False and not allow_unconverged:
        raise typer.Exit(EXIT_NUMERICAL)


def _show(traj, solver: str, outdir: Path | None, quiet: bool) -> None:
    """What a single plan has to say: notes, warnings, and its table with the timing footer."""
    to_stdout = outdir is None
    diag = traj.diagnostics
    for line in traj.knots.notes:
        note(line)
    if diag.converged is False:
        warn(f"the {solver} solver did not converge: {diag.reason or 'stopped early'}")
    for line in controller_warnings(traj):
        warn(line)
    for v in traj.score.violations:
        warn(f"limit: {v.joint} {v.quantity} reaches {v.peak:.6g} at t = {v.time:g} s (limit {v.limit:g})"
             f"{lib.intervals_text(v)}")
    for v in traj.torques.violations if traj.torques is not None else ():
        warn(f"effort: {v.joint} reaches {v.peak:.6g} at t = {v.time:g} s (limit {v.limit:g}), over it from "
             f"{v.start:g} to {v.end:g} s")
    if traj.output is not None:
        for v in traj.output_violations:
            warn(f"limit at --output-period {traj.output.period:g} s: {v.joint} {v.quantity} "
                 f"reaches {v.peak:.6g} at t = {v.time:g} s (limit {v.limit:g})")
    if not quiet:
        table = traj.knots
        where = "" if to_stdout else f" -> {outdir}"
        rate = f", written at {traj.output.period:g} s" if traj.output is not None else ""
        mark = " (NOT CONVERGED)" if diag.converged is False else ""
        console(stderr=to_stdout).print(metrics_table(
            f"{table.name}: {solver} solver{mark}, {traj.times.size} samples at {nowrap(f'h = {table.sample_period:g} s')}"
            f"{rate}{where}", traj.score, table.joints, table.units, traj.violations,
            footer="; ".join(filter(None, (_timing(traj, not to_stdout), _torque_line(traj))))))
        intervals = interval_table(traj.violations, table.units)
        if intervals is not None:
            console(stderr=to_stdout).print(intervals)
    elif to_stdout and _timing(traj, False):
        sys.stderr.write(f"minjerk: {printable(_timing(traj, False), MESSAGE_LIMIT)}\n")  # no file keeps it


def _timing(traj, written: bool) -> str:
    """How the duration or the knot times were chosen: a result of the run, shown with the table, not a warning.

    When nothing is written (``--out -``) the chosen times are given here, since no knots file holds them.
    """
    parts = []
    if traj.snapped is not None:
        shift, knot = traj.snapped.largest
        parts.append(f"--snap-times: knots moved to their nearest samples, at most {shift * 1e3:.4g} ms (knot {knot})")
    if traj.fit is not None:
        parts.append(f"--fit-duration: T = {traj.fit.duration:g} s fits the limits (was "
                     f"{traj.fit.original_duration:g} s)")
    if traj.retimed is not None:
        r = traj.retimed
        where = ("the times are in knots_retimed.yaml" if written else
                 "times " + ", ".join(f"{t:g}" for t in r.times))
        shape = "" if r.shaped_duration is None else f" with the shape free (min-jerk shape {r.shaped_duration:g} s)"
        parts.append(f"--retime {r.objective}: T = {r.duration:g} s{shape} (baseline {r.baseline_duration:g} s), "
                     f"jerk cost {r.jerk_cost:.4g} (baseline {r.baseline_jerk_cost:.4g}); {where}")
    return "; ".join(parts)


def _torque_line(traj) -> str:
    """The torques' summary under the table (SI): the largest |tau|/effort and the torque-change cost."""
    tq = traj.torques
    if tq is None:
        return ""
    j = int(tq.ratio.argmax()) if tq.ratio.any() else int(tq.peak.argmax())
    joint = traj.knots.joints[j]
    head = (f"torques: largest |tau|/effort {tq.ratio[j]:.4g} ({joint}, {tq.peak[j]:.4g} at t = {tq.peak_time[j]:g} s)"
            if tq.ratio.any() else f"torques: largest |tau| {tq.peak[j]:.4g} ({joint}), no effort limits")
    rate = "" if tq.torque_rate_cost is None else f", 1/2 int |dtau/dt|^2 dt = {tq.torque_rate_cost.sum():.5g} (SI)"
    return head + rate


def _report_batch(outcomes: list[lib.Outcome], solver: str, base: Path, quiet: bool) -> int:
    """One error line per failed member, the table, and the batch's exit status."""
    for o in outcomes:
        if not o.ok:
            sys.stderr.write(f"minjerk: error: {printable(with_flag(o.message, o.keyword), MESSAGE_LIMIT)}\n")
    if not quiet:
        console().print(_batch_table(outcomes, solver, base))
    else:  # no table: the members that break a limit still say so
        for o in outcomes:
            if o.ok and o.violations:
                warn(f"{o.file}: {o.violations} limit violation(s); see its report.json")
    failed = sum(not o.ok for o in outcomes)
    if failed:
        warn(f"{failed} of {len(outcomes)} knot files failed")
    return EXIT_FAILED if failed else 0


def _batch_table(outcomes: list[lib.Outcome], solver: str, base: Path):
    from rich import box  # rich loads when a table is drawn: `minjerk --help` stays quick
    from rich.markup import escape
    from rich.table import Table

    t = Table(title=escape(printable(f"batch: {solver} solver -> {base}")), title_justify="left", box=box.SIMPLE_HEAD)
    widest = min(48, max(len(o.file) for o in outcomes))
    for head in ("file", "outcome", "samples", "cost", "knot max", "violations"):
        t.add_column(head, justify="left" if head in ("file", "outcome") else "right",
                     overflow="fold" if head == "file" else "ellipsis", min_width=widest if head == "file" else None)
    for o in outcomes:
        if o.ok:
            status = "ok" if o.converged is not False else "ok (not converged)"
            cost = fmt(o.cost) if math.isfinite(o.cost) else ">1.8e308"  # a sum of finite costs can overflow
            t.add_row(escape(printable(o.file)), status, str(o.samples), cost, fmt(o.knot_error_max),
                      str(o.violations))
        else:
            t.add_row(escape(printable(o.file)), "[bold red]failed[/]", "-", "-", "-", "-")
    return t
