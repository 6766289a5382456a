#!/usr/bin/env python
"""Benchmark the trajectory CSV engines: polars vs pyarrow vs Python formatting.

The array is the shape of a 1 kHz, 1000 s, 6-joint trajectory: (N+1) x 7 float64,
N = 10^6 (``--rows``), time ``k / 1000`` then 6 columns of standard normals x 100
(17 significant digits each: the worst case for text length).  Each case runs
``--reps`` times (default 3); the table shows the median and the range.

Measured side by side in one run:

* engine alone, in-process: polars ``DataFrame.write_csv`` / ``read_csv`` (float64
  schema), pyarrow ``csv.write_csv`` / ``csv.read_csv`` (frame/table construction
  from the numpy columns included);
* engine in a bare process: ``python -c "import numpy, polars; ..."`` that makes a
  random array and writes it (or reads the file): the write/read time inside the
  child and the child's whole wall time (interpreter start and imports included);
* the tool: ``output.csv.write_trajectory`` (finite check + atomic rename),
  ``read_trajectory_path`` and ``read_trajectory`` on a text stream (as the CLI);
* references: the previous writer (``'%.12g'`` time / ``'%.17g'`` values, Python
  ``%`` formatting in 65536-row chunks), ``numpy.savetxt`` with ``'%.17g'``, and
  ``numpy.loadtxt`` (the previous reader's fast path).

Then a bit-identity check on random float64 bit patterns (subnormals, extremes,
+-0, negatives): each engine's text parsed back by polars, pyarrow and Python's
``float`` gives the same bits, and polars' digits equal Python ``repr``'s (shortest).

Quick run:  python bench/bench_csv.py --rows 100000
Full run:   python bench/bench_csv.py          (about a minute on 2 cores)
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_s, median, print_machine, table  # noqa: E402

sys.path.insert(0, str(REPO))

JOINTS = tuple(f"j{i}" for i in range(1, 7))
COLUMNS = ["time", *JOINTS]


def make_array(rows: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = np.empty((rows, 7))
    a[:, 0] = np.arange(rows) / 1000.0
    a[:, 1:] = rng.standard_normal((rows, 6)) * 100.0
    return a


def timed(fn, reps: int) -> list[float]:
    out = []
    for _ in range(reps):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


# ---------------------------------------------------------------------------
# the cases


def polars_write(a: np.ndarray, path: Path) -> None:
    import polars as pl

    pl.DataFrame([pl.Series(c, a[:, i]) for i, c in enumerate(COLUMNS)]).write_csv(path)


def pyarrow_write(a: np.ndarray, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    pacsv.write_csv(pa.Table.from_arrays([pa.array(a[:, i]) for i in range(a.shape[1])], names=COLUMNS), path)


def polars_read(path: Path) -> np.ndarray:
    import polars as pl

    return pl.read_csv(path, schema={c: pl.Float64 for c in COLUMNS}).to_numpy()


def pyarrow_read(path: Path) -> np.ndarray:
    import pyarrow.csv as pacsv

    t = pacsv.read_csv(path)
    return np.column_stack([t.column(i).to_numpy() for i in range(t.num_columns)])


def previous_writer(a: np.ndarray, path: Path) -> None:
    """The writer this module replaced: Python '%' formatting, 65536-row chunks."""
    fmt = ",".join(["%.12g"] + ["%.17g"] * (a.shape[1] - 1)) + "\n"
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(COLUMNS) + "\n")
        for start in range(0, a.shape[0], 1 << 16):
            fh.write("".join([fmt % tuple(row) for row in a[start:start + (1 << 16)].tolist()]))


def savetxt(a: np.ndarray, path: Path) -> None:
    np.savetxt(path, a, fmt="%.17g", delimiter=",", header=",".join(COLUMNS), comments="")


def loadtxt(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


BARE_WRITE = {
    "polars": ("import numpy as np, polars as pl, time, sys\n"
               "rng = np.random.default_rng(1); n = int(sys.argv[2])\n"
               "a = np.column_stack([np.arange(n) / 1000.0, rng.standard_normal((n, 6)) * 100.0])\n"
               "t = time.perf_counter()\n"
               "pl.DataFrame([pl.Series(f'c{i}', a[:, i]) for i in range(7)]).write_csv(sys.argv[1])\n"
               "print(time.perf_counter() - t)\n"),
    "pyarrow": ("import numpy as np, pyarrow as pa, pyarrow.csv as pacsv, time, sys\n"
                "rng = np.random.default_rng(1); n = int(sys.argv[2])\n"
                "a = np.column_stack([np.arange(n) / 1000.0, rng.standard_normal((n, 6)) * 100.0])\n"
                "t = time.perf_counter()\n"
                "pacsv.write_csv(pa.Table.from_arrays([pa.array(a[:, i]) for i in range(7)],"
                " names=[f'c{i}' for i in range(7)]), sys.argv[1])\n"
                "print(time.perf_counter() - t)\n"),
}
BARE_READ = {
    "polars": ("import numpy, polars as pl, time, sys\n"
               "t = time.perf_counter()\n"
               "a = pl.read_csv(sys.argv[1], schema={f'c{i}': pl.Float64 for i in range(7)}).to_numpy()\n"
               "print(time.perf_counter() - t)\n"),
    "pyarrow": ("import numpy, pyarrow.csv as pacsv, time, sys\n"
                "t = time.perf_counter()\n"
                "tb = pacsv.read_csv(sys.argv[1])\n"
                "a = numpy.column_stack([tb.column(i).to_numpy() for i in range(tb.num_columns)])\n"
                "print(time.perf_counter() - t)\n"),
}


def bare(code: str, *args: str) -> tuple[float, float]:
    """(time inside the child, child wall time) of ``python -c code args``."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True)
    return float(proc.stdout.strip().splitlines()[-1]), time.perf_counter() - start


