"""``--ros-points knots``: one JointTrajectory point per knot, played back exactly by a quintic controller.

The controller's interpolation is implemented here on its own, from the
closed-form coefficients of the quintic between two points that carry
position, velocity and acceleration (what ROS 2's joint_trajectory_controller
does with ``interpolation_method: splines``), and sampled at 1 kHz.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import minjerk_cli as mj
from minjerk_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"


def controller_quintic(p0, v0, a0, p1, v1, a1, duration, tau):
    """Position at ``tau`` in [0, duration] of the quintic with the given end states (the Hermite formula)."""
    T = duration
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * T - (a0 - a1) * T**2) / (2 * T**5)
    return p0 + v0 * tau + a0 / 2 * tau**2 + c3 * tau**3 + c4 * tau**4 + c5 * tau**5


def play_back(message: dict, times: np.ndarray) -> np.ndarray:
    points = message["points"]
    stamps = np.array([p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points])
    state = {k: np.array([p[k] for p in points]) for k in ("positions", "velocities", "accelerations")}
    seg = np.clip(np.searchsorted(stamps, times, side="right") - 1, 0, len(points) - 2)
    tau = (times - stamps[seg])[:, None]
    d = (stamps[seg + 1] - stamps[seg])[:, None]
    return controller_quintic(state["positions"][seg], state["velocities"][seg], state["accelerations"][seg],
                              state["positions"][seg + 1], state["velocities"][seg + 1],
                              state["accelerations"][seg + 1], d, tau)


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def test_the_puma_knots_alone_reproduce_the_1_khz_plan_through_a_quintic_controller(tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--format", "ros", "--ros-points", "knots", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    message = yaml.safe_load((out / "trajectory.ros.yaml").read_text())
    assert len(message["points"]) == 8
    traj = mj.plan(mj.load_knots(PUMA))
    t = np.arange(0, int(round(traj.knots.duration * 1000)) + 1) / 1000.0
    played = play_back(message, t)
    planned = np.deg2rad(traj(t))  # the knot file is in degrees, ROS is SI
    assert np.max(np.abs(played - planned)) <= 1e-9


def test_the_message_has_the_fields_and_nesting_of_trajectory_msgs_joint_trajectory(tmp_path):
    out = tmp_path / "out"
    assert invoke(["plan", PUMA, "--format", "ros", "--ros-points", "knots", "--no-plots", "-q", "--out",
                   out]).exit_code == 0
    message = yaml.safe_load((out / "trajectory.ros.yaml").read_text())
    assert set(message) == {"header", "joint_names", "points"}
    assert set(message["header"]) == {"stamp", "frame_id"} and set(message["header"]["stamp"]) == {"sec", "nanosec"}
    assert message["joint_names"] == ["j1", "j2", "j3", "j4", "j5", "j6"]
    for point in message["points"]:
        assert set(point) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
        assert point["effort"] == []
        assert all(len(point[k]) == 6 for k in ("positions", "velocities", "accelerations"))
        stamp = point["time_from_start"]
        assert set(stamp) == {"sec", "nanosec"} and isinstance(stamp["sec"], int) and 0 <= stamp["nanosec"] < 10**9
    # minjerk reads its own message back as a knot table: the same knots, in rad
    back = mj.load_knots(out / "trajectory.ros.yaml", sample_period=0.5)
    np.testing.assert_allclose(back.values, np.deg2rad(mj.load_knots(PUMA).values), atol=1e-15)


def test_a_kept_limits_plan_gives_a_point_at_every_piece_and_plays_back_exactly(tmp_path):
    limited = ROOT / "sample_knots" / "pick_place_limits.yaml"
    out = tmp_path / "kept"
    r = invoke(["plan", limited, "--fit-duration", "--format", "ros", "--ros-points", "knots", "--no-plots", "-q",
                "--out", out])
    assert r.exit_code == 0, r.stderr
    message = yaml.safe_load((out / "trajectory.ros.yaml").read_text())
    traj = mj.plan(mj.load_knots(out / "knots_fitted.yaml"))
    assert "kept for all t (quintic B-spline" in traj.diagnostics.details["limits"]
    assert len(message["points"]) > traj.knots.n_knots  # the pieces the kept-limits spline adds
    t = np.arange(0.0, traj.knots.duration, 1e-3)
    assert np.max(np.abs(play_back(message, t) - np.deg2rad(traj(t)))) <= 1e-9


def test_off_grid_knots_with_states_play_back_exactly_too():
    knots = mj.load_knots(ROOT / "sample_knots" / "moveit_parameterized_ros.yaml", sample_period=0.001)
    traj = mj.plan(knots)
    times = knots.times
    message = {"points": [{"positions": traj(t).tolist(), "velocities": traj(t, 1).tolist(),
                           "accelerations": traj(t, 2).tolist(),
                           "time_from_start": {"sec": int(math.floor(t)), "nanosec": int(round((t % 1) * 1e9))}}
                          for t in times]}
    t = np.arange(5001) / 1000.0
    assert np.max(np.abs(play_back(message, t) - traj(t))) <= 1e-9


@pytest.mark.parametrize("args, pattern", [
    (["--solver", "exact", "--format", "ros", "--ros-points", "knots"],
     r"ros_points: 'knots' plays back a piecewise quintic between its points; the exact method's plan is not one "
     r"\(the quintic and torque-change plans are\) \(option --ros-points\)$"),
    (["--solver", "trig", "--format", "ros", "--ros-points", "knots"],
     r"the trig method's plan is not one"),
    (["--ros-points", "knots"], r"--ros-points knots: the points of trajectory\.ros\.yaml; add --format ros$"),
    (["--format", "ros", "--ros-points", "every"], r"ros_points: expected one of samples, knots, got 'every'"),
])
def test_ros_points_knots_is_refused_where_it_cannot_hold(args, pattern, tmp_path):
    out = tmp_path / "out"
    r = invoke(["plan", PUMA, "--no-plots", "-q", "--out", out, *args])
    assert r.exit_code == 2
    assert len(r.stderr.splitlines()) == 1
    assert r.stderr.startswith("minjerk: error: ") and __import__("re").search(pattern, r.stderr.strip())
    assert not out.exists()
