"""The scoring module: discrete cost, differences, continuous cost, knot errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import PUMA, make_problem, ref_cost, ref_stencil
from scipy.integrate import simpson
from scipy.interpolate import make_interp_spline

import minjerk_cli as mj
from minjerk_cli.core import metrics, sweep
from minjerk_cli.core.quadrature import continuous_cost
from minjerk_cli.io.config import defaults
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.solvers import exact

# ---------------------------------------------------------------------------
# discrete cost


@pytest.mark.parametrize("n, h", [(5, 0.5), (12, 0.01), (70, 0.5), (301, 0.003)])
def test_discrete_cost_is_the_documented_sum(n, h):
    rng = np.random.default_rng(n)
    samples = rng.uniform(-50, 50, (n + 1, 3))
    got = discrete_cost(samples, h)
    assert got.shape == (3,)
    np.testing.assert_allclose(got, ref_cost(samples, h), rtol=1e-12)


def test_discrete_cost_at_half_second_is_four_times_eq20():
    rng = np.random.default_rng(1)
    samples = rng.uniform(-50, 50, (71, 6))
    eq20 = np.sum(ref_stencil(samples) ** 2, axis=0)
    np.testing.assert_allclose(discrete_cost(samples, 0.5), 4.0 * eq20, rtol=1e-13)


def test_discrete_cost_scales_like_h_to_minus_five():
    rng = np.random.default_rng(2)
    samples = rng.uniform(-1, 1, (40, 2))
    np.testing.assert_allclose(discrete_cost(samples, 0.01), discrete_cost(samples, 0.5) * 50.0**5,
                               rtol=1e-12)


def test_discrete_cost_of_rest_is_zero_and_keeps_trailing_axes():
    assert not discrete_cost(np.full((30, 2), 3.0), 0.1).any()
    rng = np.random.default_rng(3)
    samples = rng.normal(size=(20, 2, 4))
    got = discrete_cost(samples, 0.2)
    assert got.shape == (2, 4)
    np.testing.assert_allclose(got[1, 3], ref_cost(samples[:, 1, 3], 0.2), rtol=1e-12)


# ---------------------------------------------------------------------------
# differences (Eq. 19)


def poly_samples(coef, n, h):
    """Samples of the polynomial sum c_k t^k and its first three derivatives at t = k h."""
    p = np.polynomial.Polynomial(coef)
    t = np.arange(n + 1) * h
    return t, [p.deriv(k)(t) if k else p(t) for k in range(4)], p


@pytest.mark.parametrize("h", [0.5, 0.01])
def test_differences_exact_for_low_order_polynomials(h):
    n = 40
    quadratic = [1.0, -2.0, 0.7]
    cubic = [1.0, -2.0, 0.7, 0.3]
    quartic = [1.0, -2.0, 0.7, 0.3, -0.05]
    inner1 = slice(1, n)  # velocity, acceleration: one neighbour each side
    inner2 = slice(2, n - 1)  # jerk: two neighbours each side

    _, d, _ = poly_samples(quadratic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["velocity"][inner1, 0], d[1][inner1], rtol=1e-9, atol=1e-9)

    _, d, p = poly_samples(cubic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["acceleration"][inner1, 0], d[2][inner1], rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(got["jerk"][inner2, 0], d[3][inner2], rtol=1e-9, atol=1e-5)
    # the central first difference is off by h^2 p'''/6 for a cubic (and only that)
    np.testing.assert_allclose(got["velocity"][inner1, 0], d[1][inner1] + h**2 * d[3][inner1] / 6.0,
                               rtol=1e-9, atol=1e-9)

    _, d, p = poly_samples(quartic, n, h)
    got = metrics.differences(d[0][:, None], h)
    np.testing.assert_allclose(got["jerk"][inner2, 0], d[3][inner2], rtol=1e-8, atol=1e-5)
    assert set(got) == {"velocity", "acceleration", "jerk"}
    assert all(v.shape == (n + 1, 1) for v in got.values())


def test_differences_use_the_rest_extension_at_the_ends():
    h = 0.5
    samples = np.array([0.0, 1.0, 4.0, 9.0, 16.0, 25.0])[:, None]
    got = metrics.differences(samples, h)
    # theta(-1) = theta(-2) = theta(0), theta(N+1) = theta(N+2) = theta(N)
    assert got["velocity"][0, 0] == pytest.approx((1.0 - 0.0) / (2 * h))
    assert got["velocity"][-1, 0] == pytest.approx((25.0 - 16.0) / (2 * h))
    assert got["acceleration"][0, 0] == pytest.approx((1.0 - 0.0 + 0.0) / h**2)
    assert got["jerk"][0, 0] == pytest.approx((-0.0 + 0.0 - 2.0 * 1.0 + 4.0) / (2 * h**3))
    assert got["jerk"][1, 0] == pytest.approx((-0.0 + 0.0 - 2.0 * 4.0 + 9.0) / (2 * h**3))


# ---------------------------------------------------------------------------
# continuous cost


class SplineRep:
    """A scipy BSpline as the library's Continuous protocol."""

    def __init__(self, spline, breakpoints):
        self.spline = spline
        self.breakpoints = np.asarray(breakpoints, dtype=float)

    def __call__(self, t, nu=0):
        return self.spline(np.asarray(t, dtype=float), nu)


