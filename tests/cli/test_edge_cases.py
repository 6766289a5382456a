"""Edge cases found in review: output paths, huge values, config bounds, stale files, output-grid limits."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from conftest import PUMA, SAMPLE_KNOTS


@pytest.mark.slow
def test_output_path_under_a_file_is_one_line_exit_2(minjerk, tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    for args in (["plan", PUMA, "--solver", "exact", "--out", blocker / "sub"],
                 ["compare", PUMA, "--trig", "--solver", "exact", "--out", blocker],
                 ["sweep", PUMA, "--solver", "soft", "--set-range", "soft.knot_weight=1,2", "--out", blocker]):
        r = minjerk(args, tmp_path)
        assert r.returncode == 2, (args, r.stderr)
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert r.stderr.startswith("minjerk: error: ")


@pytest.mark.slow
def test_report_out_into_a_folder_is_exit_2(minjerk, tmp_path):
    csv = tmp_path / "t.csv"
    assert minjerk(["plan", PUMA, "--solver", "exact", "--out", "-", "-q"], tmp_path).returncode == 0
    csv.write_text(minjerk(["plan", PUMA, "--solver", "exact", "--out", "-", "-q"], tmp_path).stdout)
    (tmp_path / "adir").mkdir()
    r = minjerk(["report", csv, "--knots", PUMA, "--out", tmp_path / "adir"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr


@pytest.mark.slow
def test_values_that_would_overflow_are_refused(minjerk, tmp_path):
    knots = tmp_path / "huge.yaml"
    knots.write_text(yaml.safe_dump({"joints": ["a"], "sample_period": 0.1, "duration": 2.0,
                                     "knots": [[0.0], [1.7e308], [-1.7e308]]}))
    for solver in ("quintic", "trig", "soft", "exact"):
        r = minjerk(["plan", knots, "--solver", solver, "--out", tmp_path / "o"], tmp_path)
        assert r.returncode == 2 and "beyond +-1e+100" in r.stderr and "knot 2, joint a" in r.stderr
        assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize("assignment, message", [
    ("annealing.seed=-1", "annealing.seed: must be >= 0"),
    ("annealing.restarts=1000000000", "annealing.restarts: must be <= 1000"),
    ("network.dense_limit=100000", "network.dense_limit: must be <= 8192"),
    ("network.rtol=1e-300", "network.rtol: must be >= 1e-13"),
])
def test_config_bounds(minjerk, tmp_path, assignment, message):
    r = minjerk(["plan", PUMA, "--set", assignment, "--out", tmp_path / "o"], tmp_path)
    assert r.returncode == 2 and message in r.stderr and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_tolerance_with_a_solver_that_ignores_it_is_refused(minjerk, tmp_path):
    r = minjerk(["plan", PUMA, "--solver", "exact", "--tolerance", "5", "--out", tmp_path / "o"], tmp_path)
    assert r.returncode == 2 and "does not use tolerance bands" in r.stderr


@pytest.mark.slow
def test_stale_outputs_of_an_earlier_run_are_removed(minjerk, tmp_path):
    out = tmp_path / "o"
    assert minjerk(["plan", PUMA, "--solver", "network", "--out", out, "--format", "ros"], tmp_path).returncode == 0
    assert (out / "energy.png").exists() and (out / "trajectory.ros.yaml").exists()
    assert minjerk(["plan", PUMA, "--solver", "exact", "--out", out, "--no-plots"], tmp_path).returncode == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["report.json", "trajectory.csv"]


@pytest.mark.slow
def test_network_output_at_controller_rate_is_rest_to_rest(minjerk, tmp_path):
    out = tmp_path / "o"
    assert minjerk(["plan", PUMA, "--solver", "network", "--output-period", "0.05", "--out", out, "--no-plots",
                    "--derivatives"],
                   tmp_path).returncode == 0
    data = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert "zero end velocity" in json.loads((out / "report.json").read_text())["output"]["method"]
    velocity = data[:, 7:13]
    np.testing.assert_allclose(velocity[[0, -1]], 0.0, atol=1e-6)


@pytest.mark.slow
def test_output_grid_limits_are_reported_and_fitted(minjerk, tmp_path):
    knots = SAMPLE_KNOTS / "pick_place_limits.yaml"
    out = tmp_path / "o"
    r = minjerk(["plan", knots, "--solver", "exact", "--fit-duration", "--output-period", "0.01", "--out", out,
                 "--no-plots", "-q"], tmp_path)
    assert r.returncode == 0, r.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["violations"] == [] and report["output"]["violations"] == []
    fitted = report["fit_duration"]["duration"]
    retimed = tmp_path / "retimed.yaml"
    doc = yaml.safe_load(knots.read_text())
    doc["duration"] = fitted
    retimed.write_text(yaml.safe_dump(doc))
    check = minjerk(["check", out / "trajectory.csv", "--knots", retimed, "--limits"], tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr


@pytest.mark.slow
def test_report_against_a_csv_knot_table_without_times(minjerk, tmp_path):
    knots = tmp_path / "k.csv"
    knots.write_text("a,b\n0,0\n10,-5\n20,5\n")
    plan = minjerk(["plan", knots, "--solver", "exact", "--sample-period", "0.1", "--duration", "2", "--out", "-",
                    "-q"], tmp_path)
    assert plan.returncode == 0, plan.stderr
    traj = tmp_path / "t.csv"
    traj.write_text(plan.stdout)
    r = minjerk(["check", traj, "--knots", knots, "--max-knot-error", "1e-9"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.slow
def test_resample_needs_a_joint_column(minjerk, tmp_path):
    traj = tmp_path / "t.csv"
    traj.write_text("time\n" + "".join(f"{0.1 * k:g}\n" for k in range(10)))
    r = minjerk(["resample", traj, "--period", "0.05"], tmp_path)
    assert r.returncode == 2 and "no joint columns" in r.stderr


@pytest.mark.slow
def test_resample_keeps_a_joint_named_like_a_derivative(minjerk, tmp_path):
    traj = tmp_path / "t.csv"
    t = np.linspace(0, 1, 11)
    rows = "".join(f"{a:g},{a * a:g},{a ** 3:g}\n" for a in t)
    traj.write_text("time,a,a_velocity\n" + rows)
    r = minjerk(["resample", traj, "--period", "0.05"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0] == "time,a,a_velocity"


@pytest.mark.slow
def test_batch_names_the_file_and_keeps_duplicate_folders_apart(minjerk, tmp_path):
    r = minjerk(["plan", PUMA, PUMA, "--solver", "exact", "--no-plots", "--out", tmp_path / "b", "-q"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["puma560_yaml", "puma560_yaml_2"]


@pytest.mark.slow
def test_fit_duration_writes_the_retimed_knots_its_trajectory_passes(minjerk, tmp_path):
    out = tmp_path / "o"
    knots = SAMPLE_KNOTS / "pick_place_limits.yaml"
    assert minjerk(["plan", knots, "--solver", "exact", "--fit-duration", "--no-plots", "-q", "--out", out],
                   tmp_path).returncode == 0
    fitted = out / "knots_fitted.yaml"
    r = minjerk(["check", out / "trajectory.csv", "--knots", fitted, "--limits", "--max-knot-error", "1e-9"],
                tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_knots_yaml_round_trips(tmp_path):
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.output.knots_yaml import knots_yaml

    for name in ("pick_place_limits.yaml", "unequal_spacing.yaml", "puma560.yaml"):
        table = load_knots(SAMPLE_KNOTS / name).with_tolerance(2.5)
        path = tmp_path / name
        path.write_text(knots_yaml(table))
        back = load_knots(path)
        assert back.joints == table.joints and back.sample_period == table.sample_period
        np.testing.assert_array_equal(back.values, table.values)
        np.testing.assert_array_equal(back.times, table.times)
        np.testing.assert_array_equal(back.tolerance, table.tolerance)
        if table.limits is not None:
            for key in ("position_min", "position_max", "velocity", "acceleration", "jerk"):
                np.testing.assert_array_equal(getattr(back.limits, key), getattr(table.limits, key))


@pytest.mark.slow
def test_report_refuses_times_that_do_not_increase(minjerk, tmp_path):
    traj = tmp_path / "t.csv"
    traj.write_text("time,j1\n0,0\n0.5,1\n0.5,2\n1.0,3\n")
    r = minjerk(["report", traj, "--knots", PUMA], tmp_path)
    assert r.returncode == 2 and "time: must increase: row 4" in r.stderr


class _Terminal:
    """A stand-in stderr that says it is a terminal and keeps what is written."""

    def __init__(self):
        self.parts = []

    def isatty(self):
        return True

    def write(self, text):
        self.parts.append(text)
        return len(text)

    def flush(self):
        pass

    @property
    def encoding(self):
        return "utf-8"


def test_progress_bar_only_on_a_terminal_and_not_quiet(monkeypatch):
    import io
    import sys

    from minjerk_cli.cli.common import network_progress

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with network_progress(True) as progress:
        assert progress is None  # not a terminal: pipelines and CI logs see nothing
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with network_progress(False) as progress:
        assert progress is None  # --quiet
    with network_progress(True) as progress:
        assert callable(progress)
        progress(time=10.0, max_time=100.0, restart=0, restarts=10)
        progress(time=50.0, max_time=100.0, restart=1, restarts=10)
    assert "annealing restarts" in "".join(term.parts)
