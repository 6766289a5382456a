"""PNG plots: planned trajectories, method comparisons, sweeps and network energy.

matplotlib is imported only inside these functions, so a run without plots
never pays for it, and only its object-oriented core is used: a
:class:`~matplotlib.figure.Figure` on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`.  pyplot would
select a GUI backend, keep a global registry of figures and cost import time
for nothing here.

Plots are part of every ``minjerk plan`` run, so they are built for speed:

* one figure serves all joints: creating axes costs more than drawing them,
  and the parts every joint shares (time axis, knot lines, legend, title) are
  rendered once into a background that each joint restores before drawing
  its own artists;
* artists are few (knot lines are one NaN-separated line per panel, not one
  line per knot; upper panels draw their time grid as one line instead of
  unlabelled ticks) and the layout is computed, not measured with
  ``tight_layout``;
* long series are decimated to at most :data:`MAX_POINTS` points per line by
  a per-bucket min/max rule that keeps every peak;
* PNGs are encoded from the Agg buffer as 256-colour palette images (the
  plots hold about 200 distinct colours), twice as fast as RGBA;
* the garbage collector is paused while figures are built and drawn.

Every figure is written atomically (temporary name, then rename), so a
reader never sees half a PNG.
"""

from __future__ import annotations

import gc
import math
import re
import textwrap
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from minjerk_cli.output.files import atomic_open

__all__ = [
    "DPI",
    "MAX_POINTS",
    "QUANTITIES",
    "decimate",
    "decimate_index",
    "plot_compare",
    "plot_energy",
    "plot_plan",
    "plot_sweep",
    "safe_name",
]

#: A line never has more points than this (plus the knot samples): a figure is
#: well under 1000 pixels wide, so more points only cost rendering time.
MAX_POINTS = 4000
#: Resolution of every PNG; figure sizes below are in inches.
DPI = 100
#: The four stacked panels of a joint figure, in derivative order.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")
#: A series whose range is below this fraction of its magnitude is drawn as
#: flat: otherwise the axis zooms into round-off and shows noise as a trend.
FLAT_RTOL = 1e-9
#: Values this small (in the series' units) count as exactly zero when an
#: axis decides whether it is flat; knot errors of an exact solver live there.
ZERO_ATOL = 1e-9
#: A figure of all methods grows one row per joint up to this many rows; more
#: joints continue in a further column group instead of squashing the rows.
COMPARE_MAX_ROWS = 10

_SUFFIX = ("", "/s", "/s²", "/s³")
_TRAJ_COLOR = "tab:blue"
_LIMIT_COLOR = "tab:red"
_ALERT = "#c00000"
_KNOT_LINE = "0.55"
_NOT_CONVERGED = "(NOT CONVERGED)"

# A user's matplotlibrc must not change what (or whether) we can render:
# usetex would need a LaTeX install and be slow; offsets make flat data look
# like a trend and make tick labels unreadable without the offset text.
_RC = {
    "text.usetex": False,
    "axes.formatter.useoffset": False,
    "axes.unicode_minus": True,
    "path.simplify": True,
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "figure.titlesize": 11.0,
    # opaque white: the PNGs are written without an alpha channel
    "figure.facecolor": "white",
    "axes.facecolor": "white",
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    # a fixed title height skips measuring every tick label on each draw
    "axes.titley": 1.0,
    "axes.titlepad": 4.0,
}


def _mpl():
    """The Figure and canvas classes and the context to build and draw in.

    matplotlib is imported here, on first use only: a run without plots never
    pays for it.  The context applies :data:`_RC` and pauses the garbage
    collector (see :func:`_quiet_gc`).
    """
    with _quiet_gc():  # the import allocates as much as a figure
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

    return Figure, FigureCanvasAgg, _context(matplotlib.rc_context(_RC))


@contextmanager
def _context(rc):
    with rc, _quiet_gc():
        yield


