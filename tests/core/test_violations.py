"""Every interval beyond a limit, not only the worst sample."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLE_KNOTS

import minjerk_cli as mj
from minjerk_cli.core import metrics
from minjerk_cli.core.violations import find_violations, intervals
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.limits import JointLimits
from minjerk_cli.model.problem import Problem
from minjerk_cli.model.score import MAX_INTERVALS

LIMITS = SAMPLE_KNOTS / "pick_place_limits.yaml"


def twice(limits: bool = True) -> mj.Knots:
    """Up, hold, down: the velocity breaks 15 units/s on the way up and again on the way down."""
    return mj.Knots(times=[0, 1, 2, 3], values=[[0.0], [10.0], [10.0], [0.0]], sample_period=0.001,
                    limits={"j1": {"velocity": 15.0}} if limits else None)


def planned_then_scored(method: str):
    """The plan without limits (so no method keeps them), scored against them."""
    traj = mj.plan(twice(limits=False), method=method)
    problem = Problem.from_knots(twice())
    return traj, metrics.score_samples(problem, traj.positions, traj.result.continuous, traj.derivatives)


def runs(x: np.ndarray, bad: np.ndarray, t: np.ndarray) -> list[tuple[float, float, float]]:
    """(start, end, worst |x|) of every run of ``bad``, by a plain loop."""
    out, start = [], None
    for i, b in enumerate(list(bad) + [False]):
        if b and start is None:
            start = i
        elif not b and start is not None:
            out.append((t[start], t[i - 1], float(np.abs(x[start:i]).max())))
            start = None
    return out


@pytest.mark.parametrize("method", ["quintic", "exact"])
def test_a_joint_that_breaks_the_same_limit_twice_has_two_intervals(method):
    traj, score = planned_then_scored(method)
    (v,) = score.violations
    assert (v.joint, v.quantity, v.limit, v.interval_count) == ("j1", "velocity", 15.0, 2)
    first, second = v.intervals
    assert 0 < first.start < first.time < first.end < 1.0 < 2.0 < second.start < second.time < second.end < 3.0
    # the worst interval holds the violation's own peak, bit for bit
    assert max(first.peak, second.peak) == v.peak and v.time in (first.time, second.time)
    vel = traj.derivatives["velocity"][:, 0]
    assert [(i.start, i.end, i.peak) for i in v.intervals] == runs(vel, np.abs(vel) > 15.0, traj.times)


def test_intervals_of_every_limit_match_a_plain_loop():
    traj = mj.plan(load_knots(LIMITS), method="exact")
    limits, d = traj.knots.limits, traj.derivatives
    assert len(traj.violations) == 9
    for v in traj.violations:
        x = d[v.quantity][:, v.column]
        want = runs(x, np.abs(x) > v.limit, traj.times)
        assert v.interval_count == len(want) >= 1
        assert [(i.start, i.end, i.peak) for i in v.intervals] == want
        assert v.limit == getattr(limits, v.quantity)[v.column]


def test_the_discrete_path_derives_only_what_it_needs_and_agrees_with_given_derivatives():
    traj = mj.plan(load_knots(LIMITS), method="exact")
    p = traj.problem
    given = metrics.violations(p.times, traj.positions, traj.derivatives, p.knots.limits, p.column_names)
    asked = []

    def derive(cols):
        asked.append(cols.tolist())
        return metrics.differences(traj.positions[:, cols], p.h)

    made = find_violations(p.times, traj.positions, None, p.knots.limits, p.column_names,
                           peaks={q: (traj.score.peak[q], traj.score.peak_time[q]) for q in traj.score.peak},
                           derive=derive)
    assert made == given == traj.score.violations
    assert len(asked) == 1


def test_position_intervals_on_both_sides():
    t = np.arange(9) * 0.5
    x = np.array([0.0, 2.0, 0.0, -3.0, -1.0, -4.0, 0.0, 5.0, 0.0])[:, None]
    inf = np.full(1, np.inf)
    lim = JointLimits(np.array([-2.0]), np.array([1.0]), inf, inf, inf)
    zero = {q: np.zeros_like(x) for q in ("velocity", "acceleration", "jerk")}
    hi, lo = find_violations(t, x, zero, lim, ("a",))
    assert (hi.peak, hi.limit, hi.interval_count) == (5.0, 1.0, 2)
    assert [(i.start, i.end, i.peak) for i in hi.intervals] == [(0.5, 0.5, 2.0), (3.5, 3.5, 5.0)]
    assert (lo.peak, lo.limit, lo.interval_count) == (-4.0, -2.0, 2)
    assert [(i.start, i.end, i.peak, i.time) for i in lo.intervals] == [(1.5, 1.5, -3.0, 1.5), (2.5, 2.5, -4.0, 2.5)]


def test_a_zig_zag_keeps_the_first_intervals_and_counts_them_all():
    x = np.tile([1.0, -1.0, 0.0], 2 * MAX_INTERVALS)
    found, count = intervals(x, np.arange(x.size) * 1e-3, magnitude=0.5)
    assert count == 2 * MAX_INTERVALS and len(found) == MAX_INTERVALS
    assert found[0].start == 0.0 and found[0].end == pytest.approx(1e-3) and found[1].start == pytest.approx(3e-3)


def test_within_the_limits_nothing_is_examined():
    traj = mj.plan(load_knots(LIMITS).with_duration(20.0), method="exact")
    assert traj.violations == []
    calls = []
    p = traj.problem
    out = find_violations(p.times, traj.positions, None, p.knots.limits, p.column_names,
                          peaks={q: (traj.score.peak[q], traj.score.peak_time[q]) for q in traj.score.peak},
                          derive=lambda cols: calls.append(cols))
    assert out == [] and calls == []
