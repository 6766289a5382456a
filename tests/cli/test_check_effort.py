"""``minjerk check TRAJ --effort``: the torques of a trajectory CSV against the effort limits of its dynamics model.

The pass and the failures are confirmed by Pinocchio (the independent
implementation) on the written samples.
"""

from __future__ import annotations

import csv
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from pinocchio_reference import Reference
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "sample_knots"
TORQUE_SAMPLE = SAMPLES / "puma560_torque.yaml"
PUMA_URDF = SAMPLES / "puma560_dynamics.urdf"
DEG = math.pi / 180
JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
EFFORT = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])  # the rated torques in puma560_dynamics.urdf [N m]


def invoke(args):
    return CliRunner().invoke(app, [str(a) for a in args])


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def reference_torques(data: np.ndarray, head: list[str]) -> np.ndarray:
    """Pinocchio's torques from the exact derivatives the CSV was written with (--derivatives) [N m]."""
    col = {name: i for i, name in enumerate(head)}
    q, qd, qdd = (data[:, [col[j + s] for j in JOINTS]] * DEG for s in ("", "_velocity", "_acceleration"))
    return Reference(mj.load_knots(TORQUE_SAMPLE).robot, PUMA_URDF).rnea(q, qd, qdd)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory) -> tuple[Path, Path]:
    """The PUMA knots at 1 kHz with the duration fitted to the limits and efforts; its knots_fitted.yaml, which
    names the URDF and holds the dynamics: section, so it is checked with the efforts as planned."""
    folder = tmp_path_factory.mktemp("fitted")
    out = folder / "out"
    r = invoke(["plan", TORQUE_SAMPLE, "--sample-period", "0.001", "--fit-duration", "--derivatives", "--no-plots",
                "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    return out / "trajectory.csv", out / "knots_fitted.yaml"


def test_the_fitted_table_carries_the_model_it_was_planned_with(fitted):
    """knots_fitted.yaml names the URDF (absolute) and writes back the dynamics section: the same robot."""
    _, knots = fitted
    planned, again = mj.load_knots(TORQUE_SAMPLE).robot, mj.load_knots(knots).robot
    assert again is not None and Path(again.source) == PUMA_URDF.resolve()
    np.testing.assert_array_equal(again.armature, planned.armature)
    np.testing.assert_array_equal(again.gravity, planned.gravity)
    assert again.effort_limits().tolist() == planned.effort_limits().tolist()


@pytest.fixture(scope="module")
def fast(tmp_path_factory) -> tuple[Path, Path]:
    """The same knots in 2.1 s instead of 7 s at 1 kHz, planned with the limits only reported."""
    folder = tmp_path_factory.mktemp("fast")
    shutil.copy(PUMA_URDF, folder / PUMA_URDF.name)
    knots = folder / "fast.yaml"
    knots.write_text(TORQUE_SAMPLE.read_text().replace("duration: 7.0", "duration: 2.1"))
    out = folder / "out"
    r = invoke(["plan", knots, "--sample-period", "0.001", "--limits", "report-only", "--derivatives", "--no-plots",
                "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    return out / "trajectory.csv", knots


def test_the_fitted_plan_passes_within_its_efforts(fitted):
    pytest.importorskip("pinocchio")
    trajectory, knots = fitted
    r = invoke(["check", trajectory, "--knots", knots, "--effort"])
    assert r.exit_code == 0, r.stdout + r.stderr
    assert r.stdout == f"ok {trajectory}: effort limits\n"
    head, data = read_csv(trajectory)
    largest = float((np.abs(reference_torques(data, head)) / EFFORT).max())
    assert 0.99 <= largest <= 1.0  # what --fit-duration promises, by Pinocchio


def test_a_faster_plan_fails_naming_the_joint_its_peak_and_every_interval(fast):
    pytest.importorskip("pinocchio")
    trajectory, knots = fast
    r = invoke(["check", trajectory, "--knots", knots, "--effort"])
    assert r.exit_code == 1, r.stdout + r.stderr
    head, data = read_csv(trajectory)
    tau = reference_torques(data, head)
    t = data[:, 0]
    over = np.flatnonzero((np.abs(tau) > EFFORT).any(axis=0))
    lines = r.stdout.splitlines()
    assert [JOINTS[j] for j in over] == ["j1"] and len(lines) == 1
    m = re.fullmatch(rf"FAIL {re.escape(str(trajectory))}: j1: \|torque\| (\S+) N m at t = (\S+) s breaks the effort "
                     r"limit 97\.6 N m in (\d+) intervals: (.*)", lines[0])
    assert m, lines[0]
    k = int(np.argmax(np.abs(tau[:, 0])))
    # the check differentiates the samples (Eq. 19) as --limits does; the reference has the exact derivatives
    assert float(m[1]) == pytest.approx(abs(tau[k, 0]), rel=1e-4)
    assert float(m[2]) == pytest.approx(t[k], abs=2e-3)
    edges = np.diff(np.concatenate([[0], (np.abs(tau[:, 0]) > EFFORT[0]).astype(int), [0]]))
    starts, ends = t[np.flatnonzero(edges == 1)], t[np.flatnonzero(edges == -1) - 1]
    assert int(m[3]) == starts.size >= 2
    spans = re.findall(r"(\S+) to (\S+) s \(peak (\S+)\)", m[4])
    assert len(spans) == starts.size
    for (a, b, _), start, end in zip(spans, starts, ends, strict=True):
        assert float(a) == pytest.approx(start, abs=2e-3) and float(b) == pytest.approx(end, abs=2e-3)


def test_effort_is_checked_only_when_asked(fast):
    trajectory, knots = fast
    r = invoke(["check", trajectory, "--knots", knots, "--max-knot-error", "1e-6"])
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "effort" not in r.stdout


def test_uneven_steps_are_checked_at_their_own_times(fast):
    pytest.importorskip("pinocchio")
    trajectory, knots = fast
    head, data = read_csv(trajectory)
    keep = np.flatnonzero(np.arange(data.shape[0]) % 3 != 1)  # steps of 1 and 2 ms
    uneven = trajectory.with_name("uneven.csv")
    with open(uneven, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(head)
        writer.writerows(data[keep].tolist())
    r = invoke(["check", uneven, "--knots", knots, "--effort"])
    assert r.exit_code == 1, r.stdout + r.stderr
    tau = reference_torques(data[keep], head)
    m = re.search(r": j1: \|torque\| (\S+) N m at t = (\S+) s breaks the effort limit 97\.6 N m", r.stdout)
    assert m and len(r.stdout.splitlines()) == 1, r.stdout
    assert float(m[1]) == pytest.approx(np.abs(tau[:, 0]).max(), rel=1e-3)


def test_without_a_dynamics_model_it_says_what_is_missing(fast, tmp_path):
    trajectory, knots = fast
    plain = tmp_path / "plain.yaml"  # the same table, no urdf: and no dynamics:
    plain.write_text(knots.read_text().split("\nurdf:")[0] + "\n")
    r = invoke(["check", trajectory, "--knots", plain, "--effort"])
    assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1 and r.stdout == ""
    assert re.search(r"checking effort needs the arm's dynamics; give a URDF with link inertias as urdf .*"
                     r"\(option --urdf\)$", r.stderr.strip())
    shutil.copy(SAMPLES / "puma560.urdf", tmp_path / "limits_only.urdf")
    r = invoke(["check", trajectory, "--knots", plain, "--urdf", tmp_path / "limits_only.urdf", "--effort"])
    assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1 and r.stdout == ""
    assert re.search(rf"{re.escape(str(tmp_path / 'limits_only.urdf'))} has no <inertial> elements: the inertials "
                     r"are missing", r.stderr)


def test_a_model_without_any_effort_limit_is_refused(fast, tmp_path):
    trajectory, knots = fast
    urdf = tmp_path / PUMA_URDF.name
    # effort="0" means "not given" in a URDF
    urdf.write_text(re.sub(r'effort="[^"]*"', 'effort="0"', PUMA_URDF.read_text()))
    table = tmp_path / knots.name
    table.write_text(knots.read_text())
    r = invoke(["check", trajectory, "--knots", table, "--effort"])
    assert r.exit_code == 2 and len(r.stderr.splitlines()) == 1
    assert re.search(r"effort: checking effort needs effort limits", r.stderr)


def test_urdf_still_implies_the_joint_limits_and_effort_adds_to_them(fitted):
    trajectory, knots = fitted
    r = invoke(["check", trajectory, "--knots", knots, "--urdf", PUMA_URDF])
    assert r.exit_code == 0, r.stdout + r.stderr
    assert r.stdout == f"ok {trajectory}: joint limits\n"
    r = invoke(["check", trajectory, "--knots", knots, "--urdf", PUMA_URDF, "--effort", "--max-knot-error", "1e-6"])
    assert r.exit_code == 0, r.stdout + r.stderr
    assert r.stdout == f"ok {trajectory}: knot error <= 1e-06, joint limits, effort limits\n"