@contextmanager
def _quiet_gc():
    """The cyclic garbage collector paused while figures are built and drawn.

    matplotlib allocates tens of thousands of small objects per figure; each
    collection then rescans every object of the process (scipy, polars, ...),
    which costs a sixth of the plotting time in a full ``minjerk plan`` run.
    Nothing is lost: the collector runs again afterwards.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _new_figure(Figure, Canvas, width: float, height: float):
    fig = Figure(figsize=(width, height), dpi=DPI)
    Canvas(fig)
    return fig


def _fixed_labels(ax, *, x_pt: float = -46.0, y_pt: float = -24.0, nbins: int = 5, x_nbins: int | None = None
                  ) -> None:
    """Axis labels at fixed offsets from the axes and a bounded number of ticks.

    matplotlib otherwise places each label by measuring the tick labels of the
    axes and of every axes sharing it, on every draw, a large part of drawing
    a stacked figure; and every tick is an object built and drawn.
    """
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_label_coords(0.0, 0.5, transform=_offset(ax, x_pt, 0))
    ax.xaxis.set_label_coords(0.5, 0.0, transform=_offset(ax, 0, y_pt))
    ax.yaxis.set_major_locator(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]))
    if x_nbins is not None:
        ax.xaxis.set_major_locator(MaxNLocator(nbins=x_nbins, steps=[1, 2, 2.5, 5, 10]))


def _offset(ax, dx_pt: float, dy_pt: float):
    """Axes coordinates shifted by a fixed number of points."""
    from matplotlib.transforms import offset_copy

    return offset_copy(ax.transAxes, ax.get_figure(), x=dx_pt, y=dy_pt, units="points")


def _write(fig, path: Path, *, drawn: bool = False) -> Path:
    """Render ``fig`` (unless ``drawn``) and write its pixels as a PNG, atomically.

    The pixels are encoded straight from the Agg buffer instead of through
    ``print_png``, which would render the whole figure again (undoing the
    background reuse of the joint figures).  Plots are opaque, so the alpha
    channel is dropped, and they hold few distinct colours, so a 256-colour
    palette is exact to the eye and makes encoding about twice as fast and
    files about three times smaller; zlib level 1 because higher levels buy
    little on such images.
    """
    from PIL import Image

    canvas = fig.canvas
    if not drawn:
        canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    image = Image.frombuffer("RGBA", (rgba.shape[1], rgba.shape[0]), rgba, "raw", "RGBA", 0, 1).convert("RGB")
    image = image.quantize(256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    with atomic_open(path, "wb") as fh:
        image.save(fh, format="png", compress_level=1, dpi=(DPI, DPI))
    return path


# ---------------------------------------------------------------------------
# text


def safe_name(name: str) -> str:
    """A joint name made safe for a file name.

    Parameters
    ----------
    name : str
        Any joint name.

    Returns
    -------
    str
        ``name`` with every run of characters other than letters, digits,
        ``_``, ``.`` and ``-`` replaced by ``_`` (``"joint"`` if nothing is left).
    """
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "joint"


def _plain(text: str) -> str:
    # user text (titles, joint names, units) is never mathtext: a name such as
    # "$q_1$ cost $" would otherwise fail to parse at draw time
    return str(text).replace("$", r"\$")


def _label(units: str, quantity: str, order: int | None = None) -> str:
    """``"velocity (deg/s)"``; just the quantity when there are no units."""
    units = (units or "").strip()
    if not units:
        return quantity
    if order is None:
        order = QUANTITIES.index(quantity)
    return f"{quantity} ({_plain(units)}{_SUFFIX[order]})"


def _wrap(text: str, width_in: float, fontsize: float) -> str:
    # about 0.55 em per character for DejaVu Sans; 0.6 leaves a margin
    chars = max(20, int(width_in * 72.0 / (0.6 * fontsize)))
    return "\n".join(textwrap.wrap(_plain(text), chars)) or " "


def _number(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _field(item, name: str):
    # violations come as objects with attributes or as the dicts of
    # minjerk_cli.limits.violations / report.json
    if isinstance(item, Mapping):
        return item.get(name)
    return getattr(item, name, None)


# ---------------------------------------------------------------------------
# decimation


def decimate_index(values: np.ndarray, max_points: int = MAX_POINTS, keep: Sequence[int] | np.ndarray = ()
                   ) -> np.ndarray:
    """Indices of a long series that draw the same picture with few points.

    The samples are split into equal buckets and each bucket keeps its
    minimum and its maximum, so every peak (and the global extremes) survives
    exactly; the first and last samples and the ``keep`` indices are always
    kept.

    Parameters
    ----------
    values : ndarray, shape (n,)
        The series.
    max_points : int
        Largest number of points returned, not counting ``keep``.
    keep : sequence of int
        Indices that must be kept (the knot samples).

    Returns
    -------
    ndarray of int, increasing
        All of ``range(n)`` when ``n <= max_points``.
    """
    values = np.asarray(values)
    return _decimate_columns(values.reshape(values.shape[0], 1), max_points, keep)[0]


def _decimate_columns(values: np.ndarray, max_points: int = MAX_POINTS, keep=()) -> list[np.ndarray]:
    """:func:`decimate_index` of every column of ``values`` (n, J) in one pass."""
    n, n_cols = values.shape
    if n <= max_points:
        return [np.arange(n)] * n_cols
    buckets = max(1, (max_points - 2) // 2)
    width = -(-n // buckets)
    full = n // width
    # all columns at once: a (full, width, J) view is read in memory order,
    # a single strided column of a C-ordered (n, J) array is many times slower
    head = values[: full * width].reshape(full, width, n_cols)
    base = (np.arange(full) * width)[:, None]
    lo, hi = base + np.argmin(head, axis=1), base + np.argmax(head, axis=1)
    tail = values[full * width:]
    fixed = np.concatenate([[0, n - 1], np.clip(np.asarray(keep, dtype=np.int64).ravel(), 0, n - 1)])
    out = []
    for j in range(n_cols):
        parts = [fixed, lo[:, j], hi[:, j]]
        if tail.shape[0]:
            parts.append(full * width + np.array([np.argmin(tail[:, j]), np.argmax(tail[:, j])]))
        out.append(np.unique(np.concatenate(parts)))
    return out


def decimate(times: np.ndarray, values: np.ndarray, max_points: int = MAX_POINTS,
             keep_times: Sequence[float] | np.ndarray = ()) -> tuple[np.ndarray, np.ndarray]:
    """A long series reduced to at most about ``max_points`` points, peaks kept.

    Parameters
    ----------
    times : ndarray, shape (n,)
        Increasing sample times [s].
    values : ndarray, shape (n,)
        The series.
    max_points : int
        See :func:`decimate_index`.
    keep_times : sequence of float
        Times whose nearest samples are always kept (the knots).

    Returns
    -------
    times, values : ndarray
        The kept samples, in time order.
    """
    times = np.asarray(times, dtype=float)
    values = np.asarray(values)
    idx = decimate_index(values, max_points, _sample_index(times, keep_times))
    return times[idx], values[idx]


def _sample_index(times: np.ndarray, at) -> np.ndarray:
    """The nearest sample index of each time in ``at``."""
    at = np.asarray(at, dtype=float).ravel()
    if times.size == 0 or at.size == 0:
        return np.zeros(0, dtype=np.int64)
    right = np.clip(np.searchsorted(times, at), 1, max(1, times.size - 1))
    left = right - 1
    if times.size == 1:
        return np.zeros(at.size, dtype=np.int64)
    pick_left = np.abs(at - times[left]) <= np.abs(times[right] - at)
    return np.where(pick_left, left, right).astype(np.int64)


# ---------------------------------------------------------------------------
# axis limits


def _finite_range(arrays) -> tuple[float, float] | None:
    lo, hi = math.inf, -math.inf
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.size == 0:
            continue
        a = a[np.isfinite(a)]
        if a.size:
            lo, hi = min(lo, float(a.min())), max(hi, float(a.max()))
    return None if lo > hi else (lo, hi)


def _flat_band(lo: float, hi: float, zero_atol: float = 0.0) -> tuple[float, float] | None:
    """Y-limits for a series that is flat to round-off, or None if it is not flat."""
    mag = max(abs(lo), abs(hi))
    if mag <= zero_atol:
        return (-1e-3, 1e-3) if zero_atol > 0 else (-1.0, 1.0)
    if hi - lo > FLAT_RTOL * mag:
        return None
    centre = 0.5 * (lo + hi)
    half = 0.01 * abs(centre) if centre != 0 else 1.0
    return centre - half, centre + half


def _ylim(arrays, margin: float = 0.06, zero_atol: float = 0.0) -> tuple[float, float]:
    span = _finite_range(arrays)
    if span is None:
        return -1.0, 1.0
    lo, hi = span
    band = _flat_band(lo, hi, zero_atol)
    if band is not None:
        return band
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


def _apply_flat(ax, arrays, zero_atol: float = 0.0) -> None:
    """Keep matplotlib's autoscaling unless the data is flat to round-off."""
    span = _finite_range(arrays)
    if span is None:
        return
    band = _flat_band(*span, zero_atol)
    if band is not None:
        ax.set_ylim(*band)


