"""``traj(t)`` like a scipy spline: shapes, the end state held outside [0, T], ``traj.spline``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import minjerk_cli as mj

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"


@pytest.fixture(scope="module")
def rest():
    """A 6 s rest-to-rest plan of three joints."""
    k = mj.Knots(times=[0, 2, 6], values=[[0.0, 10, -5], [40, 5, 0], [10, -20, 30]], sample_period=0.01,
                 units="deg")
    return mj.plan(k)


def test_a_scalar_time_gives_one_row_of_joints(rest):
    assert rest(0.6).shape == (3,)
    assert rest(0.6, derivative=2).shape == (3,)
    assert rest([0.6]).shape == (1, 3) and rest(np.array([0.6, 1.2])).shape == (2, 3)
    np.testing.assert_array_equal(rest(0.6), rest([0.6])[0])


def test_beyond_the_end_the_end_state_is_held(rest):
    end = rest.knots.values[-1]
    np.testing.assert_array_equal(rest(7.0), end)
    np.testing.assert_array_equal(rest(-1.0), rest.knots.values[0])
    for order in (1, 2, 3):
        assert not rest(7.0, order).any() and not rest(-0.5, order).any()
    # the polynomial, when asked, leaves the end state: this is what the default protects against
    assert np.abs(rest(7.0, extrapolate=True) - end).max() > 1.0


def test_extrapolate_raise_refuses_times_outside(rest):
    with pytest.raises(mj.InputError, match=r"^t: 7 s is outside the trajectory's \[0, 6\] s"):
        rest([1.0, 7.0], extrapolate="raise")
    np.testing.assert_array_equal(rest(3.0, extrapolate="raise"), rest(3.0))
    with pytest.raises(mj.InputError, match="extrapolate: expected True, False or 'raise'"):
        rest(3.0, extrapolate="sometimes")


def test_the_spline_is_the_trajectory(rest):
    t = np.linspace(0.0, 6.0, 601)
    spline = rest.spline
    assert spline.k == 5
    np.testing.assert_allclose(spline(t), rest(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(spline.derivative(3)(t), rest(t, 3), rtol=0, atol=1e-9)
    np.testing.assert_allclose(spline(rest.knots.times), rest.knots.values, rtol=0, atol=1e-12)


def test_a_batch_member_has_its_own_spline():
    k = mj.load_knots(PUMA)
    batch = mj.plan(k, values=np.stack([k.values, 0.5 * k.values]))
    assert batch(3.0).shape == (2, 6)
    np.testing.assert_allclose(batch[1].spline(3.0), batch(3.0)[1], rtol=0, atol=1e-12)


def test_a_method_without_polynomials_has_no_spline():
    traj = mj.plan(mj.load_knots(PUMA), "trig")
    assert traj(3.0).shape == (6,)
    with pytest.raises(mj.InputError, match="the trig method has no piecewise-polynomial form"):
        traj.spline  # noqa: B018


def test_the_first_sample_is_the_start_knot_bit_for_bit():
    k = mj.Knots(times=[0, 1.2, 2.0], values=[[-0.5, 0.1], [30.3, 5.7], [10.1, -0.3]], sample_period=0.001)
    traj = mj.plan(k)
    np.testing.assert_array_equal(traj.positions[0], k.values[0])
    np.testing.assert_array_equal(traj.positions[k.knot_index], k.values)
