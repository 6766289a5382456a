"""The figures of ``minjerk plan``: one PNG per joint and an overview of all joints.

These are the only figures made on every ``minjerk plan`` run, so they are
the ones built for speed:

* one figure serves all joints: creating axes costs more than drawing them,
  and the parts every joint shares (time axis, knot lines, legend, title) are
  rendered once into a background that each joint restores before drawing
  its own artists (:class:`_JointFigure`);
* artists are few (knot lines are one NaN-separated line per panel, not one
  line per knot; upper panels draw their time grid as one line instead of
  unlabelled ticks) and the layout is computed, not measured with
  ``tight_layout``;
* every series is validated and decimated once (:class:`_PlanData`) and
  shared by the joint figures and the overview.

Every interval of samples beyond a limit is shaded across its panel (one
collection per panel), from half a sample step before its first sample to
half a step after its last, so a single sample shows as a thin band.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from minjerk_cli.output.plots._beside import beside
from minjerk_cli.output.plots._canvas import (
    _KNOT_LINE,
    _SUFFIX,
    MAX_POINTS,
    QUANTITIES,
    _decimate_columns,
    _fixed_labels,
    _knot_segments,
    _label,
    _mpl,
    _new_figure,
    _offset,
    _plain,
    _png,
    _sample_index,
    _wrap,
    _write,
    _write_png,
    _ylim,
    safe_name,
)

__all__ = ["plot_plan"]

_TRAJ_COLOR = "tab:blue"
_LIMIT_COLOR = "tab:red"
_ALERT = "#c00000"
_SHADE_ALPHA = 0.14
_NOT_CONVERGED = "(NOT CONVERGED)"


def _number(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _field(item, name: str):
    # violations come as objects with attributes (the score's) or as the
    # dicts of report.json
    if isinstance(item, Mapping):
        return item.get(name)
    return getattr(item, name, None)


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
        steps = np.diff(self.times)
        self.step = float(np.median(steps)) if steps.size and np.isfinite(steps).all() else 0.0

    def line(self, quantity: str, j: int) -> tuple[np.ndarray, np.ndarray]:
        """The decimated series of one joint (all joints decimated on first use)."""
        if quantity not in self._index:
            self._index[quantity] = _decimate_columns(self.series[quantity], MAX_POINTS, self._keep)
        idx = self._index[quantity][j]
        return self.times[idx], self.series[quantity][idx, j]

    def spans(self, quantity: str, j: int) -> list[list[tuple[float, float]]]:
        """The shaded bands (polygon vertices, x in seconds, y in axes fraction) of one panel's intervals."""
        half = 0.5 * self.step
        out = []
        for v in self.violations.get(j, {}).get(quantity, []):
            intervals = _field(v, "intervals") or ()
            pairs = [(_number(_field(i, "start")), _number(_field(i, "end"))) for i in intervals]
            if not pairs:  # a violation without intervals: its worst sample
                pairs = [(_number(_field(v, "time")),) * 2]
            for a, b in pairs:
                if a is not None and b is not None:
                    out.append([(a - half, 0.0), (b + half, 0.0), (b + half, 1.0), (a - half, 1.0)])
        return out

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
            count = _number(_field(v, "interval_count"))
            spread = f" in {int(count)} intervals" if count is not None and count > 1 else ""
            notes.append(f"{peak:.4g}{unit} at t = {t:g} s{bound}{spread}")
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
        self.data = data
        self.fig = _new_figure(Figure, Canvas, self.WIDTH, self.HEIGHT)
        self.axes = list(self.fig.subplots(4, 1, sharex=True))
        self.lines, self.limit_lines, self.marks, self.notes, self.ylabels, self.shades = {}, {}, {}, {}, {}, {}
        self.dynamic = []  # drawn per joint, in this order, over the background
        self.targets = None
        kx, ky = _knot_segments(data.knot_times)
        for ax, q in zip(self.axes, QUANTITIES, strict=True):
            self._build_panel(ax, q, kx, ky)
        self._share_time_axis()
        self.legend = self._build_legend()
        n_title = self._build_titles()
        for artist in self.dynamic:
            artist.set_animated(True)
        # one layout for every joint (room for the longest joint line), so one background fits all
        n_joint = max((self.title_text(j)[0].count("\n") + 1 for j in range(len(data.joints))), default=1)
        self.layout(n_title + n_joint)
        self._background = None

    def _build_panel(self, ax, q: str, kx: np.ndarray, ky: np.ndarray) -> None:
        """The artists of one panel: static grid and knot lines, empty joint-dependent artists."""
        from matplotlib.collections import PolyCollection

        ax.grid(True, color="0.88", lw=0.6)
        ax.set_axisbelow(True)
        ax.plot(kx, ky, color=_KNOT_LINE, lw=0.7, ls=(0, (2, 2)), transform=ax.get_xaxis_transform(), zorder=1)
        self.limit_lines[q], = ax.plot([], [], color=_LIMIT_COLOR, lw=1.0, ls="--",
                                       transform=ax.get_yaxis_transform(), zorder=2)
        self.lines[q], = ax.plot([], [], color=_TRAJ_COLOR, lw=1.5, zorder=3)
        self.marks[q], = ax.plot([], [], ls="none", marker="X", ms=9, mfc=_ALERT, mec="white", mew=0.8,
                                 zorder=6, clip_on=False)
        self.notes[q] = ax.text(1.0, 1.0, "", transform=_offset(ax, 0, 4), ha="right", va="bottom",
                                color=_ALERT, fontsize=8.5)
        # plain text, not the axis label: the y axis is redrawn for every
        # joint and would redraw its label with it
        self.ylabels[q] = ax.text(0.0, 0.5, _label(self.data.units, q), transform=_offset(ax, -40, 0), rotation=90,
                                  ha="center", va="bottom", fontsize=9.0, rotation_mode="anchor")
        _fixed_labels(ax, nbins=6)
        self.shades[q] = PolyCollection([], facecolors=_ALERT, alpha=_SHADE_ALPHA, edgecolors="none",
                                        transform=ax.get_xaxis_transform(), zorder=0.8)
        ax.add_collection(self.shades[q], autolim=False)
        self.dynamic += [ax.yaxis, self.shades[q], self.limit_lines[q], self.lines[q]]
        if q == "position":
            self._build_knots(ax)
        self.dynamic += [self.marks[q], self.notes[q]]

    def _build_knots(self, ax) -> None:
        """The knot markers of the position panel (and the knots as placed, if any)."""
        if self.data.knot_targets is not None:
            self.moves, = ax.plot([], [], color="tab:orange", lw=1.0, ls=":", zorder=4)
            self.targets, = ax.plot([], [], ls="none", marker="o", ms=5.5, mfc="tab:orange",
                                    mec="tab:orange", zorder=5, clip_on=False)
            self.dynamic += [self.moves, self.targets]
        # unclipped: the first and last knots sit on the x limits and would show as half circles
        self.knots, = ax.plot([], [], ls="none", marker="o", ms=7, mfc="none", mec="black", mew=1.1,
                              zorder=5, clip_on=False)
        self.dynamic.append(self.knots)

    def _share_time_axis(self) -> None:
        """The bottom panel's time axis; the panels above show its ticks as grid lines only."""
        self.axes[-1].set_xlabel("time (s)")
        t = self.data.times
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

    def _build_legend(self):
        """The figure legend, with entries only for what some joint draws."""
        from matplotlib.lines import Line2D

        data = self.data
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
            from matplotlib.patches import Patch

            # the band and the marker of the worst sample, as one entry
            handles.append((Patch(facecolor=_ALERT, alpha=_SHADE_ALPHA, edgecolor="none"),
                            Line2D([], [], ls="none", marker="X", ms=9, mfc=_ALERT, mec="white")))
            labels.append("limit exceeded")
        return self.fig.legend(handles, labels, loc="lower center", ncol=len(handles), frameon=False,
                               handlelength=2.2, columnspacing=1.4)

    def _build_titles(self) -> int:
        """The title and the (empty) joint line below it; returns the title's number of lines."""
        # the title is the same for every joint (drawn once); the joint line below it is not
        title = _wrap(self.data.title, self.WIDTH - 0.4, 11.0) if self.data.title.strip() else ""
        n_title = title.count("\n") + 1 if title else 0
        self.suptitle = self.fig.suptitle(title, x=0.5, y=1 - 0.08 / self.HEIGHT, va="top")
        self.joint_title = self.fig.text(0.5, 1 - (0.1 + 0.2 * n_title) / self.HEIGHT, " ", ha="center", va="top",
                                         fontsize=11.0, fontweight="bold")
        self.dynamic.append(self.joint_title)
        return n_title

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
            self.shades[q].set_verts(data.spans(q, j))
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
        bands = data.spans("position", j)
        if bands:
            from matplotlib.collections import PolyCollection

            ax.add_collection(PolyCollection(bands, facecolors=_ALERT, alpha=_SHADE_ALPHA, edgecolors="none",
                                             transform=ax.get_xaxis_transform(), zorder=0.8), autolim=False)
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

    def joints_here() -> list[Path]:
        written: list[Path] = []
        figure = _JointFigure(data, Figure, Canvas)
        for j, name in enumerate(data.joints):
            stem = safe_name(name)
            path = outdir / f"joint_{stem}.png"
            if path in written:  # two names that sanitise alike ("a/b", "a b") keep their own files
                path = outdir / f"joint_{stem}_{j + 1}.png"
            written.append(_write(figure.render(j), path, drawn=True))
        return written

    def overview() -> list[tuple[Path, bytes]]:
        return [(outdir / "overview.png", _png(_overview_figure(data, Figure, Canvas)))]

    with rc:  # the overview beside the joint figures: in a child process where there is a second CPU
        return beside(overview, joints_here, _write_png)
