"""The command line's reliability contract, 4: numbers.

The contract (``docs/reliability.md`` lists every guarantee with the test that holds it):

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

The shared helpers (the CLI in a child process or in-process, the one-line check,
snapshots, leftovers, complete sets) are in ``hardening_helpers.py``.
"""

from __future__ import annotations

import io
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import PUMA
from hardening_helpers import (
    _env,
    _huge_knots,
    _patch_plan,
    _raise,
    assert_complete_set,
    assert_one_error,
    invoke,
    leftovers,
    run,
    write,
)

import minjerk_cli as mj
import minjerk_cli.cli.lib


def _sine_csv(path: Path, amplitude: float, h: float = 0.1, n: int = 21) -> Path:
    t = np.arange(n) * h
    x = np.sin(t / (h * 10)) * amplitude
    return write(path, "time,a\n" + "".join(f"{float(round(a, 12))!r},{float(b)!r}\n" for a, b in zip(t, x, strict=True)))


@pytest.mark.slow
@pytest.mark.parametrize("amplitude", [1e305, 1.7e308])
def test_resample_stays_finite_near_the_top_of_double_range(tmp_path, amplitude):
    src = _sine_csv(tmp_path / "huge.csv", amplitude)
    small = _sine_csv(tmp_path / "small.csv", 1.0)
    out = tmp_path / "r.csv"
    r = run(["resample", src, "--period", "0.05", "--derivatives", "--out", out], tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert np.isfinite(data).all() and "nan" not in out.read_text() and "inf" not in out.read_text()
    r = run(["resample", small, "--period", "0.05", "--derivatives"], tmp_path)
    unit = np.loadtxt(r.stdout.splitlines(), delimiter=",", skiprows=1)
    # the spline is linear in the data: the huge trajectory is the unit one, scaled
    np.testing.assert_allclose(data[:, 1:] / amplitude, unit[:, 1:], rtol=1e-9, atol=1e-12)
    r = run(["resample", src, "--period", "0.05", "--derivatives"], tmp_path)
    assert r.returncode == 0 and "nan" not in r.stdout and "inf" not in r.stdout


@pytest.mark.slow
def test_resample_derivatives_beyond_double_range_are_exit_3_nothing_written(tmp_path):
    src = _sine_csv(tmp_path / "huge.csv", 1e308, h=1e-3)
    out = tmp_path / "r.csv"
    line = assert_one_error(run(["resample", src, "--period", "0.0005", "--derivatives", "--out", out], tmp_path), 3,
                            r"r\.csv: line \d+, column a_(velocity|acceleration|jerk): non-finite value")
    assert "nothing written" in line and not out.exists() and not leftovers(tmp_path)
    r = run(["resample", src, "--period", "0.0005", "--derivatives"], tmp_path)
    assert_one_error(r, 3, r"<stdout>: line \d+, column a_\w+: non-finite value")
    assert r.stdout == ""


def _no_non_finite_text(*paths: Path) -> None:
    for path in paths:
        for p in (path.rglob("*") if path.is_dir() else [path]):
            if p.is_file() and p.suffix in (".json", ".csv", ".yaml", ".md"):
                text = p.read_text().lower()
                assert not re.search(r"\b(nan|inf|infinity)\b", text), p


@pytest.mark.parametrize("h", [1e-18, 1e-20, 1e-30, 1e-60])
@pytest.mark.parametrize("solver", ["quintic", "exact", "trig", "soft"])
def test_plan_of_huge_knots_on_a_tiny_grid_is_finite_or_exit_3(tmp_path, h, solver):
    knots = _huge_knots(tmp_path, h)
    out = tmp_path / "o"
    r = invoke(["plan", knots, "--solver", solver, "--out", out, "-q", "--no-plots"])
    if r.exit_code == 0:
        assert_complete_set(out)
        _no_non_finite_text(out)
    else:
        assert_one_error(r, 3, r"big\.yaml: |o/report\.json: joints\[0\] \(a\)\.\w+ is (inf|nan), beyond double precision")
        assert not out.exists()


def test_plan_to_stdout_of_huge_knots_never_shows_non_finite_figures(tmp_path):
    r = invoke(["plan", _huge_knots(tmp_path, 1e-20), "--solver", "quintic", "--out", "-"])
    if r.exit_code == 3:
        assert_one_error(r, 3, r"big\.yaml|<stdout>")
    else:
        assert r.exit_code == 0 and not re.search(r"\b(inf|nan)\b", r.stdout + r.stderr), r.stderr


@pytest.mark.parametrize("fmt", ["table", "csv", "json", "markdown"])
def test_compare_and_sweep_refuse_non_finite_figures_and_write_nothing(tmp_path, fmt):
    knots = _huge_knots(tmp_path, 1e-30)
    out = tmp_path / "c"
    r = invoke(["compare", knots, "--trig", "--quintic", "--solver", "exact", "--format", fmt, "--out", out,
                "--no-plots"])
    assert_one_error(r, 3, r"c/compare\.(csv|json): .* is inf")
    assert r.stdout == "" and not out.exists()
    r = invoke(["compare", knots, "--trig", "--solver", "exact", "--format", fmt])
    assert_one_error(r, 3, r"<stdout>: .* is inf")
    assert r.stdout == ""
    out = tmp_path / "s"
    r = invoke(["sweep", knots, "--solver", "soft", "--set-range", "soft.knot_weight=1,2", "--format", fmt,
                "--out", out, "--no-plots"])
    assert_one_error(r, 3, r"s/sweep\.(csv|json): .* is inf")
    assert r.stdout == "" and not out.exists() and not leftovers(tmp_path)


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_text_tables_refuse_non_finite_values(value):
    from minjerk_cli.errors import NumericalError
    from minjerk_cli.output.tables import to_csv, to_markdown

    rows = [["j1", 1.0, None, True], ["j2", np.float64(value), 2, False]]
    for writer in (to_csv, to_markdown):
        with pytest.raises(NumericalError, match=r"^sweep\.csv: row 2 \(j2\), column cost is -?(inf|nan)$"):
            writer(["joint", "cost", "n", "ok"], rows, destination="sweep.csv")
    assert to_csv(["joint", "cost"], [["j1", 1.5], ["j2", None]]) == "joint,cost\nj1,1.5\nj2,\n"


@pytest.mark.parametrize("exc, pattern", [
    (MemoryError(), r"puma560\.yaml: out of memory"),
    (OverflowError(34, "Numerical result out of range"), r"puma560\.yaml: numerical overflow"),
    (FloatingPointError("overflow encountered"), r"puma560\.yaml: numerical overflow"),
], ids=["memory", "overflow", "floating-point"])
def test_memory_and_overflow_anywhere_are_exit_3_naming_the_file(tmp_path, monkeypatch, traj_csv, exc, pattern):
    out = tmp_path / "o"
    _patch_plan(monkeypatch, _raise(exc))
    assert_one_error(invoke(["plan", PUMA, "--out", out]), 3, pattern)
    assert_one_error(invoke(["compare", PUMA, "--trig"]), 3, pattern)
    assert_one_error(invoke(["sweep", PUMA, "--set-range", "soft.knot_weight=1,2", "--out", out]), 3, pattern)
    monkeypatch.setattr(minjerk_cli.cli.lib, "assess", _raise(exc), raising=False)
    assert_one_error(invoke(["report", traj_csv, "--knots", PUMA]), 3, r"puma\.csv: ")
    assert not out.exists()
    # a batch member: failed on its own line, the others complete
    monkeypatch.undo()
    import minjerk_cli.batch as cli_plan

    real = cli_plan.plan_file
    monkeypatch.setattr(cli_plan, "plan_file",
                        lambda knots, *a, **k: _raise(exc)() if knots.name == "b.yaml" else real(knots, *a, **k))
    shutil.copy(PUMA, tmp_path / "a.yaml")
    shutil.copy(PUMA, tmp_path / "b.yaml")
    r = invoke(["plan", tmp_path / "a.yaml", tmp_path / "b.yaml", "--solver", "exact", "--no-plots", "--out", out])
    assert r.exit_code == 1 and "Traceback" not in r.stderr
    assert re.search(r"^minjerk: error: .*b\.yaml: (out of memory|numerical overflow)", r.stderr, re.M), r.stderr
    assert_complete_set(out / "a")


@pytest.mark.slow
def test_a_plan_too_large_for_ulimit_v_is_exit_3_one_line(tmp_path):
    out = tmp_path / "o"
    cmd = f"ulimit -v 1500000; exec {sys.executable} -m minjerk_cli plan {PUMA} --sample-period 1e-5 --solver exact " \
          f"--out {out} --no-plots"
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert_one_error(r, 3, r"puma560\.yaml: sample_period: .* GiB of working memory, but this process can use")
    assert not out.exists() and not leftovers(tmp_path)


@pytest.mark.slow
def test_a_plan_that_just_fits_ulimit_v_never_aborts(tmp_path):
    """polars aborts the process when an allocation fails, so under a tight ``ulimit -v`` it is never loaded."""
    out = tmp_path / "o"
    cmd = f"ulimit -v 1500000; exec {sys.executable} -m minjerk_cli plan {PUMA} --sample-period 1.6e-5 " \
          f"--solver exact --out {out} --no-plots -q"
    r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert r.returncode in (0, 3), r.stderr[-500:]
    if r.returncode == 3:
        assert_one_error(r, 3)
        assert not out.exists()
        return
    assert_complete_set(out)
    # the file the Python writer made parses back to the plan's samples, bit for bit
    from minjerk_cli.io.trajectory_csv import read_trajectory_path

    times, values, joints = read_trajectory_path(out / "trajectory.csv")
    traj = mj.plan(mj.load_knots(PUMA, sample_period=1.6e-5), method="exact")
    assert np.array_equal(values, traj.positions) and np.array_equal(times, traj.times)
    # checking that 265 MB CSV in even less room: one line and exit 3, never an abort
    cmd = f"ulimit -v 1000000; exec {sys.executable} -m minjerk_cli check {out / 'trajectory.csv'} " \
          f"--knots {PUMA} --max-knot-error 1"
    for _ in range(3):  # the abort, when there was one, came one run in two
        r = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                           env=_env())
        assert r.returncode in (0, 3), r.stderr[-500:]
        if r.returncode == 3:
            assert_one_error(r, 3, "out of memory")