def test_continuous_cost_of_a_quintic_spline_matches_quadrature():
    table = load_knots(PUMA)
    zero = np.zeros(table.n_joints)
    ends = [(1, zero), (2, zero)]
    spline = make_interp_spline(table.times, table.values, k=5, bc_type=(ends, ends))
    got = continuous_cost(SplineRep(spline, table.times))
    assert got.shape == (6,)
    # composite Simpson on a fine grid, per knot interval (jerk^2 is smooth inside each)
    want = np.zeros(6)
    for a, b in zip(table.times[:-1], table.times[1:], strict=True):
        t = np.linspace(a, b, 4001)
        want += 0.5 * simpson(spline(t, 3) ** 2, x=t, axis=0)
    np.testing.assert_allclose(got, want, rtol=1e-9)
    # the discrete cost of the fine-grid exact solution approaches it from below-ish: same scale
    fine = load_knots(PUMA, sample_period=0.01)
    samples = exact.solve(Problem.from_knots(fine), defaults()).samples
    np.testing.assert_allclose(discrete_cost(samples, 0.01), got, rtol=0.05)


def test_continuous_cost_of_a_cubic_is_analytic():
    # theta = t^3 on [0, 2]: jerk 6, cost 1/2 * 36 * 2 = 36; split at an interior breakpoint
    class Cubic:
        breakpoints = np.array([0.0, 0.7, 2.0])

        def __call__(self, t, nu=0):
            t = np.asarray(t, dtype=float)
            col = {0: t**3, 1: 3 * t**2, 2: 6 * t, 3: np.full_like(t, 6.0)}[nu]
            return np.stack([col, 2.0 * col], axis=-1)

    np.testing.assert_allclose(continuous_cost(Cubic()), [36.0, 144.0], rtol=1e-13)


# ---------------------------------------------------------------------------
# knot errors and the score


def test_knot_errors_rms_and_max():
    index = [0, 10, 20, 30, 40]
    values = np.array([[0.0, 5.0], [10.0, -5.0], [20.0, 5.0], [10.0, -5.0], [0.0, 5.0]])
    p = make_problem(index, values, h=0.05)
    samples = exact.solve(p, defaults()).samples.copy()
    offsets = np.array([[0.0, 0.0], [0.3, -1.2], [-0.4, 0.0], [0.1, 0.5], [0.0, 0.0]])
    samples[index] += offsets
    s = metrics.score_samples(p, samples)
    np.testing.assert_allclose(s.knot_errors, offsets, atol=1e-12)
    np.testing.assert_allclose(s.knot_error_rms, np.sqrt(np.mean(offsets**2, axis=0)), rtol=1e-12)
    np.testing.assert_allclose(s.knot_error_max, [0.4, 1.2], rtol=1e-12)
    np.testing.assert_allclose(s.cost, ref_cost(samples, 0.05), rtol=1e-12)
    assert s.cost_continuous is None and s.derivatives_from == "differences"
    np.testing.assert_array_equal(s.position_min, samples.min(axis=0))
    np.testing.assert_array_equal(s.position_max, samples.max(axis=0))


