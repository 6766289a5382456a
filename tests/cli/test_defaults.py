"""Right by default on a real robot: the quintic, a metric a zig-zag cannot fool, an honest network, boundary states."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import yaml
from conftest import PUMA, SAMPLE_KNOTS

import minjerk_cli as mj
from minjerk_cli.cli import app

#: Samples whose knot times are meant for --fit-duration or --retime time: too short for their limits.
TOO_FAST_FOR_ITS_LIMITS = {"pick_place_limits"}
SAMPLES = sorted(p for p in SAMPLE_KNOTS.glob("*.yaml") if "joint_limits" not in p.name and "_ros" not in p.name)


def invoke(args):
    from typer.testing import CliRunner

    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.parametrize("sample", SAMPLES, ids=[p.stem for p in SAMPLES])
def test_default_method_plans_every_bundled_sample(sample, tmp_path):
    out = tmp_path / "o"
    r = invoke(["plan", sample, "--out", out, "--no-plots", "-q"])
    if sample.stem in TOO_FAST_FOR_ITS_LIMITS:
        # the limits are kept, and these times are too short for them: exit 3 naming the stretch that works
        assert r.exit_code == 3 and re.search(r"stretch them by at least [\d.]+x", r.stderr), r.output
        assert not out.exists()
        r = invoke(["plan", sample, "--out", out, "--no-plots", "-q", "--fit-duration"])
    assert r.exit_code == 0, r.output
    report = json.loads((out / "report.json").read_text())
    assert report["solver"] == "quintic" and report["converged"] is True
    assert max(j["knot_error_max"] for j in report["joints"]) < 1e-9


# ---------------------------------------------------------------------------
# the jerk a controller executes


@pytest.fixture(scope="module")
def puma_1khz():
    knots = mj.load_knots(PUMA, sample_period=0.001)
    return mj.plan(knots, method="quintic"), mj.plan(knots, method="exact")


def test_eq20_cannot_see_the_exact_solutions_zigzag_at_1khz(puma_1khz):
    quintic, exact = puma_1khz
    j3 = 2
    # Eq. 20's cost calls them equal; the controller's cost tells them apart
    assert exact.score.cost[j3] == pytest.approx(quintic.score.cost[j3], rel=0.01)
    assert exact.score.cost_controller[j3] >= 5 * quintic.score.cost_controller[j3]
    assert exact.score.peak_jerk_controller[j3] >= 1.8 * quintic.score.peak_jerk_controller[j3]
    assert exact.score.zigzag_max[j3] > 5 * quintic.score.zigzag_max[j3]


def test_quintic_controller_cost_is_its_jerk_integral_and_it_has_no_zigzag(puma_1khz):
    quintic, _ = puma_1khz
    np.testing.assert_allclose(quintic.score.cost_controller, quintic.score.cost_continuous, rtol=0.01)
    assert np.all(quintic.score.zigzag_max < 1e-9 * quintic.score.span)


def test_controller_cost_matches_a_plain_reference():
    """½ Σ (Δ³θ/h³)² h with three rest samples at each end, by explicit loops."""
    knots = mj.load_knots(PUMA)
    traj = mj.plan(knots, method="exact")
    h = knots.sample_period
    for j in range(6):
        theta = [traj.positions[0, j]] * 3 + list(traj.positions[:, j]) + [traj.positions[-1, j]] * 3
        d3 = [theta[i + 3] - 3 * theta[i + 2] + 3 * theta[i + 1] - theta[i] for i in range(len(theta) - 3)]
        ref = 0.5 * h * sum((d / h**3) ** 2 for d in d3)
        assert traj.score.cost_controller[j] == pytest.approx(ref, rel=1e-12)
        # a pure zig-zag of amplitude a has a sixth difference of 64 a
        assert traj.score.peak_jerk_controller[j] == pytest.approx(max(abs(d) for d in d3) / h**3, rel=1e-12)


def test_zigzag_measure_is_exact_for_an_alternating_component():
    k = mj.Knots(times=[0, 1.0, 2.0], values=[[0.0], [1.0], [0.0]], sample_period=0.01)
    smooth = mj.plan(k, method="quintic")
    from minjerk_cli.model.problem import Problem

    samples = smooth.positions.copy()
    samples[10:-10, 0] += 1e-3 * (-1.0) ** np.arange(10, samples.shape[0] - 10)
    from minjerk_cli.core.metrics import score_samples

    s = score_samples(Problem.from_knots(k), samples)
    assert s.zigzag_max[0] == pytest.approx(1e-3, rel=1e-6)


def test_discrete_method_warns_and_names_the_quintic(tmp_path):
    r = invoke(["plan", PUMA, "--solver", "exact", "--out", tmp_path / "o", "--no-plots", "-q"])
    assert r.exit_code == 0
    assert "minjerk: warning: j1, j2, j3, j4, j5, j6: a controller stepping" in r.output
    assert "--solver quintic" in r.output
    quiet = invoke(["plan", PUMA, "--out", tmp_path / "q", "--no-plots", "-q"])
    assert quiet.exit_code == 0 and quiet.output == ""


def test_check_gates_the_controller_cost_by_default(tmp_path):
    out = tmp_path / "o"
    assert invoke(["plan", PUMA, "--solver", "exact", "--out", out, "--no-plots", "-q"]).exit_code == 0
    report = json.loads((out / "report.json").read_text())
    j3 = report["joints"][2]
    bound = 0.5 * (j3["cost"] + j3["cost_controller"])  # between the two costs of j3
    r = invoke(["check", out / "trajectory.csv", "--knots", PUMA, "--max-cost", bound])
    assert r.exit_code == 1 and "j3: controller jerk cost" in r.output
    r = invoke(["check", out / "trajectory.csv", "--knots", PUMA, "--max-cost", bound, "--cost", "paper", "-q"])
    assert "j3" not in r.output


# ---------------------------------------------------------------------------
# an honest network


def network_runs(knots, max_times):
    # the network measures its distance to the piecewise factorization's optimum (the sample-basis solve
    # that auto may choose agrees with it to ~1e-11 relative, not to the 1e-12 this compares at)
    exact = mj.plan(knots, method="exact", exact_method="piecewise")
    span = exact.score.span
    for max_time in max_times:
        traj = mj.plan(knots, method="network", max_time=max_time, restarts=1)
        distance = np.abs(traj.positions - exact.positions).max(axis=0)
        np.testing.assert_allclose(traj.diagnostics.distance_to_optimum, distance, rtol=1e-12, atol=1e-300)
        yield traj, distance, span


@pytest.mark.parametrize("case", ["micrometres", "puma_1e-9"])
def test_network_never_claims_convergence_it_has_not_reached(case):
    if case == "micrometres":
        knots = mj.Knots(times=[0, 0.5, 1.0, 1.5, 2.0], values=[[0.0], [3e-6], [1e-6], [4e-6], [2e-6]],
                         sample_period=0.05, units="m")
    else:
        puma = mj.load_knots(PUMA)
        knots = mj.Knots(times=puma.times, values=puma.values * 1e-9, sample_period=puma.sample_period)
    tol = mj.plan(knots, method="network", max_time=1.0, restarts=0).config["network"]["tolerance"]
    seen = set()
    for traj, distance, span in network_runs(knots, (1.0, 13.0, 100.0, 1e5)):
        converged = traj.diagnostics.converged
        seen.add(converged)
        if converged:
            assert np.all(distance <= tol * span), (distance, tol * span)
        errors = np.abs(traj.positions[knots.knot_index] - knots.values).max(axis=0)
        if np.any(distance > tol * span) or np.any(errors > tol * span):
            assert converged is False
    assert seen == {False, True}  # the short runs really stop short, the long one gets there


@pytest.mark.slow
def test_unconverged_plan_is_written_marked_and_exits_3(tmp_path):
    out = tmp_path / "o"
    r = invoke(["plan", PUMA, "--solver", "network", "--set", "network.max_time=5", "--out", out])
    assert r.exit_code == 3, r.output
    assert "did not converge" in r.output and "(NOT CONVERGED)" in r.output
    report = json.loads((out / "report.json").read_text())
    assert report["converged"] is False and report["solver_info"]["converged"] is False
    assert (out / "trajectory.csv").exists() and (out / "overview.png").exists()
    again = invoke(["plan", PUMA, "--solver", "network", "--set", "network.max_time=5", "--out", out, "-q",
                    "--allow-unconverged", "--no-plots"])
    assert again.exit_code == 0, again.output


def test_sweep_reports_convergence_per_row_and_exits_0(tmp_path):
    r = invoke(["sweep", PUMA, "--set-range", "network.max_time=5,100000", "--joint", "j1", "--out",
                tmp_path / "s", "--no-plots", "--format", "csv", "--set", "annealing.restarts=0"])
    assert r.exit_code == 0, r.output
    rows = [line.split(",") for line in r.output.splitlines() if line.startswith(("5.0,", "100000.0,"))]
    assert [row[-1] for row in rows] == ["false", "true"]


def test_network_refused_for_a_fine_grid_is_numerical_trouble(tmp_path):
    r = invoke(["plan", SAMPLE_KNOTS / "arm7_1khz.yaml", "--solver", "network", "--out", tmp_path / "o"])
    assert r.exit_code == 3, r.output
    assert "use the exact method" in r.output
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------
# boundary states


def with_states(tmp_path, name, start=None, end=None, times=(0, 1.0, 2.5), values=((0, 10), (40, -20), (90, 5))):
    doc = {"units": "deg", "joints": ["a", "b"], "sample_period": 0.001, "times": list(times),
           "knots": [list(v) for v in values]}
    if start is not None:
        doc["start"] = start
    if end is not None:
        doc["end"] = end
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_start_state_from_the_file_is_honoured(tmp_path):
    path = with_states(tmp_path, "k", start={"velocity": [30.0, -12.0], "acceleration": [5.0, 40.0]})
    traj = mj.plan(mj.load_knots(path))
    np.testing.assert_allclose(traj(0.0, derivative=1), [30.0, -12.0], atol=1e-9)
    np.testing.assert_allclose(traj(0.0, derivative=2), [5.0, 40.0], atol=1e-9)
    np.testing.assert_allclose(traj.derivatives["velocity"][0], [30.0, -12.0], atol=1e-9)
    np.testing.assert_allclose(traj(2.5, derivative=1)[0], [0.0, 0.0], atol=1e-9)  # end at rest
    # either key alone: the other is zero
    only = mj.load_knots(with_states(tmp_path, "v", start={"velocity": [1.0, 2.0]}))
    assert only.start.acceleration.tolist() == [0.0, 0.0]


def test_two_chained_plans_join_c2(tmp_path):
    first = mj.plan(mj.load_knots(with_states(tmp_path, "a", end={"velocity": [20.0, -5.0],
                                                                    "acceleration": [-3.0, 7.0]})))
    end_v, end_a = first(2.5, 1), first(2.5, 2)
    second_path = with_states(tmp_path, "b", start={"velocity": end_v.tolist(), "acceleration": end_a.tolist()},
                              times=(0, 1.5, 3.0), values=(first.positions[-1].tolist(), (0, 0), (30, 30)))
    second = mj.plan(mj.load_knots(second_path))
    for order in range(3):
        np.testing.assert_allclose(first(2.5, order), second(0.0, order), rtol=0, atol=1e-9)


@pytest.mark.parametrize("method", ["exact", "network", "trig", "soft"])
def test_methods_without_boundary_states_refuse_them(method, tmp_path):
    path = with_states(tmp_path, "k", start={"velocity": [1.0, 0.0]})
    out = tmp_path / "o"
    r = invoke(["plan", path, "--solver", method, "--out", out])
    assert r.exit_code == 2
    assert "plans only rest-to-rest motions; methods that honour start and end states: quintic" in r.output
    assert not out.exists()


# ---------------------------------------------------------------------------
# command-line conventions


def test_version_and_short_help():
    r = invoke(["--version"])
    assert r.exit_code == 0 and r.output.strip() == f"minjerk {mj.__version__}"
    r = invoke(["plan", "-h"])
    assert r.exit_code == 0 and "Usage: minjerk plan [OPTIONS] KNOTS..." in r.output
    assert "<list[" not in r.output and "{knots}" not in r.output
