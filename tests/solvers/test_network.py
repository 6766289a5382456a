"""The Platt-Barr network solver (Simon 1993, Eq. 24) against independent computations.

The reference network here is built from the definition of the problem
(Eq. 20: the stencil, the rest extension, the L + 2 constraints), never from
the library's matrices:

    f(theta) = sum_i S_i^2 over the free samples theta_1..theta_{N-1}
    (theta_0 = phi_1 and theta_N = phi_L held fixed),

    dtheta/dt  = -df/dtheta - G^T (lambda + c o g)      (= -2 A theta - b - ...)
    dlambda/dt = c o g,          g = theta[constraint samples] - their values,

and it is integrated with a plain classical RK4 loop written below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PUMA, ROOT, make_problem, ref_cost, ref_kkt, ref_stencil_matrix, run_minjerk

import minjerk_cli as mj
from minjerk_cli.api import plan as api_plan
from minjerk_cli.core.network_rk4 import RK4_REAL_LIMIT
from minjerk_cli.core.network_system import stencil_bound
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io.config import load_config
from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, discrete_cost
from minjerk_cli.solvers import exact
from minjerk_cli.solvers import network as nw

SIMON = ROOT / "configs" / "simon1993.yaml"

#: a small table with unequal knot spacing (fixed samples 0,1,2,7,20,26,43,44,45)
SMALL_INDEX = [0, 7, 20, 26, 45]
SMALL_VALUES = np.array([[0.0, 10.0, -20.0], [45.0, 35.0, -60.0], [60.0, 20.0, -10.0],
                         [30.0, 5.0, 15.0], [-10.0, 0.0, 0.0]])

#: step counts checked for the propagators
KS = (1, 7, 64, 1000, 5000)


# ---------------------------------------------------------------------------
# the reference network, from the definition


class RefNetwork:
    """Eq. (24) for one knot table, assembled from Eq. (20) (all joints as columns)."""

    def __init__(self, knot_index, values, weights=1.0):
        knots = [int(k) for k in knot_index]
        n = knots[-1]
        values = np.asarray(values, dtype=float)
        self.n = n
        self.n_theta = n - 1
        self.d = ref_stencil_matrix(n)  # S_1..S_{N-1} over theta_0..theta_N
        self.first = values[0]
        self.last = values[-1]
        # constraint samples of Eq. (20): theta_1 = theta_2 = phi_1, interior knots, theta_{N-2} = theta_{N-1} = phi_L
        self.index = np.array([1, 2, *knots[1:-1], n - 2, n - 1])
        self.target = np.vstack([values[:1], values[:1], values[1:-1], values[-1:], values[-1:]])
        c = np.asarray(weights, dtype=float)
        self.c = np.full(self.index.size, float(c)) if c.ndim == 0 else c.copy()
        self.size = self.n_theta + self.index.size

    def parts(self, y: np.ndarray, homogeneous: bool = False):
        """dtheta/dt, g and dlambda/dt at states y (size, J); ``homogeneous`` drops the knot values."""
        theta, lam = y[: self.n_theta], y[self.n_theta:]
        first, last, target = self.first, self.last, self.target
        if homogeneous:
            first, last, target = (np.zeros((1, y.shape[1])),) * 2 + (np.zeros((self.index.size, y.shape[1])),)
        full = np.vstack([np.broadcast_to(first, (1, y.shape[1])), theta, np.broadcast_to(last, (1, y.shape[1]))])
        s = self.d @ full
        grad = 2.0 * self.d[:, 1: self.n].T @ s  # d/dtheta of sum S_i^2 (the ends are constants)
        g = theta[self.index - 1] - target
        dtheta = -grad
        dtheta[self.index - 1] -= lam + self.c[:, None] * g
        return dtheta, g, self.c[:, None] * g

    def derivative(self, y: np.ndarray, homogeneous: bool = False) -> np.ndarray:
        dtheta, _, dlam = self.parts(y, homogeneous)
        return np.vstack([dtheta, dlam])

    def energy(self, y: np.ndarray) -> np.ndarray:
        """Eq. (6): 1/2 sum dtheta^2 + 1/2 sum c g^2, per column."""
        dtheta, g, _ = self.parts(y)
        return 0.5 * np.sum(dtheta**2, axis=0) + 0.5 * np.sum(self.c[:, None] * g**2, axis=0)

    def jacobian(self) -> np.ndarray:
        """The dense matrix of the (affine) system: its linear part applied to every unit vector."""
        return self.derivative(np.eye(self.size), homogeneous=True)

    def rk4(self, y0: np.ndarray, step: float, steps: int, record=(), energy: bool = False):
        """Plain classical RK4, one step at a time; states at the ``record`` step counts."""
        f = self.derivative
        y = np.array(y0, dtype=float)
        out = {}
        energies = [self.energy(y)] if energy else None
        for k in range(1, steps + 1):
            k1 = f(y)
            k2 = f(y + 0.5 * step * k1)
            k3 = f(y + 0.5 * step * k2)
            k4 = f(y + step * k3)
            y = y + step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if k in record:
                out[k] = y.copy()
            if energy:
                energies.append(self.energy(y))
        return out, (np.array(energies) if energy else None)


def rk4_reference(net, y0: np.ndarray, forcing: np.ndarray, step: float, steps: int) -> np.ndarray:
    """Step-by-step classical RK4 on the library's system ``net.derivative`` (the propagators must reproduce it)."""
    y = np.array(y0, dtype=float)
    for _ in range(steps):
        k1 = net.derivative(y, forcing)
        k2 = net.derivative(y + 0.5 * step * k1, forcing)
        k3 = net.derivative(y + 0.5 * step * k2, forcing)
        k4 = net.derivative(y + step * k3, forcing)
        y = y + step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to the largest entry of the reference."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def random_state(net: RefNetwork, joints: int, seed: int, scale: float = 50.0) -> np.ndarray:
    """A state that excites every mode (theta and lambda), in the knot units."""
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, scale, size=(net.size, joints))