def test_score_of_the_exact_solution():
    table = load_knots(PUMA)
    p = Problem.from_knots(table)
    samples = exact.solve(p, defaults()).samples
    s = metrics.score_samples(p, samples)
    assert not s.knot_errors.any() and not s.knot_error_max.any() and not s.knot_error_rms.any()
    # theta_0 = theta_1 = theta_2 and the rest extension: every end derivative is zero
    for name in ("velocity", "acceleration", "jerk"):
        assert s.endpoint[name].shape == (2, 6)
        assert not s.endpoint[name].any(), name
    d = metrics.differences(samples, p.h)
    for name in ("velocity", "acceleration", "jerk"):
        np.testing.assert_array_equal(s.peak[name], np.abs(d[name]).max(axis=0))
        where = np.abs(d[name]).argmax(axis=0)
        np.testing.assert_array_equal(s.peak_time[name], where * p.h)
    from minjerk_cli.output.report import joint_entries

    entries = joint_entries(s, table.joints)
    assert [e["name"] for e in entries] == list(table.joints)
    assert entries[0]["cost"] == pytest.approx(float(ref_cost(samples[:, 0], p.h)), rel=1e-12)


# ---------------------------------------------------------------------------
# the tiled sweep against whole-array references


def whole_array_differences(samples):
    """Eq. (19) at every sample from the rest-extended cascade of first differences, in one piece."""
    ext = np.concatenate([samples[:1], samples[:1], samples, samples[-1:], samples[-1:]])
    n1 = samples.shape[0]
    e1 = np.diff(ext, axis=0)
    e2 = np.diff(e1, axis=0)
    d3 = np.diff(e2, axis=0)
    return {"velocity": e1[1:n1 + 1] + e1[2:n1 + 2], "acceleration": e2[1:n1 + 1], "jerk": d3[:n1] + d3[1:n1 + 1]}


def first_peak(values):
    """Largest |value| per column and the first row of the signed extreme holding it (the maximum on a tie)."""
    hi, lo = values.max(axis=0), values.min(axis=0)
    neg = -lo > hi
    return np.where(neg, -lo, hi), np.where(neg, values.argmin(axis=0), values.argmax(axis=0))


