"""The torque figure of a plan with a dynamics model: ``torques.png``.

One panel per joint, in a grid like the overview's: the joint torque (force
for a prismatic joint) at every sample, SI units, the effort limits as dashed
lines at ±effort, and every interval over them shaded, with a marker on its
worst sample, as the joint figures shade the limits broken.  Like every
figure module it imports nothing of the model: the torque score and the
robot are read by their attributes.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from minjerk_cli.output.plots._canvas import (
    _KNOT_LINE,
    MAX_POINTS,
    _decimate_columns,
    _fixed_labels,
    _knot_segments,
    _mpl,
    _new_figure,
    _plain,
    _sample_index,
    _wrap,
    _write,
    _ylim,
)

__all__ = ["plot_torques"]

_TORQUE_COLOR = "tab:purple"
_LIMIT_COLOR = "tab:red"
_ALERT = "#c00000"
_SHADE_ALPHA = 0.14


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else 2 if n <= 4 else 3 if n <= 9 else 4
    return max(1, math.ceil(n / cols)), cols


def _bands(torques, j: int, name: str, half: float) -> tuple[list, list[float], list[float]]:
    """The shaded intervals of joint ``j`` (x in s, y in axes fraction) and markers on their worst samples."""
    bands, xs, ys = [], [], []
    for v in torques.violations:
        if v.joint != name:
            continue
        bands.append([(v.start - half, 0.0), (v.end + half, 0.0), (v.end + half, 1.0), (v.start - half, 1.0)])
        # the peak is a magnitude: the marker goes on the side the torque is on
        k = int(np.argmin(np.abs(torques.times - v.time)))
        xs.append(v.time)
        ys.append(-v.peak if torques.torques[k, j] < 0 else v.peak)
    return bands, xs, ys


def _panel(ax, x: np.ndarray, y: np.ndarray, torques, j: int, name: str, kind: str,
           knot_lines: tuple[np.ndarray, np.ndarray], half: float) -> None:
    """One joint: its torque, the ±effort lines, the intervals over them and a title with the peak and its ratio."""
    from matplotlib.collections import PolyCollection

    ax.grid(True, color="0.88", lw=0.6)
    ax.set_axisbelow(True)
    _fixed_labels(ax, nbins=5, x_nbins=5)
    ax.plot(*knot_lines, color=_KNOT_LINE, lw=0.6, ls=(0, (2, 2)), transform=ax.get_xaxis_transform(), zorder=1)
    ax.plot(x, y, color=_TORQUE_COLOR, lw=1.3, zorder=3)
    effort = float(torques.effort[j])
    levels = [-effort, effort] if math.isfinite(effort) else []
    for level in levels:
        ax.axhline(level, color=_LIMIT_COLOR, lw=1.0, ls="--", zorder=2)
    bands, mx, my = _bands(torques, j, name, half)
    if bands:
        ax.add_collection(PolyCollection(bands, facecolors=_ALERT, alpha=_SHADE_ALPHA, edgecolors="none",
                                         transform=ax.get_xaxis_transform(), zorder=0.8), autolim=False)
        ax.plot(mx, my, ls="none", marker="X", ms=8, mfc=_ALERT, mec="white", mew=0.8, zorder=6, clip_on=False)
    unit = "N" if kind == "prismatic" else "N m"
    peak = float(torques.peak[j])
    text = f"{_plain(name)}: peak |τ| {peak:.4g} {unit} at {float(torques.peak_time[j]):g} s"
    if levels:
        text += f", {peak / effort:.3g} × effort" + (f" ({len(bands)} interval{'s' if len(bands) != 1 else ''} over)"
                                                   if bands else "")
    else:
        text += ", no effort limit"
    ax.set_title(textwrap.shorten(text, 70, placeholder="…"), fontsize=9.0, color=_ALERT if bands else "black")
    ax.set_ylim(*_ylim([y, levels, my]))
    if x.size >= 2 and x[-1] > x[0]:
        ax.set_xlim(x[0], x[-1])


def plot_torques(path: Path, torques, robot, *, title: str = "",
                 knot_times: Sequence[float] | np.ndarray = ()) -> Path:
    """The joint torques of a plan against the effort limits: one panel per joint.

    Parameters
    ----------
    path : Path
        The PNG to write (``torques.png`` in a plan's folder).
    torques : TorqueScore
        ``traj.torques``: the torques at the samples [N m, N] and every interval over an effort limit.
    robot : RobotModel
        The table's dynamics model (``traj.knots.robot``): the joint names
        (its columns are the table's joints) and kinds (N m, or N for a
        prismatic joint).
    title : str
        The figure title.
    knot_times : sequence of float
        Drawn as dashed vertical lines [s].

    Returns
    -------
    Path
        ``path``.
    """
    Figure, Canvas, rc = _mpl()
    times = np.asarray(torques.times, dtype=float)
    values = np.asarray(torques.torques, dtype=float).reshape(times.size, -1)
    names = list(robot.names)
    kinds = [robot.kinds[c] for c in robot.columns]
    knots = np.asarray(knot_times, dtype=float).ravel()
    steps = np.diff(times)
    half = 0.5 * float(np.median(steps)) if steps.size and np.isfinite(steps).all() else 0.0
    index = _decimate_columns(np.where(np.isfinite(values), values, 0.0), MAX_POINTS, _sample_index(times, knots))
    with rc:
        fig, axes, cols = _figure(Figure, Canvas, len(names), title or "joint torques")
        kx, ky = _knot_segments(knots)
        for j, name in enumerate(names):
            ax = axes[j // cols][j % cols]
            _panel(ax, times[index[j]], values[index[j], j], torques, j, name, kinds[j], (kx, ky), half)
            if j % cols == 0:
                ax.set_ylabel("torque (N m)" if kinds[j] != "prismatic" else "force (N)")
            if j + cols >= len(names):
                ax.set_xlabel("time (s)")
        for k in range(len(names), len(axes) * cols):
            axes[k // cols][k % cols].set_visible(False)
        return _write(fig, Path(path))


def _figure(Figure, Canvas, n: int, title: str):
    """The figure and its grid of axes: the overview's cell size, a title and a legend row."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    rows, cols = _grid(n)
    cell_w, cell_h = 4.3, 2.55
    width = cols * cell_w
    text = _wrap(title, width - 0.4, 11.0)
    top_in = 0.2 + 0.2 * (text.count("\n") + 1) + 0.6
    bottom_in, left_in, right_in = 0.5, 0.8, 0.2
    height = top_in + bottom_in + rows * cell_h
    fig = _new_figure(Figure, Canvas, width, height)
    fig.subplots_adjust(left=left_in / width, right=1 - right_in / width, bottom=bottom_in / height,
                        top=1 - top_in / height, wspace=0.6 / (cell_w - 0.9), hspace=0.55 / (cell_h - 0.55))
    fig.suptitle(text, y=1 - 0.08 / height, va="top")
    axes = fig.subplots(rows, cols, squeeze=False)
    handles = [Line2D([], [], color=_TORQUE_COLOR, lw=1.3), Line2D([], [], color=_LIMIT_COLOR, lw=1.0, ls="--"),
               (Patch(facecolor=_ALERT, alpha=_SHADE_ALPHA, edgecolor="none"),
                Line2D([], [], ls="none", marker="X", ms=8, mfc=_ALERT, mec="white"))]
    fig.legend(handles, ["torque", "± effort limit", "effort exceeded"], loc="lower right", ncol=3, frameon=False,
               bbox_to_anchor=(1 - right_in / width, 1 - (top_in - 0.3) / height))
    return fig, axes, cols
