"""``minjerk plan``: knots in, trajectory CSV, report, plots and a table out.

One knot file plans into its folder; several files (or a folder of them)
form a batch: each plans into its own folder under ``--out``, optionally in
a process pool, a bad file is reported and the others still complete.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Optional

import typer

from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import (
    EXIT_FAILED,
    EXIT_NUMERICAL,
    JointLimitsOption,
    UrdfOption,
    console,
    controller_warnings,
    default_outdir,
    handle_errors,
    metrics_table,
    network_progress,
    nowrap,
    warn,
)

KNOT_SUFFIXES = (".yaml", ".yml", ".csv")
TRAJECTORY_FORMATS = ("csv", "ros")


@dataclass(frozen=True)
class PlanOptions:
    """Everything one plan needs besides its knot file (picklable for the process pool)."""

    solver: str
    config: dict
    plots: bool = True
    derivatives: bool = False
    sample_period: float | None = None
    duration: float | None = None
    units: str | None = None
    tolerance: float | None = None
    output_period: float | None = None
    fit_duration: bool = False
    ros: bool = False
    allow_unconverged: bool = False
    urdf: Path | None = None
    joint_limits: Path | None = None
    ros_scale: float | None = None
    retime: str | None = None
    weight: float | None = None


def plan_file(knots: Path, options: PlanOptions, outdir: Path | None, progress=None):
    """Load, plan (one library call) and write one knot file; ``outdir=None`` writes to stdout.

    Returns the Trajectory; raises MinjerkError on bad input or numerical trouble.
    """
    from minjerk_cli.api import plan
    from minjerk_cli.knots import load_knots
    from minjerk_cli.output.writer import write_stream

    table = load_knots(knots, sample_period=options.sample_period, duration=options.duration, units=options.units,
                       urdf=options.urdf, joint_limits=options.joint_limits)
    if options.ros:
        from minjerk_cli.robot import si_scale

        si_scale(table.units, ros_scale=options.ros_scale, source=table.source)  # unknown units fail before planning
    if outdir is not None:
        check_outdir(outdir)
    traj = plan(table, options.solver, config=options.config, knot_tolerance=options.tolerance,
                output_period=options.output_period, fit_duration=options.fit_duration,
                retime=options.retime, weight=options.weight, progress=progress, knots_file=str(knots))
    if outdir is None:
        from minjerk_cli.output.files import to_json

        to_json(traj.report(), source="<stdout>")  # a non-finite figure fails before anything is written
        write_stream(traj, sys.stdout, ros=options.ros, derivatives=options.derivatives, ros_scale=options.ros_scale)
        sys.stdout.flush()
    else:
        traj.write(outdir, plots=options.plots, ros=options.ros, derivatives=options.derivatives,
                   ros_scale=options.ros_scale)
    return traj


def check_outdir(outdir: Path) -> None:
    """Refuse an output folder that cannot be one, before any work."""
    from minjerk_cli.output.folder import check_target

    check_target(outdir)


def _batch_member(args: tuple[Path, PlanOptions, Path]) -> dict:
    """One file of a batch, in this process or a worker: never raises, except KeyboardInterrupt.

    A batch survives its members, so anything a member raises becomes a
    failed outcome naming the file: bad input, numerical trouble, an OS or
    memory error, and (reported as such) an unexpected exception.
    """
    from minjerk_cli.errors import MinjerkError

    knots, options, outdir = args

    def failed(message: str, code: int) -> dict:
        if not message.startswith(str(knots)):
            message = f"{knots}: {message}"  # numerical errors do not name the file themselves
        return {"file": str(knots), "ok": False, "message": message, "exit": code}

    try:
        traj = plan_file(knots, options, outdir)
    except MinjerkError as exc:
        return failed(str(exc), exc.exit_code)
    except OSError as exc:
        return failed(f"{exc.filename or knots}: {exc.strerror or exc}", 3)
    except MemoryError:
        return failed("out of memory; use a larger sample period or fewer samples", 3)
    except ArithmeticError as exc:
        return failed(f"numerical overflow ({exc}); the values or their derivatives are too large for double "
                      "precision at this sample period", 3)
    except Exception as exc:  # a bug must not take the other members down; its name is kept
        return failed(f"unexpected {type(exc).__name__}: {exc}", 3)
    score = traj.score
    if traj.diagnostics.converged is False and not options.allow_unconverged:
        return {"file": str(knots), "ok": False, "exit": 3, "out": str(outdir),
                "message": f"{knots}: the {options.solver} solver did not converge (outputs written, marked "
                           "unconverged; --allow-unconverged accepts them)"}
    return {"file": str(knots), "ok": True, "out": str(outdir), "samples": int(traj.times.size),
            "cost": float(score.cost.sum()), "knot_error_max": float(score.knot_error_max.max()),
            "violations": len(traj.violations), "converged": traj.diagnostics.converged}


def _interrupted(item: tuple[Path, PlanOptions, Path]) -> dict:
    return {"file": str(item[0]), "ok": False, "message": f"{item[0]}: interrupted", "exit": 130,
            "interrupted": True}


def _worker_init() -> None:
    """A pool worker ignores Ctrl-C between members (an idle worker must not die with a traceback)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _worker_member(item: tuple[Path, PlanOptions, Path]) -> dict:
    """:func:`_batch_member` in a worker: Ctrl-C interrupts the member (its staging folder is removed)."""
    import signal

    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return _batch_member(item)
    except KeyboardInterrupt:
        return _interrupted(item)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _isolated_child(item, conn) -> None:
    _worker_init()
    try:
        conn.send(_worker_member(item))
    finally:
        conn.close()