# ---------------------------------------------------------------------------
# the per-joint figure


def _knot_segments(knot_times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y (axes fraction) of one NaN-separated line with a vertical stroke per knot."""
    k = np.asarray(knot_times, dtype=float).ravel()
    x = np.repeat(k, 3)
    y = np.tile([0.0, 1.0, np.nan], k.size)
    x[2::3] = np.nan
    return x, y


def _hlines(levels) -> tuple[np.ndarray, np.ndarray]:
    """x (axes fraction), y of one NaN-separated line with a full-width stroke per finite level."""
    levels = [float(v) for v in levels if v is not None and np.isfinite(v)]
    if not levels:
        return np.zeros(0), np.zeros(0)
    x = np.tile([0.0, 1.0, np.nan], len(levels))
    y = np.repeat(levels, 3)
    y[2::3] = np.nan
    return x, y


def _limit_levels(limits, quantity: str, j: int) -> list[float]:
    if limits is None:
        return []
    if quantity == "position":
        return [float(np.asarray(limits.position_min, dtype=float)[j]),
                float(np.asarray(limits.position_max, dtype=float)[j])]
    bound = float(np.asarray(getattr(limits, quantity), dtype=float)[j])
    return [-bound, bound]


def _has_limits(limits) -> bool:
    if limits is None:
        return False
    return any(np.isfinite(np.asarray(getattr(limits, name), dtype=float)).any()
               for name in ("position_min", "position_max", "velocity", "acceleration", "jerk"))


def _joint_index(joint, joints: Sequence[str]) -> int | None:
    if isinstance(joint, (int, np.integer)) and not isinstance(joint, bool):
        return int(joint) if 0 <= int(joint) < len(joints) else None
    try:
        return list(joints).index(str(joint))
    except ValueError:
        return None


def _violations_by_joint(violations, joints: Sequence[str]) -> dict[int, dict[str, list]]:
    out: dict[int, dict[str, list]] = {}
    for v in violations or ():
        j = _joint_index(_field(v, "joint"), joints)
        quantity = _field(v, "quantity")
        if j is None or quantity not in QUANTITIES:
            continue
        out.setdefault(j, {}).setdefault(quantity, []).append(v)
    return out


class _PlanData:
    """The inputs of :func:`plot_plan`, validated and decimated once."""

    def __init__(self, *, times, positions, derivatives, knot_times, knot_values, joints, units, title,
                 limits=None, violations=(), unconverged=None, knot_targets=None):
        self.times = np.asarray(times, dtype=float).ravel()
        n = self.times.size
        self.joints = [str(name) for name in joints]
        n_joints = len(self.joints)
        self.series = {"position": np.asarray(positions, dtype=float).reshape(n, n_joints)}
        for q in QUANTITIES[1:]:
            self.series[q] = np.asarray(derivatives[q], dtype=float).reshape(n, n_joints)
        self.knot_times = np.asarray(knot_times, dtype=float).ravel()
        self.knot_values = np.asarray(knot_values, dtype=float).reshape(self.knot_times.size, n_joints)
        self.knot_targets = (None if knot_targets is None
                             else np.asarray(knot_targets, dtype=float).reshape(self.knot_values.shape))
        self.units = units or ""
        self.title = str(title)
        self.limits = limits
        self.has_limits = _has_limits(limits)
        self.violations = _violations_by_joint(violations, self.joints)
        flags = [False] * n_joints if unconverged is None else [bool(u) for u in unconverged]
        self.unconverged = (flags + [False] * n_joints)[:n_joints]
        self._keep = _sample_index(self.times, self.knot_times)
        self._index: dict[str, list[np.ndarray]] = {}

    def line(self, quantity: str, j: int) -> tuple[np.ndarray, np.ndarray]:
        """The decimated series of one joint (all joints decimated on first use)."""
        if quantity not in self._index:
            self._index[quantity] = _decimate_columns(self.series[quantity], MAX_POINTS, self._keep)
        idx = self._index[quantity][j]
        return self.times[idx], self.series[quantity][idx, j]

    def marks(self, quantity: str, j: int) -> tuple[list[float], list[float], str]:
        """Violation markers (x, y) and the panel's warning text."""
        found = self.violations.get(j, {}).get(quantity, [])
        if not found:
            return [], [], ""
        xs, ys, notes = [], [], []
        unit = f" {_plain(self.units)}{_SUFFIX[QUANTITIES.index(quantity)]}" if self.units else ""
        for v in found:
            t, peak = _number(_field(v, "time")), _number(_field(v, "peak"))
            if t is None or peak is None:
                continue
            y = peak
            if quantity != "position":
                # a derivative violation reports |peak|: put the marker on the side the curve is on
                side = float(np.interp(t, self.times, self.series[quantity][:, j])) if self.times.size else 1.0
                y = -abs(peak) if side < 0 else abs(peak)
            xs.append(t)
            ys.append(y)
            limit = _number(_field(v, "limit"))
            bound = f" (limit {limit:.4g})" if limit is not None else ""
            notes.append(f"{peak:.4g}{unit} at t = {t:g} s{bound}")
        text = f"{quantity} limit exceeded" + (": " + "; ".join(notes) if notes else "")
        return xs, ys, textwrap.shorten(text, 120, placeholder=" …")


class _JointFigure:
    """One four-panel figure (position, velocity, acceleration, jerk) redrawn per joint.

    Building axes costs more than drawing them and drawing the shared parts
    (time axes, knot lines, legend, frames) costs as much as the rest, so the
    figure is built once, its joint-independent parts are rendered once into
    a background, and each joint only restores that background and draws its
    own artists (marked animated, so the background render skips them) on top.
    """

    WIDTH, HEIGHT = 8.0, 9.4
    LEFT, RIGHT, BOTTOM = 0.95, 0.25, 0.55  # inches
    GAP = 0.32  # inches between panels, room for a red warning note

    def __init__(self, data: _PlanData, Figure, Canvas):
        from matplotlib.lines import Line2D

        self.data = data
        self.fig = fig = _new_figure(Figure, Canvas, self.WIDTH, self.HEIGHT)
        self.axes = list(fig.subplots(4, 1, sharex=True))
        kx, ky = _knot_segments(data.knot_times)
        self.lines, self.limit_lines, self.marks, self.notes, self.ylabels = {}, {}, {}, {}, {}
        self.dynamic = []
        for ax, q in zip(self.axes, QUANTITIES, strict=True):
            ax.grid(True, color="0.88", lw=0.6)
            ax.set_axisbelow(True)
            ax.plot(kx, ky, color=_KNOT_LINE, lw=0.7, ls=(0, (2, 2)), transform=ax.get_xaxis_transform(),
                    zorder=1)
            self.limit_lines[q], = ax.plot([], [], color=_LIMIT_COLOR, lw=1.0, ls="--",
                                           transform=ax.get_yaxis_transform(), zorder=2)
            self.lines[q], = ax.plot([], [], color=_TRAJ_COLOR, lw=1.5, zorder=3)
            self.marks[q], = ax.plot([], [], ls="none", marker="X", ms=9, mfc=_ALERT, mec="white", mew=0.8,
                                     zorder=6, clip_on=False)
            self.notes[q] = ax.text(1.0, 1.0, "", transform=_offset(ax, 0, 4), ha="right", va="bottom",
                                    color=_ALERT, fontsize=8.5)
            # plain text, not the axis label: the y axis is redrawn for every
            # joint and would redraw its label with it
            self.ylabels[q] = ax.text(0.0, 0.5, _label(data.units, q), transform=_offset(ax, -40, 0), rotation=90,
                                      ha="center", va="bottom", fontsize=9.0, rotation_mode="anchor")
            _fixed_labels(ax, nbins=6)
            self.dynamic += [ax.yaxis, self.limit_lines[q], self.lines[q]]
            if q == "position":
                self.targets = None
                if data.knot_targets is not None:
                    self.moves, = ax.plot([], [], color="tab:orange", lw=1.0, ls=":", zorder=4)
                    self.targets, = ax.plot([], [], ls="none", marker="o", ms=5.5, mfc="tab:orange",
                                            mec="tab:orange", zorder=5, clip_on=False)
                    self.dynamic += [self.moves, self.targets]
                # unclipped: the first and last knots sit on the x limits and would show as half circles
                self.knots, = ax.plot([], [], ls="none", marker="o", ms=7, mfc="none", mec="black", mew=1.1,
                                      zorder=5, clip_on=False)
                self.dynamic.append(self.knots)
            self.dynamic += [self.marks[q], self.notes[q]]
        self.axes[-1].set_xlabel("time (s)")
        t = data.times
        if t.size >= 2 and t[-1] > t[0]:
            self.axes[0].set_xlim(t[0], t[-1])
        # the upper panels share the bottom time axis: their own x axes would
        # only add unlabelled ticks, so a single line draws their vertical grid
        lo, hi = self.axes[-1].get_xlim()
        ticks = [x for x in self.axes[-1].xaxis.get_major_locator().tick_values(lo, hi) if lo <= x <= hi]
        gx, gy = _knot_segments(ticks)
        for ax in self.axes[:-1]:
            ax.xaxis.set_visible(False)
            ax.plot(gx, gy, color="0.88", lw=0.6, transform=ax.get_xaxis_transform(), zorder=0.5)

        # proxies, not the drawn lines: a legend copies visibility, and the
        # drawn limit line is hidden for joints without limits
        handles = [Line2D([], [], color=_TRAJ_COLOR, lw=1.5),
                   Line2D([], [], ls="none", marker="o", ms=7, mfc="none", mec="black")]
        labels = ["trajectory", "knots"]
        if data.knot_targets is not None:
            handles.append(Line2D([], [], ls=":", color="tab:orange", marker="o", ms=5.5, mfc="tab:orange"))
            labels.append("knots as placed (tolerance)")
        handles.append(Line2D([], [], color=_KNOT_LINE, lw=0.7, ls=(0, (2, 2))))
        labels.append("knot times")
        if data.has_limits:
            handles.append(Line2D([], [], color=_LIMIT_COLOR, lw=1.0, ls="--"))
            labels.append("limit")
        if data.violations:
            handles.append(Line2D([], [], ls="none", marker="X", ms=9, mfc=_ALERT, mec="white"))
            labels.append("limit exceeded")
        self.legend = fig.legend(handles, labels, loc="lower center", ncol=len(handles), frameon=False,
                                 handlelength=2.2, columnspacing=1.4)
        # the title is the same for every joint (drawn once); the joint line below it is not
        title = _wrap(data.title, self.WIDTH - 0.4, 11.0) if data.title.strip() else ""
        n_title = title.count("\n") + 1 if title else 0
        self.suptitle = fig.suptitle(title, x=0.5, y=1 - 0.08 / self.HEIGHT, va="top")
        self.joint_title = fig.text(0.5, 1 - (0.1 + 0.2 * n_title) / self.HEIGHT, " ", ha="center", va="top",
                                    fontsize=11.0, fontweight="bold")
        self.dynamic.append(self.joint_title)
        for artist in self.dynamic:
            artist.set_animated(True)
        # one layout for every joint (room for the longest joint line), so one background fits all
        n_joint = max((self.title_text(j)[0].count("\n") + 1 for j in range(len(data.joints))), default=1)
        self.layout(n_title + n_joint)
        self._background = None

    def title_text(self, j: int) -> tuple[str, bool]:
        """The joint line under the title and whether it is an alarm."""
        bad = self.data.unconverged[j]
        text = f"joint {self.data.joints[j]}" + (f" {_NOT_CONVERGED}" if bad else "")
        return _wrap(text, self.WIDTH - 0.4, 11.0), bad

    def layout(self, n_title_lines: int) -> None:
        h, w = self.HEIGHT, self.WIDTH
        title_h = 0.14 + 0.2 * n_title_lines
        legend_h = 0.3
        top = title_h + legend_h + self.GAP
        plot_h = h - top - self.BOTTOM
        axes_h = (plot_h - 3 * self.GAP) / 4
        self.fig.subplots_adjust(left=self.LEFT / w, right=1 - self.RIGHT / w, bottom=self.BOTTOM / h,
                                 top=1 - top / h, hspace=self.GAP / axes_h)
        self.legend.set_bbox_to_anchor((0.5, 1 - (title_h + legend_h) / h), transform=self.fig.transFigure)

    def update(self, j: int):
        """Point every joint-dependent artist at joint ``j``; returns the Figure."""
        data = self.data
        text, bad = self.title_text(j)
        self.joint_title.set_text(text)
        self.joint_title.set_color(_ALERT if bad else "black")
        for ax, q in zip(self.axes, QUANTITIES, strict=True):
            x, y = data.line(q, j)
            self.lines[q].set_data(x, y)
            levels = [v for v in _limit_levels(data.limits, q, j) if np.isfinite(v)]
            lx, ly = _hlines(levels)
            self.limit_lines[q].set_data(lx, ly)
            self.limit_lines[q].set_visible(bool(levels))
            mx, my, note = data.marks(q, j)
            self.marks[q].set_data(mx, my)
            extra = [data.knot_values[:, j]] if q == "position" else []
            if q == "position" and data.knot_targets is not None:
                extra.append(data.knot_targets[:, j])
            ax.set_ylim(*_ylim([y, levels, my, *extra]))
            self.notes[q].set_text(note)
        kt, kv = data.knot_times, data.knot_values[:, j]
        self.knots.set_data(kt, kv)
        if self.targets is not None:
            tv = data.knot_targets[:, j]
            self.targets.set_data(kt, tv)
            mx = np.repeat(kt, 3)
            my = np.column_stack([kv, tv, np.full(kt.size, np.nan)]).ravel()
            mx[2::3] = np.nan
            self.moves.set_data(mx, my)
        return self.fig

    def render(self, j: int):
        """Update for joint ``j`` and render it into the canvas; returns the Figure."""
        self.update(j)
        canvas = self.fig.canvas
        if self._background is None:
            canvas.draw()  # the animated (joint-dependent) artists are left out
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self._background)
        for artist in self.dynamic:
            artist.draw(canvas.get_renderer())
        return self.fig


