"""Torques along every plan with a dynamics model, the effort fit, and the torque-change method, end to end.

Every figure is recomputed from the written files by Pinocchio (the
independent reference), never taken from minjerk's own report.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from pinocchio_reference import Reference

import minjerk_cli as mj
from minjerk_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
TORQUE_SAMPLE = ROOT / "sample_knots" / "puma560_torque.yaml"
PUMA_URDF = ROOT / "sample_knots" / "puma560_dynamics.urdf"
UR5_URDF = ROOT / "tests" / "data" / "ur5_tree.urdf"

pytest.importorskip("pinocchio")


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def plan_into(tmp_path: Path, name: str, *args) -> Path:
    out = tmp_path / name
    r = invoke(["plan", *args, "--no-plots", "-q", "--derivatives", "--out", out])
    assert r.exit_code == 0, r.stderr
    return out


def written_states(out: Path, joints: tuple[str, ...], scale: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Time and q, qd, qdd, qddd in SI from trajectory.csv written with --derivatives."""
    head, data = read_csv(out / "trajectory.csv")
    col = {name: i for i, name in enumerate(head)}
    states = [data[:, [col[j + suffix] for j in joints]] * scale
              for suffix in ("", "_velocity", "_acceleration", "_jerk")]
    return data[:, 0], states


def torque_rate_cost(reference: Reference, t: np.ndarray, states: list[np.ndarray]) -> float:
    rate = reference.rate(*states)
    # the trapezoid rule at 1 kHz is far finer than the 20 % the test asks about
    return float(0.5 * np.sum(0.5 * (rate[1:] ** 2 + rate[:-1] ** 2) * np.diff(t)[:, None]))


def test_torques_csv_equals_pinocchio_on_every_sample_of_the_puma_plan(tmp_path):
    out = plan_into(tmp_path, "puma", TORQUE_SAMPLE)
    knots = mj.load_knots(TORQUE_SAMPLE)
    head, torques = read_csv(out / "torques.csv")
    assert head == ["time", *knots.joints]
    t, (q, qd, qdd, _) = written_states(out, knots.joints, np.pi / 180)
    np.testing.assert_array_equal(torques[:, 0], t)
    expected = Reference(knots.robot, PUMA_URDF).rnea(q, qd, qdd)
    assert np.max(np.abs(torques[:, 1:] - expected)) <= 1e-9


def test_a_second_arm_with_a_tree_of_fixed_links(tmp_path):
    names = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint")
    knot_file = tmp_path / "ur5.yaml"
    knot_file.write_text(f"joints: [{', '.join(names)}]\nunits: rad\nsample_period: 0.01\nduration: 3.0\n"
                         "knots:\n  - [0, -1.2, 1.0, 0, 0.5, 0]\n  - [0.8, -0.6, 0.4, -0.5, 1.0, 1.2]\n"
                         "  - [1.5, -1.5, 1.6, 0.4, -0.2, 0.3]\n"
                         f"urdf: {UR5_URDF}\n")
    out = plan_into(tmp_path, "ur5", knot_file)
    knots = mj.load_knots(knot_file)
    _, torques = read_csv(out / "torques.csv")
    _, (q, qd, qdd, _) = written_states(out, knots.joints, 1.0)
    expected = Reference(knots.robot, UR5_URDF).rnea(q, qd, qdd)
    assert np.max(np.abs(torques[:, 1:] - expected)) <= 1e-9


@pytest.mark.slow
def test_torque_change_lowers_the_torque_rate_cost_by_a_fifth_with_the_knots_exact(tmp_path):
    knots = mj.load_knots(TORQUE_SAMPLE, sample_period=0.001)
    quintic = plan_into(tmp_path, "quintic", TORQUE_SAMPLE, "--sample-period", "0.001")
    change = plan_into(tmp_path, "change", TORQUE_SAMPLE, "--sample-period", "0.001", "--solver", "torque-change",
                       "--set", "torque_change.starts=3")
    reference = Reference(knots.robot, PUMA_URDF)
    costs = {}
    for name, out in (("quintic", quintic), ("change", change)):
        t, states = written_states(out, knots.joints, np.pi / 180)
        costs[name] = torque_rate_cost(reference, t, states)
    assert costs["change"] <= 0.80 * costs["quintic"]
    traj = mj.plan(knots, method="torque-change", starts=3)
    assert np.max(np.abs(traj(knots.times) - knots.values)) <= 1e-9
    assert max(traj.diagnostics.details["spread_between_starts"]) <= 1e-2  # deg


