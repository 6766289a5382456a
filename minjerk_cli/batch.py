"""Planning many knot files: each into its own folder, in parallel processes, each failure its own.

:func:`plan_many` is the library's batch runner (``minjerk plan`` with several
files or a folder calls it): every member is loaded, planned and written
exactly as :func:`plan_file` does for one file, optionally in a process pool.
A member that fails — bad input, numerical trouble, a worker process that
dies — becomes a failed :class:`Outcome` naming the file and the type of the
error; the others still complete.  Ctrl-C stops the batch
(``KeyboardInterrupt``) and every interrupted member's staging folder is
removed.
"""

from __future__ import annotations

import inspect
import multiprocessing
import os
import pickle
import signal
import sys
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from minjerk_cli.api.planner import plan
from minjerk_cli.core import sweep
from minjerk_cli.errors import InputError, MinjerkError, NumericalError
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.io.units import si_scale
from minjerk_cli.messages import clip
from minjerk_cli.model.trajectory import Trajectory
from minjerk_cli.output.folder import check_target, child_folder, safe_folder_name
from minjerk_cli.output.plots import draw_beside
from minjerk_cli.output.writer import write

__all__ = ["KNOT_SUFFIXES", "Outcome", "WorkerDied", "batch_folders", "expand_inputs", "plan_file", "plan_many"]

#: The file endings a folder's knot files have.
KNOT_SUFFIXES = (".yaml", ".yml", ".csv")


class WorkerDied(NumericalError):
    """The process planning a member died (killed by a signal, out of memory) before it reported."""


@dataclass(frozen=True)
class Outcome:
    """What became of one member of a batch.

    Attributes
    ----------
    file : str
        The knot file.
    ok : bool
        Planned and written (and converged, unless unconverged plans are accepted).
    message : str
        Why it failed, one line naming the file ("" when ok).
    error : type or None
        The type of the error that failed it (an ``InputError``, a
        ``NumericalError``, an ``OSError``, ``KeyboardInterrupt``, ...).
    out : str or None
        Its output folder.
    samples : int
    cost : float
        Eq. (20) cost summed over joints.
    knot_error_max : float
    violations : int
        Limits broken (on the sample and the output grid).
    converged : bool or None
    keyword : str or None
        The library argument the failure is about, when there is one.
    """

    file: str
    ok: bool
    message: str = ""
    error: type | None = None
    out: str | None = None
    samples: int = 0
    cost: float = float("nan")
    knot_error_max: float = float("nan")
    violations: int = 0
    converged: bool | None = None
    keyword: str | None = None

    @property
    def interrupted(self) -> bool:
        """True when Ctrl-C stopped this member."""
        return self.error is KeyboardInterrupt


@dataclass(frozen=True)
class _Job:
    """One member's work, picklable for the process pool."""

    knots: Path
    out: Path
    load: Mapping[str, Any] = field(default_factory=dict)
    plan: Mapping[str, Any] = field(default_factory=dict)
    write: Mapping[str, Any] = field(default_factory=dict)
    allow_unconverged: bool = False


def plan_file(knots: str | Path, out: str | Path | None, *, load: Mapping[str, Any] | None = None,
              write_options: Mapping[str, Any] | None = None, progress=None, **plan_options: Any) -> Trajectory:
    """Load, plan and (unless ``out`` is None) write one knot file.

    Parameters
    ----------
    knots : str or Path
        The knot file.
    out : str, Path or None
        Its output folder; ``None`` plans without writing.
    load : mapping, optional
        Keywords of :func:`~minjerk_cli.io.knot_file.load_knots` (``sample_period``, ``urdf``, ...).
    write_options : mapping, optional
        Keywords of :func:`~minjerk_cli.output.writer.write` (``plots``, ``ros``, ...).
    progress : callable, optional
        Passed to :func:`~minjerk_cli.api.planner.plan`.
    **plan_options
        Keywords of :func:`~minjerk_cli.api.planner.plan` (``method``, ``config``, ...).

    Returns
    -------
    Trajectory

    Raises
    ------
    InputError, NumericalError, OutputError
        As the steps raise them; an unusable output folder and units with no
        SI factor (for ``ros``) before anything is planned.
    """
    write_options = dict(write_options or {})
    table = load_knots(knots, **dict(load or {}))
    if write_options.get("ros"):
        si_scale(table.units, ros_scale=write_options.get("ros_scale"), source=table.source)
    if out is not None:
        check_target(Path(out))
    traj = plan(table, progress=progress, knots_file=str(knots), **plan_options)
    if out is not None:
        write(traj, out, **write_options)
    return traj


