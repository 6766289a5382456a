"""The PNG plots of the package ``minjerk_cli.output.plots``.

The figures are checked through their artists (built by the figure modules'
own builders, without rendering where possible) and the written files
through their PNG signature and decoded size.  The trajectory is the quintic
spline through the PUMA 560 knots of Simon (1993), Table 1.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from minjerk_cli.output import plots as P
from minjerk_cli.output.plots import _canvas, compare, plan, sweep

PUMA_KNOTS = np.array([[10, 15, 45, 5, 10, 6], [60, 25, 180, 20, 30, 40], [75, 30, 200, 60, -40, 80],
                       [130, -45, 120, 110, -60, 70], [110, -55, 15, 20, 10, -10], [100, -70, -10, 60, 50, 10],
                       [-10, -10, 100, -100, -40, 30], [-50, 10, 50, -30, 10, 20]], dtype=float)
KNOT_TIMES = np.arange(8) * 5.0
JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
INF = np.inf


def puma(samples: int = 71) -> dict:
    from minjerk_cli.splines.quintic import QuinticSpline

    times = np.linspace(0.0, 35.0, samples)
    spline = QuinticSpline(KNOT_TIMES, PUMA_KNOTS)
    return {"times": times, "positions": spline(times),
            "derivatives": {q: spline(times, k) for k, q in enumerate(P.QUANTITIES[1:], start=1)},
            "knot_times": KNOT_TIMES, "knot_values": PUMA_KNOTS}


@pytest.fixture(scope="module")
def data():
    return puma()


def limits(**given):
    """Joint limits as the plots read them: the five per-joint arrays of ``JointLimits``, nothing else.

    A plain namespace, not ``JointLimits`` itself: the plots package depends on
    no model type, only on these attribute names.
    """
    fields = {"position_min": -INF, "position_max": INF, "velocity": INF, "acceleration": INF, "jerk": INF}
    arrays = {k: np.full(6, v, dtype=float) for k, v in fields.items()}
    for key, (j, value) in given.items():
        arrays[key][j] = value
    return SimpleNamespace(**arrays)


def joint_figure(data, units="deg", title="PUMA", **extra):
    """The reusable joint figure of plot_plan, built but not rendered."""
    Figure, Canvas, _ = _canvas._mpl()
    plan_data = plan._PlanData(joints=JOINTS, units=units, title=title, **data, **extra)
    return plan._JointFigure(plan_data, Figure, Canvas), plan_data


def overview_figure(data, **extra):
    Figure, Canvas, _ = _canvas._mpl()
    plan_data = plan._PlanData(joints=JOINTS, units="deg", title="PUMA", **data, **extra)
    return plan._overview_figure(plan_data, Figure, Canvas)


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) of a PNG, after checking its signature and decoding it."""
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == PNG_SIGNATURE, path
    pixels = imread(path)
    assert pixels.ndim == 3 and pixels.shape[2] in (3, 4)
    return pixels.shape[1], pixels.shape[0]


# ---------------------------------------------------------------------------
# files


