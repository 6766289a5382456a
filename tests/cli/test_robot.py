"""What a robot integration needs, through the real command line.

``minjerk check`` as a CI gate (exit 0 / 1 / 2, also in a shell pipeline),
``minjerk report`` agreeing with ``plan``'s own report, ``--fit-duration``
against joint limits, batches in a process pool, ROS JointTrajectory YAML,
controller-rate output (``--output-period`` and ``minjerk resample``) and the
limit violations of the report.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import PUMA, SAMPLE_KNOTS, run_minjerk

from minjerk_cli.api.fit import duration_step
from minjerk_cli.core.resample import resample
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.io.trajectory_csv import read_trajectory_bytes, read_trajectory_path
from minjerk_cli.splines.quintic import QuinticSpline

LIMITS = SAMPLE_KNOTS / "pick_place_limits.yaml"
QUANTITIES = ("velocity", "acceleration", "jerk")


# ---------------------------------------------------------------------------
# helpers


def plan(cwd: Path, knots, out: Path, *args) -> dict:
    """``minjerk plan`` without plots; returns report.json (the run must succeed)."""
    r = run_minjerk(["plan", knots, "--no-plots", "-q", "--out", out, *args], cwd)
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stderr}"
    assert "Traceback" not in r.stderr
    return json.loads((out / "report.json").read_text())


def read_csv(path: Path):
    """(times, values, columns) of a trajectory CSV, by the csv module (exact float parsing)."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array([[float(c) for c in row] for row in rows[1:]])
    assert head[0] == "time"
    return data[:, 0], data[:, 1:], head[1:]


def assert_input_error(r: subprocess.CompletedProcess, pattern: str) -> None:
    assert r.returncode == 2, f"exit {r.returncode}\nstdout: {r.stdout}\nstderr: {r.stderr}"
    assert "Traceback" not in r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("minjerk: error: "), r.stderr
    assert re.search(pattern, lines[0]), lines[0]
    assert r.stdout == ""


def safe_load(text: str):
    """yaml.safe_load, by libyaml's C parser when present (same resolver, 20x faster on 3501 points)."""
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