def _overview_figure(data: _PlanData, Figure, Canvas):
    """Positions of all joints in a grid; unconverged and violating joints titled in red."""
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    grid = None
    n = len(data.joints)
    cols = 1 if n == 1 else 2 if n <= 4 else 3 if n <= 9 else 4
    rows = max(1, math.ceil(n / cols))
    cell_w, cell_h = 4.3, 2.55
    width = cols * cell_w
    title = _wrap(data.title or "trajectories", width - 0.4, 11.0)
    top_in = 0.2 + 0.2 * (title.count("\n") + 1) + 0.6  # title, legend row, axes titles
    bottom_in, left_in, right_in = 0.5, 0.8, 0.2
    height = top_in + bottom_in + rows * cell_h
    fig = _new_figure(Figure, Canvas, width, height)
    fig.subplots_adjust(left=left_in / width, right=1 - right_in / width, bottom=bottom_in / height,
                        top=1 - top_in / height, wspace=0.6 / (cell_w - 0.9), hspace=0.45 / (cell_h - 0.45))
    fig.suptitle(title, y=1 - 0.08 / height, va="top")
    axes = fig.subplots(rows, cols, squeeze=False)
    kx, ky = _knot_segments(data.knot_times)
    for j, name in enumerate(data.joints):
        ax = axes[j // cols][j % cols]
        ax.grid(True, color="0.88", lw=0.6)
        # few ticks: every tick of a new axes is built and drawn, and the knot
        # lines already mark the times that matter
        _fixed_labels(ax, nbins=5, x_nbins=5)
        ax.set_axisbelow(True)
        ax.plot(kx, ky, color=_KNOT_LINE, lw=0.6, ls=(0, (2, 2)), transform=ax.get_xaxis_transform(), zorder=1)
        x, y = data.line("position", j)
        ax.plot(x, y, color=_TRAJ_COLOR, lw=1.3, zorder=3)
        extra = [data.knot_values[:, j]]
        if data.knot_targets is not None:
            ax.plot(data.knot_times, data.knot_targets[:, j], ls="none", marker="o", ms=4, color="tab:orange",
                    zorder=4, clip_on=False)
            extra.append(data.knot_targets[:, j])
        ax.plot(data.knot_times, data.knot_values[:, j], ls="none", marker="o", ms=5, mfc="none", mec="black",
                zorder=5, clip_on=False)
        flags = []
        if data.unconverged[j]:
            flags.append(_NOT_CONVERGED)
        if data.violations.get(j):
            flags.append("limit exceeded: " + ", ".join(q for q in QUANTITIES if q in data.violations[j]))
        label = _plain(name) + (" " + " ".join(flags) if flags else "")
        ax.set_title(textwrap.shorten(label, 60, placeholder="…"), fontsize=9.5, color=_ALERT if flags else "black")
        ax.set_ylim(*_ylim([y, *extra]))
        if data.times.size >= 2 and data.times[-1] > data.times[0]:
            ax.set_xlim(data.times[0], data.times[-1])
        if j % cols == 0:  # one label per row: every panel shows the same quantity
            ax.set_ylabel(_label(data.units, "position"))
        if j + cols >= n:  # lowest panel of its column
            ax.set_xlabel("time (s)")
        else:  # the time axis of the panel below: a grid line instead of ticks that would go unlabelled
            ax.xaxis.set_visible(False)
            if grid is None:
                lo, hi = ax.get_xlim()
                grid = _knot_segments([x for x in MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
                                       if lo <= x <= hi])
            ax.plot(*grid, color="0.88", lw=0.6, transform=ax.get_xaxis_transform(), zorder=0.5)
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    handles = [Line2D([], [], color=_TRAJ_COLOR, lw=1.3),
               Line2D([], [], ls="none", marker="o", ms=5, mfc="none", mec="black")]
    labels = ["trajectory", "knots"]
    if data.knot_targets is not None:
        handles.append(Line2D([], [], ls="none", marker="o", ms=4, color="tab:orange"))
        labels.append("knots as placed (tolerance)")
    fig.legend(handles, labels, loc="lower right", ncol=len(handles), frameon=False,
               bbox_to_anchor=(1 - right_in / width, 1 - (top_in - 0.3) / height))
    return fig


def plot_plan(outdir: Path, *, times, positions, derivatives, knot_times, knot_values, joints, units, title,
              limits=None, violations=(), unconverged=None, knot_targets=None) -> list[Path]:
    """One PNG per joint (position, velocity, acceleration, jerk) and an overview.

    Parameters
    ----------
    outdir : Path
        Existing folder the PNGs are written into.
    times : ndarray, shape (N+1,)
        Sample times [s].
    positions : ndarray, shape (N+1, J)
        The trajectory [units].
    derivatives : dict of str -> ndarray, shape (N+1, J)
        ``"velocity"``, ``"acceleration"``, ``"jerk"`` [units/s^k].
    knot_times : ndarray, shape (L,)
        [s].
    knot_values : ndarray, shape (L, J)
        The knots as given [units].
    joints : sequence of str, length J
        Joint names.
    units : str
        Free-text unit of the positions (``"deg"``, ``"mm"``, ...; ``""`` for
        none); the y labels are built from it.
    title : str
        Figure title (wrapped when long); the joint name is appended.
    limits : JointLimits or None
        Per-joint ``position_min``, ``position_max``, ``velocity``,
        ``acceleration``, ``jerk`` (``inf`` = none); finite ones are drawn as
        dashed red lines.
    violations : sequence
        Objects (or dicts) with ``joint`` (name or index), ``quantity`` (one of
        :data:`QUANTITIES`), ``time`` [s] and ``peak`` (and optionally
        ``limit``); each gets a red marker at ``(time, ±peak)`` and a red note
        above its panel.
    unconverged : sequence of bool, length J, or None
        True where the solver did not converge for that joint: the title says
        "(NOT CONVERGED)" in red, here and in the overview.
    knot_targets : ndarray, shape (L, J), or None
        Where the method actually placed the knots (tolerance bands), drawn as
        filled markers joined to the original knots.

    Returns
    -------
    list of Path
        ``joint_<safe name>.png`` per joint (``joint_<stem>_<j+1>.png`` when
        two names sanitise alike), then ``overview.png``.
    """
    outdir = Path(outdir)
    Figure, Canvas, rc = _mpl()
    data = _PlanData(times=times, positions=positions, derivatives=derivatives, knot_times=knot_times,
                     knot_values=knot_values, joints=joints, units=units, title=title, limits=limits,
                     violations=violations, unconverged=unconverged, knot_targets=knot_targets)
    written: list[Path] = []
    with rc:
        figure = _JointFigure(data, Figure, Canvas)
        for j, name in enumerate(data.joints):
            stem = safe_name(name)
            path = outdir / f"joint_{stem}.png"
            if path in written:  # two names that sanitise alike ("a/b", "a b") keep their own files
                path = outdir / f"joint_{stem}_{j + 1}.png"
            written.append(_write(figure.render(j), path, drawn=True))
        written.append(_write(_overview_figure(data, Figure, Canvas), outdir / "overview.png"))
    return written


def plot_trajectories(outdir: Path, times: np.ndarray, samples: np.ndarray, knot_times: np.ndarray,
                      knot_values: np.ndarray, joints: Sequence[str], units: str, title: str) -> list[Path]:
    """The files of :func:`plot_plan` for callers that only have the samples.

    Kept so that code written against the earlier positions-only signature
    still works; the derivatives are second-order finite differences of the
    samples, so prefer :func:`plot_plan` with the solver's own derivatives.

    Returns
    -------
    list of Path
    """
    times = np.asarray(times, dtype=float)
    samples = np.asarray(samples, dtype=float)
    derivs, cur = {}, samples
    for q in QUANTITIES[1:]:
        cur = np.gradient(cur, times, axis=0) if times.size >= 2 else np.zeros_like(cur)
        derivs[q] = cur
    return plot_plan(outdir, times=times, positions=samples, derivatives=derivs, knot_times=knot_times,
                     knot_values=knot_values, joints=joints, units=units, title=title)


# ---------------------------------------------------------------------------
# energy, sweep, compare


def plot_energy(path: Path, time: np.ndarray, energy: np.ndarray, joints: Sequence[str]) -> Path:
    """The Lyapunov energy E of Eq. (6) against network time, one line per joint.

    Parameters
    ----------
    path : Path
        The PNG to write.
    time : ndarray, shape (K,)
        Network time.
    energy : ndarray, shape (K, J)
        Energy per joint (drawn on a log scale; zeros are clipped to the
        smallest positive float).
    joints : sequence of str, length J

    Returns
    -------
    Path
        ``path``.
    """
    Figure, Canvas, rc = _mpl()
    time = np.asarray(time, dtype=float).ravel()
    energy = np.asarray(energy, dtype=float).reshape(time.size, -1)
    floor = np.finfo(float).tiny
    with rc:
        fig = _new_figure(Figure, Canvas, 7.4, 4.4)
        fig.subplots_adjust(left=0.11, right=0.83, bottom=0.12, top=0.9)
        ax = fig.add_subplot()
        for j, name in enumerate(joints):
            col = np.maximum(energy[:, j], floor)
            idx = decimate_index(col)
            ax.semilogy(time[idx], col[idx], lw=1.2, label=_plain(name))
        ax.set_xlabel("network time")
        ax.set_ylabel("energy E (Eq. 6)")
        ax.set_title("Network energy during the first run", fontsize=10)
        ax.grid(True, which="both", color="0.9", lw=0.5)
        # outside the axes: decaying curves leave no corner reliably free
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=max(1, math.ceil(len(joints) / 16)),
                  frameon=False)
        return _write(fig, Path(path))


