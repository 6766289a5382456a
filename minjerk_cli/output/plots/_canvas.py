"""The canvas every PNG of :mod:`minjerk_cli.output.plots` is drawn on.

The figure modules (:mod:`.plan`, :mod:`.energy`, :mod:`.sweep`,
:mod:`.compare`) differ only in what they draw; how a figure is made, styled,
labelled, thinned out and written is the same for all of them and lives here,
so that one change (a faster PNG encoder, a new rc setting) reaches every
figure.  It imports no other module of the plots package.

matplotlib is imported only inside functions (:func:`_mpl` first), so a run
without plots never pays for it, and only its object-oriented core is used: a
:class:`~matplotlib.figure.Figure` on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`.  pyplot would
select a GUI backend, keep a global registry of figures and cost import time
for nothing here.

Every figure is written atomically (temporary name, then rename), so a
reader never sees half a PNG; PNGs are encoded from the Agg buffer as
256-colour palette images (the plots hold about 200 distinct colours), twice
as fast as RGBA.  Long series are decimated to at most :data:`MAX_POINTS`
points per line by a per-bucket min/max rule that keeps every peak.
"""

from __future__ import annotations

import gc
import io
import math
import re
import textwrap
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from minjerk_cli.output.files import atomic_open

# the private names are the interface of this module to the figure modules
__all__ = [
    "DPI",
    "FLAT_RTOL",
    "MAX_POINTS",
    "QUANTITIES",
    "ZERO_ATOL",
    "_KNOT_LINE",
    "_SUFFIX",
    "_apply_flat",
    "_decimate_columns",
    "_fixed_labels",
    "_knot_segments",
    "_label",
    "_mpl",
    "_new_figure",
    "_offset",
    "_plain",
    "_png",
    "_sample_index",
    "_wrap",
    "_write",
    "_write_png",
    "_ylim",
    "decimate",
    "decimate_index",
    "safe_name",
]

#: A line never has more points than this (plus the knot samples): a figure is
#: well under 1000 pixels wide, so more points only cost rendering time.
MAX_POINTS = 4000
#: Resolution of every PNG; figure sizes are in inches.
DPI = 100
#: The four stacked panels of a joint figure, in derivative order.
QUANTITIES = ("position", "velocity", "acceleration", "jerk")
#: A series whose range is below this fraction of its magnitude is drawn as
#: flat: otherwise the axis zooms into round-off and shows noise as a trend.
FLAT_RTOL = 1e-9
#: Values this small (in the series' units) count as exactly zero when an
#: axis decides whether it is flat; knot errors of an exact solver live there.
ZERO_ATOL = 1e-9
#: Unit suffix of each of :data:`QUANTITIES`.
_SUFFIX = ("", "/s", "/s²", "/s³")
#: Colour of the dashed knot-time lines, the same in every figure.
_KNOT_LINE = "0.55"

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
    """Render ``fig`` (unless ``drawn``) and write its pixels as a PNG, atomically (see :func:`_png`)."""
    return _write_png(path, _png(fig, drawn=drawn))


def _png(fig, *, drawn: bool = False) -> bytes:
    """Render ``fig`` (unless ``drawn``) and encode its pixels as PNG bytes.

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
    out = io.BytesIO()
    image.save(out, format="png", compress_level=1, dpi=(DPI, DPI))
    return out.getvalue()


def _write_png(path: Path, data: bytes) -> Path:
    """Write PNG bytes to ``path`` atomically; returns ``path``."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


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
# axis limits and knot lines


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


def _knot_segments(knot_times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y (axes fraction) of one NaN-separated line with a vertical stroke per knot."""
    k = np.asarray(knot_times, dtype=float).ravel()
    x = np.repeat(k, 3)
    y = np.tile([0.0, 1.0, np.nan], k.size)
    x[2::3] = np.nan
    return x, y

