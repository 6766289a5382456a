"""Helpers shared by the benchmark scripts (not part of the package, not tests).

* :func:`machine` describes the machine (cores, CPU, versions, load, date).
* :func:`run_child` runs a command with its wall time and the peak RSS of
  that one child (``os.wait4``), optionally under a timeout.
* :func:`table` renders a Markdown table.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def minjerk_exe() -> str:
    """The ``minjerk`` console script of the running interpreter's environment."""
    here = Path(sys.executable).parent / "minjerk"
    if here.exists():
        return str(here)
    found = shutil.which("minjerk")
    if not found:
        raise SystemExit("minjerk is not installed in this environment (pip install -e .)")
    return found


def machine() -> dict[str, str]:
    import numpy
    import scipy

    cpu = "unknown"
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = "unknown"
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    mem = f"{int(line.split()[1]) / 2**20:.1f} GiB"
                    break
    except OSError:
        pass
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return {
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "nproc": str(os.cpu_count()),
        "cpu": cpu,
        "memory": mem,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "load average (1/5/15 min) at start": load,
    }


def compile_package(root: Path = REPO) -> str:
    """Byte-compile ``minjerk_cli`` in place, as an installed package is (pip compiles at install).

    Where ``PYTHONDONTWRITEBYTECODE`` is set (this sandbox sets it) an editable checkout has no
    bytecode, and every child process would compile the package's modules again (about 0.2 s a
    command line run), which no installed copy does.  The ``__pycache__`` folders are git-ignored.
    """
    import compileall

    compileall.compile_dir(str(Path(root) / "minjerk_cli"), quiet=1)
    return "minjerk_cli byte-compiled in place (as pip installs it)"


def print_machine(info: dict[str, str] | None = None) -> None:
    info = dict(info or machine())
    info["bytecode"] = compile_package()
    for k, v in info.items():
        print(f"- {k}: {v}")
    print()


@dataclass
class ChildRun:
    wall: float          # seconds, from before spawn to after reap
    returncode: int | None
    maxrss: int          # bytes, peak resident set of this child (ru_maxrss)
    cpu: float           # seconds of user + system CPU of this child
    stdout: str
    stderr: str
    timed_out: bool


def run_child(cmd: list[str], *, timeout: float | None = None, cwd: str | Path | None = None,
              env: dict | None = None) -> ChildRun:
    """Run ``cmd``; wall time and the peak RSS of that child alone (``os.wait4``).

    Output goes to temporary files (no pipe can fill up while we block in
    wait4).  On timeout the child's whole process group is killed.
    """
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=cwd, env=env, start_new_session=True)
        fired = threading.Event()

        def kill() -> None:
            fired.set()
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

        timer = threading.Timer(timeout, kill) if timeout else None
        if timer:
            timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            if timer:
                timer.cancel()
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return ChildRun(wall=wall, returncode=proc.returncode, maxrss=usage.ru_maxrss * 1024,
                        cpu=usage.ru_utime + usage.ru_stime,
                        stdout=out.read().decode(errors="replace"), stderr=err.read().decode(errors="replace"),
                        timed_out=fired.is_set())


def median(xs):
    xs = sorted(xs)
    n = len(xs)
    if not n:
        return float("nan")
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def table(headers: list[str], rows: list[list], align: str | None = None) -> str:
    """A Markdown table; ``align`` is one of 'l'/'r' per column (default: first left, rest right)."""
    align = align or ("l" + "r" * (len(headers) - 1))
    cells = [[str(c) for c in r] for r in rows]
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(headers) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in cells]
    return "\n".join(lines)


def fmt_s(x: float | None) -> str:
    """Seconds with a sensible number of digits."""
    if x is None or x != x:
        return "-"
    if x < 1e-3:
        return f"{x * 1e6:.0f} µs"
    if x < 1:
        return f"{x * 1e3:.1f} ms"
    return f"{x:.2f} s"


def fmt_mib(b: float | None) -> str:
    if b is None or b != b:
        return "-"
    if b < 10 * 2**20:
        return f"{b / 2**20:.1f} MiB"
    return f"{b / 2**20:,.0f} MiB" if b < 10 * 2**30 else f"{b / 2**30:.1f} GiB"