def shell(command: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(command, shell=True, cwd=str(cwd), capture_output=True, text=True, timeout=120,
                          env={**os.environ, "MPLBACKEND": "Agg"})


MINJERK = f"{shlex.quote(sys.executable)} -m minjerk_cli"


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("robot")


@pytest.fixture(scope="module")
def exact_puma(work) -> tuple[Path, dict]:
    out = work / "exact"
    return out, plan(work, PUMA, out, "--solver", "exact")


@pytest.fixture(scope="module")
def network_puma(work) -> tuple[Path, dict]:
    out = work / "network"
    return out, plan(work, PUMA, out, "--solver", "network")


# ---------------------------------------------------------------------------
# minjerk check


@pytest.mark.slow
def test_check_passes_with_exit_0(exact_puma, work):
    out, _ = exact_puma
    csv_path = out / "trajectory.csv"
    r = run_minjerk(["check", csv_path, "--knots", PUMA, "--max-knot-error", "0.5", "--max-cost", "1000",
                     "--cost", "paper"], work)
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"ok {csv_path}: knot error <= 0.5, paper cost <= 1000\n"
    r = run_minjerk(["check", csv_path, "--knots", PUMA, "--max-knot-error", "0", "-q"], work)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""


@pytest.mark.slow
def test_check_failures_exit_1_one_line_each(exact_puma, work):
    out, report = exact_puma
    csv_path = out / "trajectory.csv"
    r = run_minjerk(["check", csv_path, "--knots", PUMA, "--max-cost", "100"], work)
    assert r.returncode == 1, r.stderr
    lines = r.stdout.splitlines()
    # by default --max-cost gates the jerk a controller executes through the samples
    over = [j for j in report["joints"] if j["cost_controller"] > 100]
    assert 0 < len(over) < 6
    assert len(lines) == len(over)
    for line, j in zip(lines, over, strict=True):
        assert line.startswith(f"FAIL {csv_path}: {j['name']}: controller jerk cost ")
        figure = float(re.search(r"jerk cost (\S+)", line).group(1))
        assert figure == pytest.approx(j["cost_controller"], rel=1e-5)
        assert "--max-cost 100" in line
    # limits: pick-and-place at its own (too short) duration breaks every derivative limit
    lim_out = work / "check_limits"
    lim_report = plan(work, LIMITS, lim_out, "--solver", "exact")
    r = run_minjerk(["check", lim_out / "trajectory.csv", "--knots", LIMITS, "--limits"], work)
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert len(lines) == len(lim_report["violations"]) == 9
    for line, v in zip(lines, lim_report["violations"], strict=True):
        assert f": {v['joint']}: {v['quantity']} " in line and f"breaks the limit {v['limit']:g}" in line
        assert float(re.search(rf"{v['quantity']} (\S+) at", line).group(1)) == pytest.approx(v["peak"], rel=1e-5)


@pytest.fixture(scope="module")
def bad_csvs(exact_puma, work) -> dict[str, Path]:
    out, _ = exact_puma
    text = (out / "trajectory.csv").read_text().splitlines()
    missing = work / "missing_joint.csv"
    missing.write_text("\n".join(",".join(line.split(",")[:-1]) for line in text) + "\n")
    uneven = work / "uneven.csv"
    rows = [line.split(",") for line in text]
    rows[5][0] = "1.5"  # sample 4 at the time of sample 3: times that do not increase
    uneven.write_text("\n".join(",".join(r) for r in rows) + "\n")
    return {"missing": missing, "uneven": uneven, "good": out / "trajectory.csv"}


@pytest.mark.slow
@pytest.mark.parametrize("case, pattern", [
    ("no file", r"nope\.csv: file not found"),
    ("no criterion", r"give at least one criterion"),
    ("missing joint", r"missing_joint\.csv: header: no column for joint 'j6'"),
    ("times that do not increase", r"uneven\.csv: time: must increase: row 6 has t = 1\.5 s after t = 1\.5 s"),
    ("limits without limits", r"puma560\.yaml: limits: checking limits needs joint limits; the knot file sets none"),
    ("negative criterion", r"--max-knot-error: must be a number >= 0"),
])
def test_check_bad_input_exits_2(case, pattern, bad_csvs, work):
    args = {
        "no file": [work / "nope.csv", "--knots", PUMA, "--max-cost", "1"],
        "no criterion": [bad_csvs["good"], "--knots", PUMA],
        "missing joint": [bad_csvs["missing"], "--knots", PUMA, "--max-cost", "1e9"],
        "times that do not increase": [bad_csvs["uneven"], "--knots", PUMA, "--max-cost", "1e9"],
        "limits without limits": [bad_csvs["good"], "--knots", PUMA, "--limits"],
        "negative criterion": [bad_csvs["good"], "--knots", PUMA, "--max-knot-error", "-1"],
    }[case]
    assert_input_error(run_minjerk(["check", *args], work), pattern)


@pytest.mark.slow
def test_check_in_a_shell_pipeline(work):
    k = shlex.quote(str(PUMA))
    ok = shell(f"{MINJERK} plan {k} --solver exact --out - -q | {MINJERK} check - --knots {k} --max-knot-error 0.5",
               work)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout == "ok <stdin>: knot error <= 0.5\n"
    # the default solver (the network) also passes the gate
    net = shell(f"{MINJERK} plan {k} --out - -q | {MINJERK} check - --knots {k} --max-knot-error 0.5", work)
    assert net.returncode == 0, net.stderr
    soft = shell(f"{MINJERK} plan {k} --solver soft --set soft.knot_weight=0.1 --out - -q | "
                 f"{MINJERK} check - --knots {k} --max-knot-error 0.5", work)
    assert soft.returncode == 1, soft.stderr
    lines = soft.stdout.splitlines()
    assert lines and all(line.startswith("FAIL <stdin>: j") and "knot error" in line for line in lines)
    assert all("exceeds --max-knot-error 0.5" in line for line in lines)
    assert not (work / "minjerk-out").exists()


# ---------------------------------------------------------------------------
# minjerk report


FIGURES = ("cost", "knot_error_rms", "knot_error_max")


def assert_same_figures(mine: dict, theirs: dict) -> None:
    assert [j["name"] for j in mine["joints"]] == [j["name"] for j in theirs["joints"]]
    for a, b in zip(mine["joints"], theirs["joints"], strict=True):
        for key in FIGURES:
            assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12), (a["name"], key)
        for group in ("endpoint", "peak"):
            for q in QUANTITIES:
                np.testing.assert_allclose(a[group][q], b[group][q], rtol=1e-9, atol=1e-9, err_msg=f"{a['name']} {group} {q}")
        assert a["peak_time"] == b["peak_time"]
        np.testing.assert_allclose(a["position_range"], b["position_range"], rtol=1e-12)
    for key in ("samples", "sample_period", "duration", "knot_times", "violations", "derivatives_from"):
        assert mine[key] == theirs[key], key


