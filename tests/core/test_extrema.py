"""The certificate: exact extrema of the continuous trajectory from the roots of the next derivative."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import PUMA, SAMPLE_KNOTS

import minjerk_cli as mj
from minjerk_cli.core.extrema import ROUNDING_ALLOWANCE, certificate, piece_extrema, piecewise_polynomial
from minjerk_cli.io.knot_file import load_knots

QUANTITIES = ("velocity", "acceleration", "jerk")
DENSE = 1e-5  # 10 us


def dense(traj, step: float = DENSE) -> dict[str, np.ndarray]:
    """The continuous form every ``step`` seconds and at the knots: min and max position, max |derivative|.

    The knots are added because a derivative may have a corner there (waypoint states leave the
    spline C2), where a grid that misses the knot time misses the peak by the step times the jump.
    """
    t = np.linspace(0.0, traj.knots.duration, int(round(traj.knots.duration / step)) + 1)
    t = np.union1d(t, traj.knots.times)
    out = {}
    for start in range(0, t.size, 200_000):  # in chunks: 3.5 million times x 6 joints
        part = t[start:start + 200_000]
        p = traj(part)
        lo, hi = p.min(axis=0), p.max(axis=0)
        out["min"] = np.minimum(out.get("min", lo), lo)
        out["max"] = np.maximum(out.get("max", hi), hi)
        for order, q in enumerate(QUANTITIES, start=1):
            m = np.abs(traj(part, order)).max(axis=0)
            out[q] = np.maximum(out.get(q, m), m)
    return out


def assert_certifies(cert, seen):
    """The certificate bounds every dense value and is within 1e-9 of the largest."""
    assert np.all(cert.position_max >= seen["max"]) and np.all(cert.position_min <= seen["min"])
    np.testing.assert_allclose(cert.position_max, seen["max"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cert.position_min, seen["min"], rtol=1e-9, atol=1e-9)
    for q in QUANTITIES:
        assert np.all(cert.peak[q] >= seen[q]), q
        np.testing.assert_allclose(cert.peak[q], seen[q], rtol=1e-9, err_msg=q)


def test_puma_certificate_against_dense_evaluation_at_10_us():
    traj = mj.plan(load_knots(PUMA, sample_period=0.001))
    cert = traj.score.certificate
    assert cert.pieces == 7
    assert_certifies(cert, dense(traj))
    # the times are where the continuous form takes those values
    for order, q in enumerate(QUANTITIES, start=1):
        at = np.array([traj(cert.peak_time[q][j], order)[j] for j in range(6)])
        np.testing.assert_allclose(np.abs(at), cert.peak[q], rtol=1e-11)


def test_certificate_sees_a_peak_between_samples():
    k = mj.Knots(times=[0, 1, 2, 3], values=[[0.0], [10.0], [10.0], [0.0]], sample_period=0.05)
    traj = mj.plan(k)
    cert = traj.score.certificate
    on_grid = np.abs(traj.derivatives["velocity"][:, 0]).max()
    assert cert.peak["velocity"][0] > on_grid  # the samples miss the top
    assert traj.score.peak["velocity"][0] == cert.peak["velocity"][0]  # the score reports the top itself
    assert_certifies(cert, dense(traj))


def test_waypoint_states_and_off_grid_knots_are_certified():
    path = SAMPLE_KNOTS / "moveit_parameterized_ros.yaml"
    traj = mj.plan(load_knots(path, sample_period=0.001))
    assert traj.score.certificate is not None
    assert_certifies(traj.score.certificate, dense(traj))


def test_a_batch_certificate_is_each_tables():
    table = load_knots(PUMA)
    batch = mj.plan(table, values=np.stack([table.values, table.values * 0.5]))
    half = batch[1].score.certificate
    np.testing.assert_array_equal(half.peak["velocity"], batch.score.certificate.peak["velocity"][6:])
    alone = mj.plan(dataclasses.replace(table, values=table.values * 0.5)).score.certificate
    for q in QUANTITIES:
        np.testing.assert_allclose(half.peak[q], alone.peak[q], rtol=1e-12)
    np.testing.assert_allclose(half.position_max, alone.position_max, rtol=1e-12)


def test_no_certificate_without_a_polynomial_form():
    table = load_knots(PUMA)
    assert mj.plan(table, method="trig").score.certificate is None
    assert mj.plan(table, method="exact").score.certificate is None
    assert certificate(object()) is None and piecewise_polynomial(None) is None


def test_piece_extrema_rounds_outwards():
    c = np.array([[-1.0, 0.0], [2.0, 0.0], [0.0, 1.0]])  # -s^2 + 2 s on [0, 2], then 1 on [2, 3]
    hi, t_hi, lo, t_lo = piece_extrema(c, np.array([0.0, 2.0, 3.0]))
    assert hi >= 1.0 and hi - 1.0 <= 4 * ROUNDING_ALLOWANCE and t_hi in (1.0, 2.0, 3.0)
    assert 0.0 - 4 * ROUNDING_ALLOWANCE * 8 <= lo <= 0.0 and t_lo in (0.0, 2.0)


@pytest.mark.parametrize("degree", [1, 3, 5])
def test_piecewise_polynomial_reproduces_the_spline(degree):
    from scipy.interpolate import make_interp_spline

    rng = np.random.default_rng(degree)
    x = np.cumsum(rng.uniform(0.2, 1.0, 12))
    spline = make_interp_spline(x, rng.normal(size=(12, 3)), k=degree)
    pp = piecewise_polynomial(spline)
    t = np.linspace(x[0], x[-1], 997)
    np.testing.assert_allclose(pp(t), spline(t), rtol=1e-10, atol=1e-10)
    assert piecewise_polynomial(pp) is pp
