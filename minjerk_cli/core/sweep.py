"""The tiled sweep over a trajectory's samples that every sampled figure of the score comes from.

One pass over the samples, tile by tile, computes the differences of
Eq. (19), their extrema, the squared third differences and stencils of the
costs, the sixth differences of the zig-zag and the position range, into small
tables of per-tile partial results (:class:`Scan`).  The tiles are split over
threads (:data:`SWEEP_THREADS`); each tile writes only its own partial
results, so the figures do not depend on the thread count.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from minjerk_cli.core.violations import column_peaks
from minjerk_cli.model.score import DERIVATIVES
from minjerk_cli.resources import usable_cpus

__all__ = ["ALIGN", "FIGURES", "LANE_WIDTH", "SWEEP_THREADS", "TILES_PER_THREAD", "TILE_ELEMENTS", "Scan", "differences"]


#: Elements (rows x columns) of one tile of the scoring sweep.  Every figure
#: is computed tile by tile, so the intermediate arrays (differences,
#: stencils, squares) stay in the cache instead of being fresh (N+1, K)
#: arrays whose first-touch page faults cost more than the arithmetic.  Fewer,
#: larger tiles mean fewer numpy calls and fewer hand-overs of the GIL between
#: threads; ``python bench/bench_score.py --variants`` measures the choice.
TILE_ELEMENTS = 1 << 17
#: Most threads the sweep splits its tiles over (each takes a contiguous run
#: of tiles with its own work arrays; numpy lets go of the GIL inside every
#: pass).  1 keeps every sweep in the calling thread.
SWEEP_THREADS = 4
#: Fewest tiles a thread is given: below it a thread's start and the hand-overs
#: of the GIL between passes cost more than the thread saves.
TILES_PER_THREAD = 4
#: Width of the lanes a tile is reduced over: numpy reduces axis 0 of an
#: (N, 6) array about twenty times slower than of an (N/84, 504) view of it.
LANE_WIDTH = 512
#: Byte alignment of every array the sweep writes: numpy's SIMD loops run
#: faster into an output that starts on a cache line (64 bytes) than into one
#: 16 or 48 bytes off (``python bench/bench_score.py --variants`` measures it).
ALIGN = 64


def _aligned_empty(shape: tuple[int, ...], dtype) -> np.ndarray:
    """``np.empty(shape, dtype)`` whose first element starts on an :data:`ALIGN`-byte boundary."""
    dtype = np.dtype(dtype)
    size = int(np.prod(shape))
    pad = ALIGN // dtype.itemsize
    buf = np.empty(size + pad, dtype)
    start = (-buf.ctypes.data % ALIGN) // dtype.itemsize
    return buf[start:start + size].reshape(shape)


def _aligned_count(count: int, width: int, itemsize: int) -> int:
    """The fewest rows, at least ``count``, of ``width`` items that span whole :data:`ALIGN`-byte lines."""
    per = ALIGN // np.gcd(ALIGN, width * itemsize)
    return _ceil_div(count, per) * per

_IDENTITY = {np.maximum: -np.inf, np.minimum: np.inf, np.add: 0.0}
#: Figures reduced per tile besides the derivatives' extrema, and how.
FIGURES = {"pos_hi": np.maximum, "pos_lo": np.minimum, "d3_sum": np.add, "d3_max": np.maximum,
            "s_sum": np.add, "d6_hi": np.maximum, "d6_lo": np.minimum}
_POS_HI, _POS_LO, _D3_SUM, _D3_MAX, _S_SUM, _D6_HI, _D6_LO = range(len(FIGURES))


def _lanes(ufunc, x: np.ndarray, row: np.ndarray, group: int) -> None:
    """Reduce the rows of ``x`` ((r, k) or (3, r, k)) into ``row``: ``group`` lanes of k, any row to any lane."""
    rows, k = x.shape[-2:]
    if rows == 0:  # nothing in this tile (a grid too short for sixth differences)
        row[...] = _IDENTITY[ufunc]
        return
    lead = x.shape[:-2]
    main = rows - rows % group
    if group == 1 or main == rows > 0:
        ufunc.reduce(x.reshape(lead + (-1, group * k)) if group > 1 else x, axis=-2, out=row)
        return
    row[...] = _IDENTITY[ufunc]
    if main:
        ufunc.reduce(x[..., :main, :].reshape(lead + (-1, group * k)), axis=-2, out=row)
    if main < rows:
        ufunc(row[..., :k], ufunc.reduce(x[..., main:, :], axis=-2), out=row[..., :k])


def _ceil_div(a: int, b: int) -> int:
    return -(-a // b)


def _threads(tiles: int) -> int:
    """Threads for a sweep of ``tiles`` tiles: at most :data:`SWEEP_THREADS` and the usable CPUs."""
    return max(1, min(SWEEP_THREADS, usable_cpus(), tiles // TILES_PER_THREAD))


def _tile_spans(r0: int, r1: int, n: int, d3_range: tuple[int, int],
                d6_range: tuple[int, int]) -> tuple[int, int, int, int, int, int]:
    """Where the tile of rows ``r0 .. r1-1`` (of N+1) meets each index range: :class:`_Layout`'s ``s_lo .. cnt6``.

    ``d3_range`` and ``d6_range`` are the valid global indices of the third
    and sixth differences, half-open; the offsets are relative to ``r0``.
    """
    s_lo = max(1, r0) - r0  # stencils S_i, i = 1 .. N-1
    s_cnt = max(0, min(n, r1) - r0 - s_lo)
    lo3 = max(d3_range[0], r0) - r0
    cnt3 = max(0, min(d3_range[1], r1 if r1 < n + 1 else r1 + 3) - r0 - lo3)
    lo6 = max(d6_range[0], r0) - r0
    cnt6 = max(0, min(d6_range[1], r1) - r0 - lo6)
    return s_lo, s_cnt, lo3, cnt3, lo6, cnt6


class _Layout:
    """The work views of one tile shape, built once for every tile of that shape.

    ``work`` holds five (rows + 5, cols) tiles T0..T4.  The cascade of first
    differences of the tile's samples fills T0 (first), T1 (second) and T2
    (third differences); Eq. (19) then reads off them: the velocity stencil
    is the sum of two first differences (into T3), the acceleration stencil
    *is* a second difference, and the jerk stencil S_i the sum of two third
    differences (into T4).  T0 and T1 are reused for the squares and the
    sixth differences.  Index arguments are relative to the tile: ``s_lo,
    s_cnt`` the stencils S_i of the cost, ``lo3, cnt3`` the third
    differences, ``lo6, cnt6`` the sixth differences the tile contributes.
    """

    def __init__(self, work: np.ndarray, group: int, r: int, kc: int, s_lo: int, s_cnt: int, lo3: int,
                 cnt3: int, lo6: int, cnt6: int):
        self.group = group
        t0, t1, t2, t3, t4 = (work[i, :, :kc] for i in range(5))
        # sample q of the tile is row q + 3 of its window: first differences e1[u] = theta[u+1] - theta[u]
        self.e1, self.e2, self.d3 = t0[:r + 5], t1[:r + 4], t2[:r + 3]
        self.v_a, self.v_b, self.v = self.e1[2:r + 2], self.e1[3:r + 3], t3[:r]
        self.acc = self.e2[2:r + 2]
        self.j_a, self.j_b, self.j = self.d3[1:r + 1], self.d3[2:r + 2], t4[:r]
        self.vj = work[3:5, :r, :kc]  # velocity and jerk stencils, reduced together
        self.s_in, self.s_sq = self.j[s_lo:s_lo + s_cnt], t0[:s_cnt]
        self.s_a, self.s_b = self.d3[s_lo + 1:s_lo + 1 + s_cnt], self.d3[s_lo + 2:s_lo + 2 + s_cnt]
        self.d3_part, self.sq = self.d3[lo3:lo3 + cnt3], t0[:cnt3]
        self.f0, self.f1, self.f2, self.d6 = self.d3[lo6:lo6 + cnt6 + 3], t0[:cnt6 + 2], t1[:cnt6 + 1], t0[:cnt6]
        self.lanes = {name: self._lane_view(getattr(self, name)) for name in ("vj", "acc", "s_sq", "sq", "d6")}

    def _lane_view(self, x: np.ndarray) -> np.ndarray | None:
        """``x`` with ``group`` rows per lane row, or None when its rows do not split evenly."""
        rows = x.shape[-2]
        if rows == 0:
            return None  # _lanes gives the identity
        if self.group == 1:
            return x
        if rows % self.group == 0:
            view = x.reshape(x.shape[:-2] + (-1, self.group * x.shape[-1]))
            if np.shares_memory(view, x):  # a copy would go stale: the tiles are written in place
                return view
        return None

    def reduce(self, ufunc, name: str, row: np.ndarray) -> None:
        """:func:`_lanes` of the view ``name`` into ``row``."""
        view = self.lanes[name]
        if view is None:
            _lanes(ufunc, getattr(self, name), row, self.group)
        else:
            ufunc.reduce(view, axis=-2, out=row)


class Scan:
    """One tiled sweep over the samples: the Eq. (19) differences, or every sampled figure of the score.

    Parameters
    ----------
    samples : ndarray, shape (N+1, K)
    h : float
    rest : bool
        Whether the third and sixth differences use the rest extension.
    derivatives : dict, optional
        Derivatives to take the extrema of.  Without them the differences
        are computed tile by tile and dropped (:meth:`peaks` recomputes the
        row tiles that hold the peaks, for the columns that need them).
    figures : bool
        Reduce the figures into tables of per-tile, per-lane partial
        results.  When False, write the differences to (N+1, K) arrays
        (``derivatives``) and nothing else.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 2.0001, 0.001)[:, None]
    >>> scan = Scan(t**3, 0.001, rest=False)
    >>> scan.figure("pos_hi").tolist(), int(scan.count_d3)
    ([8.0], 1998)
    >>> peak, when = scan.peaks(t[:, 0])["velocity"]
    >>> round(float(peak[0]), 6), float(when[0])  # the last central difference, 3 t^2 + h^2 at t = 1.999
    (11.988004, 1.999)
    """

    def __init__(self, samples: np.ndarray, h: float, *, rest: bool = True,
                 derivatives: dict[str, np.ndarray] | None = None, figures: bool = True):
        n1, k = samples.shape
        if samples.dtype.kind != "f":  # integers would wrap (unsigned) or refuse (bool) to subtract
            samples = samples.astype(np.float64)
        self.samples, self.h, self.k = samples, h, k
        dtype = samples.dtype
        names = tuple(name for name, _ in DERIVATIVES)
        keep = not figures
        local = derivatives is None and figures
        if keep:
            derivatives = {name: _aligned_empty((n1, k), dtype) for name in names}
        self.derivatives = derivatives
        c1, c2, c3 = 1.0 / (2.0 * h), 1.0 / h**2, 1.0 / (2.0 * h**3)
        # extrema of differences computed here are taken before the positive scale
        # factors, which changes no comparison: fl(c max x) == max fl(c x)
        self.scale = dict(zip(names, (c1, c2, c3) if local else (1.0, 1.0, 1.0), strict=True))
        # all columns in a tile when they are few (lanes across rows), else blocks of columns
        if k * 64 <= TILE_ELEMENTS:
            # lanes of whole cache lines where they fit, so the tiles and lane rows start aligned
            step = ALIGN // np.gcd(ALIGN, k * dtype.itemsize)
            cols, group = k, LANE_WIDTH // k // step * step or max(1, LANE_WIDTH // k)
            rows = max(group, TILE_ELEMENTS // k // group * group)
            # balanced, so the last tile is no sliver
            rows = _ceil_div(_ceil_div(n1, _ceil_div(n1, rows)), group) * group
        else:
            group = 1
            rows = _ceil_div(n1, _ceil_div(n1, min(n1, 256)))
            cols = max(1, TILE_ELEMENTS // rows)
        self.rows = rows
        tiles = _ceil_div(n1, rows)
        width = group * k if cols == k else k
        self.extreme = np.empty((tiles, 2, 3, width)) if figures else None  # [tile, max|min, derivative]
        self.figures = np.empty((tiles, len(FIGURES), width)) if figures else None
        self.cols, self.group, self.rest, self.keep, self.local = cols, group, rest, keep, local
        self.dtype, self.consts = dtype, (c1, c2, c3)
        items = [(c0, t, r0) for c0 in range(0, k, cols) for t, r0 in enumerate(range(0, n1, rows))]
        self.count_d3, self.count_d6 = self._sweep_parallel(items)

    def _sweep_parallel(self, items: list[tuple[int, int, int]]) -> tuple[int, int]:
        """:meth:`_sweep` of contiguous runs of the tiles on :func:`_threads` threads, the calling one included.

        Every tile writes only its own rows of the partial-result tables, so the
        figures are bit for bit those of one thread, whatever the thread count.
        """
        threads = _threads(len(items))
        if threads == 1:
            return self._sweep(items)
        bounds = np.linspace(0, len(items), threads + 1).astype(int)
        runs = [items[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        # numpy's error state (and its callback) is per thread: the workers take the caller's
        err, call = np.geterr(), np.geterrcall()

        def run(part):
            with np.errstate(call=call, **err):
                return self._sweep(part)

        with ThreadPoolExecutor(threads - 1, thread_name_prefix="minjerk-sweep") as pool:
            futures = [pool.submit(run, part) for part in runs[1:]]
            counts = [run(runs[0])] + [f.result() for f in futures]
        return sum(c[0] for c in counts), sum(c[1] for c in counts)

    def _sweep(self, items: list[tuple[int, int, int]]) -> tuple[int, int]:
        """Compute the tiles ``(first column, row tile, first row)``; the counts of third and sixth differences."""
        samples, derivatives, k, rows, cols, group = self.samples, self.derivatives, self.k, self.rows, self.cols, self.group
        n1 = samples.shape[0]
        n = n1 - 1
        keep, local = self.keep, self.local
        c1, c2, c3 = self.consts
        names = tuple(self.scale)
        count_d3 = count_d6 = 0
        layouts: dict[tuple, _Layout] = {}
        # five work tiles (see _Layout), each padded to whole cache lines so that all start aligned
        work = _aligned_empty((5, _aligned_count(rows + 5, cols, self.dtype.itemsize), cols), self.dtype)
        # valid global indices: third differences j (Delta^3 theta_{j-3}), sixth m, stencils i
        d3_range = (0, n + 4) if self.rest else (3, n + 1)
        d6_range = (0, n + 1) if self.rest else (3, n - 2)
        sub, add, mul, big, small = np.subtract, np.add, np.multiply, np.maximum, np.minimum
        for c0, t, r0 in items:
            cs = slice(c0, min(k, c0 + cols))
            kc = cs.stop - c0
            ls = slice(None) if cols == k else cs
            r1 = min(n1, r0 + rows)
            r = r1 - r0
            if r0 >= 3 and r1 + 3 <= n1:
                w = samples[r0 - 3:r1 + 3, cs]
            else:  # the rest extension theta_{-3..-1} = theta_0, theta_{N+1..N+3} = theta_N
                w = samples[np.clip(np.arange(r0 - 3, r1 + 3), 0, n), cs]
            s_lo, s_cnt, lo3, cnt3, lo6, cnt6 = _tile_spans(r0, r1, n, d3_range, d6_range)
            key = (r, kc, s_lo, s_cnt, lo3, cnt3, lo6, cnt6)
            lay = layouts.get(key)
            if lay is None:  # every interior tile has the same shape: its views are built once
                lay = layouts[key] = _Layout(work, group, *key)
            # first, second and third differences j = r0-3 .. r1-1 of the extended samples: each
            # exact wherever neighbouring values are within a factor of two (Sterbenz), so the
            # stencils below lose nothing to the size of the positions, as fine grids demand
            sub(w[1:], w[:-1], lay.e1)
            sub(lay.e1[1:], lay.e1[:-1], lay.e2)
            sub(lay.e2[1:], lay.e2[:-1], lay.d3)
            if keep:  # Eq. (19): the stencils of the sweep below, scaled
                v, a, j = (derivatives[name][r0:r1, cs] for name in names)
                add(lay.v_a, lay.v_b, v)
                v *= c1
                mul(lay.acc, c2, a)
                add(lay.j_a, lay.j_b, j)
                j *= c3
                continue
            ext, fig = self.extreme[t], self.figures[t]
            if local:  # the same stencils, before the scale factors
                add(lay.v_a, lay.v_b, lay.v)
                add(lay.j_a, lay.j_b, lay.j)  # unscaled, j is the stencil S_i of Eq. (20)
                lay.reduce(big, "vj", ext[0, ::2, ls])
                lay.reduce(small, "vj", ext[1, ::2, ls])
                lay.reduce(big, "acc", ext[0, 1, ls])
                lay.reduce(small, "acc", ext[1, 1, ls])
                mul(lay.s_in, lay.s_in, lay.s_sq)
            else:
                for i, name in enumerate(names):
                    x = derivatives[name][r0:r1, cs]
                    _lanes(big, x, ext[0, i, ls], group)
                    _lanes(small, x, ext[1, i, ls], group)
                s_sq = add(lay.s_a, lay.s_b, lay.s_sq)  # S_i = Delta^3 theta_{i-2} + Delta^3 theta_{i-1}
                mul(s_sq, s_sq, s_sq)
            lay.reduce(add, "s_sq", fig[_S_SUM, ls])
            mid = w[3:r + 3]
            _lanes(big, mid, fig[_POS_HI, ls], group)
            _lanes(small, mid, fig[_POS_LO, ls], group)
            mul(lay.d3_part, lay.d3_part, lay.sq)
            lay.reduce(add, "sq", fig[_D3_SUM, ls])
            lay.reduce(big, "sq", fig[_D3_MAX, ls])
            count_d3 += cnt3
            # sixth differences m = r0 .. r1-1: Delta^3 of the third differences u .. u+3
            sub(lay.f0[1:], lay.f0[:-1], lay.f1)
            sub(lay.f1[1:], lay.f1[:-1], lay.f2)
            sub(lay.f2[1:], lay.f2[:-1], lay.d6)
            lay.reduce(big, "d6", fig[_D6_HI, ls])
            lay.reduce(small, "d6", fig[_D6_LO, ls])
            count_d6 += cnt6
        return count_d3, count_d6

    def _collapse(self, table: np.ndarray, ufunc) -> np.ndarray:
        """A lane table (tiles, lanes x K) reduced to one value per column, shape (K,)."""
        lanes = ufunc.reduce(table, axis=0)  # over tiles first: the wide, fast direction
        return ufunc.reduce(lanes.reshape(-1, self.k), axis=0)

    def _first_tile(self, table: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The first row tile whose lanes hold ``target`` per column, shape (K,)."""
        lanes = table.shape[1] // self.k
        hits = np.flatnonzero(table == np.tile(target, lanes))  # tile-major order
        cols, first = np.unique(hits % self.k, return_index=True)
        tile = np.zeros(self.k, dtype=np.int64)
        tile[cols] = hits[first] // table.shape[1]
        return tile

    def figure(self, name: str) -> np.ndarray:
        """A figure of :data:`FIGURES` per column, shape (K,)."""
        return self._collapse(self.figures[:, list(FIGURES).index(name)], FIGURES[name])

    def peaks(self, times: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Largest |derivative| per column and its time, as :func:`column_peaks` gives them."""
        out, located = {}, {}
        for i, name in enumerate(self.scale):
            c = self.scale[name]
            # scaled here, so values the scale rounds together tie as they do in the derivative
            t_hi, t_lo = self.extreme[:, 0, i] * c, self.extreme[:, 1, i] * c
            hi, lo = self._collapse(t_hi, np.maximum), self._collapse(t_lo, np.minimum)
            if np.isnan(hi).any() or np.isnan(lo).any():
                out[name] = column_peaks(self._rows(0, self.samples.shape[0], None)[name], times)
                continue
            neg = -lo > hi
            # the first row tile holding the extreme; the first row in it is looked up below
            tile = np.where(neg, self._first_tile(t_lo, lo), self._first_tile(t_hi, hi))
            located[name] = (np.where(neg, -lo, hi), np.where(neg, lo, hi), tile)
        where = {name: np.empty(self.k, dtype=np.int64) for name in located}
        tiles = np.unique(np.concatenate([tile for _, _, tile in located.values()])) if located else []
        n1 = self.samples.shape[0]
        for t in tiles:  # the derivatives of one row tile, for the columns that need it, in cache-sized blocks
            need = np.zeros(self.k, dtype=bool)
            for _, _, tile in located.values():
                need |= tile == t
            cols = np.flatnonzero(need)
            r0 = int(t) * self.rows
            r1 = min(n1, r0 + self.rows)
            step = max(1, TILE_ELEMENTS // (r1 - r0))
            for c0 in range(0, cols.size, step):
                chunk = cols[c0:c0 + step]
                run = chunk[-1] - chunk[0] + 1 == chunk.size  # adjacent columns: a view, no gather
                block = self._rows(r0, r1, slice(int(chunk[0]), int(chunk[-1]) + 1) if run else chunk)
                for name, (_, target, tile) in located.items():
                    pick = np.flatnonzero(tile[chunk] == t)
                    if pick.size:
                        at = chunk[pick]
                        values = block[name] if pick.size == chunk.size else block[name][:, pick]
                        where[name][at] = r0 + (values == target[at]).argmax(axis=0)
        out.update({name: (peak, times[where[name]]) for name, (peak, _, _) in located.items()})
        return {name: out[name] for name in self.scale}

    def _rows(self, r0: int, r1: int, cols: np.ndarray | slice | None) -> dict[str, np.ndarray]:
        """The derivatives at rows r0..r1-1 (of some columns), bit for bit as the whole sweep gives them."""
        if self.derivatives is not None:
            return {name: d[r0:r1] if cols is None else d[r0:r1, cols] for name, d in self.derivatives.items()}
        lo, hi = max(0, r0 - 2), min(self.samples.shape[0], r1 + 2)  # Eq. (19) reaches two rows
        part = self.samples[lo:hi] if cols is None else self.samples[lo:hi, cols]
        return {name: d[r0 - lo:r1 - lo] for name, d in differences(part, self.h).items()}

    def endpoints(self) -> dict[str, np.ndarray]:
        """The derivatives at the first and the last sample, shape (2, K) each."""
        n = self.samples.shape[0] - 1
        first, last = self._rows(0, 1, None), self._rows(n, n + 1, None)
        return {name: np.concatenate([first[name], last[name]]) for name in first}


def differences(samples: np.ndarray, h: float) -> dict[str, np.ndarray]:
    """Central differences of Eq. (19) at every sample, with the rest extension.

    Returns
    -------
    dict
        ``velocity``, ``acceleration``, ``jerk``: each shape (N+1, K) [units/s^k].

    Examples
    --------
    >>> import numpy as np
    >>> d = differences(np.arange(6.0)[:, None] ** 2, 1.0)
    >>> d["acceleration"][2:4, 0].tolist()
    [2.0, 2.0]
    """
    return Scan(samples, h, figures=False).derivatives