def simon(*sets: str) -> dict:
    return load_config(SIMON, list(sets))


@pytest.fixture(scope="module")
def puma() -> Problem:
    return Problem.from_knots(load_knots(PUMA))


@pytest.fixture(scope="module")
def small() -> Problem:
    return make_problem(SMALL_INDEX, SMALL_VALUES, h=0.1)


def ref_for(problem: Problem, weights=1.0) -> RefNetwork:
    return RefNetwork(problem.knot_index, problem.values, weights)


@pytest.fixture(scope="module")
def puma_exact(puma) -> np.ndarray:
    return exact.solve(puma, simon()).samples


@pytest.fixture(scope="module")
def small_exact(small) -> np.ndarray:
    samples = exact.solve(small, simon()).samples
    # the exact solver itself against a dense KKT solve of the definition
    np.testing.assert_allclose(samples, ref_kkt(SMALL_INDEX, SMALL_VALUES), rtol=0, atol=1e-9)
    return samples


@pytest.fixture(scope="module")
def puma_result(puma):
    return nw.solve(puma, simon())


def stable_limit(problem: Problem, weights=1.0) -> float:
    """The largest stable RK4 step, from a dense eigen-decomposition of the reference system."""
    ev = np.linalg.eigvals(ref_for(problem, weights).jacobian())
    return RK4_REAL_LIMIT / float(-ev.real.min())


# ---------------------------------------------------------------------------
# 1. the propagators equal step-by-step RK4


