"""The figure of ``minjerk compare``: every method in one grid, a row per joint.

Its own module because its layout is its own: a grid that grows with the
number of joints (continuing in further column groups rather than squashing
rows) and line styles that keep methods that agree all visible.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from minjerk_cli.output.plots._canvas import (
    _KNOT_LINE,
    MAX_POINTS,
    QUANTITIES,
    _decimate_columns,
    _fixed_labels,
    _knot_segments,
    _label,
    _mpl,
    _new_figure,
    _plain,
    _sample_index,
    _wrap,
    _write,
    _ylim,
)

__all__ = ["COMPARE_MAX_ROWS", "plot_compare"]

#: A figure of all methods grows one row per joint up to this many rows; more
#: joints continue in a further column group instead of squashing the rows.
COMPARE_MAX_ROWS = 10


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