@pytest.mark.slow
@pytest.mark.parametrize("which", ["exact", "network"])
def test_report_agrees_with_plans_own_report(which, exact_puma, network_puma, work):
    out, report = exact_puma if which == "exact" else network_puma
    assert report["solver"] == which
    r = run_minjerk(["report", out / "trajectory.csv", "--knots", PUMA, "--format", "json",
                     "--out", work / f"{which}_scored.json"], work)
    assert r.returncode == 0, r.stderr
    scored = json.loads(r.stdout)
    assert scored["solver"] == "csv"
    assert_same_figures(scored, report)
    assert json.loads((work / f"{which}_scored.json").read_text()) == scored


# ---------------------------------------------------------------------------
# --fit-duration


@pytest.mark.slow
def test_fit_duration_meets_every_limit_and_one_step_shorter_does_not(work):
    report = plan(work, LIMITS, work / "fit", "--solver", "exact", "--fit-duration")
    fit = report["fit_duration"]
    best = fit["duration"]
    table = load_knots(LIMITS)
    step = duration_step(table)
    assert step == pytest.approx(0.4)
    assert fit["original_duration"] == 4.0 and best > 4.0
    assert abs(best / step - round(best / step)) < 1e-9
    assert report["violations"] == []
    assert report["duration"] == pytest.approx(best, rel=1e-12)
    tried = {round(t["duration"], 9): t["violations"] for t in fit["tried"]}
    assert tried[round(best, 9)] == 0 and tried[round(best - step, 9)] > 0
    # independently: re-plan at that duration and one grid step shorter
    again = plan(work, LIMITS, work / "fit_again", "--solver", "exact", "--duration", f"{best:.12g}")
    assert again["violations"] == []
    assert_same_figures(again, report)
    shorter = plan(work, LIMITS, work / "fit_shorter", "--solver", "exact", "--duration", f"{best - step:.12g}")
    assert shorter["violations"], "one grid step shorter should break a limit"
    assert {v["quantity"] for v in shorter["violations"]} <= set(QUANTITIES)
    # and the CI gate agrees, against the knot file re-timed to each duration
    for folder, duration, status in (("fit_again", best, 0), ("fit_shorter", best - step, 1)):
        knots = work / f"{folder}.yaml"
        knots.write_text(LIMITS.read_text().replace("duration: 4.0", f"duration: {duration:.12g}"))
        r = run_minjerk(["check", work / folder / "trajectory.csv", "--knots", knots, "--limits"], work)
        assert r.returncode == status, r.stdout + r.stderr
        assert len([line for line in r.stdout.splitlines() if line.startswith("FAIL")]) == \
            len(shorter["violations"] if status else [])


# ---------------------------------------------------------------------------
# batches


