"""Every interval beyond a limit in report.json, the table, ``check`` and the plots; the certificate in report.json.

The knot table goes up, holds and comes down, so its velocity breaks the
same limit twice: once on the way up and once on the way down.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from minjerk_cli.cli import app
from minjerk_cli.io.trajectory_csv import read_trajectory_path

TWICE = """\
name: up, hold, down
units: deg
joints: [lift, wrist]
sample_period: 0.01
times: [0, 1, 2, 3]
knots:
  - [0, 0]
  - [10, 1]
  - [10, 1]
  - [0, 0]
limits:
  lift: {position: [-1, 10.2], velocity: 15}
  wrist: {velocity: 15}
"""


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[Path, Path, dict]:
    """The table planned by the exact method (which reports limits, never keeps them), with plots."""
    work = tmp_path_factory.mktemp("twice")
    knots = work / "twice.yaml"
    knots.write_text(TWICE)
    out = work / "out"
    r = invoke(["plan", knots, "--solver", "exact", "--derivatives", "--out", out, "-q"])
    assert r.exit_code == 0, r.output
    return knots, out, json.loads((out / "report.json").read_text())


def velocity_runs(out: Path) -> list[tuple[float, float, float]]:
    """(first, last, worst) of every run of lift samples above 15 deg/s, from the CSV's own columns."""
    times, values, columns = read_trajectory_path(out / "trajectory.csv")
    v = np.abs(values[:, columns.index("lift_velocity")])
    bad = np.concatenate([[False], v > 15.0, [False]])
    edges = np.flatnonzero(np.diff(bad.astype(int)))
    return [(times[a], times[b - 1], v[a:b].max()) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def test_report_json_lists_both_intervals(planned):
    _, out, report = planned
    (v,) = [v for v in report["violations"] if v["quantity"] == "velocity"]
    assert v["joint"] == "lift" and v["limit"] == 15.0 and v["interval_count"] == 2
    want = velocity_runs(out)
    assert len(want) == 2
    for got, (start, end, peak) in zip(v["intervals"], want, strict=True):
        assert set(got) == {"start", "end", "peak", "time", "limit"} and got["limit"] == 15.0
        assert got["start"] == pytest.approx(start, abs=1e-12) and got["end"] == pytest.approx(end, abs=1e-12)
        assert got["peak"] == pytest.approx(peak, rel=1e-12) and got["start"] <= got["time"] <= got["end"]
    up, down = v["intervals"]
    assert up["end"] < 1.0 and down["start"] > 2.0
    assert v["peak"] == max(up["peak"], down["peak"])  # the worst sample, as before
    # the position overshoots 10.2 while holding: one interval of its own
    (p,) = [v for v in report["violations"] if v["quantity"] == "position"]
    assert p["limit"] == 10.2 and p["interval_count"] == 1 and 1.0 < p["intervals"][0]["start"] < 2.0


def test_check_names_every_interval_on_the_violations_line(planned):
    knots, out, report = planned
    r = invoke(["check", out / "trajectory.csv", "--knots", knots, "--limits"])
    assert r.exit_code == 1
    lines = r.stdout.splitlines()
    assert len(lines) == len(report["violations"])  # one line per joint and limit, as before
    line = next(line for line in lines if ": lift: velocity " in line)
    m = re.search(r"breaks the limit 15 in 2 intervals: (\S+) to (\S+) s \(peak (\S+)\), (\S+) to (\S+) s "
                  r"\(peak (\S+)\)$", line)
    assert m, line
    want = velocity_runs(out)
    for k, (start, end, peak) in enumerate(want):
        assert float(m.group(3 * k + 1)) == pytest.approx(start, abs=1e-9)
        assert float(m.group(3 * k + 2)) == pytest.approx(end, abs=1e-9)
        assert float(m.group(3 * k + 3)) == pytest.approx(peak, rel=1e-5)
    position = next(line for line in lines if ": lift: position " in line)
    assert re.search(r"breaks the limit 10\.2 over \S+ to \S+ s$", position), position


def test_the_report_table_has_one_row_per_interval(planned):
    knots, out, report = planned
    r = invoke(["report", out / "trajectory.csv", "--knots", knots])
    assert r.exit_code == 0, r.output
    text = r.stdout
    total = sum(v["interval_count"] for v in report["violations"])
    assert f"limits broken: {total} intervals" in text
    rows = [line.split() for line in text.splitlines() if line.strip().startswith("lift ")]
    velocity_rows = [row for row in rows if row[1] == "velocity"]
    assert len(velocity_rows) == 2
    for row, (start, end, _) in zip(velocity_rows, velocity_runs(out), strict=True):
        assert float(row[3]) == pytest.approx(start, abs=1e-9) and float(row[4]) == pytest.approx(end, abs=1e-9)


def test_the_plots_are_written_with_the_intervals(planned):
    _, out, _ = planned
    assert (out / "joint_lift.png").stat().st_size > 0 and (out / "overview.png").is_file()


def test_report_json_has_the_certificate_of_a_continuous_plan(tmp_path):
    knots = tmp_path / "loose.yaml"
    knots.write_text(TWICE.replace("velocity: 15}", "velocity: 100}").replace("position: [-1, 10.2], ", ""))
    out = tmp_path / "out"
    r = invoke(["plan", knots, "--out", out, "-q", "--no-plots"])
    assert r.exit_code == 0, r.output
    report = json.loads((out / "report.json").read_text())
    cert = report["certificate"]
    assert cert["pieces"] == 3 and "roots of the next derivative" in cert["method"]
    lift = cert["joints"][0]
    assert lift["name"] == "lift" and set(lift) == {"name", "position", "velocity", "acceleration", "jerk"}
    assert set(lift["velocity"]) == {"max", "time", "limit", "ratio", "within"}
    assert lift["velocity"]["limit"] == 100.0 and lift["velocity"]["within"] is True
    assert lift["velocity"]["ratio"] == pytest.approx(lift["velocity"]["max"] / 100.0, rel=1e-15)
    # at least every sample's figure, and the continuous top between samples
    joint = report["joints"][0]
    assert lift["velocity"]["max"] >= joint["peak"]["velocity"]
    assert lift["position"]["max"] >= joint["position_range"][1] and lift["position"]["min"] <= joint["position_range"][0]
    assert lift["acceleration"]["limit"] is None and lift["acceleration"]["ratio"] is None
    assert lift["position"]["limit"] == [None, None] and lift["position"]["ratio"] is None