@pytest.mark.parametrize("which", ["puma", "small"])
def test_network_system_is_eq24(which, puma, small):
    """build_network's J y + f is the definition's right-hand side (scalar and per-constraint c)."""
    problem = puma if which == "puma" else small
    m = problem.n_knots + 2
    for weights in (1.0, 0.3, list(np.linspace(0.5, 3.0, m))):
        ref = ref_for(problem, weights)
        net = nw.build_network(problem, weights)
        assert net.size == ref.size == problem.n - 1 + m
        y = random_state(ref, problem.n_joints, seed=1)
        want = ref.derivative(y)
        np.testing.assert_allclose(net.derivative(y, net.forcing), want, rtol=0, atol=1e-11 * np.abs(want).max())
        np.testing.assert_allclose(net.jac.toarray(), ref.jacobian(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(net.energy(*net.residuals(y, net.forcing)), ref.energy(y), rtol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["puma", "small"])
@pytest.mark.parametrize("step_kind", ["paper", "near_limit"])
def test_rk4_propagators_equal_plain_rk4(which, step_kind, puma, small):
    problem = puma if which == "puma" else small
    ref = ref_for(problem)
    net = nw.build_network(problem, 1.0)
    step = 0.005 if step_kind == "paper" else 0.9 * stable_limit(problem)
    y0 = random_state(ref, problem.n_joints, seed=2)
    plain, _ = ref.rk4(y0, step, max(KS), record=KS)

    def check(got, k, what):
        want = plain[k]
        assert rel(got, want) <= 1e-9, f"{what}: k={k}: state off by {rel(got, want):.3g}"
        # the motion itself, not only the state, must agree
        moved = np.max(np.abs(want - y0))
        assert np.max(np.abs(got - want)) <= 1e-9 * moved, f"{what}: k={k}: displacement off"

    # the powered dense map, from y0 for each k
    powered = nw.RK4Powers(net, step).bind(net.forcing)
    for k in KS:
        check(powered.advance(y0, k), k, "powered")
    # ... and chained (the run's own use: many advances in a row on one binding)
    chained = nw.RK4Powers(net, step).bind(net.forcing)
    y, done = y0, 0
    for k in KS:
        y = chained.advance(y, k - done)
        done = k
        check(y, k, "powered, chained")
    # the sparse stepper
    stepper = nw.RK4Stepper(net, step).bind(net.forcing)
    y, done = y0, 0
    for k in KS:
        y = stepper.advance(y, k - done)
        done = k
        check(y, k, "sparse stepper")
    # a plain loop on the library's own J y + f (no propagator code shared)
    for k in KS[:4]:
        check(rk4_reference(net, y0, net.forcing, step, k), k, "rk4_reference")


def test_rk4_one_step_matrix_is_the_rk4_polynomial(small):
    """R = I + hJ + (hJ)^2/2 + (hJ)^3/6 + (hJ)^4/24 and Q = h (I + hJ/2 + (hJ)^2/6 + (hJ)^3/24)."""
    ref = ref_for(small)
    net = nw.build_network(small, 1.0)
    step = 0.03
    hj = step * ref.jacobian()
    eye = np.eye(ref.size)
    r = eye.copy()
    term = eye.copy()
    for p in range(1, 5):
        term = term @ hj / p
        r = r + term
    powers = nw.RK4Powers(net, step)
    np.testing.assert_allclose(powers.powers[0], r, rtol=0, atol=1e-13)
    np.testing.assert_allclose(powers.power(5), np.linalg.matrix_power(r, 32), rtol=0, atol=1e-11)
    q = step * (eye + hj / 2 + hj @ hj / 6 + hj @ hj @ hj / 24)
    np.testing.assert_allclose(powers.one_step, q, rtol=0, atol=1e-14)


# ---------------------------------------------------------------------------
# 2. the Lyapunov energy of Eq. (6)


@pytest.mark.slow
@pytest.mark.parametrize("start", ["trig", "random"])
@pytest.mark.parametrize("step_kind", ["paper", "near_limit"])
def test_energy_never_increases_along_plain_rk4(start, step_kind, puma):
    ref = ref_for(puma)
    step = 0.005 if step_kind == "paper" else 0.95 * stable_limit(puma)
    if start == "trig":
        theta0, _ = nw.initial_theta(puma, "trig")
        y0 = np.vstack([theta0, np.zeros((ref.size - ref.n_theta, puma.n_joints))])
    else:
        y0 = random_state(ref, puma.n_joints, seed=3)
    _, energy = ref.rk4(y0, step, 3000, energy=True)  # (steps + 1, J)
    assert np.isfinite(energy).all()
    assert (energy[-1] < energy[0]).all()
    rise = energy[1:] - energy[:-1] * (1.0 + 1e-12)
    floor = 1e-25 * energy[0]
    assert (rise <= floor).all(), f"energy rose by {np.max(rise / energy[:-1]):.3g} (relative) in one step"


def test_solver_energy_trace_is_nonincreasing(puma_result, puma):
    t = puma_result.traces["energy_time"]
    e = puma_result.traces["energy"]
    assert e.shape == (t.size, puma.n_joints)
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(puma_result.info["network_time"])
    # the first record is Eq. (6) at the paper's initial state (trig theta, lambda = 0)
    ref = ref_for(puma)
    theta0, _ = nw.initial_theta(puma, "trig")
    y0 = np.vstack([theta0, np.zeros((ref.size - ref.n_theta, puma.n_joints))])
    np.testing.assert_allclose(e[0], ref.energy(y0), rtol=1e-10)
    # the early records are Eq. (6) at the plain-RK4 states of those times
    step = puma_result.info["step"]
    ks = np.rint(t / step).astype(int)
    np.testing.assert_allclose(ks * step, t, rtol=1e-12)
    early = [int(k) for k in ks if 0 < k <= 1000]
    assert len(early) >= 10
    states, _ = ref.rk4(y0, step, max(early), record=set(early))
    for i, k in enumerate(ks):
        if k in states:
            np.testing.assert_allclose(e[i], ref.energy(states[k]), rtol=1e-9, err_msg=f"record at step {k}")
    assert np.isfinite(e).all() and (e >= 0).all()
    # non-increasing, up to rounding: E is a sum of squares of J y + f, which loses ~eps (|J| |y| + |f|)
    net = nw.build_network(puma, 1.0)
    scale = nw.largest_eigenvalue(net)[0] * np.abs(y0).max() + np.abs(net.forcing).max()
    floor = net.size * (4 * np.finfo(float).eps * scale) ** 2
    rise = e[1:] - e[:-1] * (1.0 + 1e-12)
    assert (rise <= floor).all(), f"the energy trace rose by up to {rise.max():.3g}"
    assert (e[-1] < 1e-12 * e[0]).all()


# ---------------------------------------------------------------------------
# 3. stability: the largest eigenvalue and the refused step


def test_rk4_real_limit_constant():
    """|p(z)| = 1 on the negative real axis, p(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    # p(z) = -1 has no real root (p > 0 on the real line) ...
    roots = np.roots([1 / 24, 1 / 6, 1 / 2, 1, 2])
    assert not np.any(np.abs(roots.imag) < 1e-12)
    # ... so the boundary is p(z) = +1: z = 0 and one negative root
    roots = np.roots([1 / 24, 1 / 6, 1 / 2, 1, 0])
    real = sorted(r.real for r in roots if abs(r.imag) < 1e-12)
    assert len(real) == 2 and real[1] == pytest.approx(0.0, abs=1e-12)
    assert real[0] == pytest.approx(-RK4_REAL_LIMIT, rel=1e-14)


@pytest.mark.parametrize("which", ["puma", "small"])
def test_largest_eigenvalue_matches_dense_eigvals(which, puma, small):
    problem = puma if which == "puma" else small
    net = nw.build_network(problem, 1.0)
    ev = np.linalg.eigvals(ref_for(problem).jacobian())
    assert ev.real.max() < 0  # a stable system
    fastest = float(-ev.real.min())
    rate = nw.largest_eigenvalue(net)[0]
    assert rate == pytest.approx(fastest, rel=1e-3)
    assert rate == pytest.approx(float(np.abs(ev).max()), rel=1e-3)
    assert nw.rk4_stability_limit(rate) == pytest.approx(RK4_REAL_LIMIT / fastest, rel=1e-3)


def test_max_stable_step_separates_stable_from_unstable(puma, puma_result):
    info = puma_result.info["stability"]
    limit = info["max_stable_step"]
    assert limit == pytest.approx(RK4_REAL_LIMIT / info["largest_eigenvalue"], rel=1e-12)
    hj_base = ref_for(puma).jacobian()
    eye = np.eye(hj_base.shape[0])

    def spectral_radius(step):
        hj = step * hj_base
        r = eye + hj @ (eye + hj @ (eye / 2 + hj @ (eye / 6 + hj / 24)))
        return float(np.abs(np.linalg.eigvals(r)).max())

    assert spectral_radius(0.999 * limit) < 1.0
    assert spectral_radius(1.01 * limit) > 1.0


def test_unstable_step_refused_before_integration(puma, puma_result, monkeypatch):
    limit = puma_result.info["stability"]["max_stable_step"]

    def no_integration(*args, **kwargs):
        raise AssertionError("integration started for a refused step")

    monkeypatch.setattr(nw, "run_rk4", no_integration)
    monkeypatch.setattr(nw, "RK4Powers", no_integration)
    monkeypatch.setattr(nw, "RK4Stepper", no_integration)
    for step in (1.01 * limit, 1.0):
        with pytest.raises(InputError, match=r"largest stable step") as caught:
            nw.solve(puma, simon(f"network.step={step!r}"))
        assert f"{limit:.6g}" in str(caught.value)
    # the stiff integrator has no step limit: the check does not apply to it
    monkeypatch.setattr(nw, "run_stiff", no_integration)
    with pytest.raises(AssertionError, match="integration started"):
        nw.solve(puma, simon("network.integrator=stiff", "network.step=1"))


def test_integration_seams_are_the_ones_solve_uses(puma, monkeypatch):
    """The names replaced above are live: with a stable step, solve reaches each of them."""

    def no_integration(*args, **kwargs):
        raise AssertionError("integration started")

    for name, sets in (("RK4Powers", ()), ("RK4Stepper", ("network.dense_limit=1",)), ("run_rk4", ()),
                       ("run_stiff", ("network.integrator=stiff",))):
        with monkeypatch.context() as patched:
            patched.setattr(nw, name, no_integration)
            with pytest.raises(AssertionError, match="integration started"):
                nw.solve(puma, simon("network.max_time=1", "annealing.enabled=false", *sets))


def test_unstable_step_just_below_limit_is_accepted(puma, puma_result):
    limit = puma_result.info["stability"]["max_stable_step"]
    result = nw.solve(puma, simon(f"network.step={0.999 * limit!r}", "network.max_time=2",
                                  "annealing.enabled=false"))
    assert result.info["step"] == pytest.approx(0.999 * limit)
    assert np.isfinite(result.samples).all()


@pytest.mark.slow
def test_cli_refuses_unstable_step(tmp_path):
    out = tmp_path / "out"
    run = run_minjerk(["plan", PUMA, "--solver", "network", "--set", "network.step=1", "--out", out, "--quiet"],
                      tmp_path)
    assert run.returncode == 2, run.stderr
    assert "largest stable step" in run.stderr
    assert not out.exists()


# ---------------------------------------------------------------------------
# 4. the paper's PUMA run reaches the exact optimum


def test_puma_reaches_exact_solution(puma, puma_result, puma_exact):
    info = puma_result.info
    samples = puma_result.samples
    assert samples.shape == (puma.n + 1, 6) and np.isfinite(samples).all()
    assert info["converged"] is True
    assert "reason" not in info
    cost = ref_cost(samples, puma.h)
    best = ref_cost(puma_exact, puma.h)
    np.testing.assert_allclose(cost, best, rtol=1e-6)
    np.testing.assert_allclose(discrete_cost(samples, puma.h), best, rtol=1e-6)
    np.testing.assert_allclose(samples, puma_exact, rtol=0, atol=1e-5)
    # the constraints hold (the hard ends exactly)
    np.testing.assert_array_equal(samples[[0, -1]], puma.values[[0, -1]])
    assert np.abs(samples[puma.knot_index] - puma.values).max() < 1e-6


def test_puma_restart_report(puma, puma_result):
    info = puma_result.info
    runs = info["restarts"]
    assert len(runs) == 11
    assert [r["index"] for r in runs] == list(range(11))
    assert runs[0]["kind"] == "initial" and all(r["kind"] == "restart" for r in runs[1:])
    samples_by_run = {}
    for r in runs:
        for key in ("cost", "knot_error_rms", "knot_error_max", "constraint_error_max", "converged"):
            assert len(r[key]) == 6, key
        assert all(math.isfinite(v) and v > 0 for v in r["cost"])
        assert all(0 <= v < 1e-6 for v in r["knot_error_max"])
        assert all(0 <= a <= b for a, b in zip(r["knot_error_rms"], r["knot_error_max"], strict=True))
        assert all(r["converged"])
        samples_by_run[r["index"]] = r
    for r in runs[1:]:
        assert len(r["perturbation_rms"]) == 6
        assert all(0 <= v <= 10.0 for v in r["perturbation_rms"])
    best = info["best_restart"]
    assert list(best) == list(puma.knots.joints)
    cost = ref_cost(puma_result.samples, puma.h)
    kerr = np.abs(puma_result.samples[puma.knot_index] - puma.values)
    for j, name in enumerate(puma.knots.joints):
        b = best[name]
        assert isinstance(b, int) and 0 <= b <= 10
        run = samples_by_run[b]
        assert run["cost"][j] == pytest.approx(cost[j], rel=1e-12)
        assert run["knot_error_max"][j] == pytest.approx(kerr[:, j].max(), rel=1e-9, abs=1e-15)
        # the chosen run is the cheapest one that meets the tolerance
        feasible = [r["cost"][j] for r in runs if r["constraint_error_max"][j] <= info["tolerance"]]
        assert run["cost"][j] == min(feasible)
    spread = info["restart_cost_spread"]
    for j in range(6):
        costs = [r["cost"][j] for r in runs]
        assert spread[j] == pytest.approx(max(costs) - min(costs), rel=1e-9, abs=1e-15)


def test_puma_stopped_early_reports_true_knot_errors(puma):
    knots = load_knots(PUMA)
    config = simon("network.max_time=5")
    planned = api_plan(knots, "network", config=config)
    result = planned.result
    info = result.info
    assert info["converged"] is False
    assert "network.max_time" in info["reason"]
    assert info["network_time"] == pytest.approx(5.0)
    samples = result.samples
    assert np.isfinite(samples).all()
    errors = samples[puma.knot_index] - puma.values
    assert np.abs(errors).max() > 1e-3  # really unconverged: the check below is not vacuous
    joints = mj.report(planned)["joints"]
    for j, entry in enumerate(joints):
        assert entry["knot_error_max"] == pytest.approx(np.abs(errors[:, j]).max(), rel=1e-12)
        assert entry["knot_error_rms"] == pytest.approx(np.sqrt(np.mean(errors[:, j] ** 2)), rel=1e-12)
        assert entry["cost"] == pytest.approx(float(ref_cost(samples[:, [j]], puma.h)[0]), rel=1e-10)
        # the solver's own per-run figures for the chosen run agree with the samples
        best = info["best_restart"][entry["name"]]
        run = info["restarts"][best]
        assert run["knot_error_max"][j] == pytest.approx(np.abs(errors[:, j]).max(), rel=1e-12)
        assert run["cost"][j] == pytest.approx(entry["cost"], rel=1e-12)
        # no run met the tolerance, so the chosen one is the one nearest to feasible
        # (not the cheapest: dropping constraints is what makes a run cheap)
        gerr = [r["constraint_error_max"][j] for r in info["restarts"]]
        assert min(gerr) > info["tolerance"]
        assert best == int(np.argmin(gerr))
    assert any(info["best_restart"][e["name"]] != int(np.argmin([r["cost"][j] for r in info["restarts"]]))
               for j, e in enumerate(joints))


# ---------------------------------------------------------------------------
# 5. initial states and the stiff integrator


@pytest.mark.parametrize("init", ["trig", "quintic", "linear", "zeros"])
def test_every_init_converges_to_exact(init, small, small_exact):
    result = nw.solve(small, simon(f"network.init={init}"))
    assert result.info["init"] == init
    assert result.info["converged"] is True
    np.testing.assert_allclose(result.samples, small_exact, rtol=0, atol=1e-5)
    # the init really was used: the first energy record is Eq. (6) at that state
    ref = ref_for(small)
    theta0 = {
        "zeros": np.zeros((small.n - 1, 3)),
        "linear": np.stack([np.interp(small.times[1:-1], small.knots.times, small.values[:, j]) for j in range(3)],
                           axis=1),
    }.get(init, nw.initial_theta(small, init)[0])
    y0 = np.vstack([theta0, np.zeros((ref.size - ref.n_theta, 3))])
    np.testing.assert_allclose(result.traces["energy"][0], ref.energy(y0), rtol=1e-10)


def test_inits_start_from_different_states(small):
    starts = {init: nw.initial_theta(small, init)[0] for init in ("trig", "quintic", "linear", "zeros")}
    names = list(starts)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            assert np.abs(starts[names[a]] - starts[names[b]]).max() > 1e-3, (names[a], names[b])
    # the spline inits pass through the knots
    for init in ("trig", "quintic", "linear"):
        full = np.vstack([small.values[:1], starts[init], small.values[-1:]])
        np.testing.assert_allclose(full[small.knot_index], small.values, atol=1e-9)


def test_stiff_converges_to_exact_small(small, small_exact):
    result = nw.solve(small, simon("network.integrator=stiff", "annealing.enabled=false"))
    assert result.info["integrator"] == "stiff"
    assert result.info["converged"] is True
    np.testing.assert_allclose(result.samples, small_exact, rtol=0, atol=1e-5)


@pytest.fixture(scope="module")
def puma_stiff(puma):
    return nw.solve(puma, simon("network.integrator=stiff", "annealing.enabled=false"))


def test_stiff_reaches_exact_solution_puma(puma, puma_stiff, puma_exact):
    assert puma_stiff.info["integrator"] == "stiff"
    assert puma_stiff.info["network_time"] < 1e5  # stopped by convergence, far before max_time
    np.testing.assert_allclose(puma_stiff.samples, puma_exact, rtol=0, atol=1e-5)
    np.testing.assert_allclose(ref_cost(puma_stiff.samples, puma.h), ref_cost(puma_exact, puma.h), rtol=1e-6)
    assert max(puma_stiff.info["final_residuals"]["g_max"]) < 1e-9


def test_stiff_puma_reports_converged(puma_stiff):
    assert puma_stiff.info["converged"] is True


# ---------------------------------------------------------------------------
# 6. per-constraint weights


def test_per_constraint_weights(small, small_exact):
    m = small.n_knots + 2
    weights = [0.5, 1.0, 2.0, 3.0, 1.5, 0.7, 4.0]
    assert len(weights) == m
    config = simon(f"network.constraint_weight={weights!r}")
    assert config["network"]["constraint_weight"] == weights
    net = nw.build_network(small, config["network"]["constraint_weight"])
    np.testing.assert_array_equal(net.weights, weights)
    ref = ref_for(small, weights)
    np.testing.assert_allclose(net.jac.toarray(), ref.jacobian(), rtol=0, atol=1e-12)
    result = nw.solve(small, config)
    assert result.info["converged"] is True
    assert result.info["constraint_weight"] == weights
    np.testing.assert_allclose(result.samples, small_exact, rtol=0, atol=1e-5)
    # a list of ones is the scalar 1
    ones = nw.solve(small, simon(f"network.constraint_weight={[1.0] * m!r}", "annealing.enabled=false"))
    scalar = nw.solve(small, simon("annealing.enabled=false"))
    np.testing.assert_allclose(ones.samples, scalar.samples, rtol=0, atol=1e-12)


@pytest.mark.parametrize("length", [1, 6, 8, 12])
def test_wrong_length_weights_refused(length, small):
    """A list needs exactly L + 2 weights (a one-element list is a list, not a scalar)."""
    m = small.n_knots + 2
    assert length != m
    config = simon(f"network.constraint_weight={[1.0] * length!r}")
    with pytest.raises(InputError, match=rf"one weight per constraint.*{m}.*got {length}"):
        nw.solve(small, config)
    with pytest.raises(InputError, match=r"one weight per constraint"):
        nw.build_network(small, [1.0] * length)


# ---------------------------------------------------------------------------
# 7. annealing


def annealing_config(seed: int) -> dict:
    # a loose tolerance leaves every run at a different point near the optimum,
    # so the runs' costs really differ and the choice among them matters
    return simon("network.tolerance=1e-3", "annealing.restarts=6", "annealing.perturbation=20",
                 f"annealing.seed={seed}")


def test_annealing_is_reproducible(small):
    a = nw.solve(small, annealing_config(7))
    b = nw.solve(small, annealing_config(7))
    np.testing.assert_array_equal(a.samples, b.samples)
    assert [r["cost"] for r in a.info["restarts"]] == [r["cost"] for r in b.info["restarts"]]
    assert [r.get("perturbation_rms") for r in a.info["restarts"]] == [r.get("perturbation_rms") for r in b.info["restarts"]]
    assert a.info["best_restart"] == b.info["best_restart"]
    other = nw.solve(small, annealing_config(8))
    assert [r.get("perturbation_rms") for r in other.info["restarts"][1:]] != \
        [r.get("perturbation_rms") for r in a.info["restarts"][1:]]


def test_annealing_choice_never_worse_than_first_run(small):
    result = nw.solve(small, annealing_config(7))
    info = result.info
    runs = info["restarts"]
    assert len(runs) == 7
    tol = info["tolerance"]
    cost = ref_cost(result.samples, small.h)
    ref = ref_for(small)
    improved = False
    for j, name in enumerate(small.knots.joints):
        costs = np.array([r["cost"][j] for r in runs])
        assert costs.max() - costs.min() > 0  # the runs differ
        feasible = np.array([r["constraint_error_max"][j] <= tol for r in runs])
        assert feasible.any()
        assert cost[j] == pytest.approx(costs[feasible].min(), rel=1e-12)
        if feasible[0]:
            assert cost[j] <= runs[0]["cost"][j] * (1 + 1e-12)
            improved |= cost[j] < runs[0]["cost"][j]
        assert info["best_restart"][name] == int(np.flatnonzero(feasible)[np.argmin(costs[feasible])])
        # the returned samples are that run's: its constraint error is the samples'
        chosen = runs[info["best_restart"][name]]
        gerr = np.abs(result.samples[ref.index, j] - ref.target[:, j]).max()
        assert chosen["constraint_error_max"][j] == pytest.approx(gerr, rel=1e-9, abs=1e-15)
    assert improved  # at least one joint took a restart cheaper than the first run


def test_restart_perturbations(small, monkeypatch):
    """Each restart adds r u sqrt(n) to the converged theta (RMS r per neuron), lambda kept."""
    calls = []
    real = nw.run_rk4

    def spy(net, engine, y0, forcing, *args, **kwargs):
        out = real(net, engine, y0, forcing, *args, **kwargs)
        calls.append((y0.copy(), forcing.copy(), out.state.copy()))
        return out

    monkeypatch.setattr(nw, "run_rk4", spy)
    restarts, joints, n = 5, small.n_joints, small.n - 1
    result = nw.solve(small, simon(f"annealing.restarts={restarts}", "annealing.perturbation=8", "annealing.seed=2"))
    assert len(calls) == 2  # the first run, then every restart in one batch
    converged = calls[0][2]
    batch, forcing = calls[1][0], calls[1][1]
    assert batch.shape == (converged.shape[0], restarts * joints)
    runs = result.info["restarts"]
    deltas = []
    for r in range(restarts):
        cols = slice(r * joints, (r + 1) * joints)
        np.testing.assert_array_equal(forcing[:, cols], calls[0][1])
        np.testing.assert_array_equal(batch[n:, cols], converged[n:])  # lambda keeps its value
        delta = batch[:n, cols] - converged[:n]
        rms = np.sqrt(np.mean(delta**2, axis=0))
        np.testing.assert_allclose(rms, runs[r + 1]["perturbation_rms"], rtol=1e-9)
        assert all(0 <= v <= 8.0 for v in runs[r + 1]["perturbation_rms"])
        deltas.append(delta / rms)
    # random directions: no two restarts (or joints) share one
    flat = np.concatenate(deltas, axis=1) / math.sqrt(n)
    gram = flat.T @ flat
    assert np.abs(gram - np.diag(np.diag(gram))).max() < 0.9


def test_annealing_disabled_has_one_run(small):
    result = nw.solve(small, simon("annealing.enabled=false"))
    assert len(result.info["restarts"]) == 1
    assert set(result.info["best_restart"].values()) == {0}


# ---------------------------------------------------------------------------
# 8. divergence is a NumericalError, never NaNs


@pytest.fixture
def no_step_limit(monkeypatch):
    """Let an unstable step through the up-front check so the run's own divergence check is exercised."""
    monkeypatch.setattr(nw, "rk4_stability_limit", lambda rate: math.inf)


@pytest.mark.parametrize("factor,message", [(1.15, r"energy rose"), (20.0, r"no longer finite|energy rose")])
def test_divergence_is_numerical_error_dense(factor, message, puma, puma_result, no_step_limit):
    limit = puma_result.info["stability"]["max_stable_step"]
    with np.errstate(all="ignore"), pytest.raises(NumericalError, match=rf"diverged.*({message})"):
        nw.solve(puma, simon(f"network.step={factor * limit!r}"))


def test_divergence_is_numerical_error_sparse(small, no_step_limit):
    limit = stable_limit(small)
    config = simon(f"network.step={1.15 * limit!r}", "network.dense_limit=1", "annealing.enabled=false")
    with pytest.raises(NumericalError, match=r"diverged.*energy rose"):
        nw.solve(small, config)


def test_divergence_overflow_is_caught(small):
    """A step so large that the state overflows: the non-finite check, through the internal runner."""
    net = nw.build_network(small, 1.0)
    rate = nw.largest_eigenvalue(net)[0]
    params = simon("network.step=5")["network"]
    theta0, _ = nw.initial_theta(small, "trig")
    y0 = np.vstack([theta0, np.zeros((net.n_lambda, 3))])
    with np.errstate(all="ignore"), pytest.raises(NumericalError, match=r"no longer finite"):
        target = nw.Target(np.full(3, 1e-9), np.zeros((net.n_theta, 3)))
        nw.run_rk4(net, nw.RK4Powers(net, 5.0), y0, net.forcing, params, rate, None, {}, target)


def test_divergence_cli_writes_nothing(tmp_path, monkeypatch, no_step_limit):
    from typer.testing import CliRunner

    from minjerk_cli.cli import app

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["plan", str(PUMA), "--solver", "network", "--set", "network.step=0.06",
                                      "--out", str(out), "--quiet"])
    assert result.exit_code == 3, result.output
    assert "diverged" in result.output
    assert not out.exists()


def test_stable_run_is_not_called_divergent(small):
    """Just inside the limit the run converges (the rise check does not fire on a decaying run)."""
    limit = stable_limit(small)
    result = nw.solve(small, simon(f"network.step={0.98 * limit!r}", "annealing.enabled=false"))
    assert result.info["converged"] is True


# ---------------------------------------------------------------------------
# 9. the batch: every joint as a column equals each joint alone


@pytest.mark.parametrize("which", ["puma", "small"])
def test_batched_rk4_equals_each_joint_alone(which, puma, small):
    problem = puma if which == "puma" else small
    net = nw.build_network(problem, 1.0)
    ref = ref_for(problem)
    y0 = random_state(ref, problem.n_joints, seed=4)
    step = 0.005
    batch = nw.RK4Powers(net, step).bind(net.forcing).advance(y0, 1000)
    stepped = nw.RK4Stepper(net, step).bind(net.forcing).advance(y0, 300)
    for j in range(problem.n_joints):
        alone = nw.RK4Powers(net, step).bind(net.forcing[:, [j]]).advance(y0[:, [j]], 1000)
        assert rel(batch[:, [j]], alone) <= 1e-12
        alone = nw.RK4Stepper(net, step).bind(net.forcing[:, [j]]).advance(y0[:, [j]], 300)
        assert rel(stepped[:, [j]], alone) <= 1e-12
    # one joint's own problem (a one-column knot table) has the same forcing column
    for j in range(problem.n_joints):
        one = make_problem(problem.knot_index, problem.values[:, j], h=problem.h)
        net_j = nw.build_network(one, 1.0)
        np.testing.assert_allclose(net_j.forcing[:, 0], net.forcing[:, j], rtol=0, atol=1e-12)
        assert (net_j.jac != net.jac).nnz == 0


def test_batched_solve_equals_each_joint_alone(small):
    config = simon("annealing.enabled=false")
    batch = nw.solve(small, config)
    for j in range(small.n_joints):
        one = make_problem(SMALL_INDEX, SMALL_VALUES[:, j], h=small.h)
        alone = nw.solve(one, config)
        assert alone.info["converged"] is True
        # both stop within the tolerance of the same fixed point
        np.testing.assert_allclose(batch.samples[:, [j]], alone.samples, rtol=0, atol=1e-5)


@pytest.mark.parametrize("h, weight", [(0.5, 1.0), (0.1, 1.0), (0.5, 3.0), (0.05, 0.2)])
def test_stencil_bound_is_a_close_upper_bound(h, weight):
    problem = Problem.from_knots(load_knots(PUMA, sample_period=h))
    net = nw.build_network(problem, weight)
    dense = float(np.linalg.eigvalsh(net.hessian.toarray())[-1])
    bound = stencil_bound(net)
    assert dense <= bound <= dense * 1.06