@pytest.mark.slow
def test_torque_change_at_35_s_is_unique_and_stays_near_the_quintic():
    knots = mj.load_knots(TORQUE_SAMPLE, duration=35.0)
    traj = mj.plan(knots, method="torque-change", starts=3)
    details = traj.diagnostics.details
    assert max(details["spread_between_starts"]) <= 1e-2
    assert max(details["deviation_from_quintic"]) <= 45.0


def test_fit_duration_with_effort_limits_brings_the_largest_torque_to_its_limit(tmp_path):
    out = plan_into(tmp_path, "fit", TORQUE_SAMPLE, "--sample-period", "0.001", "--fit-duration")
    knots = mj.load_knots(out / "knots_fitted.yaml", urdf=PUMA_URDF)
    reference = Reference(mj.load_knots(TORQUE_SAMPLE).robot, PUMA_URDF)
    _, (q, qd, qdd, _) = written_states(out, knots.joints, np.pi / 180)
    ratio = np.max(np.abs(reference.rnea(q, qd, qdd)) / np.array(knots.robot.efforts))
    assert 0.99 <= ratio <= 1.001


def test_torque_change_without_inertials_says_they_are_missing(tmp_path):
    out = tmp_path / "o"
    r = invoke(["plan", ROOT / "sample_knots" / "puma560.yaml", "--urdf", ROOT / "sample_knots" / "puma560.urdf",
                "--solver", "torque-change", "--limits", "report-only", "--out", out])
    assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1
    assert re.search(r"urdf: the torque-change method needs the arm's dynamics; .*puma560\.urdf has no <inertial> "
                     r"elements: the inertials are missing \(option --urdf\)$", r.stderr.strip())
    assert not out.exists()
    r = invoke(["plan", ROOT / "sample_knots" / "puma560.yaml", "--solver", "torque-change", "--out", out])
    assert r.exit_code == 2 and "give a URDF with link inertias" in r.stderr


def test_a_dynamics_section_without_a_urdf_with_inertias_is_refused(tmp_path):
    path = tmp_path / "k.yaml"
    path.write_text("joints: [a]\nsample_period: 0.1\nduration: 1\nknots: [[0], [1]]\n"
                    "dynamics: {gravity: [0, 0, -9.81]}\n")
    with pytest.raises(mj.InputError, match=r"k\.yaml: dynamics: describes the arm's dynamics, but no urdf: is "
                                            r"given; give a URDF with link inertias"):
        mj.load_knots(path)


def test_retime_time_then_keeps_the_effort_limits():
    base = mj.load_knots(TORQUE_SAMPLE, sample_period=0.001)
    fast = {j: {"velocity": 1000.0, "acceleration": 1e4, "jerk": 1e6} for j in base.joints}
    knots = mj.Knots(times=base.times, values=base.values, sample_period=base.sample_period, joints=base.joints,
                     units=base.units, limits=fast, robot=base.robot)
    kinematic = mj.retime(knots, "time")
    traj = mj.plan(knots, retime="time")
    assert traj.knots.duration > kinematic.duration  # the efforts, not the kinematic limits, set it
    reference = Reference(base.robot, PUMA_URDF)
    t = traj.times
    q, qd, qdd = (traj(t, nu) * np.pi / 180 for nu in range(3))
    ratio = np.max(np.abs(reference.rnea(q, qd, qdd)) / np.array(base.robot.efforts))
    assert 0.99 <= ratio <= 1.0 + 1e-9
