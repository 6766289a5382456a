"""Knot times off the sample grid: the splines take them anywhere, the discrete methods snap or refuse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import minjerk_cli as mj
from minjerk_cli.core.snap import snap_nearest

ROOT = Path(__file__).resolve().parents[2]
OFF_GRID_ROS = ROOT / "sample_knots" / "moveit_parameterized_ros.yaml"


def off_grid_table(**kw) -> mj.Knots:
    return mj.Knots(times=[0, 1.233333333, 2.466666667, 3.7, 5.0],
                    values=[[0.0, 1.0], [1.0, 2.0], [0.5, 0.0], [2.0, -1.0], [0.0, 0.0]], sample_period=0.001, **kw)


def test_the_off_grid_joint_trajectory_plans_with_the_quintic_at_1_khz_knots_met_at_their_own_times():
    knots = mj.load_knots(OFF_GRID_ROS, sample_period=0.001)
    assert not knots.on_grid
    assert knots.times[1] == pytest.approx(1.233333333, abs=1e-12)  # kept as given, not rounded onto the grid
    traj = mj.plan(knots)
    assert traj.positions.shape == (5001, 6)
    assert np.max(np.abs(traj(knots.times) - knots.values)) <= 1e-9
    assert np.max(traj.score.knot_error_max) <= 1e-9
    # the score measures the knots where they are, not at the nearest samples
    nearest = traj.positions[knots.nearest_index]
    assert np.max(np.abs(nearest - knots.values)) > 1e-6


@pytest.mark.parametrize("method", ["trig", "quintic"])
def test_the_continuous_methods_meet_off_grid_knots(method):
    knots = off_grid_table()
    traj = mj.plan(knots, method=method)
    assert np.max(np.abs(traj(knots.times) - knots.values)) <= 1e-9
    assert traj.times[-1] == 5.0 and traj.times.size == 5001


@pytest.mark.parametrize("method", ["exact", "network", "soft"])
def test_the_discrete_methods_refuse_off_grid_knots_with_a_hint(method):
    with pytest.raises(mj.InputError, match=r"^Knots: times\[1\]: knot 2 at t = 1\.23333333 s is not on the h = "
                                            rf"0\.001 s grid \(nearest samples 1\.233, 1\.234\); the {method} method "
                                            r"needs knots on it \(snap_times moves them; quintic, trig, torque-change "
                                            r"take any time\)$") as err:
        mj.plan(off_grid_table(), method=method)
    assert err.value.keyword == "snap_times"


def test_snap_times_moves_each_knot_at_most_half_a_sample_and_reports_it():
    knots = off_grid_table()
    traj = mj.plan(knots, method="exact", snap_times=True)
    assert traj.knots.on_grid
    np.testing.assert_allclose(traj.knots.times, [0, 1.233, 2.467, 3.7, 5.0], atol=1e-12)
    shift, knot = traj.snapped.largest
    assert shift == pytest.approx(3.33333e-4, rel=1e-4) and knot in (2, 3)
    assert np.all(np.abs(traj.snapped.shifts) <= 0.0005 + 1e-12)
    assert np.max(traj.score.knot_error_max) < 1e-9  # the exact method meets the snapped knots


def test_snap_times_refuses_knots_that_would_come_too_close():
    knots = mj.Knots(times=[0, 0.0101, 0.0114, 0.05], values=[[0.0], [1.0], [2.0], [0.0]], sample_period=0.001)
    with pytest.raises(mj.InputError, match=r"knots 2 and 3 \(t = 0\.01 s and 0\.011 s\) are 1 sample\(s\) apart .*"
                                            r"after moving each knot to its nearest sample"):
        snap_nearest(knots)
    # the quintic needs no snapping: it plans them as they are
    assert np.max(np.abs(mj.plan(knots)(knots.times) - knots.values)) < 1e-9


def test_the_end_time_must_be_on_the_grid_and_the_message_says_so():
    with pytest.raises(mj.InputError, match=r"^Knots: times\[2\]: the last knot at t = 2\.0005 s is not on the sample "
                                            r"grid of h = 0\.001 s \(2000\.5 samples\): the output ends at the end "
                                            r"time, so use a multiple of h, e.g\. 2 or 2\.001$"):
        mj.Knots(times=[0, 1.0, 2.0005], values=[[0.0], [1.0], [0.0]], sample_period=0.001)


def test_on_grid_tables_keep_their_grid_times_bit_for_bit():
    knots = mj.Knots(times=[0, 0.1 + 0.2, 0.6], values=[[0.0], [1.0], [0.0]], sample_period=0.1)
    assert knots.on_grid and knots.times[1] == 0.3  # rounded onto the grid as before, not 0.30000000000000004


def test_knots_close_on_the_grid_plan_with_the_quintic_and_are_refused_by_the_exact_method():
    knots = mj.Knots(times=[0, 0.1, 0.2, 1.0], values=[[0.0], [1.0], [2.0], [0.0]], sample_period=0.05)
    assert not knots.on_grid
    assert mj.plan(knots).score.knot_error_max[0] == 0.0
    with pytest.raises(mj.InputError, match=r"are 2 sample\(s\) apart at h = 0\.05 s; knots must be at least 3 "
                                            r"samples \(0\.15 s\) apart; quintic, trig, torque-change take any "
                                            r"spacing$"):
        mj.plan(knots, method="exact")


def test_a_batch_member_of_off_grid_knots_indexes_like_the_whole():
    knots = off_grid_table()
    values = np.stack([knots.values, 2 * knots.values])
    traj = mj.plan(knots, values=values)
    member = traj[1]
    np.testing.assert_allclose(member(knots.times), 2 * knots.values, atol=1e-9)
