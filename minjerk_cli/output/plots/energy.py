"""The network-energy figure of the Platt-Barr network method.

A figure of its own because it has nothing in common with the trajectory
figures but the canvas: one log-scale axes of the Lyapunov energy of every
joint against network time, written next to the plan when the solver
records that energy (the network method).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from minjerk_cli.output.plots._canvas import _mpl, _new_figure, _plain, _write, decimate_index

__all__ = ["plot_energy"]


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
