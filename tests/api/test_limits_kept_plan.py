"""Limits kept by the plan: the PUMA within its real ranges, too-short times, the fit with the shape free."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import minjerk_cli as mj
from minjerk_cli.cli.app import app
from minjerk_cli.core.limits_input import InfeasibleLimitsError

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"
RANGES = ROOT / "tests" / "data" / "puma560_ranges.urdf"
PICK = ROOT / "sample_knots" / "pick_place_limits.yaml"


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def puma_in_range():
    knots = mj.load_knots(PUMA, urdf=RANGES)
    return knots, mj.plan(knots), mj.plan(knots, limits="report-only")


def test_the_puma_within_its_real_j3_range_plans_with_the_knots_exact(puma_in_range):
    knots, kept, plain = puma_in_range
    assert plain.violations and plain.violations[0].joint == "j3" and plain.violations[0].peak > 226.6
    assert not kept.violations
    np.testing.assert_allclose(kept(knots.times), knots.values, atol=1e-9, rtol=0)
    dense = kept(np.arange(0.0, knots.duration + 1e-12, 1e-5))  # every 10 us
    assert dense[:, 2].max() <= 225.0
    assert np.all(dense >= knots.limits.position_min) and np.all(dense <= knots.limits.position_max)
    rise = kept.score.cost_continuous.sum() / plain.score.cost_continuous.sum() - 1.0
    assert 0.0 <= rise < 0.05


def test_the_cli_plans_it_and_says_how(tmp_path):
    r = invoke(["plan", PUMA, "--urdf", RANGES, "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 0, r.stderr
    assert "warning" not in r.stderr


def test_a_plain_quintic_that_keeps_its_limits_is_the_plan():
    base = mj.load_knots(PUMA)
    generous = {j: {"position": [-400, 400], "velocity": 1e3, "acceleration": 1e4, "jerk": 1e5} for j in base.joints}
    knots = mj.Knots(times=base.times, values=base.values, sample_period=base.sample_period, joints=base.joints,
                     limits=generous)
    kept = mj.plan(knots)
    plain = mj.plan(knots, limits="report-only")
    span = np.ptp(knots.values, axis=0)
    assert np.max(np.abs(kept.positions - plain.positions) / span) <= 1e-9
    assert "the plain quintic already keeps them" in kept.diagnostics.details["limits"]


def test_too_short_times_exit_3_naming_the_joint_the_quantity_and_a_tight_stretch(tmp_path):
    knots = mj.load_knots(PICK, sample_period=0.001)
    with pytest.raises(InfeasibleLimitsError, match=r"pick_place_limits\.yaml: limits: the knot times are too short "
                                                   r"for joint (\w+)'s (velocity|acceleration|jerk) limit: stretch "
                                                   r"them by at least [\d.]+x") as err:
        mj.plan(knots)
    stretch = err.value.stretch

    def at(factor):  # the stretched end on the grid (rounded outwards, so the claim is tested, not helped)
        ticks = knots.duration * factor / 0.001
        return knots.with_duration((np.ceil(ticks) if factor == stretch else np.floor(ticks)) * 0.001, anywhere=True)

    assert mj.plan(at(stretch)).violations == []
    with pytest.raises(InfeasibleLimitsError):
        mj.plan(at(0.99 * stretch))
    r = invoke(["plan", PICK, "--no-plots", "-q", "--out", tmp_path / "o"])
    assert r.exit_code == 3 and len(r.stderr.splitlines()) == 1
    assert re.search(rf"joint {err.value.joint}'s {err.value.quantity} limit: stretch them by at least", r.stderr)
    assert not (tmp_path / "o").exists()


def test_a_method_that_cannot_keep_limits_reports_them_and_says_so(tmp_path):
    knots = mj.load_knots(PUMA, urdf=RANGES)
    traj = mj.plan(knots, method="exact")
    assert traj.violations
    assert any("the limits are checked, not kept: the exact method plans, then reports them" in n
               for n in traj.knots.notes)
    with pytest.raises(mj.InputError, match=r"limits: the exact method does not keep the joint limits"):
        mj.plan(knots, method="exact", limits="keep")
    r = invoke(["plan", PUMA, "--urdf", RANGES, "--solver", "exact", "--no-plots", "-q", "--out", tmp_path / "o"])
    notes = [line for line in r.stderr.splitlines() if line.startswith("minjerk: note: ")]
    assert r.exit_code == 0 and len(notes) == 1


def test_limits_must_be_keep_or_report_only():
    with pytest.raises(mj.InputError, match=r"^limits: expected one of keep, report-only, got 'maybe'$"):
        mj.plan(mj.load_knots(PUMA), limits="maybe")


@pytest.mark.slow
def test_fit_duration_with_the_shape_free_is_shorter_and_passes_check(tmp_path):
    knots = mj.load_knots(PICK, sample_period=0.001)
    shaped = mj.plan(knots, fit_duration=True, limits="report-only")
    free = mj.plan(knots, fit_duration=True)
    assert free.fit.duration < shaped.fit.duration
    assert not free.violations
    out = tmp_path / "o"
    assert invoke(["plan", PICK, "--sample-period", "0.001", "--fit-duration", "--no-plots", "-q", "--out",
                   out]).exit_code == 0
    r = invoke(["check", out / "trajectory.csv", "--knots", out / "knots_fitted.yaml", "--limits"])
    assert r.exit_code == 0, r.stdout + r.stderr
    # the fit is tight: one grid step shorter breaks a limit
    with pytest.raises(InfeasibleLimitsError):
        mj.plan(knots.with_duration(free.fit.duration - 0.004, anywhere=True))
