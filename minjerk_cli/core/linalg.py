"""Equilibration, LAPACK banded storage and banded solves for sparse square systems."""

from __future__ import annotations

import numpy as np

__all__ = ["all_finite", "band_storage", "block_columns", "block_rows", "lapack", "ruiz_scale", "ruiz_scale_blocks", "RUIZ_SWEEPS", "spd_banded_solve"]

#: Sweeps of Ruiz equilibration: each halves the log-spread of row and column
#: magnitudes, and eight bring the piecewise system's scales (powers of the
#: interval-length ratios) to within a few percent of one.
RUIZ_SWEEPS = 8


def ruiz_scale(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, size: int,
               sweeps: int = RUIZ_SWEEPS) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scales that balance a sparse matrix given as triplets.

    Parameters
    ----------
    rows, cols : ndarray of int, shape (nnz,)
    vals : ndarray, shape (nnz,)
        Non-zero entries (no explicit zeros).
    size : int
        The matrix is ``size x size``.

    Returns
    -------
    row_scale, col_scale : ndarray, shape (size,)
        ``diag(row_scale) A diag(col_scale)`` has every row and column of
        largest magnitude close to one, so partial pivoting is honest.

    Examples
    --------
    >>> import numpy as np
    >>> r, c = ruiz_scale(np.array([0, 1]), np.array([0, 1]), np.array([1e6, 1e-6]), 2)
    >>> np.allclose([1e6 * r[0] * c[0], 1e-6 * r[1] * c[1]], 1.0)
    True
    """
    row_scale = np.ones(size)
    col_scale = np.ones(size)
    mag0 = np.abs(vals)
    for _ in range(sweeps):
        mag = mag0 * row_scale[rows] * col_scale[cols]
        rmax = np.zeros(size)
        cmax = np.zeros(size)
        np.maximum.at(rmax, rows, mag)
        np.maximum.at(cmax, cols, mag)
        row_scale /= np.sqrt(rmax)
        col_scale /= np.sqrt(cmax)
    return row_scale, col_scale


def block_rows(scale: np.ndarray) -> np.ndarray:
    """``scale[4 + 8k + a]`` as ``out[a, k]``, shape (8, B), for a staircase of :func:`ruiz_scale_blocks`."""
    return np.ascontiguousarray(scale[4:scale.size - 4].reshape(-1, 8).T)


def block_columns(scale: np.ndarray) -> np.ndarray:
    """``scale[8k + b]`` as ``out[b, k]``, shape (16, B), for a staircase of :func:`ruiz_scale_blocks`."""
    count = scale.size // 8 - 1
    pairs = np.lib.stride_tricks.as_strided(scale, shape=(16, count), strides=(scale.itemsize, 8 * scale.itemsize),
                                            writeable=False)
    return np.ascontiguousarray(pairs)


def ruiz_scale_blocks(start: np.ndarray, end: np.ndarray, knots: np.ndarray, size: int,
                      sweeps: int = RUIZ_SWEEPS) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ruiz_scale` for a staircase of blocks, without triplets: the same scales, bit for bit.

    Parameters
    ----------
    start, end : ndarray, shape (4, 8)
        Rows ``0..3`` over columns ``0..7``, and the last four rows over the
        last eight columns.
    knots : ndarray, shape (8, 16, B)
        ``knots[a, b, k]`` is the entry at row ``4 + 8k + a``, column ``8k + b``.
    size : int
        ``8 (B + 1)``.

    Returns
    -------
    row_scale, col_scale : ndarray, shape (size,)

    Notes
    -----
    Zeros inside the blocks change no maximum, so the sweeps see what the
    triplet form sees, and the products are formed in the same order
    (``|a| * row * col``): the scales agree to the last bit.  The block axis
    is the last, so every product and maximum runs along contiguous memory.

    Examples
    --------
    >>> import numpy as np
    >>> start, end = np.ones((4, 8)), np.full((4, 8), 1e6)
    >>> r, c = ruiz_scale_blocks(start, end, np.zeros((8, 16, 0)), 8)
    >>> rows, cols = np.nonzero(np.vstack([start, end]))
    >>> r2, c2 = ruiz_scale(rows, cols, np.vstack([start, end])[rows, cols], 8)
    >>> bool(np.array_equal(r, r2) and np.array_equal(c, c2))
    True
    """
    row_scale = np.ones(size)
    col_scale = np.ones(size)
    mag_start, mag_end, mag_knots = np.abs(start), np.abs(end), np.abs(knots)
    count = knots.shape[2]
    mag = np.empty_like(mag_knots)
    for _ in range(sweeps):
        rmax = np.zeros(size)
        cmax = np.zeros(size)
        head = mag_start * row_scale[:4, None] * col_scale[None, :8]
        rmax[:4] = head.max(axis=1)
        cmax[:8] = head.max(axis=0)
        tail = mag_end * row_scale[size - 4:, None] * col_scale[None, size - 8:]
        np.maximum(rmax[size - 4:], tail.max(axis=1), out=rmax[size - 4:])
        np.maximum(cmax[size - 8:], tail.max(axis=0), out=cmax[size - 8:])
        if count:
            np.multiply(mag_knots, block_rows(row_scale)[:, None, :], out=mag)
            mag *= block_columns(col_scale)[None, :, :]
            rmax[4:size - 4] = mag.max(axis=1).T.ravel()
            by_column = mag.max(axis=0)  # (16, B)
            blocks = cmax.reshape(-1, 8)
            np.maximum(blocks[:-1], by_column[:8].T, out=blocks[:-1])
            np.maximum(blocks[1:], by_column[8:].T, out=blocks[1:])
        row_scale /= np.sqrt(rmax)
        col_scale /= np.sqrt(cmax)
    return row_scale, col_scale