def _member(job: _Job) -> Outcome:
    """One file of a batch, in this process or a worker: never raises, except KeyboardInterrupt."""
    knots = job.knots

    def failed(message: str, error: type, keyword: str | None = None) -> Outcome:
        if not message.startswith(str(knots)):
            message = f"{knots}: {message}"  # numerical errors do not name the file themselves
        return Outcome(file=str(knots), ok=False, message=clip(message), error=error, keyword=keyword)

    try:
        traj = plan_file(knots, job.out, load=job.load, write_options=job.write, **job.plan)
    except MinjerkError as exc:
        return failed(str(exc), type(exc), exc.keyword)
    except OSError as exc:
        return failed(f"{exc.filename or knots}: {exc.strerror or exc}", OSError)
    except MemoryError:
        return failed("out of memory; use a larger sample period or fewer samples", MemoryError)
    except ArithmeticError as exc:
        return failed(f"numerical overflow ({exc}); the values or their derivatives are too large for double "
                      "precision at this sample period", ArithmeticError)
    except Exception as exc:  # a bug must not take the other members down; its name is kept
        return failed(f"unexpected {type(exc).__name__}: {exc}", type(exc))
    score, diag = traj.score, traj.diagnostics
    figures = dict(file=str(knots), out=str(job.out), samples=int(traj.times.size), cost=float(score.cost.sum()),
                   knot_error_max=float(score.knot_error_max.max()), violations=len(traj.violations),
                   converged=diag.converged)
    if diag.converged is False and not job.allow_unconverged:
        return Outcome(ok=False, error=NumericalError, keyword="allow_unconverged", **figures,
                       message=f"{knots}: the {traj.method} method did not converge (outputs written, marked "
                               "unconverged; allow_unconverged accepts them)")
    return Outcome(ok=True, **figures)


def _interrupted(job: _Job) -> Outcome:
    return Outcome(file=str(job.knots), ok=False, message=f"{job.knots}: interrupted", error=KeyboardInterrupt)


def _sigmask(how: int) -> None:
    """Block or unblock Ctrl-C in this thread, where the platform can (not on Windows)."""
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(how, {signal.SIGINT})


def _worker_init(pids=None) -> None:
    """A pool worker ignores Ctrl-C between members (an idle worker must not die with a traceback).

    It scores on one thread and draws its plots alone: the workers already share out the CPUs.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sweep.SWEEP_THREADS = 1
    draw_beside(False)
    _sigmask(signal.SIG_UNBLOCK)
    if pids is not None:
        pids.put(os.getpid())  # so that the batch can pass a Ctrl-C on to every worker


def _worker_member(job: _Job) -> Outcome:
    """:func:`_member` in a worker: Ctrl-C interrupts the member (its staging folder is removed)."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return _member(job)
    except KeyboardInterrupt:
        return _interrupted(job)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _isolated_child(item, conn) -> None:
    _worker_init()
    try:
        conn.send(_worker_member(item))
    finally:
        conn.close()


def _died(job: _Job, exitcode: int | None) -> Outcome:
    if exitcode is not None and exitcode < 0:
        try:
            how = f"was killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"was killed by signal {-exitcode}"
        if -exitcode == signal.SIGKILL:
            how += " (out of memory?)"  # what the kernel's OOM killer sends
    else:
        how = f"exited with status {exitcode}" if exitcode is not None else "died"
    return Outcome(file=str(job.knots), ok=False, error=WorkerDied,
                   message=f"{job.knots}: the worker process planning it {how}")


