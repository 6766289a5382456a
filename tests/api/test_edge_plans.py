"""Plans at the edges of the new features: durations that round, knots on a bound, states with timing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import minjerk_cli as mj

ROOT = Path(__file__).resolve().parents[2]
MOVEIT = ROOT / "sample_knots" / "moveit_parameterized_ros.yaml"


@pytest.mark.parametrize("duration", [1.4, 1.5, 1.62, 1.68, 1.8, 2.0])
def test_one_joint_in_the_program_and_one_plain_plans_at_any_duration(duration):
    # the plain joint is written on the refined knots at its Greville points, whose last can round past T
    table = mj.Knots(times=[0, duration], values=[[0.0, 0.0], [10.0, 5.0]], sample_period=0.01, joints=["a", "b"],
                     limits={"a": {"velocity": 9.0}})
    traj = mj.plan(table)
    assert traj.violations == []
    assert "kept for all t (quintic B-spline" in traj.diagnostics.details["limits"]
    assert np.max(np.abs(traj(table.times) - table.values)) <= 1e-9


def test_a_knot_exactly_on_a_position_bound_is_within_it():
    knots = mj.Knots(times=[0, 1, 2], values=[[0.0], [100.0], [0.0]], sample_period=0.01,
                     limits={"j1": {"position": [-5, 100]}})
    traj = mj.plan(knots, limits="report-only")
    assert traj.violations == []


def test_knots_too_close_for_any_trajectory_are_refused():
    with pytest.raises(mj.InputError, match=r"^Knots: times\[2\]: knots 2 and 3 \(t = 1 s and 1\.000000000001 s\) "
                                            r"are 1e-12 s apart; knots this close give no usable trajectory"):
        mj.Knots(times=[0, 1, 1.000000000001, 2], values=[[0.0], [1.0], [2.0], [0.0]], sample_period=0.01)


def test_retime_with_waypoint_states_is_refused():
    knots = mj.load_knots(MOVEIT, sample_period=0.001, waypoint_states="keep")
    limited = mj.Knots(times=knots.times, values=knots.values, sample_period=0.001, joints=knots.joints,
                       units=knots.units, states=knots.states,
                       limits={j: {"velocity": 3.0, "acceleration": 10.0} for j in knots.joints})
    with pytest.raises(mj.InputError, match=r"retime: choosing knot times is for knots without waypoint states"):
        mj.plan(limited, retime="time")


def test_waypoint_states_with_limits_say_the_limits_are_checked_not_kept():
    knots = mj.load_knots(MOVEIT, sample_period=0.001, waypoint_states="keep")
    limited = mj.Knots(times=knots.times, values=knots.values, sample_period=0.001, joints=knots.joints,
                       units=knots.units, states=knots.states,
                       limits={j: {"velocity": 0.35} for j in knots.joints})
    traj = mj.plan(limited)
    assert traj.violations
    assert any("the limits are checked, not kept: keeping them with waypoint states" in n for n in traj.knots.notes)


def test_fit_duration_of_the_min_jerk_shape_takes_off_grid_knots():
    knots = mj.load_knots(MOVEIT, sample_period=0.001, waypoint_states="ignore")
    limited = mj.Knots(times=knots.times, values=knots.values, sample_period=0.001, joints=knots.joints,
                       units=knots.units, limits={j: {"velocity": 0.5} for j in knots.joints})
    traj = mj.plan(limited, fit_duration=True, limits="report-only")
    assert not traj.knots.on_grid and traj.violations == []


def test_a_method_without_bands_says_it_meets_the_knots_exactly():
    knots = mj.Knots(times=[0, 1, 2], values=[[0.0], [1.0], [0.0]], sample_period=0.01, tolerance=0.1)
    traj = mj.plan(knots, method="trig")
    assert any("the trig method does not use tolerance bands; it meets the knots exactly" in n
               for n in traj.knots.notes)
