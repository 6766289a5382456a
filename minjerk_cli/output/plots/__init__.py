"""PNG plots: planned trajectories, method comparisons, sweeps and network energy.

One module per figure, all drawn on one shared canvas:

* :mod:`.plan`: the figures of every ``minjerk plan`` run, one per joint
  (position, velocity, acceleration, jerk) and an overview of all joints;
* :mod:`.compare`: every method of ``minjerk compare`` in one grid;
* :mod:`.sweep`: jerk cost and knot errors of ``minjerk sweep``;
* :mod:`.energy`: the energy of the network method;
* :mod:`.torques`: the joint torques against the effort limits (a plan with
  a dynamics model);
* :mod:`._canvas`: what they share (lazy matplotlib, rc settings, labels,
  decimation, axis limits, atomic PNG writing);
* :mod:`._beside`: figures drawn in a forked child while this process draws
  others, once :func:`draw_beside` turns it on (the command line does).

matplotlib is imported on first use only, inside the plotting functions, so
importing this package (and any run without plots) never pays for it.  Plots
are part of every ``minjerk plan`` run, so they are built for speed: few
artists, computed layouts, long series decimated to :data:`MAX_POINTS`
points per line with every peak kept, PNGs encoded straight from the Agg
buffer as palette images, and the garbage collector paused while figures are
built and drawn.  Every figure is written atomically (temporary name, then
rename), so a reader never sees half a PNG.
"""

from __future__ import annotations

from minjerk_cli.output.plots._beside import draw_beside
from minjerk_cli.output.plots._canvas import (
    DPI,
    FLAT_RTOL,
    MAX_POINTS,
    QUANTITIES,
    ZERO_ATOL,
    decimate,
    decimate_index,
    safe_name,
)
from minjerk_cli.output.plots.compare import COMPARE_MAX_ROWS, plot_compare
from minjerk_cli.output.plots.energy import plot_energy
from minjerk_cli.output.plots.plan import plot_plan
from minjerk_cli.output.plots.sweep import plot_sweep
from minjerk_cli.output.plots.torques import plot_torques

__all__ = [
    "COMPARE_MAX_ROWS",
    "DPI",
    "FLAT_RTOL",
    "MAX_POINTS",
    "QUANTITIES",
    "ZERO_ATOL",
    "decimate",
    "decimate_index",
    "draw_beside",
    "plot_compare",
    "plot_energy",
    "plot_plan",
    "plot_sweep",
    "plot_torques",
    "safe_name",
]