def _died(item: tuple[Path, PlanOptions, Path], exitcode: int | None) -> dict:
    import signal

    if exitcode is not None and exitcode < 0:
        try:
            how = f"was killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"was killed by signal {-exitcode}"
        if -exitcode == signal.SIGKILL:
            how += " (out of memory?)"  # what the kernel's OOM killer sends
    else:
        how = f"exited with status {exitcode}" if exitcode is not None else "died"
    return {"file": str(item[0]), "ok": False, "exit": 3,
            "message": f"{item[0]}: the worker process planning it {how}"}


def _context():
    """How batch workers start: from a fork server (or spawned), never forked from this process.

    A forked copy of a process that has used polars (or any library with its
    own thread pool) can deadlock in the child; the fork server starts clean,
    with the planning modules preloaded, and forks cheap workers from there.
    """
    import multiprocessing

    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["minjerk_cli.api", "minjerk_cli.cli.plan"])
        return ctx
    return multiprocessing.get_context("spawn")


def _run_isolated(item: tuple[Path, PlanOptions, Path]) -> dict:
    """One member alone in a fresh process, so a death is its own: the outcome, or a failure naming how it died."""
    import signal

    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    # the child starts with Ctrl-C blocked and ignores it until it runs the member
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        child = ctx.Process(target=_isolated_child, args=(item, send), daemon=True)
        child.start()
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    send.close()
    try:
        try:
            outcome = receive.recv()
        except EOFError:  # the child died before sending its outcome
            outcome = None
        child.join()
    except KeyboardInterrupt:
        if child.is_alive():
            try:
                os.kill(child.pid, signal.SIGINT)
            except OSError:
                pass
        child.join()
        raise
    finally:
        receive.close()
    return outcome if outcome is not None else _died(item, child.exitcode)


def _run_pool(work: list, jobs: int) -> list[dict]:
    """Plan the members in a process pool; members a dying worker took down are re-run one by one, isolated."""
    import signal
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    outcomes: list[dict | None] = [None] * len(work)
    broken: list[int] = []
    pool = None
    try:
        # workers start with Ctrl-C blocked: none can die of it before _worker_init ignores it
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            pool = ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=_context(),
                                       initializer=_worker_init)
            futures = []
            for item in work:
                try:
                    futures.append(pool.submit(_worker_member, item))
                except BrokenProcessPool:  # a worker died already: the rest are re-run below
                    futures.append(None)
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a Ctrl-C meanwhile is raised here
        for i, future in enumerate(futures):
            try:
                if future is None:
                    raise BrokenProcessPool
                outcomes[i] = future.result()
            except BrokenProcessPool:
                broken.append(i)
    except KeyboardInterrupt:
        if pool is not None:
            # Ctrl-C at the terminal reaches the workers too; `kill -INT` of this process alone is passed on
            processes = getattr(pool, "_processes", None) or {}
            for process in list(processes.values()):
                try:
                    os.kill(process.pid, signal.SIGINT)
                except (OSError, AttributeError, TypeError):
                    pass
            pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    for i in broken:
        outcomes[i] = _run_isolated(work[i])
    return outcomes


def _run_batch(files: list[Path], options: PlanOptions, base: Path, jobs: int, quiet: bool) -> int:
    """Plan every file into its folder under ``base``; returns the exit status.

    A member that fails (bad input, numerical trouble, a worker that dies)
    is reported on its own line and in the table; the others complete.
    Ctrl-C stops the batch (KeyboardInterrupt, exit 130 in handle_errors).
    """
    from minjerk_cli.output.tables import printable

    folders = batch_folders(files, base)
    work = list(zip(files, [options] * len(files), folders, strict=True))
    if jobs > 1 and len(files) > 1:
        outcomes = _run_pool(work, jobs)
    else:
        outcomes = [_batch_member(w) for w in work]
    if any(o.get("interrupted") for o in outcomes):
        raise KeyboardInterrupt
    for o in outcomes:
        if not o["ok"]:
            sys.stderr.write(f"minjerk: error: {printable(o['message'], 400)}\n")
    if not quiet:
        console().print(_batch_table(outcomes, options.solver, base))
    failed = sum(not o["ok"] for o in outcomes)
    if failed:
        warn(f"{failed} of {len(outcomes)} knot files failed")
    return EXIT_FAILED if failed else 0


