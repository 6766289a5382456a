"""--retime time with the shape free: the plan may saturate a limit over an interval, so it is faster."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import minjerk_cli as mj
from minjerk_cli.cli.app import app

ROOT = Path(__file__).resolve().parents[2]
PICK = ROOT / "sample_knots" / "pick_place_limits.yaml"
PUMA_LIMITS = ROOT / "sample_knots" / "puma560_limits.yaml"


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


def dense_ratio(traj) -> float:
    """The largest |derivative| / limit of the continuous plan every 10 us (and at the knots)."""
    knots = traj.knots
    t = np.union1d(np.arange(0.0, knots.duration, 1e-5), knots.times)
    worst = 0.0
    for order, name in ((1, "velocity"), (2, "acceleration"), (3, "jerk")):
        bound = getattr(knots.limits, name)
        finite = np.isfinite(bound)
        if finite.any():
            worst = max(worst, float((np.abs(traj(t, order))[:, finite] / bound[finite]).max()))
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("path, most", [(PICK, None), (PUMA_LIMITS, 6.2)], ids=["pick_place", "puma"])
def test_shape_free_retime_is_shorter_keeps_every_limit_and_passes_check(path, most, tmp_path):
    knots = mj.load_knots(path, sample_period=0.001)
    shaped = mj.plan(knots, retime="time", retime_shape="min-jerk", limits="report-only")
    free = mj.plan(knots, retime="time")
    assert free.retimed.shape == "free" and free.retimed.shaped_duration == shaped.knots.duration
    assert free.knots.duration <= 0.98 * shaped.knots.duration
    if most is not None:
        assert free.knots.duration < most
    assert free.violations == []
    ratio = dense_ratio(free)
    assert ratio <= 1.001  # kept for all t, within the margin of rounding
    assert ratio >= 0.999  # and tight: some limit is reached
    out = tmp_path / "o"
    r = invoke(["plan", path, "--sample-period", "0.001", "--retime", "time", "--no-plots", "-q", "--out", out])
    assert r.exit_code == 0, r.stderr
    assert "warning" not in r.stderr
    r = invoke(["check", out / "trajectory.csv", "--knots", out / "knots_retimed.yaml", "--limits"])
    assert r.exit_code == 0, r.stdout + r.stderr


def test_shape_is_checked():
    knots = mj.load_knots(PICK)
    with pytest.raises(mj.InputError, match=r"^shape: expected one of free, min-jerk, got 'round'"):
        mj.retime(knots, "time", shape="round")
    with pytest.raises(mj.InputError, match=r"shape: 'free' is for retime='time'"):
        mj.retime(knots, "jerk", shape="free")
    with pytest.raises(mj.InputError, match=r"retime_shape: 'free' times are planned with the limits kept, which "
                                            r"the exact method does not do"):
        mj.plan(knots, method="exact", retime="time", retime_shape="free")
    with pytest.raises(mj.InputError, match=r"retime_shape: only with retime='time'"):
        mj.plan(knots, retime_shape="free")


def test_the_min_jerk_shape_stays_available():
    knots = mj.load_knots(PICK)
    shaped = mj.retime(knots, "time", shape="min-jerk")
    free = mj.retime(knots, "time")
    assert free.duration < shaped.duration


def test_many_knots_are_timed_for_the_min_jerk_shape_with_a_note(monkeypatch, tmp_path):
    """Above FREE_SHAPE_MAX_KNOTS the default is the min-jerk timing (the free search grows as L^2), said in a
    note; an explicit shape is obeyed at any size."""
    from minjerk_cli.api import retiming

    knots = mj.load_knots(PUMA_LIMITS)
    monkeypatch.setattr(retiming, "FREE_SHAPE_MAX_KNOTS", knots.n_knots - 1)
    table, info = retiming.retime_with_info(knots, "time", None, None)
    shaped, shaped_info = retiming.retime_with_info(knots, "time", None, None, "min-jerk")
    assert info.shape == "min-jerk" and info.refine is None
    np.testing.assert_array_equal(table.times, shaped.times)
    assert table.notes[-1].startswith(f"{PUMA_LIMITS}: retime: {knots.n_knots} knots are timed for the min-jerk "
                                      "shape")
    assert "shape='free', --retime-shape free, asks for it" in table.notes[-1] and not shaped.notes
    traj = mj.plan(knots, retime="time")
    assert traj.retimed.shape == "min-jerk" and traj.knots.duration == shaped.duration
    assert any("timed for the min-jerk shape" in n for n in traj.knots.notes)
    r = invoke(["plan", PUMA_LIMITS, "--retime", "time", "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert "minjerk: note:" in r.stderr and "timed for the min-jerk shape" in r.stderr
    monkeypatch.setattr(retiming, "FREE_SHAPE_MAX_KNOTS", 2)
    with pytest.raises(mj.InputError, match=r"retime_shape: 'free' times are planned with the limits kept"):
        mj.plan(knots, retime="time", retime_shape="free", limits="report-only")