def plot_sweep(path: Path, key: str, values: np.ndarray, cost: np.ndarray, rms: np.ndarray, worst: np.ndarray,
               joints: Sequence[str], units: str) -> Path:
    """Jerk cost and knot errors against a swept config value (the layout of Table 3).

    Flat results are drawn flat: the axes never use an offset, and a series
    that varies by less than :data:`FLAT_RTOL` of its magnitude (or whose
    values are all below :data:`ZERO_ATOL`) gets a y-range of ±1 % around its
    value instead of a zoom into round-off.

    Parameters
    ----------
    path : Path
        The PNG to write.
    key : str
        The swept setting (x label).
    values : ndarray, shape (S,)
        Its values.
    cost : ndarray, shape (S, J)
        Jerk cost per joint [units²/s⁵].
    rms, worst : ndarray, shape (S, J)
        RMS and largest knot error per joint [units].
    joints : sequence of str, length J
    units : str
        Free-text unit of the positions.

    Returns
    -------
    Path
        ``path``.
    """
    Figure, Canvas, rc = _mpl()
    with rc:
        return _write(_sweep_figure(Figure, Canvas, key, values, cost, rms, worst, joints, units), Path(path))


def _sweep_figure(Figure, Canvas, key, values, cost, rms, worst, joints, units):
    """The Figure of :func:`plot_sweep` (not written)."""
    from matplotlib.lines import Line2D

    values = np.asarray(values, dtype=float).ravel()
    shape = (values.size, -1)
    cost, rms, worst = (np.asarray(a, dtype=float).reshape(shape) for a in (cost, rms, worst))
    units = (units or "").strip()
    fig = _new_figure(Figure, Canvas, 11.0, 4.6)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.13, top=0.86, wspace=0.28)
    ax1, ax2 = fig.subplots(1, 2)
    for j, name in enumerate(joints):
        color = f"C{j % 10}"
        ax1.plot(values, cost[:, j], "o-", color=color, ms=4, lw=1.3, label=_plain(name))
        ax2.plot(values, rms[:, j], "o-", color=color, ms=4, lw=1.3)
        ax2.plot(values, worst[:, j], "s--", color=color, ms=4, lw=1.0)
    ax1.set_ylabel(f"jerk cost ({_plain(units)}²/s⁵)" if units else "jerk cost")
    ax2.set_ylabel(_label(units, "knot error", 0))
    ax1.set_title("jerk cost", fontsize=10)
    ax2.set_title("knot error", fontsize=10)
    positive = values.size >= 2 and np.all(values > 0) and values.max() >= 100 * values.min()
    for ax, arrays, atol in ((ax1, [cost], 0.0), (ax2, [rms, worst], ZERO_ATOL)):
        ax.set_xlabel(_plain(key))
        if positive:  # a sweep over decades reads best on a log axis
            ax.set_xscale("log")
        ax.grid(True, color="0.88", lw=0.6)
        _fixed_labels(ax, x_pt=-52.0, y_pt=-26.0)
        _apply_flat(ax, arrays, atol)
    ax1.legend(loc="best", ncol=max(1, math.ceil(len(joints) / 8)))
    ax2.legend([Line2D([], [], color="0.3", marker="o", ms=4), Line2D([], [], color="0.3", ls="--", marker="s",
                                                                      ms=4)],
               ["RMS over knots", "largest"], loc="best")
    fig.suptitle(_wrap(f"sweep of {key}", 10.6, 11.0), y=0.985, va="top")
    return fig