@pytest.mark.slow
def test_batch_with_a_bad_file_in_a_process_pool(work):
    folder = work / "batch_in"
    folder.mkdir()
    good1 = folder / "puma.yaml"
    good1.write_text(PUMA.read_text())
    bad = folder / "broken.yaml"
    bad.write_text("joints: [a]\nknots: [[0], [1]]\nduration: 1\n")  # no sample_period
    good2 = folder / "rest.yaml"
    good2.write_text((SAMPLE_KNOTS / "rest_to_rest.yaml").read_text())
    out = work / "batch_out"
    names = ["batch_in/puma.yaml", "batch_in/broken.yaml", "batch_in/rest.yaml"]  # relative: short table cells
    r = run_minjerk(["plan", *names, "--solver", "exact", "--no-plots", "--jobs", "2", "--out", out], work)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    for name in ("puma", "rest"):
        assert (out / name / "trajectory.csv").is_file() and (out / name / "report.json").is_file()
        assert json.loads((out / name / "report.json").read_text())["solver"] == "exact"
    assert not (out / "broken" / "trajectory.csv").exists() and not (out / "broken" / "report.json").exists()
    assert "minjerk: error: batch_in/broken.yaml: sample_period: missing" in r.stderr
    assert "1 of 3 knot files failed" in r.stderr
    # the summary has one row per file, in order, with its outcome
    rows = [line.split() for line in r.stdout.splitlines() if line.strip().startswith("batch_in/")]
    assert [row[0] for row in rows] == names
    assert [row[1] for row in rows] == ["ok", "failed", "ok"]
    assert rows[0][2] == "71" and rows[2][2] == "201"
    assert rows[1][2:] == ["-"] * 4
    assert good1.is_file() and bad.is_file() and good2.is_file()


# ---------------------------------------------------------------------------
# ROS JointTrajectory YAML