def _context():
    """How batch workers start: from a fork server (or spawned), never forked from this process.

    A forked copy of a process that has used polars (or any library with its
    own thread pool) can deadlock in the child; the fork server starts clean,
    with the planning modules preloaded, and forks cheap workers from there.
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["minjerk_cli.batch"])
        return ctx
    return multiprocessing.get_context("spawn")


def _run_isolated(job: _Job) -> Outcome:
    """One member alone in a fresh process, so a death is its own: the outcome, or a failure naming how it died."""
    ctx = _context()
    receive, send = ctx.Pipe(duplex=False)
    # the child starts with Ctrl-C blocked and ignores it until it runs the member
    _sigmask(signal.SIG_BLOCK)
    try:
        child = ctx.Process(target=_isolated_child, args=(job, send), daemon=True)
        child.start()
    finally:
        _sigmask(signal.SIG_UNBLOCK)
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
    return outcome if outcome is not None else _died(job, child.exitcode)


def _run_pool(work: list[_Job], jobs: int) -> list[Outcome]:
    """Plan the members in a process pool; members a dying worker took down are re-run one by one, isolated."""
    ctx = _context()
    pids = ctx.SimpleQueue()
    # workers start with Ctrl-C blocked: none can die of it before _worker_init ignores it
    _sigmask(signal.SIG_BLOCK)
    try:
        pool = ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=ctx, initializer=_worker_init,
                                   initargs=(pids,))
    finally:
        _sigmask(signal.SIG_UNBLOCK)
    try:
        outcomes, broken = _collect(pool, work)
    except KeyboardInterrupt:
        _interrupt_workers(pids)  # Ctrl-C at the terminal reaches them too; `kill -INT` of this process alone not
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True)
    for i in broken:
        outcomes[i] = _run_isolated(work[i])
    return outcomes


def _collect(pool: ProcessPoolExecutor, work: list[_Job]) -> tuple[list[Outcome | None], list[int]]:
    """Every member's outcome from the pool, and the members a dead worker took down."""
    _sigmask(signal.SIG_BLOCK)
    try:
        futures = []
        for item in work:
            try:
                futures.append(pool.submit(_worker_member, item))
            except BrokenProcessPool:  # a worker died already: the rest are re-run one by one
                futures.append(None)
    finally:
        _sigmask(signal.SIG_UNBLOCK)  # a Ctrl-C meanwhile is raised here
    outcomes: list[Outcome | None] = [None] * len(work)
    broken: list[int] = []
    for i, future in enumerate(futures):
        try:
            if future is None:
                raise BrokenProcessPool
            outcomes[i] = future.result()
        except BrokenProcessPool:
            broken.append(i)
    return outcomes, broken


def _interrupt_workers(pids) -> None:
    while not pids.empty():
        try:
            os.kill(pids.get(), signal.SIGINT)
        except (OSError, TypeError, ValueError):
            pass


def plan_many(files: Sequence[str | Path], out: str | Path, *, jobs: int = 1, load: Mapping[str, Any] | None = None,
              write_options: Mapping[str, Any] | None = None, allow_unconverged: bool = False,
              **plan_options: Any) -> list[Outcome]:
    """Plan every knot file into its own folder under ``out``, each failure isolated.

    Parameters
    ----------
    files : sequence of str or Path
        Knot files; folders are expanded to the knot files in them
        (:func:`expand_inputs`).
    out : str or Path
        The parent folder: member ``dir/arm.yaml`` writes ``out/arm/``
        (:func:`batch_folders` keeps the names distinct and inside ``out``).
    jobs : int
        Worker processes (1: plan in this process, one after another).
    load, write_options : mapping, optional
        Keywords of :func:`~minjerk_cli.io.knot_file.load_knots` and
        :func:`~minjerk_cli.output.writer.write` for every member.
    allow_unconverged : bool
        Count a member whose iterative method stopped short as ok.
    **plan_options
        Keywords of :func:`~minjerk_cli.api.planner.plan` for every member.

    Returns
    -------
    list of Outcome
        One per member, in order.

    Raises
    ------
    InputError
        An unusable ``out``, a bad ``jobs``, a folder without knot files.
    KeyboardInterrupt
        Ctrl-C: the batch stops and every interrupted member's staging
        folder is removed.

    Examples
    --------
    >>> import tempfile, pathlib, minjerk_cli as mj
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "batch"
    >>> got = mj.plan_many(["sample_knots/puma560.yaml", "missing.yaml"], out, write_options={"plots": False})
    >>> [(o.ok, o.error.__name__ if o.error else None) for o in got]
    [(True, None), (False, 'InputError')]
    """
    files, base = _check_request(files, out, jobs, load, write_options, plan_options)
    members = expand_inputs(files)
    work = [_Job(knots=f, out=d, load=dict(load or {}), plan=dict(plan_options), write=dict(write_options or {}),
                 allow_unconverged=allow_unconverged) for f, d in zip(members, batch_folders(members, base), strict=True)]
    if jobs > 1 and len(work) > 1:
        _check_picklable(work)
        outcomes = _run_pool(work, jobs)
    else:
        outcomes = [_member(job) for job in work]
    if any(o.interrupted for o in outcomes):
        raise KeyboardInterrupt
    return outcomes


