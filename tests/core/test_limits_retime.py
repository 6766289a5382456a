"""Shortest time with the shape free: against ruckig's time-optimal profiles and dense evaluation.

ruckig (a bench extra) is the independent reference: for one segment at rest
at both ends its profile is the true time optimum under the same v/a/j
limits, so ours can only be longer (our shapes are C4 quintic splines
checked conservatively) and should be close; for several knots its
stop-and-go (at rest at every knot) is one feasible motion, which a free
shape should beat.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLE_KNOTS

from minjerk_cli.core.limits_input import InfeasibleLimitsError
from minjerk_cli.core.limits_qp import keep_limits
from minjerk_cli.core.limits_retime import shortest_time
from minjerk_cli.errors import InputError


def ruckig_segment(start, goal, v, a, j) -> float:
    ruckig = pytest.importorskip("ruckig")
    dofs = len(start)
    inp = ruckig.InputParameter(dofs)
    inp.current_position, inp.target_position = list(start), list(goal)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
    traj = ruckig.Trajectory(dofs)
    assert ruckig.Ruckig(dofs).calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return float(traj.duration)


def table(name):
    from minjerk_cli.io.knot_file import load_knots

    k = load_knots(SAMPLE_KNOTS / name)
    lim = k.limits
    return k, {"position_min": lim.position_min, "position_max": lim.position_max, "velocity": lim.velocity,
               "acceleration": lim.acceleration, "jerk": lim.jerk}


def assert_dense_within(spline, times, limits, period=1e-3, rtol=1e-3):
    t = np.concatenate([np.arange(times[0], times[-1], period), [times[-1]]])
    for p, key in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        assert np.all(np.abs(spline(t, p)) <= np.asarray(limits[key]) * (1 + rtol)), key
    pos = spline(t)
    assert np.all(pos <= np.asarray(limits["position_max"]) + 1e-9)
    assert np.all(pos >= np.asarray(limits["position_min"]) - 1e-9)


@pytest.mark.slow
def test_one_segment_is_close_to_the_time_optimum():
    lim = {"velocity": 1.0, "acceleration": 4.0, "jerk": 40.0}
    best = ruckig_segment([0.0], [1.0], [1.0], [4.0], [40.0])
    out = shortest_time(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), lim)
    assert best <= out.duration <= 1.03 * best
    assert out.kept.certificate.kept()
    assert np.allclose(out.kept(out.times)[:, 0], [0.0, 1.0], atol=1e-12)


@pytest.mark.slow
def test_durations_stay_on_the_sample_grid_and_the_result_keeps_the_limits():
    times = np.array([0.0, 1.0, 2.0, 3.0])
    values = np.array([[0.0, 0.0], [1.0, -0.5], [0.2, 0.5], [1.0, 0.0]])
    lim = {"position_min": -1.0, "position_max": 1.05, "velocity": 2.0, "acceleration": 8.0, "jerk": 60.0}
    out = shortest_time(times, values, lim, sample_period=0.01)
    steps = np.diff(out.times) / 0.01
    assert np.allclose(steps, np.rint(steps), atol=1e-9)
    assert out.duration <= min(out.given_uniform, out.segments_uniform) + 1e-12
    assert out.duration == pytest.approx(min(out.from_given, out.from_segments))
    assert_dense_within(out.kept.spline, out.times, lim, rtol=1e-9)
    # the grid costs at most a sample per segment over the free optimum
    free = shortest_time(times, values, lim)
    assert out.duration <= free.duration + 3 * 0.01 + 0.01 * free.duration


def test_no_derivative_limit_is_refused():
    with pytest.raises(InputError, match="needs a velocity, acceleration or jerk limit"):
        shortest_time([0.0, 1.0], [[0.0], [1.0]], {"position_max": 2.0})


def test_a_knot_outside_the_range_is_refused():
    with pytest.raises(InfeasibleLimitsError, match="outside the position range"):
        shortest_time([0.0, 1.0], [[0.0], [3.0]], {"position_max": 2.0, "velocity": 1.0})


def test_a_bad_sample_period_is_refused():
    with pytest.raises(InputError, match="sample_period: must be positive"):
        shortest_time([0.0, 1.0], [[0.0], [1.0]], {"velocity": 1.0}, sample_period=-1.0)


@pytest.mark.slow
def test_pick_and_place_beats_todays_retime_and_stop_and_go():
    k, lim = table("pick_place_limits.yaml")
    out = shortest_time(k.times, k.values, lim, sample_period=0.001)
    stop_and_go = sum(ruckig_segment(k.values[i], k.values[i + 1], lim["velocity"], lim["acceleration"],
                                     lim["jerk"]) for i in range(k.n_knots - 1))
    assert out.duration <= 0.98 * 10.475
    assert out.duration <= 1.02 * stop_and_go
    assert_dense_within(out.kept.spline, out.times, lim)
    again = keep_limits(out.times, k.values, lim, refine=out.refine, compare=False)
    assert again.certificate.kept()


@pytest.mark.slow
def test_puma_limits_sample_is_faster_than_todays_retime():
    k, lim = table("puma560_limits.yaml")
    out = shortest_time(k.times, k.values, lim, sample_period=0.001)
    assert out.duration < 6.2  # the motion's duration [s] (today's retime: 6.29 s), not a run time
    assert_dense_within(out.kept.spline, out.times, lim)