def expand_inputs(paths: list[Path]) -> list[Path]:
    """Knot files from the arguments: files as given, folders expanded to their knot files (sorted)."""
    from minjerk_cli.errors import InputError

    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in KNOT_SUFFIXES and q.is_file())
            if not found:
                raise InputError(f"{p}: folder holds no knot files ({', '.join(KNOT_SUFFIXES)})")
            files.extend(found)
        else:
            files.append(p)
    return files


def batch_folders(files: list[Path], base: Path) -> list[Path]:
    """One distinct output folder per file, always inside ``base``: its sanitized stem, then stem_suffix, ..."""
    from minjerk_cli.output.folder import child_folder, safe_folder_name

    stems = [safe_folder_name(f.stem) for f in files]
    out: list[Path] = []
    for f, stem in zip(files, stems, strict=True):
        name = stem if stems.count(stem) == 1 else safe_folder_name(f"{stem}_{f.suffix.lstrip('.')}")
        candidate, k = name, 2
        while base / candidate in out:
            candidate, k = f"{name}_{k}", k + 1
        out.append(child_folder(base, candidate))
    return out


@app.command("plan")
@handle_errors
def plan_command(
    knots: Annotated[list[Path], typer.Argument(metavar="KNOTS...", help="Knot table(s): .yaml/.yml (see README) or .csv, or folders of them.", show_default=False)],
    solver: Annotated[str, typer.Option("--solver", "-s", metavar="METHOD", help="quintic (the continuous optimum, for robots), exact (the paper's discrete problem), network (the paper's method), trig, tolerance, soft.")] = "quintic",
    config_file: Annotated[Optional[Path], typer.Option("--config", "-c", metavar="FILE", help="YAML config merged over configs/default.yaml.")] = None,
    sets: Annotated[Optional[list[str]], typer.Option("--set", metavar="SECTION.KEY=VALUE", help="Override one config key: section.key=value (repeatable).")] = None,
    out: Annotated[Optional[str], typer.Option("--out", "-o", metavar="PATH", help="Output folder (default minjerk-out/<knot file stem>/; for a batch, the parent of one folder per file); '-' writes the trajectory to stdout and everything else to stderr.")] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write PNG plots.")] = True,
    derivatives: Annotated[bool, typer.Option("--derivatives", help="Add velocity, acceleration and jerk columns to the CSV.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table, no progress bar.")] = False,
    sample_period: Annotated[Optional[float], typer.Option("--sample-period", metavar="SECONDS", help="Override h [s] (required for CSV knot tables).")] = None,
    duration: Annotated[Optional[float], typer.Option("--duration", metavar="SECONDS", help="Override T [s] for equally spaced knots.")] = None,
    units: Annotated[Optional[str], typer.Option("--units", metavar="UNITS", help="Override the unit label.")] = None,
    tolerance: Annotated[Optional[float], typer.Option("--tolerance", metavar="X", help="Tolerance band +-X [units] on every interior knot (replaces the file's).")] = None,
    output_period: Annotated[Optional[float], typer.Option("--output-period", metavar="SECONDS", help="Write the trajectory at this period [s] (controller rate).")] = None,
    fit_duration: Annotated[bool, typer.Option("--fit-duration", help="Plan with the shortest duration on the grid that meets the knot file's limits.")] = False,
    retime: Annotated[Optional[str], typer.Option("--retime", metavar="OBJECTIVE", help="Choose the knot times first: jerk (least jerk at the same duration), time (the shortest duration within the joint limits) or time-jerk (weighted by --weight); writes knots_retimed.yaml.")] = None,
    weight: Annotated[Optional[float], typer.Option("--weight", metavar="W", help="With --retime time-jerk: the weight of time against jerk, 0 to 1.")] = None,
    urdf: UrdfOption = None,
    joint_limits: JointLimitsOption = None,
    ros_scale: Annotated[Optional[float], typer.Option("--ros-scale", metavar="FACTOR", help="With --format ros: the factor from the knot file's units to SI (needed for units other than deg, rad, mm, m).")] = None,
    fmt_name: Annotated[str, typer.Option("--format", "-f", metavar="FORMAT", help="csv, or ros: also write trajectory.ros.yaml (trajectory_msgs/JointTrajectory).")] = "csv",
    jobs: Annotated[int, typer.Option("--jobs", "-j", metavar="N", min=1, help="Batch: plan this many files in parallel processes.")] = 1,
    allow_unconverged: Annotated[bool, typer.Option("--allow-unconverged", help="Exit 0 even when an iterative method (the network) stops before converging (its outputs are written and marked either way).")] = False,
) -> None:
    """Plan minimum-jerk trajectories through the knots and write CSV, report.json and PNGs."""
    from minjerk_cli.cli.common import plan_options
    from minjerk_cli.config import load_config
    from minjerk_cli.errors import InputError

    if fmt_name not in TRAJECTORY_FORMATS:
        raise InputError(f"--format {fmt_name!r}: expected one of {', '.join(TRAJECTORY_FORMATS)}")
    config = load_config(config_file, sets or ())
    plan_options(solver, tolerance)  # an unknown method or a flag it cannot honour fails before any work
    options = PlanOptions(solver=solver, config=config, plots=plots, derivatives=derivatives,
                          sample_period=sample_period, duration=duration, units=units, tolerance=tolerance,
                          output_period=output_period, fit_duration=fit_duration, ros=fmt_name == "ros",
                          allow_unconverged=allow_unconverged, urdf=urdf, joint_limits=joint_limits,
                          ros_scale=ros_scale, retime=retime, weight=weight)
    files = expand_inputs(knots)
    if len(files) > 1 or any(p.is_dir() for p in knots):
        if out == "-":
            raise InputError("--out -: a batch cannot write to stdout; give a folder")
        base = Path(out) if out else Path("minjerk-out")
        check_outdir(base)
        raise typer.Exit(_run_batch(files, options, base, jobs, quiet))

    path = files[0]
    to_stdout = out == "-"
    outdir = None if to_stdout else (Path(out) if out else default_outdir(path))
    with network_progress(not quiet) as progress:
        traj = plan_file(path, options, outdir, progress)
    diag = traj.diagnostics
    if diag.converged is False:
        warn(f"the {solver} solver did not converge: {diag.reason or 'stopped early'}")
    for line in controller_warnings(traj):
        warn(line)
    for v in traj.score.violations:
        warn(f"limit: {v.joint} {v.quantity} reaches {v.peak:.6g} at t = {v.time:g} s (limit {v.limit:g})")
    if traj.output is not None:
        for v in traj.output_violations:
            warn(f"limit at --output-period {traj.output.period:g} s: {v.joint} {v.quantity} "
                 f"reaches {v.peak:.6g} at t = {v.time:g} s (limit {v.limit:g})")
    if traj.fit is not None:
        warn(f"--fit-duration: planned with T = {traj.fit.duration:g} s (was {traj.fit.original_duration:g} s)")
    if traj.retimed is not None:
        r = traj.retimed
        warn(f"--retime {r.objective}: T = {r.duration:g} s (baseline {r.baseline_duration:g} s), jerk cost "
             f"{r.jerk_cost:.4g} (baseline {r.baseline_jerk_cost:.4g}); times {', '.join(f'{t:g}' for t in r.times)}")
    if not quiet:
        table = traj.knots
        where = "" if to_stdout else f" -> {outdir}"
        rate = f", written at {traj.output.period:g} s" if traj.output is not None else ""
        mark = " (NOT CONVERGED)" if diag.converged is False else ""
        console(stderr=to_stdout).print(metrics_table(
            f"{table.name}: {solver} solver{mark}, {traj.times.size} samples at {nowrap(f'h = {table.sample_period:g} s')}"
            f"{rate}{where}", traj.score, table.joints, table.units, traj.violations))
    if diag.converged is False and not allow_unconverged:
        raise typer.Exit(EXIT_NUMERICAL)


def _batch_table(outcomes: list[dict], solver: str, base: Path):
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    from minjerk_cli.cli.common import fmt
    from minjerk_cli.output.tables import printable

    t = Table(title=escape(printable(f"batch: {solver} solver -> {base}")), title_justify="left", box=box.SIMPLE_HEAD)
    widest = min(48, max(len(o["file"]) for o in outcomes))
    for head in ("file", "outcome", "samples", "cost", "knot max", "violations"):
        t.add_column(head, justify="left" if head in ("file", "outcome") else "right",
                     overflow="fold" if head == "file" else "ellipsis", min_width=widest if head == "file" else None)
    for o in outcomes:
        if o["ok"]:
            status = "ok" if o["converged"] is not False else "ok (not converged)"
            cost = fmt(o["cost"]) if math.isfinite(o["cost"]) else ">1.8e308"  # a sum of finite costs can overflow
            t.add_row(escape(printable(o["file"])), status, str(o["samples"]), cost, fmt(o["knot_error_max"]),
                      str(o["violations"]))
        else:
            t.add_row(escape(printable(o["file"])), "[bold red]failed[/]", "-", "-", "-", "-")
    return t