def _check_request(files: Any, out: Any, jobs: Any, load: Any, write_options: Any, plan_options: dict
                   ) -> tuple[list[Path], Path]:
    """Refuse what cannot be a batch before any member runs; the files as paths and the base folder."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs: expected a whole number of processes >= 1, got {jobs!r}", keyword="jobs")
    # a worker runs the user's script again as __mp_main__ (beside its own __main__) to start
    importing_main = sys.modules.get("__mp_main__", sys.modules.get("__main__")) is not sys.modules.get("__main__")
    if jobs > 1 and (multiprocessing.parent_process() is not None or importing_main):
        raise InputError("jobs: plan_many with worker processes was called while a worker imported the script; "
                         "put the call under `if __name__ == \"__main__\":`", keyword="jobs")
    if isinstance(files, (str, os.PathLike)):
        files = [files]
    if isinstance(files, bytes) or not all(isinstance(f, (str, os.PathLike)) and not isinstance(f, bytes)
                                           for f in files):
        raise InputError("files: expected knot file paths (str or Path)", keyword="files")
    if not isinstance(out, (str, os.PathLike)) or not str(out):
        raise InputError(f"out: expected a folder path, got {out!r}", keyword="out")
    for name, given, function in (("load", load, load_knots), ("write_options", write_options, write),
                                  ("plan_options", plan_options, plan)):
        if given is not None and not isinstance(given, Mapping):
            raise InputError(f"{name}: expected a mapping of keywords, got {type(given).__name__}", keyword=name)
        accepted = set(inspect.signature(function).parameters) - {"knots", "path", "traj", "outdir", "progress"}
        unknown = sorted(set(given or {}) - accepted) if "options" not in accepted else []
        if unknown:
            raise InputError(f"{name}: unknown keyword {unknown[0]!r}; accepted: {', '.join(sorted(accepted))}",
                             keyword=name)
    base = Path(out)
    check_target(base, link_ok=True)  # minjerk only adds folders there
    return [Path(f) for f in files], base


def _check_picklable(work: list[_Job]) -> None:
    try:
        pickle.dumps(work)
    except Exception as exc:
        raise InputError(f"plan_options: cannot be sent to a worker process ({type(exc).__name__}: {exc}); "
                         "use jobs=1 or plain values", keyword="jobs") from None


def expand_inputs(paths: list[Path]) -> list[Path]:
    """Knot files from the arguments: files as given, folders expanded to their knot files (sorted)."""
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            # anything but a folder with a knot file's ending is a member, so a pipe fails as one, not silently
            found = sorted(q for q in p.iterdir() if q.suffix.lower() in KNOT_SUFFIXES and not q.is_dir())
            if not found:
                raise InputError(f"{p}: folder holds no knot files ({', '.join(KNOT_SUFFIXES)})")
            files.extend(found)
        else:
            files.append(p)
    return files

def batch_folders(files: list[Path], base: Path) -> list[Path]:
    """One distinct output folder per file, always inside ``base``: its sanitized stem, then stem_suffix, ..."""
    stems = [safe_folder_name(f.stem) for f in files]
    out: list[Path] = []
    for f, stem in zip(files, stems, strict=True):
        name = stem if stems.count(stem) == 1 else safe_folder_name(f"{stem}_{f.suffix.lstrip('.')}")
        candidate, k = name, 2
        while base / candidate in out:
            candidate, k = f"{name}_{k}", k + 1
        out.append(child_folder(base, candidate))
    return out