def sweep_case(n1, k, seed, quantum):
    """Smooth samples with a zig-zag, rounded to ``quantum`` (coarse: many exact ties)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n1)[:, None]
    s = 40.0 * np.sin(2 * np.pi * (1 + np.arange(k)) * t + rng.uniform(0, 6, k)) + rng.uniform(-1e-6, 1e-6, (n1, k))
    return np.round(s / quantum) * quantum


#: The long grids take most of a second each: the quick loop (-m "not slow") leaves them out.
LONG = pytest.mark.slow


@pytest.mark.parametrize("n1, k, quantum, rest", [
    (71, 6, 1e-9, True), (6, 1, 1e-9, True), (7, 3, 1e-9, False),
    pytest.param(40_003, 6, 1e-9, True, marks=LONG), pytest.param(40_003, 6, 0.5, True, marks=LONG),
    pytest.param(40_003, 6, 1e-9, False, marks=LONG),
    (20_001, 1, 1e-9, True), (9_001, 7, 0.25, True), pytest.param(30_001, 5, 1e-12, False, marks=LONG),
    (300, 700, 1e-9, True), (1_001, 900, 2.0, True),  # column blocks: more joints than a tile spans
    # the shortest grid moving at its ends has no sixth differences, whatever the tiling
    (6, 73, 1e-9, False), (6, 513, 1e-9, False), (6, 6, 1e-9, False), (7, 1, 1e-9, False),
])
def test_the_tiled_sweep_equals_whole_array_figures(n1, k, quantum, rest):
    h = 0.001
    samples = sweep_case(n1, k, n1 + k, quantum)
    ref = whole_array_differences(samples)
    got = metrics.differences(samples, h)
    scale = {"velocity": 1 / (2 * h), "acceleration": 1 / h**2, "jerk": 1 / (2 * h**3)}
    for name, d in ref.items():
        np.testing.assert_array_equal(got[name], d * scale[name], err_msg=name)
    table = make_problem([0, n1 - 1], samples[[0, -1]], h=h)
    if not rest:
        table = Problem.from_knots(dataclasses.replace(table.knots, start={"velocity": [1.0] * k}))
    assert table.knots.at_rest is rest
    s = metrics.score_samples(table, samples)
    for name in ref:
        peak, row = first_peak(got[name])
        np.testing.assert_array_equal(s.peak[name], peak, err_msg=name)
        np.testing.assert_array_equal(s.peak_time[name], table.times[row], err_msg=name)
        np.testing.assert_array_equal(s.endpoint[name], got[name][[0, -1]], err_msg=name)
    np.testing.assert_array_equal(s.position_max, samples.max(axis=0))
    np.testing.assert_array_equal(s.position_min, samples.min(axis=0))
    ext = np.concatenate([samples[:1]] * 3 + [samples] + [samples[-1:]] * 3) if rest else samples
    d3 = np.diff(ext, n=3, axis=0)
    d6 = np.diff(ext, n=6, axis=0)
    np.testing.assert_allclose(s.cost_controller, 0.5 * np.sum(d3**2, axis=0) / h**5, rtol=1e-12)
    np.testing.assert_array_equal(s.peak_jerk_controller, np.abs(d3).max(axis=0) * (1.0 / h**3))
    np.testing.assert_array_equal(s.zigzag_max, np.abs(d6).max(axis=0, initial=0.0) / 64.0)
    np.testing.assert_allclose(s.cost, ref_cost(samples, h), rtol=1e-10, atol=1e-300)
    # the given-derivatives path (a continuous form's, or these) finds the same peaks
    given = metrics.score_samples(table, samples, derivatives=got)
    for name in ref:
        np.testing.assert_array_equal(given.peak[name], s.peak[name])
        np.testing.assert_array_equal(given.peak_time[name], s.peak_time[name])


def test_differences_are_the_exact_differences_of_the_stored_samples():
    """At 1 kHz the cascade loses nothing: the acceleration is the exact second difference, scaled once."""
    from fractions import Fraction

    h = 0.001
    t = np.arange(2001) * h
    samples = (90.0 + 30.0 * np.sin(3.0 * t) + 1e-3 * t**5)[:, None]
    got = metrics.differences(samples, h)
    exact_e2 = [Fraction(samples[i + 1, 0]) - 2 * Fraction(samples[i, 0]) + Fraction(samples[i - 1, 0])
                for i in range(1, 2000)]
    want = np.array([float(x) for x in exact_e2]) * (1 / h**2)
    np.testing.assert_array_equal(got["acceleration"][1:-1, 0], want)
    # the three-point stencil of the same doubles, (x+ + x-) - 2x, rounds twice and is off by up to 1e-8
    stencil = ((samples[2:] + samples[:-2]) - 2.0 * samples[1:-1])[:, 0] / h**2
    assert np.abs(stencil - want).max() > 100 * np.abs(got["acceleration"][1:-1, 0] - want).max()


def test_sweep_work_arrays_start_on_cache_lines():
    for shape in [(7,), (5, 3), (1000, 6)]:
        for _ in range(5):
            a = sweep._aligned_empty(shape, np.float64)
            assert a.shape == shape and a.flags.c_contiguous and a.ctypes.data % sweep.ALIGN == 0
    for count, width in [(1, 6), (5381, 6), (3, 1), (17, 5), (256, 700)]:
        rows = sweep._aligned_count(count, width, 8)
        assert rows >= count and rows * width * 8 % sweep.ALIGN == 0
        assert rows - count < sweep.ALIGN


def test_score_needs_no_grid_of_times_and_derivatives_wait_until_asked():
    k = mj.Knots(times=[0, 1, 2], values=[[0.0, 1.0], [3.0, -2.0], [1.0, 0.5]], sample_period=0.001)
    p = Problem.from_knots(k)
    s = metrics.score_samples(p, exact.solve(p, defaults()).samples)
    assert "times" not in p.__dict__  # the peaks' few times were computed alone
    np.testing.assert_array_equal(p.time_at(np.arange(p.n + 1)), p.times)
    assert p.time_at(-1) == p.times[-1] == 2.0
    for name in s.peak_time:
        assert np.isin(s.peak_time[name], p.times).all()
    traj = mj.plan(k, method="exact")
    assert traj.known_derivatives is None
    d = traj.derivatives
    assert d is traj.derivatives  # computed once
    for name in d:
        np.testing.assert_array_equal(np.abs(d[name]).max(axis=0), traj.score.peak[name])


def test_integer_samples_are_scored_as_floats():
    ints = (np.arange(40)[:, None] ** 2 * np.array([1, -3])).astype(np.int64)
    got = metrics.differences(ints, 1.0)
    want = metrics.differences(ints.astype(float), 1.0)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name])
    p = make_problem([0, 39], ints[[0, -1]].astype(float), h=1.0)
    a, b = metrics.score_samples(p, ints), metrics.score_samples(p, ints.astype(float))
    np.testing.assert_array_equal(a.peak["acceleration"], b.peak["acceleration"])
    np.testing.assert_array_equal(a.zigzag_max, b.zigzag_max)


def test_clean_times_rounds_like_np_round_for_every_kind_of_input():
    from minjerk_cli.model.problem import clean_times

    rng = np.random.default_rng(7)
    for x in (rng.uniform(0, 1000, 1000), np.arange(10**5) * 0.001, np.array(0.123456789012345),
              np.arange(5, dtype=np.float32) * np.float32(0.1), np.array([]), rng.uniform(0, 1e-30, 10)):
        top = float(np.max(np.abs(x))) if x.size else 0.0
        digits = max(0, 12 - (int(np.floor(np.log10(top))) + 1 if top > 0 else 0))
        np.testing.assert_array_equal(clean_times(x), np.round(x, digits))


def test_time_at_refuses_what_an_index_would():
    import minjerk_cli as mj

    p = Problem.from_knots(mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01))
    assert p.time_at(-101) == 0.0 and p.time_at(100) == 1.0
    with pytest.raises(IndexError, match="outside -101..100"):
        p.time_at(101)
    with pytest.raises(IndexError, match="outside"):
        p.time_at(np.array([3, -102]))
    for built in (False, True):  # the same answers before and after the grid of times exists
        if built:
            assert p.times.size == 101
        assert p.time_at([]).shape == (0,) and p.time_at(np.array([], dtype=np.int64)).shape == (0,)
        for bad in (np.array([True, False]), 1.5, np.array([2.0])):
            with pytest.raises(IndexError, match="integers"):
                p.time_at(bad)
        with pytest.raises(IndexError, match="outside"):
            p.time_at(101)


def test_writing_makes_the_derivatives_only_for_the_files_that_hold_them(tmp_path):
    import minjerk_cli as mj

    k = mj.Knots(times=[0, 1, 2], values=[[0.0, 1.0], [3.0, -2.0], [1.0, 0.5]], sample_period=0.001)
    traj = mj.plan(k, method="exact")
    mj.write(traj, tmp_path / "a", plots=False)
    assert traj.known_derivatives is None
    assert (tmp_path / "a" / "trajectory.csv").read_text().splitlines()[0] == "time,j1,j2"
    # a refused ROS export fails before any derivative is made
    with pytest.raises(mj.InputError, match="units"):
        mj.write(traj, tmp_path / "r", plots=False, ros=True)
    assert traj.known_derivatives is None and not (tmp_path / "r").exists()
    mj.write(traj, tmp_path / "b", plots=False, derivatives=True)
    assert traj.known_derivatives is not None
    assert "j1_velocity" in (tmp_path / "b" / "trajectory.csv").read_text().splitlines()[0]


SCORE_FIGURES = ("cost", "cost_controller", "peak_jerk_controller", "zigzag_max", "position_min", "position_max")


@pytest.mark.parametrize("n1, k, rest, threads", [
    (40_003, 6, True, 2), (20_001, 1, False, 3), (1_001, 900, True, 2), (300, 700, False, 3), (9_001, 7, True, 4),
])
def test_threads_give_the_figures_of_one_thread_bit_for_bit(monkeypatch, n1, k, rest, threads):
    """The sweep split over threads: each tile writes its own partial results, so nothing moves by rounding."""
    h = 0.001
    samples = sweep_case(n1, k, 11 + k, 1e-9)
    table = make_problem([0, n1 - 1], samples[[0, -1]], h=h)
    if not rest:
        table = Problem.from_knots(dataclasses.replace(table.knots, start={"velocity": [1.0] * k}))
    monkeypatch.setattr(sweep, "TILE_ELEMENTS", 1 << 12)  # many tiles, and column blocks at 700 and 900 joints
    monkeypatch.setattr(sweep, "TILES_PER_THREAD", 1)
    monkeypatch.setattr(sweep, "SWEEP_THREADS", 1)
    one, one_d = metrics.score_samples(table, samples), metrics.differences(samples, h)
    monkeypatch.setattr(sweep, "SWEEP_THREADS", threads)
    monkeypatch.setattr(sweep, "usable_cpus", lambda: threads)
    assert sweep._threads(threads) == threads
    many, many_d = metrics.score_samples(table, samples), metrics.differences(samples, h)
    for name in SCORE_FIGURES:
        np.testing.assert_array_equal(getattr(many, name), getattr(one, name), err_msg=name)
    for name in one.peak:
        np.testing.assert_array_equal(many.peak[name], one.peak[name], err_msg=name)
        np.testing.assert_array_equal(many.peak_time[name], one.peak_time[name], err_msg=name)
        np.testing.assert_array_equal(many_d[name], one_d[name], err_msg=name)


def test_threaded_sweep_keeps_the_callers_error_state(monkeypatch):
    """Overflow in a worker thread is as silent as in the caller's (numpy's error state is per thread)."""
    import warnings

    monkeypatch.setattr(sweep, "TILE_ELEMENTS", 1 << 12)
    monkeypatch.setattr(sweep, "TILES_PER_THREAD", 1)
    monkeypatch.setattr(sweep, "usable_cpus", lambda: 2)
    samples = sweep_case(20_001, 6, 3, 1e-9) * 1e200  # third differences overflow when squared
    samples[[0, -1]] = 0.0  # on the knots: finite knot errors
    table = make_problem([0, 20_000], np.zeros((2, 6)), h=0.001)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = metrics.score_samples(table, samples)
    assert np.isinf(s.cost_controller).all()
    with pytest.warns(RuntimeWarning, match="overflow"), np.errstate(over="warn"):
        sweep.Scan(samples, 0.001)


def test_threaded_sweep_calls_the_callers_error_callback(monkeypatch):
    monkeypatch.setattr(sweep, "TILE_ELEMENTS", 1 << 12)
    monkeypatch.setattr(sweep, "TILES_PER_THREAD", 1)
    monkeypatch.setattr(sweep, "usable_cpus", lambda: 2)
    samples = sweep_case(20_001, 6, 3, 1e-9) * 1e200
    seen = []
    with np.errstate(over="call", call=lambda kind, flag: seen.append(kind)):
        sweep.Scan(samples, 0.001)
    assert seen and set(seen) == {"overflow"}


@pytest.mark.parametrize("dtype", [np.uint8, np.int64, np.bool_])
def test_integer_samples_are_scored_as_the_numbers_they_are(dtype):
    samples = (np.arange(40)[:, None] % 2 == 0).astype(dtype) if dtype is np.bool_ else \
        np.arange(40, dtype=dtype)[:, None] * np.array([1, 2], dtype=dtype)
    got = metrics.differences(samples, 1.0)
    want = metrics.differences(samples.astype(float), 1.0)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)