def plot_compare(path: Path, times: np.ndarray, methods: Mapping[str, Mapping[str, np.ndarray]],
                 knot_times: np.ndarray, knot_values: np.ndarray, joints: Sequence[str], units: str) -> Path:
    """Every method in one figure: a row per joint, columns position … jerk.

    Parameters
    ----------
    path : Path
        The PNG to write; an existing folder means ``<folder>/compare.png``.
    times : ndarray, shape (N+1,)
        Sample times [s], shared by all methods.
    methods : mapping of str -> mapping of str -> ndarray, shape (N+1, J)
        Method name -> ``{"position", "velocity", "acceleration", "jerk"}``.
    knot_times : ndarray, shape (L,)
    knot_values : ndarray, shape (L, J)
    joints : sequence of str, length J
    units : str
        Free-text unit of the positions.

    Returns
    -------
    Path
        The file written.

    Notes
    -----
    Rows stay about 1.8 in tall: beyond :data:`COMPARE_MAX_ROWS` joints the
    rows continue in a further group of four columns to the right.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "compare.png"
    Figure, Canvas, rc = _mpl()
    with rc:
        return _write(_compare_figure(Figure, Canvas, times, methods, knot_times, knot_values, joints, units), path)


def _compare_figure(Figure, Canvas, times, methods, knot_times, knot_values, joints, units):
    """The Figure of :func:`plot_compare` (not written)."""
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    times = np.asarray(times, dtype=float).ravel()
    knot_times = np.asarray(knot_times, dtype=float).ravel()
    n_joints = len(joints)
    knot_values = np.asarray(knot_values, dtype=float).reshape(knot_times.size, n_joints)
    keep = _sample_index(times, knot_times)
    series = {m: {q: np.asarray(v[q], dtype=float).reshape(times.size, n_joints) for q in QUANTITIES}
              for m, v in methods.items()}
    index = {m: {q: _decimate_columns(a, MAX_POINTS, keep) for q, a in v.items()} for m, v in series.items()}
    groups = max(1, math.ceil(n_joints / COMPARE_MAX_ROWS))
    rows = max(1, math.ceil(n_joints / groups))
    cell_w, cell_h = 3.3, 1.85
    left_in, right_in, gap_w = 0.85, 0.2, 0.75
    width = left_in + right_in + groups * 4 * cell_w
    title = _wrap("methods compared: " + ", ".join(str(m) for m in methods), width - 0.4, 11.0)
    top_in = 0.2 + 0.2 * (title.count("\n") + 1) + 0.35 + 0.3
    bottom_in = 0.5
    height = top_in + bottom_in + rows * cell_h
    # thick solid first, thinner and dashed later: methods that agree still all show
    styles = [("-", 2.6), ("--", 1.8), ("-.", 1.5), (":", 1.5), ((0, (5, 1, 1, 1, 1, 1)), 1.2), ("-", 0.9)]
    fig = _new_figure(Figure, Canvas, width, height)
    fig.subplots_adjust(left=left_in / width, right=1 - right_in / width, bottom=bottom_in / height,
                        top=1 - top_in / height, wspace=gap_w / (cell_w - gap_w), hspace=0.32 / (cell_h - 0.32))
    fig.suptitle(title, y=1 - 0.08 / height, va="top")
    axes = fig.subplots(rows, 4 * groups, squeeze=False, sharex=True)
    if times.size >= 2 and times[-1] > times[0]:
        axes[0][0].set_xlim(times[0], times[-1])
    lo, hi = axes[0][0].get_xlim()
    # rows above the last share its time axis: one grid line each instead of
    # a full set of unlabelled ticks (every tick is an object built and drawn)
    grid = _knot_segments([x for x in MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
                           if lo <= x <= hi])
    kx, ky = _knot_segments(knot_times)
    for j, name in enumerate(joints):
        g, r = divmod(j, rows)
        for c, q in enumerate(QUANTITIES):
            ax = axes[r][4 * g + c]
            ax.grid(True, color="0.88", lw=0.6)
            _fixed_labels(ax, x_pt=-40.0, nbins=5)
            ax.set_axisbelow(True)
            ax.plot(kx, ky, color=_KNOT_LINE, lw=0.6, ls=(0, (2, 2)), transform=ax.get_xaxis_transform(),
                    zorder=1)
            drawn = []
            for m, method in enumerate(methods):
                arr, idx = series[method][q], index[method][q][j]
                ls, lw = styles[m % len(styles)]
                ax.plot(times[idx], arr[idx, j], color=f"C{m % 10}", ls=ls, lw=lw, zorder=3 + m)
                drawn.append(arr[idx, j])
            if q == "position":
                ax.plot(knot_times, knot_values[:, j], ls="none", marker="o", ms=5, mfc="none", mec="black",
                        zorder=20, clip_on=False)
                drawn.append(knot_values[:, j])
                ax.set_ylabel(_plain(name), fontsize=10, fontweight="bold")
            ax.set_ylim(*_ylim(drawn))
            if r == 0:
                ax.set_title(_label(units, q), fontsize=9.5)
            if r == rows - 1 or j == n_joints - 1:
                ax.set_xlabel("time (s)")
                ax.xaxis.set_tick_params(labelbottom=True)
            else:
                ax.xaxis.set_visible(False)
                ax.plot(*grid, color="0.88", lw=0.6, transform=ax.get_xaxis_transform(), zorder=0.5)
    for k in range(n_joints, rows * groups):
        g, r = divmod(k, rows)
        for c in range(4):
            axes[r][4 * g + c].set_visible(False)
    handles = [Line2D([], [], color=f"C{m % 10}", ls=styles[m % len(styles)][0], lw=styles[m % len(styles)][1])
               for m in range(len(methods))]
    handles.append(Line2D([], [], ls="none", marker="o", ms=5, mfc="none", mec="black"))
    labels = [_plain(m) for m in methods] + ["knots"]
    fig.legend(handles, labels, loc="lower center", ncol=min(len(handles), 8), frameon=False,
               bbox_to_anchor=(0.5, 1 - (top_in - 0.3) / height), handlelength=3.0)
    return fig