def band_storage(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, size: int, kl: int, ku: int) -> np.ndarray:
    """Triplets in the storage LAPACK's ``dgbtrf`` expects (``2 kl + ku + 1`` rows).

    Examples
    --------
    >>> import numpy as np
    >>> ab = band_storage(np.array([0, 1, 1]), np.array([0, 0, 1]), np.array([2.0, 1.0, 3.0]), 2, 1, 1)
    >>> ab.shape, float(ab[2, 0]), float(ab[3, 0]), float(ab[2, 1])
    ((4, 2), 2.0, 1.0, 3.0)
    """
    ab = np.zeros((2 * kl + ku + 1, size))
    ab[kl + ku + rows - cols, cols] = vals
    return ab


def spd_banded_solve(ab: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, int]:
    """Solve a symmetric positive definite banded system in place (LAPACK ``dpbtrf`` + ``dpbtrs``).

    Parameters
    ----------
    ab : ndarray, shape (kd + 1, n), Fortran order
        The upper triangle in LAPACK storage (``ab[kd + i - j, j] = A[i, j]``);
        overwritten by its Cholesky factor.
    rhs : ndarray, shape (n, K), Fortran order
        Overwritten by the solution.

    Returns
    -------
    x : ndarray, shape (n, K)
        ``rhs`` itself, holding the solution (Fortran order).
    info : int
        LAPACK's: 0 on success, ``i > 0`` when the leading minor of order i
        is not positive definite.

    Notes
    -----
    What ``scipy.linalg.solveh_banded`` does, without its finiteness scans and
    copies of both arrays (at 10^6 rows those are a tenth of the solve).
    Each right-hand side is solved on its own (``dtbsv``), so a column
    comes out the same whatever the other columns are.

    Examples
    --------
    >>> import numpy as np
    >>> ab = np.asfortranarray([[0.0, 1.0, 1.0], [4.0, 4.0, 4.0]])  # tridiagonal 1, 4, 1
    >>> x, info = spd_banded_solve(ab, np.asfortranarray([[5.0], [6.0], [5.0]]))
    >>> info, np.round(x[:, 0], 12).tolist()
    (0, [1.0, 1.0, 1.0])
    """
    routines = lapack()
    factor, info = routines.dpbtrf(ab, lower=0, overwrite_ab=1)
    if info != 0:
        return rhs, int(info)
    x, info = routines.dpbtrs(factor, rhs, lower=0, overwrite_b=1)
    return x, int(info)


_LAPACK = None


def lapack():
    """scipy's LAPACK wrappers (``dgbtrf``, ``dgbtrs``, ``dpbtrf``, ``dpbtrs``: the banded paths).

    Loaded straight from their extension module when possible: ``import
    scipy.linalg`` is slow (its array-API layer star-imports numpy, which
    drags in numpy.f2py), a sizeable part of a whole ``minjerk plan`` of
    10^6 samples, while the module with the wrappers needs only numpy.
    Anything unexpected falls back to the ordinary import.

    Examples
    --------
    >>> callable(lapack().dgbtrf)
    True
    """
    global _LAPACK
    if _LAPACK is None:
        try:
            _LAPACK = _load_flapack()
        except (ImportError, OSError, AttributeError, TypeError, StopIteration):
            from scipy.linalg import lapack as scipy_lapack

            _LAPACK = scipy_lapack
    return _LAPACK


def _load_flapack():
    import sys
    from importlib.machinery import EXTENSION_SUFFIXES
    from importlib.util import find_spec, module_from_spec, spec_from_file_location
    from pathlib import Path

    name = "scipy.linalg._flapack"
    if name in sys.modules:
        return sys.modules[name]
    root = find_spec("scipy")
    if root is None or not root.submodule_search_locations:
        raise ImportError("scipy")
    folder = Path(next(iter(root.submodule_search_locations))) / "linalg"
    path = next(folder / f"_flapack{suffix}" for suffix in EXTENSION_SUFFIXES if (folder / f"_flapack{suffix}").is_file())
    spec = spec_from_file_location(name, path)
    module = module_from_spec(spec)
    spec.loader.exec_module(module)
    for routine in ("dgbtrf", "dgbtrs", "dpbtrf", "dpbtrs"):
        getattr(module, routine)
    return module


#: Elements up to which :func:`all_finite` makes the boolean array.
_FINITE_SMALL = 4096


def all_finite(a: np.ndarray) -> bool:
    """True when every element is finite: two reductions, no boolean array the size of ``a``.

    The minimum and the maximum are NaN when any element is, and infinite when any is.

    Examples
    --------
    >>> import numpy as np
    >>> all_finite(np.array([1.0, -2.0])), all_finite(np.array([1.0, np.nan])), all_finite(np.array([-np.inf, 1.0]))
    (True, False, False)
    """
    if a.size <= _FINITE_SMALL:  # a boolean array this small costs less than two reductions' calls
        return bool(np.isfinite(a).all())
    return bool(np.isfinite(a.min()) and np.isfinite(a.max()))