# ---------------------------------------------------------------------------
# bit identity


def random_bits(rows: int, seed: int = 2) -> np.ndarray:
    """float64 bit patterns: uniform over all finite doubles, plus subnormals, extremes, +-0."""
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2**64, size=(rows, 7), dtype=np.uint64, endpoint=False).view(np.float64)
    a[~np.isfinite(a)] = 1.5
    k = rows // 8
    a[:k, 1] = rng.integers(1, 2**52, k, dtype=np.uint64).view(np.float64) * rng.choice([-1, 1], k)  # subnormal
    a[:k, 2] = rng.standard_normal(k) * 10.0 ** rng.integers(-12, 12, k)
    special = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
               -1.7976931348623157e308, 1e-7, 1e-5, 1e16, 1e15, 0.1, 1 / 3]
    a[:len(special), 3] = special
    return a


def identity_report(tmp: Path, rows: int) -> list[list[str]]:
    import polars as pl
    import pyarrow.csv as pacsv

    from minjerk_cli.io.trajectory_csv import read_trajectory_path
    from minjerk_cli.output.csv import write_trajectory

    a = random_bits(rows)
    bits = a.view(np.uint64)
    out = []
    files = {"polars": tmp / "bits_polars.csv", "pyarrow": tmp / "bits_pyarrow.csv",
             "write_trajectory": tmp / "bits_tool.csv"}
    polars_write(a, files["polars"])
    pyarrow_write(a, files["pyarrow"])
    write_trajectory(files["write_trajectory"], a[:, 0], a[:, 1:], JOINTS)
    for name, path in files.items():
        checks = {
            "polars": pl.read_csv(path, schema={c: pl.Float64 for c in COLUMNS}).to_numpy(),
            "pyarrow": np.column_stack([c.to_numpy() for c in pacsv.read_csv(path).columns]),
            "python float": np.array([[float(x) for x in line.split(",")]
                                      for line in path.read_text().splitlines()[1:]]),
            "read_trajectory_path": np.column_stack(read_trajectory_path(path)[:2]),
        }
        same = [k for k, v in checks.items() if np.array_equal(v.view(np.uint64), bits)]
        cells = [c for line in path.read_text().splitlines()[1:] for c in line.split(",")]
        longer = sum(_digits(c) > _digits(repr(float(c))) for c in cells)
        out.append([name, ", ".join(same) or "none", "yes" if len(same) == len(checks) else "**NO**",
                    f"{longer} of {len(cells)}"])
    return out


def _digits(text: str) -> int:
    """Significant digits of a decimal float text."""
    mantissa = re.split(r"[eE]", text.lstrip("+-"))[0].replace(".", "")
    return len(mantissa.strip("0")) or 1


