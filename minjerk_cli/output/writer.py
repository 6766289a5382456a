"""The output folder of a plan: every serializer of a :class:`~minjerk_cli.model.trajectory.Trajectory` in one place.

``minjerk plan`` and :func:`write` produce the same files:
``trajectory.csv`` (the file's units), ``report.json``, optionally
``trajectory.ros.yaml`` (SI units), ``knots_fitted.yaml`` after a duration
fit, and the PNG plots.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.io.units import si_scale
from minjerk_cli.model.trajectory import Trajectory
from minjerk_cli.output.csv import write_rows, write_trajectory
from minjerk_cli.output.files import to_json, write_text
from minjerk_cli.output.folder import OutputFolder, check_target
from minjerk_cli.output.knots_yaml import knots_yaml
from minjerk_cli.output.plots import plot_energy, plot_plan, plot_torques
from minjerk_cli.output.report import check_single, report
from minjerk_cli.output.ros import write_ros, write_ros_stream

__all__ = ["ROS_POINTS", "write", "write_stream"]

#: What the points of ``trajectory.ros.yaml`` are: every written sample, or the knots alone.
ROS_POINTS = ("samples", "knots")

#: Points a continuous form is drawn with when its sample grid is coarser.
PLOT_POINTS = 2001


def _ros_points(traj: Trajectory, points: str) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The JointTrajectory's points: the written samples, or one per knot with its exact state.

    Each piece of a quintic spline is one quintic polynomial, which a controller interpolating
    quintically between points that carry positions, velocities and accelerations rebuilds exactly.
    """
    if points not in ROS_POINTS:
        raise InputError(f"ros_points: expected one of {', '.join(ROS_POINTS)}, got {points!r}", keyword="ros_points")
    if points == "samples":
        return traj.written()
    rep = traj.result.continuous
    if traj.method not in traj.continuous_methods or getattr(rep, "spline", None) is None:
        raise InputError(f"ros_points: 'knots' plays back a piecewise quintic between its points; the {traj.method} "
                         "method's plan is not one (the quintic and torque-change plans are)", keyword="ros_points")
    # one point per piece boundary: the knots, and those a kept-limits plan adds between them
    times = np.asarray(rep.breakpoints, dtype=float)
    return times, traj(times), {"velocity": traj(times, 1), "acceleration": traj(times, 2)}


def write_stream(traj: Trajectory, fh: IO[str], *, ros: bool = False, derivatives: bool = False,
                 ros_scale: float | None = None, ros_points: str = "samples") -> None:
    """The trajectory alone on a text stream (``--out -``): CSV, or the ROS YAML."""
    if ros:
        scale = si_scale(traj.knots.units, ros_scale=ros_scale, source=traj.knots.source)
        times, samples, derivs = _ros_points(traj, ros_points)
        write_ros_stream(fh, times, samples, derivs, traj.knots.joints, scale=scale)
    else:
        times, samples, derivs = traj.written(derivatives)
        write_rows(fh, times, samples, traj.knots.joints, derivs)