def assert_ros_matches_csv(folder: Path, derivatives: bool = False, scale: float = math.pi / 180) -> dict:
    """The ROS YAML is the CSV in SI units: positions and derivatives times ``scale`` (deg -> rad)."""
    doc = safe_load((folder / "trajectory.ros.yaml").read_text())
    times, values, columns = read_csv(folder / "trajectory.csv")
    joints = doc["joint_names"]
    assert columns[:len(joints)] == joints
    points = doc["points"]
    assert len(points) == times.size
    positions = np.array([p["positions"] for p in points], dtype=float)
    np.testing.assert_allclose(positions, values[:, :len(joints)] * scale, rtol=1e-12, atol=0)
    assert all(isinstance(v, (int, float)) for p in points for v in p["positions"])
    ns = np.array([p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"] for p in points])
    np.testing.assert_array_equal(ns, np.rint(times * 1e9).astype(np.int64))
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in points)
    for p in points:
        assert len(p["velocities"]) == len(p["accelerations"]) == len(joints) and p["effort"] == []
    if derivatives:
        j = len(joints)
        np.testing.assert_allclose(np.array([p["velocities"] for p in points], dtype=float),
                                   values[:, j:2 * j] * scale, rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(np.array([p["accelerations"] for p in points], dtype=float),
                                   values[:, 2 * j:3 * j] * scale, rtol=1e-12, atol=1e-300)
    return doc


@pytest.mark.slow
@pytest.mark.parametrize("extra", [[], ["--output-period", "0.01"]], ids=["planned", "period-0.01"])
def test_ros_yaml_round_trips(extra, work):
    out = work / f"ros{len(extra)}"
    plan(work, PUMA, out, "--solver", "exact", "--format", "ros", "--derivatives", *extra)
    doc = assert_ros_matches_csv(out, derivatives=True)
    assert doc["joint_names"] == [f"j{i}" for i in range(1, 7)]
    assert len(doc["points"]) == (3501 if extra else 71)
    assert doc["header"]["frame_id"] == ""


@pytest.mark.slow
def test_ros_yaml_quotes_joint_names(work):
    knots = work / "quoted.yaml"
    knots.write_text("units: rad\njoints: [\"it's\", 'a: b', 'c]']\nsample_period: 0.1\nduration: 1.0\n"
                     "knots:\n  - [0, 0, 0]\n  - [1, 2, 3]\n")
    out = work / "ros_quoted"
    plan(work, knots, out, "--solver", "exact", "--format", "ros")
    doc = yaml.safe_load((out / "trajectory.ros.yaml").read_text())
    assert doc["joint_names"] == ["it's", "a: b", "c]"]


@pytest.mark.slow
@pytest.mark.parametrize("name, why", [("a, b", "contains ','"), ("Time", "cannot be a joint name"),
                                       ('a"b', "contains '\"'")])
def test_joint_names_that_would_break_outputs_are_refused(work, name, why):
    knots = work / "badname.yaml"
    knots.write_text(yaml.safe_dump({"joints": [name, "q"], "sample_period": 0.1, "duration": 1.0,
                                     "knots": [[0, 0], [1, 2]]}))
    r = run_minjerk(["plan", knots, "--solver", "exact", "--out", work / "badname_out"], work)
    assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr
    assert not (work / "badname_out").exists()


@pytest.mark.slow
def test_ros_yaml_to_stdout(work):
    r = run_minjerk(["plan", PUMA, "--solver", "exact", "--format", "ros", "--out", "-", "-q"], work)
    assert r.returncode == 0, r.stderr
    doc = yaml.safe_load(r.stdout)
    assert len(doc["points"]) == 71 and doc["points"][-1]["time_from_start"] == {"sec": 35, "nanosec": 0}


# ---------------------------------------------------------------------------
# controller-rate output


@pytest.fixture(scope="module")
def planned_01(work, exact_puma) -> dict[str, tuple[Path, dict]]:
    runs = {}
    for solver in ("exact", "quintic", "trig"):
        out = work / f"rate_{solver}"
        runs[solver] = (out, plan(work, PUMA, out, "--solver", solver, "--output-period", "0.01"))
    return runs


@pytest.mark.slow
def test_output_period_rows_and_method(planned_01):
    for solver, (out, report) in planned_01.items():
        times, values, _ = read_csv(out / "trajectory.csv")
        assert times.size == values.shape[0] == 3501
        np.testing.assert_allclose(times, 0.01 * np.arange(3501), rtol=0, atol=1e-12)
        assert report["output"]["period"] == 0.01 and report["output"]["samples"] == 3501
        method = report["output"]["method"]
        if solver == "exact":
            assert method.startswith("C4 quintic spline through the samples")
        else:
            assert method.startswith("continuous form") and solver in method
        assert report["samples"] == 71  # the plan itself stays on the h grid


@pytest.mark.slow
def test_output_period_keeps_the_planned_samples(planned_01, work):
    table = load_knots(PUMA)
    for solver in ("exact", "quintic"):
        out, _ = planned_01[solver]
        planned = work / f"rate_{solver}_planned"
        plan(work, PUMA, planned, "--solver", solver)
        _, coarse, _ = read_csv(planned / "trajectory.csv")
        _, fine, _ = read_csv(out / "trajectory.csv")
        np.testing.assert_array_equal(fine[::50], coarse)  # t = 0, 0.5, ..., 35: bit for bit
        if solver == "quintic":
            spline = QuinticSpline(table.times, table.values)
            want = spline(0.01 * np.arange(3501))
            np.testing.assert_allclose(fine, want, rtol=0, atol=1e-12 * np.abs(table.values).max())


@pytest.mark.slow
def test_output_period_that_does_not_divide_exits_2_with_usable_durations(work):
    """The controller period is fixed: the hint is durations that are whole numbers of it (knots on the grid)."""
    out = work / "bad_period"
    r = run_minjerk(["plan", PUMA, "--solver", "exact", "--no-plots", "--output-period", "0.3", "--out", out], work)
    assert_input_error(r, r"output_period 0\.3: the duration 35 s is 116\.667 periods, not a whole number; "
                          r"durations that .* are whole numbers of periods: 31\.5 s or 42 s \(option --output-period\)$")
    assert not out.exists()
    for suggested in re.findall(r"([\d.]+) s(?: or|\s\()", r.stderr.split("periods:")[1]):
        count = float(suggested) / 0.3
        report = plan(work, PUMA, work / f"at_{suggested}", "--solver", "exact", "--duration", suggested,
                      "--output-period", "0.3")
        assert report["output"]["samples"] == round(count) + 1


@pytest.mark.slow
def test_resample_command_matches_the_library(exact_puma, work):
    out, _ = exact_puma
    r = run_minjerk(["resample", out / "trajectory.csv", "--period", "0.1"], work)
    assert r.returncode == 0, r.stderr
    assert "71 -> 351 samples" in r.stderr and "C4 quintic spline" in r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 352 and lines[0] == "time,j1,j2,j3,j4,j5,j6"
    times, values, _ = read_trajectory_path(out / "trajectory.csv")
    want = resample(times, values, 0.1)
    got_t, got_v, _ = read_trajectory_bytes(r.stdout.encode(), "<stdout>")
    np.testing.assert_array_equal(got_v, want.samples)
    np.testing.assert_allclose(got_t, want.times, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got_v[::5], values)  # planned samples kept exactly
    bad = run_minjerk(["resample", out / "trajectory.csv", "--period", "0.3"], work)
    assert_input_error(bad, r"--period 0\.3: the duration 35 s is 116\.667 periods, not a whole number; plan a duration of 34\.8 s or 35\.1 s")


# ---------------------------------------------------------------------------
# limits in the report


def derivative_columns(folder: Path):
    times, values, columns = read_csv(folder / "trajectory.csv")
    col = {name: values[:, i] for i, name in enumerate(columns)}
    return times, col


def expected_violations(times, col, limits: dict) -> dict:
    """(joint, quantity) -> (peak, limit, time) computed from the CSV's own columns."""
    want = {}
    for joint, lim in limits.items():
        pos = col[joint]
        lo, hi = lim["position"]
        if hi is not None and pos.max() > hi:
            want[(joint, "position", hi)] = (pos.max(), hi, times[np.argmax(pos)])
        if lo is not None and pos.min() < lo:
            want[(joint, "position", lo)] = (pos.min(), lo, times[np.argmin(pos)])
        for q in QUANTITIES:
            mag = np.abs(col[f"{joint}_{q}"])
            if lim[q] is not None and mag.max() > lim[q]:
                want[(joint, q, lim[q])] = (mag.max(), lim[q], times[np.argmax(mag)])
    return want


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["own duration", "duration 10", "tight position"])
def test_report_lists_every_limit_violation(variant, work):
    knots, extra = LIMITS, []
    if variant == "duration 10":
        extra = ["--duration", "10"]
    elif variant == "tight position":
        knots = work / "tight.yaml"
        knots.write_text(LIMITS.read_text().replace("position: [-170, 170]", "position: [-1, 80]"))
    out = work / f"limits_{variant.replace(' ', '_')}"
    report = plan(work, knots, out, "--solver", "exact", "--derivatives", *extra)
    joints = [j["name"] for j in report["joints"]]
    times, col = derivative_columns(out)
    want = expected_violations(times, col, report["limits"])
    got = {(v["joint"], v["quantity"], v["limit"]): v for v in report["violations"]}
    assert len(got) == len(report["violations"])
    assert set(got) == set(want)
    for key, v in got.items():
        peak, limit, when = want[key]
        assert v["peak"] == peak and v["limit"] == limit
        assert v["time"] == pytest.approx(when, abs=1e-9)
        if v["quantity"] != "position":
            j = report["joints"][joints.index(v["joint"])]
            assert j["peak"][v["quantity"]] == v["peak"]  # the report's own peak figure
    listed = {(v["joint"], v["quantity"]) for v in report["violations"]}
    if variant == "own duration":
        assert listed == {(j, q) for j in joints for q in QUANTITIES}
    elif variant == "duration 10":
        assert 0 < len(listed) < 9 and all(j == "elbow" for j, _ in listed)
        for j in report["joints"]:  # what is not listed is within its limit
            for q in QUANTITIES:
                if (j["name"], q) not in listed:
                    assert j["peak"][q] <= report["limits"][j["name"]][q]
    else:
        assert ("base", "position") in listed
        assert any(v["quantity"] == "position" and v["limit"] == 80.0 and v["peak"] >= 90.0
                   for v in report["violations"])
        assert not any(v["quantity"] == "position" and v["limit"] == -1 for v in report["violations"])


def test_limit_peaks_scale_with_the_duration():
    """A sanity check of the scaling fit_duration relies on: doubling T halves v, quarters a."""
    from minjerk_cli.api import plan as plan_lib
    from minjerk_cli.io.config import defaults

    table = load_knots(LIMITS)
    a = plan_lib(table, "exact", config=defaults()).score
    b = plan_lib(table.with_duration(8.0), "exact", config=defaults()).score
    # the discrete shape changes with M (10 -> 20 samples per interval), so only roughly
    for q, power in (("velocity", 1), ("acceleration", 2), ("jerk", 3)):
        ratio = a.peak[q] / b.peak[q]
        assert np.all(np.abs(np.log(ratio / 2**power)) < math.log(1.6)), (q, ratio)
