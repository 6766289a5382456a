"""report.json's ``torques`` section and the torque figure, for plans and trajectory CSVs with a dynamics model.

The figures asserted are recomputed from the written files by Pinocchio (the
independent implementation), never read back from minjerk's own numbers.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from pinocchio_reference import Reference
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.cli.app import app
from minjerk_cli.io.urdf_dynamics import read_robot_model
from minjerk_cli.model.torques import EffortInterval, TorqueScore
from minjerk_cli.output.files import to_json
from minjerk_cli.output.plots import plot_torques
from minjerk_cli.output.report import torques_entry

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_knots"
TORQUE_SAMPLE = SAMPLES / "puma560_torque.yaml"
PUMA_URDF = SAMPLES / "puma560_dynamics.urdf"
GANTRY_URDF = ROOT / "tests" / "data" / "gantry_mixed.urdf"
DEG = math.pi / 180
JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
ARMATURE = {"j1": 0.78403, "j2": 2.324815, "j3": 0.576873, "j4": 0.190791, "j5": 0.170706, "j6": 0.194065}


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def strict_json(text: str) -> dict:
    def refuse(name):
        raise AssertionError(f"report.json holds {name}")

    return json.loads(text, parse_constant=refuse)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def urdf_efforts(path: Path) -> dict[str, float]:
    """The effort limits as the URDF states them (read here, not by minjerk)."""
    root = ET.parse(path).getroot()
    return {j.get("name"): float(j.find("limit").get("effort")) for j in root.findall("joint")
            if j.get("type") != "fixed" and j.find("limit") is not None}


def pinocchio_torques(out: Path) -> tuple[np.ndarray, np.ndarray]:
    """Time and the torques of trajectory.csv (written with --derivatives), by Pinocchio, in N m."""
    reference = Reference(mj.load_knots(TORQUE_SAMPLE).robot, PUMA_URDF)
    head, data = read_csv(out / "trajectory.csv")
    col = {name: i for i, name in enumerate(head)}
    q, qd, qdd = (data[:, [col[j + s] for j in JOINTS]] * DEG for s in ("", "_velocity", "_acceleration"))
    return data[:, 0], reference.rnea(q, qd, qdd)


def over_intervals(t: np.ndarray, tau: np.ndarray, effort: dict[str, float]) -> list[tuple]:
    """Every run of samples with |tau| > effort: (joint, start, end, peak, time)."""
    found = []
    for j, name in enumerate(JOINTS):
        over = np.abs(tau[:, j]) > effort[name]
        k = 0
        while k < over.size:
            if not over[k]:
                k += 1
                continue
            end = k
            while end + 1 < over.size and over[end + 1]:
                end += 1
            worst = k + int(np.argmax(np.abs(tau[k:end + 1, j])))
            found.append((name, t[k], t[end], abs(tau[worst, j]), t[worst]))
            k = end + 1
    return found


@pytest.fixture(scope="module")
def slow_plan(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("torques") / "slow"
    r = invoke(["plan", TORQUE_SAMPLE, "--derivatives", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def fast_plan(tmp_path_factory) -> Path:
    """The same knots in 2.1 s instead of 7 s, planned with the limits only reported: j1 breaks its effort."""
    folder = tmp_path_factory.mktemp("fast")
    shutil.copy(PUMA_URDF, folder / PUMA_URDF.name)
    knots = folder / "fast.yaml"
    knots.write_text(TORQUE_SAMPLE.read_text().replace("duration: 7.0", "duration: 2.1"))
    out = folder / "out"
    r = invoke(["plan", knots, "--limits", "report-only", "--derivatives", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    return out


def test_the_section_has_every_field_in_si_and_no_violation_at_7_s(slow_plan):
    pytest.importorskip("pinocchio")
    section = strict_json((slow_plan / "report.json").read_text())["torques"]
    assert set(section) == {"metric", "derivatives_from", "samples", "largest_ratio", "torque_rate_cost", "joints",
                            "violations", "violation_count", "model"}
    assert section["derivatives_from"] == "continuous" and section["samples"] == 701
    assert section["violations"] == [] and section["violation_count"] == 0
    effort = urdf_efforts(PUMA_URDF)
    t, tau = pinocchio_torques(slow_plan)
    for j, entry in enumerate(section["joints"]):
        assert set(entry) == {"name", "kind", "units", "peak", "peak_time", "effort", "ratio", "torque_rate_cost"}
        assert (entry["name"], entry["kind"], entry["units"]) == (JOINTS[j], "revolute", "N m")
        k = int(np.argmax(np.abs(tau[:, j])))
        assert entry["peak"] == pytest.approx(abs(tau[k, j]), rel=1e-9, abs=1e-9)
        assert entry["peak_time"] == pytest.approx(t[k], abs=1e-12)
        assert entry["effort"] == effort[JOINTS[j]]
        assert entry["ratio"] == pytest.approx(abs(tau[k, j]) / effort[JOINTS[j]], rel=1e-9)
        assert entry["torque_rate_cost"] > 0
    ratios = np.abs(tau).max(axis=0) / np.array([effort[j] for j in JOINTS])
    assert section["largest_ratio"]["joint"] == JOINTS[int(np.argmax(ratios))] == "j2"
    assert section["largest_ratio"]["ratio"] == pytest.approx(ratios.max(), rel=1e-9)
    assert section["torque_rate_cost"] == pytest.approx(sum(e["torque_rate_cost"] for e in section["joints"]))
    model = dict(section["model"])
    assert Path(model.pop("source")).resolve() == PUMA_URDF.resolve()
    assert model == {"armature": ARMATURE, "gravity": [0.0, 0.0, -9.81], "payload": None}


def test_every_interval_over_an_effort_limit_is_listed(fast_plan):
    pytest.importorskip("pinocchio")
    section = strict_json((fast_plan / "report.json").read_text())["torques"]
    t, tau = pinocchio_torques(fast_plan)
    expected = over_intervals(t, tau, urdf_efforts(PUMA_URDF))
    assert len(expected) >= 2 and {e[0] for e in expected} == {"j1"}  # j1 breaks its limit more than once
    assert section["violation_count"] == len(section["violations"]) == len(expected)
    for got, (joint, start, end, peak, time) in zip(section["violations"], expected, strict=True):
        assert set(got) == {"joint", "start", "end", "peak", "time", "limit"}
        assert (got["joint"], got["limit"]) == (joint, 97.6)
        assert got["start"] == pytest.approx(start, abs=1e-12) and got["end"] == pytest.approx(end, abs=1e-12)
        assert got["time"] == pytest.approx(time, abs=1e-12)
        assert got["peak"] == pytest.approx(peak, rel=1e-9)
    assert section["largest_ratio"]["joint"] == "j1" and section["largest_ratio"]["ratio"] > 1


def test_a_plan_without_a_dynamics_model_has_no_torques(tmp_path):
    r = invoke(["plan", SAMPLES / "puma560.yaml", "--urdf", SAMPLES / "puma560.urdf", "--limits", "report-only",
                "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert "torques" not in strict_json((tmp_path / "o" / "report.json").read_text())
    assert not (tmp_path / "o" / "torques.csv").exists()


def test_minjerk_report_of_a_csv_scores_its_torques_from_differences(slow_plan):
    pytest.importorskip("pinocchio")
    r = invoke(["report", slow_plan / "trajectory.csv", "--knots", TORQUE_SAMPLE, "--format", "json"])
    assert r.exit_code == 0, r.stderr
    section = strict_json(r.stdout)["torques"]
    assert section["derivatives_from"] == "differences" and section["torque_rate_cost"] is None
    assert all(e["torque_rate_cost"] is None for e in section["joints"])
    # central differences of the positions, here, and Pinocchio's RNEA on them
    head, data = read_csv(slow_plan / "trajectory.csv")
    h = 0.01
    q = data[:, [head.index(j) for j in JOINTS]] * DEG
    qd = (q[2:] - q[:-2]) / (2 * h)
    qdd = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    tau = Reference(mj.load_knots(TORQUE_SAMPLE).robot, PUMA_URDF).rnea(q[1:-1], qd, qdd)
    for j, entry in enumerate(section["joints"]):
        k = int(np.argmax(np.abs(tau[:, j])))
        assert entry["peak"] == pytest.approx(abs(tau[k, j]), rel=1e-9)
        assert entry["peak_time"] == pytest.approx(data[k + 1, 0], abs=1e-12)


def test_a_prismatic_joint_is_in_newtons_and_a_joint_without_effort_has_null_ratio():
    robot = read_robot_model(GANTRY_URDF, joints=["pitch", "rail", "extend", "swivel"])
    knots = mj.Knots(times=[0, 1, 2], values=[[0, 0, 0, 0], [0.5, 0.3, 0.1, 1.0], [0.2, -0.2, 0.0, 2.0]],
                     sample_period=0.01, joints=["pitch", "rail", "extend", "swivel"], units="rad", robot=robot)
    traj = mj.plan(knots)
    section = mj.report(traj)["torques"]
    assert [(e["name"], e["kind"], e["units"]) for e in section["joints"]] == [
        ("pitch", "revolute", "N m"), ("rail", "prismatic", "N"), ("extend", "prismatic", "N"),
        ("swivel", "continuous", "N m")]
    tq = traj.torques
    unlimited = TorqueScore(times=tq.times, torques=tq.torques, peak=tq.peak, peak_time=tq.peak_time,
                            effort=np.array([np.inf, 500.0, 300.0, 80.0]), ratio=tq.ratio, torque_rate_cost=None,
                            violations=())
    entry = torques_entry(unlimited, robot, "differences")["joints"][0]
    assert entry["effort"] is None and entry["ratio"] is None and entry["torque_rate_cost"] is None


def test_figures_beyond_double_precision_are_null_not_nan():
    robot = mj.load_knots(TORQUE_SAMPLE).robot
    times = np.array([0.0, 0.5, 1.0])
    torques = np.array([[0.0] * 6, [np.inf] + [1.0] * 5, [0.0] * 6])
    peak = np.array([np.inf] + [1.0] * 5)
    score = TorqueScore(times=times, torques=torques, peak=peak, peak_time=np.full(6, 0.5),
                        effort=np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3]), ratio=np.zeros(6),
                        torque_rate_cost=np.array([np.nan] + [1.0] * 5),
                        violations=(EffortInterval("j1", 0.5, 0.5, np.inf, 0.5, 97.6),))
    section = strict_json(to_json({"torques": torques_entry(score, robot, "differences")}))["torques"]
    first = section["joints"][0]
    assert first["peak"] is None and first["ratio"] is None and first["torque_rate_cost"] is None
    assert section["violations"][0]["peak"] is None and section["torque_rate_cost"] is None
    assert section["largest_ratio"] == {"joint": "j5", "ratio": pytest.approx(1 / 20.1)}


def test_the_torque_figure_is_written(tmp_path):
    from PIL import Image

    traj = mj.plan(mj.load_knots(TORQUE_SAMPLE, duration=2.1), limits="report-only")
    assert traj.torques.violations  # shaded
    path = plot_torques(tmp_path / "torques.png", traj.torques, traj.knots.robot, title="PUMA 560 (quintic)",
                        knot_times=traj.knots.times)
    assert path == tmp_path / "torques.png"
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == (1290, 660)  # 3 x 2 panels of 4.3 x 2.55 in at 100 dpi
    robot = read_robot_model(GANTRY_URDF, joints=["pitch", "rail", "extend", "swivel"])
    tq = TorqueScore(times=np.linspace(0, 1, 5), torques=np.array([[0, 1, 2, 3]] * 4 + [[np.inf, 0, 0, 0]], float),
                     peak=np.array([np.inf, 1, 2, 3.0]), peak_time=np.ones(4), effort=np.array([np.inf, 1, 300, 80]),
                     ratio=np.zeros(4), torque_rate_cost=None, violations=())
    assert plot_torques(tmp_path / "odd.png", tq, robot).exists()  # no effort, a non-finite sample, a prismatic joint
