"""Equilibration and LAPACK banded storage for sparse square systems."""

from __future__ import annotations

import numpy as np

__all__ = ["ruiz_scale", "band_storage", "RUIZ_SWEEPS"]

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
