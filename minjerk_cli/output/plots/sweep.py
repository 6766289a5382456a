"""The figure of ``minjerk sweep``: jerk cost and knot errors against a swept setting.

Its own module because its x axis is a setting, not time (a log axis when
the values span decades), and its results are often flat to round-off (an
exact solver's knot errors, a cost that does not depend on the setting): such
axes are drawn flat, not zoomed into noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from minjerk_cli.output.plots._canvas import (
    ZERO_ATOL,
    _apply_flat,
    _fixed_labels,
    _label,
    _mpl,
    _new_figure,
    _plain,
    _wrap,
    _write,
)

__all__ = ["plot_sweep"]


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
