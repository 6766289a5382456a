"""The Python library: `import minjerk_cli as mj`, its documentation, batches and its layering."""

from __future__ import annotations

import ast
import doctest
import importlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import PUMA, ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import minjerk_cli as mj

PACKAGE = ROOT / "minjerk_cli"


def python_blocks(path: Path) -> list[str]:
    """Every fenced ```python block of a Markdown file."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), flags=re.S | re.M)


@pytest.mark.parametrize("doc", ["README.md", "docs/api.md"])
def test_documented_python_runs_as_written(doc, monkeypatch, tmp_path):
    blocks = python_blocks(ROOT / doc)
    assert blocks, f"{doc} has no python example"
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    for block in blocks:
        # examples write into out/...: send them to a temporary folder instead of the repo
        code = block.replace('"out/', f'"{tmp_path}/out/')
        exec(compile(code, f"{doc} example", "exec"), namespace)  # noqa: S102


#: Every module of the package except the command line's (whose docstrings describe commands, not code).
PUBLIC_MODULES = sorted(
    ".".join(("minjerk_cli", *p.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__")
    for p in PACKAGE.rglob("*.py") if "cli" not in p.relative_to(PACKAGE).parts[:1] and p.stem != "__main__"
)


@pytest.mark.parametrize("name", PUBLIC_MODULES)
def test_docstring_examples_run(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_public_names_are_exactly_all():
    assert sorted(mj.__all__) == sorted(set(mj.__all__))
    for name in mj.__all__:
        assert getattr(mj, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'plan_job'"):
        mj.plan_job  # noqa: B018


@pytest.mark.slow
def test_plan_exact_equals_the_cli_csv_to_the_last_bit(minjerk, tmp_path):
    traj = mj.plan(mj.load_knots(PUMA), method="exact")
    out = tmp_path / "o"
    r = minjerk(["plan", PUMA, "--solver", "exact", "--out", out, "--no-plots", "-q"], tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, 1:], traj.positions)
    assert np.array_equal(data[:, 0], traj.times)


@pytest.mark.slow
def test_write_produces_the_folder_plan_writes(minjerk, tmp_path):
    traj = mj.plan(mj.load_knots(PUMA), method="exact", knots_file=str(PUMA))
    written = mj.write(traj, tmp_path / "lib", plots=False)
    assert sorted(p.name for p in written) == ["report.json", "trajectory.csv"]
    r = minjerk(["plan", PUMA, "--solver", "exact", "--out", tmp_path / "cli", "--no-plots", "-q"], tmp_path)
    assert r.returncode == 0, r.stderr
    for name in ("trajectory.csv", "report.json"):
        assert (tmp_path / "lib" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


# ---------------------------------------------------------------------------
# mj.Knots validates exactly as a knot file


GOOD = dict(times=[0, 1.2, 2.0], values=[[0, 10], [30, 5], [10, 0]], sample_period=0.01,
            joints=["shoulder", "elbow"], units="deg")


@pytest.mark.parametrize("change, pattern", [
    (dict(times=[0, 1.2, 1.2]), r"^Knots: times\[2\]: knot times must increase: knot 3 at t = 1\.2 s"),
    (dict(times=[0, 2.0, 1.2]), r"^Knots: times\[2\]: knot times must increase"),
    (dict(times=[0, 1.2, 2.005]), r"^Knots: times\[2\]: the last knot at t = 2\.005 s is not on the sample grid "
                                  r"of h = 0\.01 s \(200\.5 samples\): the output ends at the end time, so use a "
                                  r"multiple of h, e.g. 2 or 2\.01$"),
    (dict(times=[0.5, 1.2, 2.0]), r"^Knots: times\[0\]: the first knot must be at t = 0, got 0\.5"),
    (dict(times=[0, float("nan"), 2.0]), r"^Knots: times\[1\]: expected a finite number, got nan"),
    (dict(times=[0, 1.2]), r"^Knots: times: has 2 entries but there are 3 knots"),
    (dict(values=[[0, 10], [30, float("nan")], [10, 0]]), r"^Knots: values\[1\]\[1\]: expected a finite number, got nan"),
    (dict(values=[[0, 10], [30], [10, 0]]), r"^Knots: values\[1\]: has 1 values but the table has 2 joints"),
    (dict(values=[[0, 10], [30, "x"], [10, 0]]), r"^Knots: values\[1\]\[1\]: expected a number, got 'x'"),
    (dict(values=np.zeros((3, 2, 2))), r"^Knots: values: expected one row per knot and one column per joint, "
                                       r"shape \(L, J\); got shape \(3, 2, 2\)"),
    (dict(values=[[0, 10]], times=[0]), r"^Knots: values: needs at least 2 knots \(start and end\), got 1"),
    (dict(joints=["a", "A"]), r"^Knots: joints: joint name 'a' appears more than once"),
    (dict(joints=["a"]), r"^Knots: joints: 1 names for 2 columns of values"),
    (dict(joints=[" a", "b"]), r"^Knots: joints: joint name ' a' has leading or trailing white space"),
    (dict(joints=["a", "a_velocity"]), r"^Knots: joints: joint name 'a_velocity' is the derivative column of "
                                       r"joint 'a'"),
    (dict(joints=["a\x1b[31m", "b"]), r"^Knots: joints: joint name 'a\\x1b\[31m' contains a control character"),
    (dict(sample_period=0), r"^Knots: sample_period: must be positive, got 0"),
    (dict(values=[[0, 10], [30, 1e101], [10, 0]]), r"^Knots: values: knot 2, joint elbow: 1e\+101 is beyond "
                                                   r"\+-1e\+100"),
    (dict(tolerance=-1), r"^Knots: tolerance: knot 1, joint shoulder: must be >= 0, got -1"),
    (dict(start={"velocity": [1.0]}), r"^Knots: start\.velocity: has 1 values but the table has 2 joints"),
    (dict(start={"jerk": [1.0, 2.0]}), r"^Knots: start\.jerk: unknown key; known: velocity, acceleration"),
])
def test_knots_refuse_bad_tables_with_one_line(change, pattern):
    with pytest.raises(mj.InputError, match=pattern) as info:
        mj.Knots(**{**GOOD, **change})
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_knots_accept_arrays_and_give_defaults():
    k = mj.Knots(times=np.array([0.0, 1.5, 3.0]), values=np.arange(6.0).reshape(3, 2), sample_period=0.5)
    assert k.joints == ("j1", "j2") and k.units == "" and k.at_rest
    assert k.knot_index.tolist() == [0, 3, 6]


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(gaps=st.lists(st.integers(5, 40), min_size=1, max_size=6), joints=st.integers(1, 3),
       h=st.sampled_from([0.5, 0.01, 0.001]), data=st.data())
def test_knots_built_by_hand_plan_like_a_file(gaps, joints, h, data, tmp_path_factory):
    """A table built with mj.Knots and the same table read from a YAML file give the same plan."""
    index = np.concatenate([[0], np.cumsum(gaps)])
    values = data.draw(st.lists(st.lists(st.floats(-180, 180, allow_nan=False), min_size=joints, max_size=joints),
                                min_size=index.size, max_size=index.size))
    times = [float(f"{i * h:.12g}") for i in index]
    hand = mj.Knots(times=times, values=values, sample_period=h)
    path = tmp_path_factory.mktemp("k") / "k.yaml"
    import yaml

    path.write_text(yaml.safe_dump({"joints": list(hand.joints), "sample_period": h, "times": times,
                                    "knots": values}))
    from_file = mj.load_knots(path)
    assert np.array_equal(hand.times, from_file.times) and np.array_equal(hand.values, from_file.values)
    a = mj.plan(hand, method="exact").positions
    b = mj.plan(from_file, method="exact").positions
    assert np.array_equal(a, b)


# ---------------------------------------------------------------------------
# options, methods, evaluation


def test_options_are_checked_against_the_one_schema():
    k = mj.load_knots(PUMA)
    with pytest.raises(mj.InputError, match=r"unknown option 'stepp'; valid options: .*\bstep\b"):
        mj.plan(k, method="network", stepp=0.001)
    with pytest.raises(mj.InputError, match=r"network\.step: must be positive, got -1"):
        mj.plan(k, method="network", step=-1)
    with pytest.raises(mj.InputError, match=r"network\.init: unknown value 'bogus'"):
        mj.plan(k, method="network", init="bogus")
    with pytest.raises(mj.InputError, match=r"method: unknown method 'bogus'; available: quintic, exact"):
        mj.plan(k, method="bogus")
    traj = mj.plan(k, method="network", restarts=2, network_tolerance=1e-8)
    assert traj.config["annealing"]["restarts"] == 2 and traj.config["network"]["tolerance"] == 1e-8
    assert traj.diagnostics.restarts == 2


def test_methods_declare_capabilities():
    m = mj.methods()
    assert set(m) == {"quintic", "exact", "network", "trig", "tolerance", "soft", "torque-change"}
    assert [n for n, s in m.items() if s.capabilities.continuous] == ["quintic", "trig", "torque-change"]
    assert [n for n, s in m.items() if s.capabilities.keeps_limits] == ["quintic"]
    assert [n for n, s in m.items() if s.capabilities.waypoint_states] == ["quintic"]
    assert [n for n, s in m.items() if s.capabilities.tolerance_bands] == ["quintic", "tolerance"]
    assert [n for n, s in m.items() if s.capabilities.progress] == ["network"]


def test_continuous_evaluation_and_a_clear_error_without_it():
    k = mj.load_knots(PUMA)
    q = mj.plan(k)
    assert q.method == "quintic"
    np.testing.assert_allclose(q(q.times), q.positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(q(q.times, derivative=1), q.derivatives["velocity"], rtol=0, atol=1e-12)
    with pytest.raises(mj.InputError, match=r"^the exact method has no continuous form; methods with one: "
                                            r"quintic, trig, torque-change"):
        mj.plan(k, method="exact")([1.0])
    with pytest.raises(mj.InputError, match=r"derivative: expected 0 \(position\) to 5, got 7"):
        q([1.0], derivative=7)


def test_tolerance_band_needs_a_method_that_uses_bands():
    k = mj.load_knots(PUMA)
    with pytest.raises(mj.InputError, match=r"knot_tolerance: the exact method does not use tolerance bands; "
                                            r"methods that do: quintic, tolerance"):
        mj.plan(k, method="exact", knot_tolerance=1.0)
    t = mj.plan(k, method="tolerance", knot_tolerance=5.0)
    assert float(t.score.knot_error_max.max()) <= 5.0 + 1e-9


# ---------------------------------------------------------------------------
# batches: many tables on the same times, one factorization


@pytest.mark.parametrize("method", ["exact", "quintic", "trig", "soft", "tolerance"])
def test_batch_rows_equal_single_plans(method):
    k = mj.load_knots(PUMA).with_tolerance(3.0) if method == "tolerance" else mj.load_knots(PUMA)
    rng = np.random.default_rng(1)
    values = k.values[None] + rng.normal(0.0, 30.0, (7, k.n_knots, k.n_joints))
    batch = mj.plan(k, method=method, values=values)
    assert batch.positions.shape == (7, k.knot_index[-1] + 1, k.n_joints) and len(batch) == 7
    cost = batch.batch_score.cost
    assert cost.shape == (7, k.n_joints)
    for b in range(7):
        single = mj.plan(mj.Knots(times=k.times, values=values[b], sample_period=k.sample_period, joints=k.joints,
                                  tolerance=k.tolerance), method=method)
        np.testing.assert_allclose(batch.positions[b], single.positions, rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch[b].positions, single.positions, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cost[b], single.score.cost, rtol=1e-9)
        np.testing.assert_allclose(batch[b].score.knot_error_max, single.score.knot_error_max, atol=1e-9)
        if method == "exact":  # one LU, each column solved alone: bit for bit
            assert np.array_equal(batch.positions[b], single.positions)


def test_batch_refuses_bad_values_and_single_table_serializers():
    k = mj.load_knots(PUMA)
    with pytest.raises(mj.InputError, match=r"values: expected shape \(B, 8, 6\)"):
        mj.plan(k, method="exact", values=np.zeros((2, 7, 6)))
    bad = np.zeros((2, 8, 6))
    bad[1, 3, 2] = math.inf
    with pytest.raises(mj.InputError, match=r"values\[1\]\[3\]\[2\]: expected a finite number, got inf"):
        mj.plan(k, method="exact", values=bad)
    batch = mj.plan(k, method="exact", values=np.stack([k.values, k.values]))
    with pytest.raises(mj.InputError, match=r"report: a batch of 2 tables has no single report; index it"):
        mj.report(batch)
    with pytest.raises(mj.InputError, match=r"folder: a batch of 2 tables has no single folder; index it"):
        mj.write(batch, "unused")
    assert mj.report(batch[1])["joints"][0]["cost"] == pytest.approx(mj.report(batch[0])["joints"][0]["cost"])


# ---------------------------------------------------------------------------
# layering


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def test_only_the_cli_imports_typer_or_rich():
    for path in PACKAGE.rglob("*.py"):
        if "cli" in path.relative_to(PACKAGE).parts[:1]:
            continue
        bad = {m for m in imports_of(path) if m.split(".")[0] in ("typer", "rich", "click")}
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_solvers_import_no_other_solver_nor_metrics_nor_output():
    solvers = [p for p in (PACKAGE / "solvers").glob("*.py") if p.stem not in ("__init__", "base")]
    names = {f"minjerk_cli.solvers.{p.stem}" for p in solvers}
    for path in solvers:
        mods = imports_of(path)
        own = f"minjerk_cli.solvers.{path.stem}"
        assert not {m for m in mods if m in names and m != own}, path
        assert not any(m.startswith(("minjerk_cli.core.metrics", "minjerk_cli.output", "minjerk_cli.api",
                                     "minjerk_cli.cli")) for m in mods), path
        assert "minjerk_cli.model.grid.seconds" not in mods, path


def test_core_prints_nothing_and_matplotlib_only_in_plotting():
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "cli":
            continue
        text = path.read_text(encoding="utf-8")
        assert not re.search(r"^\s*print\(", text, flags=re.M), rel
        if rel.parts[:2] != ("output", "plots"):
            assert not any(m.startswith("matplotlib") for m in imports_of(path)), rel


def test_cli_package_has_no_import_cycle():
    """Command modules register on cli.app; cli/__init__ imports them, never the other way round."""
    for path in (PACKAGE / "cli").glob("*.py"):
        if path.stem in ("__init__", "app", "lib"):  # lib: the library's names, loaded on first use
            continue
        assert "minjerk_cli.cli.app" in imports_of(path) or path.stem == "common", path
        assert not any(m == "minjerk_cli.cli" or m.startswith("minjerk_cli.cli.__init__") for m in imports_of(path))


def test_a_batch_member_has_its_own_diagnostics():
    k = mj.load_knots(PUMA).with_tolerance(3.0)
    values = k.values[None] + np.random.default_rng(1).normal(0.0, 30.0, (3, k.n_knots, k.n_joints))
    batch = mj.plan(k, method="tolerance", values=values)
    single = mj.plan(mj.Knots(times=k.times, values=values[1], sample_period=k.sample_period, joints=k.joints,
                              tolerance=k.tolerance), method="tolerance")
    assert mj.report(batch[1])["solver_info"]["knots_on_bound"] == mj.report(single)["solver_info"]["knots_on_bound"]
    net = mj.plan(mj.load_knots(PUMA), method="network", values=values, restarts=0)
    assert len(net[2].diagnostics.distance_to_optimum) == 6
    assert len(mj.report(net[2])["solver_info"]["tolerance_units"]) == 6


def test_joint_limits_built_by_hand_are_checked():
    from minjerk_cli.model.limits import JointLimits

    inf = np.inf
    with pytest.raises(mj.InputError, match=r"limits\.velocity: has 1 values but the table has 2 joints"):
        mj.Knots(**GOOD, limits=JointLimits([-inf] * 2, [inf] * 2, [1.0], [inf] * 2, [inf] * 2))
    with pytest.raises(mj.InputError, match=r"limits\.elbow\.jerk: must be positive, got -1"):
        mj.Knots(**GOOD, limits=JointLimits([-inf] * 2, [inf] * 2, [inf] * 2, [inf] * 2, [inf, -1.0]))


def test_knots_yaml_keeps_boundary_states(tmp_path):
    from minjerk_cli.output.knots_yaml import knots_yaml

    k = mj.Knots(**GOOD, start={"velocity": [5.0, 0.0]})
    path = tmp_path / "k.yaml"
    path.write_text(knots_yaml(k))
    again = mj.load_knots(path)
    assert again.start.velocity.tolist() == [5.0, 0.0] and again.end.at_rest


def test_network_tolerance_is_floored_at_rounding():
    """A tiny move on a large offset: the relative tolerance cannot ask for less than rounding allows."""
    k = mj.Knots(times=[0, 1, 2], values=[[90.0], [90.0 + 1e-4], [90.0]], sample_period=0.1)
    assert mj.plan(k, method="network").diagnostics.converged is True
    z = mj.Knots(times=[0, 1, 2], values=[[0.0], [0.0], [0.0]], sample_period=0.1)
    assert mj.plan(z, method="network").diagnostics.converged is True