def write(traj: Trajectory, outdir: str | Path, *, plots: bool = True, ros: bool = False, derivatives: bool = False,
          ros_scale: float | None = None, ros_points: str = "samples") -> list[Path]:
    """Write the folder ``minjerk plan`` writes: trajectory.csv, report.json, plots, ...

    Everything is written into a staging folder and published at the end
    (``report.json`` last), so an interrupted or failed run leaves the
    previous complete set; the folder's manifest records what this run wrote,
    and only files an earlier run recorded are ever removed.

    Parameters
    ----------
    traj : Trajectory
        One planned table (index a batch first: ``traj[b]``).
    outdir : str or Path
        The output folder; its previous complete set is replaced as a unit.
    plots : bool
        Also write the PNGs.
    ros : bool
        Also write ``trajectory.ros.yaml`` (trajectory_msgs/JointTrajectory, SI units).
    derivatives : bool
        Add velocity, acceleration and jerk columns to the CSV.
    ros_scale : float, optional
        Factor from the table's units to SI for units other than deg, rad, mm, m.
    ros_points : {"samples", "knots"}
        The points of ``trajectory.ros.yaml``: every sample of the CSV, or
        one per piece boundary of a piecewise-quintic plan (the knots, and
        the pieces a kept-limits plan adds) with its exact position,
        velocity and acceleration: a controller interpolating quintically
        between them plays back the plan exactly.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    InputError
        Not a single trajectory, an empty or unusable ``outdir``, units with
        no SI factor for ``ros``.
    OutputError
        A file that cannot be written (disk full, permissions).

    Examples
    --------
    >>> import tempfile, pathlib, minjerk_cli as mj
    >>> traj = mj.plan(mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01))
    >>> files = mj.write(traj, pathlib.Path(tempfile.mkdtemp()) / "out", plots=False)
    >>> sorted(f.name for f in files)
    ['report.json', 'trajectory.csv']
    """
    check_single(traj, "folder")
    if not isinstance(outdir, (str, Path)) or not str(outdir):
        raise InputError(f"outdir: expected a folder path, got {outdir!r}", keyword="out")
    outdir = Path(outdir)
    table = traj.knots
    check_target(outdir)
    if ros:
        scale = si_scale(table.units, ros_scale=ros_scale, source=table.source)
        ros_rows = _ros_points(traj, ros_points)
    # serialize the report first: a non-finite figure fails before any file exists
    report_text = to_json(report(traj), source=str(outdir / "report.json"))
    # the derivatives are made only for the files that hold them (after every check above)
    times, samples, derivs = traj.written(derivatives or (ros and ros_points == "samples"))
    with OutputFolder(outdir) as folder:
        write_trajectory(folder.path("trajectory.csv"), times, samples, table.joints, derivs if derivatives else None)
        if traj.torques is not None:  # SI, whatever the table's units: N m (revolute), N (prismatic)
            write_trajectory(folder.path("torques.csv"), traj.torques.times, traj.torques.torques, table.joints)
        if ros:
            write_ros(folder.path("trajectory.ros.yaml"), *ros_rows, table.joints, scale=scale)
        if traj.fit is not None or traj.retimed is not None:
            # the re-timed knots, loadable as a knot file: `minjerk check trajectory.csv --knots knots_fitted.yaml`
            name = "knots_fitted.yaml" if traj.fit is not None else "knots_retimed.yaml"
            write_text(folder.path(name), knots_yaml(table))
        if plots:
            _plots(traj, folder)
        write_text(folder.path("report.json"), report_text)
        return folder.publish()


def _plots(traj: Trajectory, folder) -> None:
    table = traj.knots
    diag = traj.diagnostics
    stage = folder.path("overview.png").parent
    unconverged = None if diag.converged_columns is None else ~np.asarray(diag.converged_columns, dtype=bool)
    mark = " - NOT CONVERGED" if diag.converged is False else ""
    times, positions, derivatives = traj.times, traj.result.samples, traj.derivatives
    rep = traj.result.continuous
    if rep is not None and times.size < PLOT_POINTS:
        # a continuous form is drawn as the curve it is, not as a polygon through coarse samples
        times = np.linspace(0.0, table.duration, PLOT_POINTS)
        positions = np.asarray(rep(times, 0))
        derivatives = {name: np.asarray(rep(times, order)) for name, order in (("velocity", 1), ("acceleration", 2),
                                                                                ("jerk", 3))}
    plot_plan(stage, times=times, positions=positions, derivatives=derivatives,
              knot_times=table.times, knot_values=table.values, joints=table.joints, units=table.units,
              title=f"{table.name} ({traj.method}{mark})", limits=table.limits, violations=traj.score.violations,
              unconverged=unconverged, knot_targets=traj.result.knot_targets)
    if traj.torques is not None and table.robot is not None:
        plot_torques(folder.path("torques.png"), traj.torques, table.robot,
                     title=f"{table.name} ({traj.method}{mark}): joint torques", knot_times=table.times)
    traces = traj.result.traces
    if "energy" in traces:
        plot_energy(folder.path("energy.png"), traces["energy_time"], traces["energy"], table.joints)