# ---------------------------------------------------------------------------


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=10**6 + 1, help="rows of the array (default 10^6 + 1)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions per case (median shown)")
    ap.add_argument("--identity-rows", type=int, default=50_000, help="rows of the bit-identity check")
    args = ap.parse_args()

    import polars
    import pyarrow

    from minjerk_cli.io.trajectory_csv import read_trajectory_bytes, read_trajectory_path
    from minjerk_cli.output.csv import write_trajectory

    print(f"# CSV engines, {args.rows:,} x 7 float64, {args.reps} repetitions\n")
    print_machine()
    print(f"- polars {polars.__version__}, pyarrow {pyarrow.__version__}\n")
    a = make_array(args.rows)
    reps = args.reps
    results: list[tuple[str, str, list[float], list[float] | None]] = []  # (kind, case, times, walls)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        path = {k: tmp / f"{k}.csv" for k in ("polars", "pyarrow", "tool", "previous", "savetxt", "bare")}
        t0 = time.perf_counter()
        warm = make_array(1000)  # thread pools and lazy imports of both engines, outside the timings
        polars_write(warm, path["bare"])
        pyarrow_write(warm, path["bare"])
        polars_read(path["bare"])
        pyarrow_read(path["bare"])

        results.append(("write", "polars write_csv (engine, in-process)", timed(lambda: polars_write(a, path["polars"]), reps), None))
        results.append(("write", "pyarrow write_csv (engine, in-process)", timed(lambda: pyarrow_write(a, path["pyarrow"]), reps), None))
        results.append(("write", "minjerk write_trajectory (polars, atomic)",
                        timed(lambda: write_trajectory(path["tool"], a[:, 0], a[:, 1:], JOINTS), reps), None))
        for engine in ("polars", "pyarrow"):
            runs = [bare(BARE_WRITE[engine], str(path["bare"]), str(args.rows)) for _ in range(reps)]
            results.append(("write", f"{engine} bare process `python -c` (write / whole process)",
                            [r[0] for r in runs], [r[1] for r in runs]))
        results.append(("write", "previous writer (%.12g / %.17g, Python)", timed(lambda: previous_writer(a, path["previous"]), reps), None))
        results.append(("write", "numpy.savetxt %.17g", timed(lambda: savetxt(a, path["savetxt"]), reps), None))

        results.append(("read", "polars read_csv (engine, in-process)", timed(lambda: polars_read(path["polars"]), reps), None))
        results.append(("read", "pyarrow read_csv (engine, in-process)", timed(lambda: pyarrow_read(path["polars"]), reps), None))
        results.append(("read", "minjerk read_trajectory_path", timed(lambda: read_trajectory_path(path["tool"]), reps), None))

        def from_stdin_bytes():
            read_trajectory_bytes(path["tool"].read_bytes(), "<stdin>")

        results.append(("read", "minjerk read_trajectory_bytes (bytes in memory, as `-` on stdin)",
                        timed(from_stdin_bytes, reps), None))
        for engine in ("polars", "pyarrow"):
            runs = [bare(BARE_READ[engine], str(path["bare"])) for _ in range(reps)]
            results.append(("read", f"{engine} bare process `python -c` (read / whole process)",
                            [r[0] for r in runs], [r[1] for r in runs]))
        results.append(("read", "numpy.loadtxt (previous reader's fast path)", timed(lambda: loadtxt(path["previous"]), reps), None))
        sizes = {k: p.stat().st_size / 1e6 for k, p in path.items() if p.exists()}

        same_file = path["tool"].read_bytes()[path["tool"].read_bytes().index(b"\n"):] == \
            path["polars"].read_bytes()[path["polars"].read_bytes().index(b"\n"):]
        identity = identity_report(tmp, args.identity_rows)
        elapsed = time.perf_counter() - t0

    base = {"write": median(results[0][2]), "read": median(next(r[2] for r in results if r[0] == "read"))}
    rows = []
    for kind, case, times, walls in results:
        m = median(times)
        rows.append([kind, case, fmt_s(m), f"{fmt_s(min(times))} – {fmt_s(max(times))}",
                     fmt_s(median(walls)) if walls else "", f"{m / base[kind]:.2f}"])
    print(table(["", "case", "median", "range", "whole process", "× polars"], rows, "llrrrr"))
    print()
    get = {case: median(times) for _, case, times, _ in results}
    prev = get["previous writer (%.12g / %.17g, Python)"]
    tool = get["minjerk write_trajectory (polars, atomic)"]
    print(f"- write_trajectory is {prev / tool:.1f}x faster than the previous writer, "
          f"{get['numpy.savetxt %.17g'] / tool:.1f}x faster than numpy.savetxt %.17g; "
          f"pyarrow writes {get['pyarrow write_csv (engine, in-process)'] / get['polars write_csv (engine, in-process)']:.1f}x "
          f"slower than polars, reads {get['pyarrow read_csv (engine, in-process)'] / get['polars read_csv (engine, in-process)']:.1f}x.")
    print("- file sizes [MB]: " + ", ".join(f"{k} {v:.1f}" for k, v in sizes.items()))
    print(f"- write_trajectory's rows are byte-identical to polars' own: {'yes' if same_file else 'NO'}")
    print(f"- bench time {elapsed:.0f} s\n")
    print(f"## Bit identity ({args.identity_rows:,} x 7 random float64 bit patterns, subnormals, extremes, +-0)\n")
    print(table(["written by", "parsed back bit-identically by", "all", "cells longer than repr"], identity, "llll"))


if __name__ == "__main__":
    main()