def test_the_csv_engine_stands_aside_when_an_address_space_limit_leaves_it_no_room(monkeypatch):
    from minjerk_cli.io import csv_engine as csv_module
    from minjerk_cli.io.trajectory_csv import read_trajectory_bytes
    from minjerk_cli.output.csv import write_rows

    monkeypatch.setattr(csv_module, "address_space_room", lambda: None)
    assert csv_module.polars_or_none(1 << 40) is not None  # no limit: always the engine
    monkeypatch.setattr(csv_module, "address_space_room", lambda: 10 << 30)
    assert csv_module.polars_or_none(1 << 20) is not None
    assert csv_module.polars_or_none(10 << 30) is None  # the data alone would not fit
    monkeypatch.setattr(csv_module, "address_space_room", lambda: 600 << 20)
    assert csv_module.polars_or_none(0) is None  # nor the engine's threads
    rng = np.random.default_rng(3)
    times, samples = np.arange(500) * 0.001, rng.normal(size=(500, 2)) * 10.0 ** rng.integers(-8, 8, (500, 2))
    buf = io.BytesIO()
    write_rows(buf, times, samples, ("a", "b"))  # through the Python writer
    t, v, _ = read_trajectory_bytes(buf.getvalue(), "x.csv")  # and the Python reader
    assert np.array_equal(t, times) and np.array_equal(v, samples)


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_report_of_a_csv_beyond_double_precision_names_the_joint(tmp_path, fmt):
    """A figure that overflows is exit 3 in one line naming the file, the joint and what to do, not a bare field path."""
    from typer.testing import CliRunner

    from minjerk_cli.cli import app

    t = np.arange(3501) * 0.01
    x = np.zeros((3501, 6))
    x[1000:1010, 2] = 1e305
    path = tmp_path / "huge.csv"
    path.write_text("time,j1,j2,j3,j4,j5,j6\n" + "".join(
        f"{float(a)!r}," + ",".join(repr(float(v)) for v in row) + "\n" for a, row in zip(t, x, strict=True)))
    args = ["report", str(path), "--knots", str(PUMA)] + ([] if fmt == "text" else ["--format", "json"])
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 3 and r.stderr.count("\n") == 1 and r.stdout == "", r.output
    assert "joints[2] (j3).cost_controller is inf, beyond double precision" in r.stderr
    assert "rescale them" in r.stderr