@pytest.fixture(scope="module")
def written(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("plan")
    viol = [SimpleNamespace(joint="j1", quantity="velocity", time=28.0, peak=25.84, limit=25.0)]
    paths = P.plot_plan(out, units="deg", title="PUMA 560 knots (Simon 1993, Table 1) (exact)", joints=JOINTS,
                        limits=limits(velocity=(0, 25.0)), violations=viol,
                        unconverged=[False, False, True, False, False, False], **data)
    return out, paths


def test_plot_plan_writes_one_png_per_joint_and_an_overview(written):
    out, paths = written
    assert [p.name for p in paths] == [f"joint_{j}.png" for j in JOINTS] + ["overview.png"]
    for path in paths:
        assert path.parent == out and path.is_file()
        width, height = png_size(path)
        assert 500 < width < 2000 and 400 < height < 2000, (path.name, width, height)
    # the joint figures share one layout, so they all have the same size
    assert len({png_size(p) for p in paths[:-1]}) == 1
    assert not list(out.glob(".*.tmp")), "temporary files left behind"


def test_names_that_sanitise_alike_keep_their_own_files(tmp_path):
    d = puma(21)
    two = {**d, "positions": d["positions"][:, :2], "knot_values": d["knot_values"][:, :2],
           "derivatives": {q: v[:, :2] for q, v in d["derivatives"].items()}}
    paths = P.plot_plan(tmp_path, joints=["a/b", "a b"], units="", title="t", **two)
    assert [p.name for p in paths] == ["joint_a_b.png", "joint_a_b_2.png", "overview.png"]
    assert P.safe_name("x:y z") == "x_y_z" and P.safe_name("///") == "_" and P.safe_name("") == "joint"


def test_plot_compare_writes_one_figure_of_all_methods(tmp_path, data):
    two = slice(0, 2)
    methods = {"quintic": {"position": data["positions"][:, two], **{q: v[:, two] for q, v in
                                                                     data["derivatives"].items()}},
               "shifted": {"position": data["positions"][:, two] + 1,
                           **{q: 0.9 * v[:, two] for q, v in data["derivatives"].items()}}}
    args = (data["times"], methods, KNOT_TIMES, PUMA_KNOTS[:, two], JOINTS[two], "deg")
    path = P.plot_compare(tmp_path / "compare.png", *args)
    assert path == tmp_path / "compare.png"
    width, height = png_size(path)
    assert width > height  # four columns, two rows
    path.unlink()
    # a folder means compare.png inside it
    assert P.plot_compare(tmp_path, *args) == path and path.is_file()


def test_plot_sweep_and_energy_write_pngs(tmp_path):
    v = np.linspace(1, 2, 5)
    path = P.plot_sweep(tmp_path / "sweep.png", "network.tau", v, np.outer(v, [1, 2]), 0.1 * np.outer(v, [1, 1]),
                        0.2 * np.outer(v, [1, 1]), ["a", "b"], "mm")
    png_size(path)
    t = np.linspace(0, 10, 200)
    path = P.plot_energy(tmp_path / "energy.png", t, np.exp(-np.outer(t, [1, 2])), ["a", "b"])
    png_size(path)


@pytest.mark.slow
def test_no_pyplot_and_no_matplotlib_until_used():
    code = textwrap.dedent("""
        import sys
        from minjerk_cli.output import plots
        assert "matplotlib" not in sys.modules
        import numpy as np
        from pathlib import Path
        import tempfile
        t = np.linspace(0, 1, 11)
        with tempfile.TemporaryDirectory() as d:
            plots.plot_energy(Path(d) / "e.png", t, np.exp(-t)[:, None], ["a"])
        assert "matplotlib.figure" in sys.modules
        assert "matplotlib.pyplot" not in sys.modules
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def test_importing_the_plots_package_imports_no_matplotlib():
    """The package and every module in it import matplotlib (and PIL) only when a figure is made."""
    code = textwrap.dedent("""
        import importlib, pkgutil, sys
        import minjerk_cli.output.plots as plots
        names = [m.name for m in pkgutil.iter_modules(plots.__path__, plots.__name__ + ".")]
        assert len(names) >= 5, names
        for name in names:
            importlib.import_module(name)
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in ("matplotlib", "PIL"))
        assert not loaded, loaded
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


def imports(path: Path) -> list[tuple[str, int, bool]]:
    """(module, line, inside a function) of every import statement of a source file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    lazy = {id(node) for func in ast.walk(tree) if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef))
            for node in ast.walk(func)}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno, id(node) in lazy) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path.name}:{node.lineno}: relative import"
            out.append((node.module, node.lineno, id(node) in lazy))
    return out


def test_plots_modules_import_no_project_module_but_files_and_errors():
    """The canvas imports no other module of the package; no module imports a project module but the
    package's own, ``output.files``, ``errors`` and ``resources``; inside functions only matplotlib and PIL
    are imported."""
    package = Path(P.__file__).parent
    project = {"minjerk_cli.output.files", "minjerk_cli.errors", "minjerk_cli.resources"}
    for path in sorted(package.glob("*.py")):
        for mod, line, inside_function in imports(path):
            where = f"{path.name}:{line} imports {mod}"
            heavy = mod.split(".")[0] in ("matplotlib", "PIL")
            assert heavy == inside_function, where
            if mod.startswith("minjerk_cli"):
                sibling = mod.startswith(f"{P.__name__}.")
                assert mod in project or sibling, where
                assert not (sibling and path.stem == "_canvas"), where


# ---------------------------------------------------------------------------
# joint figure content


def test_joint_figure_has_four_panels_on_one_time_axis(data):
    jf, _ = joint_figure(data)
    fig = jf.update(0)
    assert len(fig.axes) == 4
    bottom = fig.axes[-1]
    for ax in fig.axes[:-1]:
        assert ax.get_shared_x_axes().joined(ax, bottom)
    assert bottom.get_xlabel() == "time (s)"
    assert bottom.get_xlim() == (0.0, 35.0)
    # the trajectory of each panel is the joint's series
    for q in P.QUANTITIES:
        x, y = jf.lines[q].get_data()
        series = data["positions"] if q == "position" else data["derivatives"][q]
        np.testing.assert_array_equal(y, series[:, 0])
        np.testing.assert_array_equal(x, data["times"])
    # knots on the position panel, knot-time lines on every panel
    np.testing.assert_array_equal(jf.knots.get_xdata(), KNOT_TIMES)
    np.testing.assert_array_equal(jf.knots.get_ydata(), PUMA_KNOTS[:, 0])
    for ax in fig.axes:
        assert any(np.array_equal(np.asarray(line.get_xdata())[::3], KNOT_TIMES) for line in ax.get_lines())


@pytest.mark.parametrize("units, expected", [
    ("mm", ["position (mm)", "velocity (mm/s)", "acceleration (mm/s²)", "jerk (mm/s³)"]),
    ("deg", ["position (deg)", "velocity (deg/s)", "acceleration (deg/s²)", "jerk (deg/s³)"]),
    ("", ["position", "velocity", "acceleration", "jerk"]),
])
def test_y_labels_follow_the_units(data, units, expected):
    jf, _ = joint_figure(data, units=units)
    assert [jf.ylabels[q].get_text() for q in P.QUANTITIES] == expected
    assert not any("angle" in t.get_text() for t in jf.ylabels.values())


def test_limit_lines_drawn_where_limits_are_finite(data):
    lim = limits(velocity=(0, 25.0), acceleration=(1, 9.0), position_min=(0, -60.0), position_max=(0, 140.0))
    jf, _ = joint_figure(data, limits=lim)
    jf.update(0)
    assert jf.limit_lines["velocity"].get_visible()
    assert sorted(np.asarray(jf.limit_lines["velocity"].get_ydata())[::3]) == [-25.0, 25.0]
    assert sorted(np.asarray(jf.limit_lines["position"].get_ydata())[::3]) == [-60.0, 140.0]
    assert not jf.limit_lines["acceleration"].get_visible()  # joint 0 has no acceleration limit
    lo, hi = jf.axes[1].get_ylim()
    assert lo <= -25.0 and hi >= 25.0, "limit lines must be inside the view"
    jf.update(1)
    assert jf.limit_lines["acceleration"].get_visible()
    assert sorted(np.asarray(jf.limit_lines["acceleration"].get_ydata())[::3]) == [-9.0, 9.0]
    assert not jf.limit_lines["velocity"].get_visible()
    # the legend explains the dashed line
    assert "limit" in [t.get_text() for t in jf.legend.get_texts()]


def test_violations_are_marked_in_red(data):
    vel = data["derivatives"]["velocity"][:, 0]
    k = int(np.argmax(np.abs(vel)))
    viol = [SimpleNamespace(joint="j1", quantity="velocity", time=float(data["times"][k]), peak=float(abs(vel[k])),
                            limit=20.0),
            {"joint": "j2", "quantity": "position", "time": 10.0, "peak": 30.0, "limit": 28.0}]  # dicts work too
    jf, _ = joint_figure(data, limits=limits(velocity=(0, 20.0), position_max=(1, 28.0)), violations=viol)
    jf.update(0)
    x, y = jf.marks["velocity"].get_data()
    assert list(x) == [data["times"][k]]
    assert y[0] == pytest.approx(vel[k])  # on the side of the curve: the peak of PUMA j1 is negative
    assert y[0] < 0
    note = jf.notes["velocity"]
    assert "velocity limit exceeded" in note.get_text() and "deg/s" in note.get_text()
    assert note.get_color() == plan._ALERT
    assert jf.notes["position"].get_text() == ""
    assert len(jf.marks["position"].get_xdata()) == 0
    jf.update(1)
    assert list(jf.marks["position"].get_ydata()) == [30.0]
    assert "position limit exceeded" in jf.notes["position"].get_text()
    assert jf.notes["velocity"].get_text() == ""
    # the overview names the violated quantities in red
    titles = [ax.get_title() for ax in overview_figure(data, violations=viol).axes if ax.get_visible()]
    assert "limit exceeded: velocity" in titles[0] and "limit exceeded: position" in titles[1]


def test_unconverged_joints_are_marked(data):
    flags = [False, False, True, False, False, False]
    jf, _ = joint_figure(data, unconverged=flags)
    jf.update(2)
    assert "(NOT CONVERGED)" in jf.joint_title.get_text()
    assert jf.joint_title.get_color() == plan._ALERT
    jf.update(0)
    assert "(NOT CONVERGED)" not in jf.joint_title.get_text()
    assert jf.joint_title.get_color() == "black"
    axes = [ax for ax in overview_figure(data, unconverged=flags).axes if ax.get_visible()]
    marked = [ax.title.get_text() for ax in axes if "(NOT CONVERGED)" in ax.title.get_text()]
    assert marked == ["j3 (NOT CONVERGED)"]
    assert axes[2].title.get_color() == plan._ALERT and axes[0].title.get_color() == "black"


def test_moved_knots_are_drawn_beside_the_knots(data):
    targets = PUMA_KNOTS + 2.0
    jf, _ = joint_figure(data, knot_targets=targets)
    jf.update(3)
    np.testing.assert_array_equal(jf.targets.get_ydata(), targets[:, 3])
    np.testing.assert_array_equal(jf.knots.get_ydata(), PUMA_KNOTS[:, 3])
    assert jf.targets.get_markerfacecolor() != "none"
    assert "knots as placed (tolerance)" in [t.get_text() for t in jf.legend.get_texts()]


def test_long_title_is_wrapped_inside_the_figure(data, tmp_path):
    title = " ".join(["a very long knot table name"] * 12)
    jf, _ = joint_figure(data, title=title)
    text = jf.suptitle.get_text()
    assert text.count("\n") >= 2
    assert text.replace("\n", " ") == title
    jf.render(0)  # renders; the text must fit the figure
    renderer = jf.fig.canvas.get_renderer()
    box = jf.suptitle.get_window_extent(renderer)
    assert box.x0 >= 0 and box.x1 <= jf.fig.bbox.width
    # and it leaves room for the panels
    assert box.y0 > jf.axes[0].get_window_extent(renderer).y1


def test_user_text_is_never_mathtext(tmp_path):
    d = puma(21)
    one = {**d, "positions": d["positions"][:, :1], "knot_values": d["knot_values"][:, :1],
           "derivatives": {q: v[:, :1] for q, v in d["derivatives"].items()}}
    # "$\\frac$" is malformed mathtext: drawing it as math would raise
    paths = P.plot_plan(tmp_path, joints=["$\\frac$"], units="$/rev", title="price $\\frac$ and $5", **one)
    assert [p.name for p in paths] == ["joint__frac_.png", "overview.png"]
    assert all(p.is_file() for p in paths)


def test_background_reuse_gives_the_same_pixels_as_a_fresh_figure(data):
    """Rendering joint 2 after joints 0 and 1 must not leave anything of them behind."""
    with _canvas._mpl()[2]:
        reused, _ = joint_figure(data, limits=limits(velocity=(0, 25.0)))
        for j in (0, 1):
            reused.render(j)
        a = np.asarray(reused.render(2).canvas.buffer_rgba()).copy()
        fresh, _ = joint_figure(data, limits=limits(velocity=(0, 25.0)))
        b = np.asarray(fresh.render(2).canvas.buffer_rgba())
    np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------------
# decimation


def test_decimation_keeps_extremes_knots_and_ends_exactly():
    n = 1_000_001
    t = np.linspace(0.0, 35.0, n)
    rng = np.random.default_rng(7)
    y = np.sin(t) + 1e-3 * rng.standard_normal(n)
    y[123_457] = 5.0  # a one-sample spike, the kind a uniform stride would hide
    y[876_543] = -4.0
    keep_t = KNOT_TIMES
    tx, yx = P.decimate(t, y, keep_times=keep_t)
    assert tx.size <= P.MAX_POINTS + keep_t.size
    assert yx.max() == y.max() == 5.0 and yx.min() == y.min() == -4.0
    assert tx[0] == t[0] and tx[-1] == t[-1]
    assert np.all(np.diff(tx) > 0)
    for k in keep_t:
        assert np.any(tx == t[np.argmin(np.abs(t - k))])
    # every bucket's min and max survive, so no peak is lost anywhere
    idx = P.decimate_index(y, 1000)
    width = -(-n // ((1000 - 2) // 2))
    for start in range(0, n, 97 * width):
        seg = y[start:start + width]
        assert seg.max() in y[idx] and seg.min() in y[idx]
    # short series pass through untouched
    np.testing.assert_array_equal(P.decimate_index(np.arange(10.0)), np.arange(10))


def test_plan_data_decimates_every_joint_and_keeps_its_peaks():
    d = puma(200_001)
    d["derivatives"]["jerk"][77_777, 4] = 1e6  # a spike on one joint only
    plan_data = plan._PlanData(joints=JOINTS, units="deg", title="", **d)
    for j in range(6):
        x, y = plan_data.line("jerk", j)
        assert x.size <= P.MAX_POINTS + KNOT_TIMES.size
        col = d["derivatives"]["jerk"][:, j]
        assert y.max() == col.max() and y.min() == col.min()
    assert plan_data.line("jerk", 4)[1].max() == 1e6


# ---------------------------------------------------------------------------
# sweep


def sweep_figure(values, cost, rms, worst, units="deg"):
    Figure, Canvas, rc = _canvas._mpl()
    with rc:
        fig = sweep._sweep_figure(Figure, Canvas, "network.gain", values, cost, rms, worst, ["j1", "j2"], units)
        fig.canvas.draw()
    return fig


def test_flat_sweep_looks_flat():
    values = np.linspace(0.1, 1.0, 8)
    noise = 1e-12 * np.random.default_rng(3).standard_normal((8, 2))
    cost = 1234.5 * (1 + noise)
    rms = 1e-13 * np.abs(noise) * 1e12  # exact-solver round-off
    worst = np.full((8, 2), 3e-13)
    fig = sweep_figure(values, cost, rms, worst)
    cost_ax, err_ax = fig.axes
    for ax in (cost_ax, err_ax):
        assert ax.yaxis.get_offset_text().get_text() == "", ax.get_ylabel()
        labels = [t.get_text() for t in ax.get_yticklabels()]
        assert len(set(labels)) == len(labels) > 1  # readable, distinct tick labels
    lo, hi = cost_ax.get_ylim()
    assert lo < 1234.5 < hi
    assert hi - lo >= 1e-3 * 1234.5, "the cost axis zooms into round-off"
    lo, hi = err_ax.get_ylim()
    assert lo <= 0 <= hi and hi - lo >= 1e-4, "the error axis zooms into round-off"


def test_nearly_flat_sweep_has_no_offset_text():
    """Real but tiny variation: plain tick labels, never "+1.2345e3" above the axis."""
    values = np.linspace(0.1, 1.0, 8)
    cost = 1234.5 * (1 + 1e-7 * np.outer(np.arange(8), [1, 2]))
    fig = sweep_figure(values, cost, 0 * cost + 0.5, 0 * cost + 0.7)
    ax = fig.axes[0]
    assert ax.yaxis.get_offset_text().get_text() == ""
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert all(lab.startswith("1234.") for lab in labels), labels  # the full value, not an offset
    assert len(set(labels)) == len(labels)


def test_varying_sweep_keeps_its_scale():
    values = np.linspace(0.1, 1.0, 8)
    cost = np.outer(values, [100, 200])
    fig = sweep_figure(values, cost, 0.01 * cost, 0.02 * cost)
    lo, hi = fig.axes[0].get_ylim()
    assert lo <= 10 and hi >= 200 and hi < 400
    assert fig.axes[0].yaxis.get_offset_text().get_text() == ""
    assert fig.axes[1].get_ylabel() == "knot error (deg)"
    assert fig.axes[0].get_ylabel() == "jerk cost (deg²/s⁵)"


# ---------------------------------------------------------------------------
# compare


def compare_figure(n_joints: int):
    d = puma(71)
    reps = -(-n_joints // 6)
    pos = np.tile(d["positions"], reps)[:, :n_joints]
    derivs = {q: np.tile(v, reps)[:, :n_joints] for q, v in d["derivatives"].items()}
    methods = {"a": {"position": pos, **derivs}, "b": {"position": pos + 1, **derivs}}
    Figure, Canvas, rc = _canvas._mpl()
    with rc:
        return compare._compare_figure(Figure, Canvas, d["times"], methods, KNOT_TIMES,
                                 np.tile(PUMA_KNOTS, reps)[:, :n_joints], [f"q{j}" for j in range(n_joints)], "mm")


def test_compare_grid_has_a_row_per_joint_and_four_quantities():
    fig = compare_figure(6)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 6 * 4
    assert [ax.get_title() for ax in axes[:4]] == ["position (mm)", "velocity (mm/s)", "acceleration (mm/s²)",
                                                   "jerk (mm/s³)"]
    assert [axes[4 * j].get_ylabel() for j in range(6)] == [f"q{j}" for j in range(6)]
    assert all(len([ln for ln in ax.get_lines() if ln.get_zorder() >= 3 and ln.get_zorder() < 20]) == 2
               for ax in axes)
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == ["a", "b", "knots"]


def test_compare_stays_legible_for_many_joints():
    n = P.COMPARE_MAX_ROWS + 1  # just past one column group
    fig = compare_figure(n)
    width, height = fig.get_size_inches()
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == n * 4
    rows = len({round(ax.get_position().y0, 6) for ax in visible})
    assert rows < n, "more joints than rows fit: a second column group"
    assert height / rows >= 1.5, "rows squashed"
    assert height <= 2.2 * P.COMPARE_MAX_ROWS + 2
    assert width / (4 * -(-n // rows)) >= 2.5, "columns squashed"


def test_every_interval_beyond_a_limit_is_shaded(data):
    from minjerk_cli.model.score import Interval, Violation

    step = float(data["times"][1] - data["times"][0])
    two = Violation("j1", "velocity", 25.84, 20.0, 28.0, 0, (Interval(3.0, 6.0, 22.0, 4.5), Interval(26.0, 30.0, 25.84, 28.0)), 2)
    as_json = {"joint": "j2", "quantity": "position", "time": 10.0, "peak": 30.0, "limit": 28.0,
               "intervals": [{"start": 9.0, "end": 11.0, "peak": 30.0, "time": 10.0, "limit": 28.0}],
               "interval_count": 1}
    bare = SimpleNamespace(joint="j3", quantity="jerk", time=12.5, peak=9.0, limit=5.0)  # no intervals: its sample
    jf, _ = joint_figure(data, limits=limits(velocity=(0, 20.0)), violations=[two, as_json, bare])
    jf.update(0)
    bands = [p.vertices[:, 0] for p in jf.shades["velocity"].get_paths()]
    assert [(b.min(), b.max()) for b in bands] == [(3.0 - step / 2, 6.0 + step / 2), (26.0 - step / 2, 30.0 + step / 2)]
    assert all(p.vertices[:, 1].min() == 0.0 and p.vertices[:, 1].max() == 1.0 for p in jf.shades["velocity"].get_paths())
    assert jf.shades["velocity"].get_transform() is not None and not jf.shades["position"].get_paths()
    assert "in 2 intervals" in jf.notes["velocity"].get_text()
    jf.update(1)
    assert [(p.vertices[:, 0].min(), p.vertices[:, 0].max()) for p in jf.shades["position"].get_paths()] == \
        [(9.0 - step / 2, 11.0 + step / 2)]
    assert not jf.shades["velocity"].get_paths() and "intervals" not in jf.notes["position"].get_text()
    jf.update(2)
    (only,) = jf.shades["jerk"].get_paths()
    assert (only.vertices[:, 0].min(), only.vertices[:, 0].max()) == (12.5 - step / 2, 12.5 + step / 2)
    # the overview shades the position intervals of each joint
    overview = overview_figure(data, violations=[two, as_json])
    shaded = [len(ax.collections) for ax in overview.axes if ax.get_visible()]
    assert shaded[1] == 1 and shaded[0] == 0


def test_the_legend_shows_the_band_with_the_marker(data):
    viol = [SimpleNamespace(joint="j1", quantity="velocity", time=28.0, peak=25.84, limit=25.0)]
    jf, _ = joint_figure(data, limits=limits(velocity=(0, 25.0)), violations=viol)
    assert "limit exceeded" in [t.get_text() for t in jf.legend.get_texts()]
