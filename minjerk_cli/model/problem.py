"""The discrete minimum-jerk problem of Simon (1993), Eqs. (16)-(23).

For each joint, samples ``theta_k = theta(k h)``, ``k = 0..N``, minimize

    f(theta) = sum_{i=1}^{N-1} S_i^2,
    S_i = -theta_{i-2} + 2 theta_{i-1} - 2 theta_{i+1} + theta_{i+2},     (20)

with ``theta_{-1} := theta_0`` and ``theta_{N+1} := theta_N`` (the robot is at
rest outside [0, T]), hard end values ``theta_0 = phi_1``, ``theta_N = phi_L``
and the L + 2 constraints of Eq. (20): ``theta_1 = theta_2 = phi_1``,
``theta_{N-2} = theta_{N-1} = phi_L`` and ``theta`` at every interior knot equal
to its knot value.  (The paper prints "-2 theta_i" in the stencil; its matrix
(22) shows the term is ``-2 theta_{i+1}``.)  ``S_i / (2 h^3)`` is the central
third difference of Eq. (19), the jerk at ``t_i``.

One :class:`Problem` serves all joints: the grid, the stencil and the
constraint pattern depend only on the knot times and ``h``; the joints differ
only in their knot values (the right-hand sides).  The columns of a problem
are the joints of one table, or of many tables on the same times (a batch,
table-major: column ``b J + j``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from minjerk_cli.model.knots import Knots

__all__ = ["Problem", "STENCIL_OFFSETS", "STENCIL_WEIGHTS", "clean_times", "discrete_cost", "jerk_stencil"]

#: Offsets and weights of the jerk stencil S_i (Eq. 20, corrected as in Eq. 22).
STENCIL_OFFSETS = (-2, -1, 1, 2)
STENCIL_WEIGHTS = (-1.0, 2.0, -2.0, 1.0)


def jerk_stencil(theta: np.ndarray) -> np.ndarray:
    """The stencil ``S_i`` of Eq. (20) for ``i = 1..N-1``.

    Parameters
    ----------
    theta : ndarray, shape (N+1, ...)
        Samples ``theta_0..theta_N``; trailing axes (joints, restarts) are
        carried along.

    Returns
    -------
    ndarray, shape (N-1, ...)
        ``S_i``; the jerk at ``t_i`` is ``S_i / (2 h^3)``.
    """
    n = theta.shape[0] - 1
    out = np.empty((n - 1,) + theta.shape[1:], dtype=np.result_type(theta, float))
    # interior rows touch theta_{i-2}..theta_{i+2} inside [0, N]
    out[1:n - 2] = (theta[0:n - 3] - theta[4:n + 1]) * -1.0 + 2.0 * (theta[1:n - 2] - theta[3:n])
    # rows 1 and N-1 reach the rest extension theta_{-1} = theta_0, theta_{N+1} = theta_N
    out[0] = theta[0] - 2.0 * theta[2] + theta[3]
    out[n - 2] = -theta[n - 3] + 2.0 * theta[n - 2] - theta[n]
    return out


def clean_times(times: np.ndarray, top: float | None = None, *, overwrite: bool = False) -> np.ndarray:
    """Times [s] rounded to 12 significant digits of the largest (grid times without last-bit noise).

    Parameters
    ----------
    times : ndarray
    top : float, optional
        The largest |time| of the whole grid, when ``times`` is part of it
        (so a part rounds exactly as the whole does).
    overwrite : bool
        Round a float64 ``times`` in place (a grid the caller has just made).

    Examples
    --------
    >>> clean_times(np.arange(4) * 0.001).tolist()
    [0.0, 0.001, 0.002, 0.003]
    """
    if top is None:
        top = float(np.max(np.abs(times))) if times.size else 0.0
    digits = max(0, 12 - (math.floor(math.log10(top)) + 1 if top > 0 else 0))
    if digits > 22 or not isinstance(times, np.ndarray) or times.dtype != np.float64 or times.ndim == 0:
        return np.round(times, digits)
    # np.round's own steps (multiply by 10^d, rint, divide), in place: no temporaries
    # of the grid's size; 10^d is exact for d <= 22, as np.round's factor is
    scale = 10.0 ** digits
    out = np.multiply(times, scale, out=times if overwrite else None)
    np.rint(out, out=out)
    out /= scale
    return out


def discrete_cost(samples: np.ndarray, h: float) -> np.ndarray:
    """Eq. (20)'s jerk cost ``1/2 sum (S_i/(2h^3))^2 h`` per column [units^2/s^5].

    Parameters
    ----------
    samples : ndarray, shape (N+1, ...)
        Trajectory samples [units].
    h : float
        Sample period [s].

    Examples
    --------
    >>> import numpy as np
    >>> float(discrete_cost(np.zeros(10), 0.1))
    0.0
    """
    s = jerk_stencil(samples)
    return 0.5 * h * np.einsum("i...,i...->...", s, s) / (2.0 * h**3) ** 2


@dataclass(frozen=True, eq=False)
class Problem:
    """The discrete problem on the ``h`` grid for every joint of a knot table.

    Attributes
    ----------
    knots : Knots
        The validated table (names, units, times, tolerance, limits).
    knot_index : ndarray of int, shape (L,)
        Sample index ``n_j`` of each knot; ``n_0 = 0``, ``n_{L-1} = N``
        (for a continuous method's knots off the grid: the nearest sample).
    columns : ndarray, shape (L, K)
        Knot values of every column [units]: the table's values, or a batch
        of B tables (K = B J).
    sample_times : ndarray, shape (N+1,), optional
        The samples' own times when they are not ``k h`` (a logged CSV with
        unequal steps, scored at its times); :attr:`times` returns them.
    """

    knots: Knots
    knot_index: np.ndarray
    columns: np.ndarray
    sample_times: np.ndarray | None = None

    @classmethod
    def from_knots(cls, knots: Knots, values: np.ndarray | None = None, anywhere: bool = False) -> Problem:
        """The problem for a table, or for ``values`` (B, L, J) of many tables on its times.

        The knots must be on the grid (:attr:`Knots.on_grid`, raising its
        InputError otherwise) unless ``anywhere``: a method with a continuous
        form samples the grid ``0..T`` wherever the interior knots fall.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> k = mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.1)
        >>> p = Problem.from_knots(k)
        >>> p.n, p.n_knots, p.n_joints
        (10, 2, 1)
        """
        if values is None:
            cols = knots.values
        else:
            batch = np.asarray(values, dtype=float)
            cols = np.ascontiguousarray(np.moveaxis(batch, 0, 1).reshape(batch.shape[1], -1))
        index = knots.nearest_index if anywhere else knots.knot_index
        return cls(knots=knots, knot_index=index, columns=cols)

    # -- sizes ------------------------------------------------------------
    @property
    def h(self) -> float:
        """Sample period [s]."""
        return self.knots.sample_period

    @property
    def n(self) -> int:
        """N: the last sample index (N + 1 samples)."""
        return int(self.knot_index[-1])

    @property
    def n_knots(self) -> int:
        """L."""
        return int(self.knot_index.size)

    @property
    def n_joints(self) -> int:
        """K, the number of columns (the joints, times the tables of a batch)."""
        return int(self.columns.shape[1])

    @property
    def batch(self) -> int:
        """How many tables the columns hold."""
        return self.n_joints // self.knots.n_joints

    @property
    def values(self) -> np.ndarray:
        """Knot values, shape (L, K) [units]."""
        return self.columns

    @property
    def column_names(self) -> tuple[str, ...]:
        """The joint name of every column."""
        return self.knots.joints * self.batch

    @property
    def tolerance(self) -> np.ndarray | None:
        """Tolerance bands per column, shape (L, K), or None."""
        tol = self.knots.tolerance
        return None if tol is None else np.tile(tol, (1, self.batch))

    @cached_property
    def times(self) -> np.ndarray:
        """Sample times ``k h``, shape (N+1,) [s], at 12 significant digits.

        ``3 * 0.001`` is 0.0030000000000000005; rounding (a multiply, a rint
        and a divide by a power of ten) gives the double nearest 0.003, so a
        CSV shows the times as the user wrote them.
        """
        if self.sample_times is not None:
            return self.sample_times
        grid = np.arange(self.n + 1, dtype=np.float64)
        grid *= self.h
        return clean_times(grid, self.n * self.h, overwrite=True)

    def time_at(self, index: np.ndarray | int) -> np.ndarray:
        """The sample times of some indices, bit for bit as :attr:`times` holds them, without building it.

        Examples
        --------
        >>> import minjerk_cli as mj
        >>> p = Problem.from_knots(mj.Knots(times=[0, 3], values=[[0.0], [1.0]], sample_period=0.001))
        >>> float(p.time_at(3)), bool(p.time_at(1234) == p.times[1234])
        (0.003, True)
        """
        index = np.asarray(index)
        if index.size == 0:
            return np.empty(index.shape)
        if index.dtype.kind not in "iu":  # numpy's own rule for indices (no floats, no masks)
            raise IndexError(f"time_at: sample indices must be integers, got {index.dtype}")
        if index.min() < -(self.n + 1) or index.max() > self.n:
            raise IndexError(f"time_at: a sample index outside -{self.n + 1}..{self.n}")
        if "times" in self.__dict__ or self.sample_times is not None:
            return self.times[index]
        index = np.where(index < 0, index + self.n + 1, index)  # as an array counts from the end
        return clean_times(index.astype(np.float64) * self.h, self.n * self.h)

    @property
    def interval_samples(self) -> np.ndarray:
        """M_j, samples per knot interval, shape (L-1,)."""
        return np.diff(self.knot_index)

    # -- constraints --------------------------------------------------------
    @cached_property
    def constraint_index(self) -> np.ndarray:
        """Sample indices of the L + 2 constraints of Eq. (20), shape (L+2,).

        In sample order: ``1, 2, n_2, ..., n_{L-1}, N-2, N-1``.
        """
        n = self.n
        return np.concatenate(([1, 2], self.knot_index[1:-1], [n - 2, n - 1])).astype(np.int64)

    @cached_property
    def constraint_values(self) -> np.ndarray:
        """Right-hand sides of the Eq. (20) constraints, shape (L+2, J)."""
        v = self.values
        return np.concatenate((v[:1], v[:1], v[1:-1], v[-1:], v[-1:]), axis=0)

    @cached_property
    def fixed_index(self) -> np.ndarray:
        """Every sample the constraints fix, shape (L+4,): ``0, 1, 2, n_2.., N-2, N-1, N``."""
        return np.concatenate(([0], self.constraint_index, [self.n])).astype(np.int64)

    @cached_property
    def fixed_values(self) -> np.ndarray:
        """Values of the fixed samples, shape (L+4, J)."""
        v = self.values
        return np.concatenate((v[:1], self.constraint_values, v[-1:]), axis=0)

    @property
    def interior_knot_rows(self) -> np.ndarray:
        """Positions of the interior knots in :attr:`fixed_index` (and its values), shape (L-2,)."""
        return np.arange(3, 3 + self.n_knots - 2)

    @cached_property
    def free_index(self) -> np.ndarray:
        """Samples the constraints leave free, ascending."""
        mask = np.ones(self.n + 1, dtype=bool)
        mask[self.fixed_index] = False
        return np.flatnonzero(mask)

    # -- the quadratic form of Eqs. (21)-(23) ---------------------------------
    @cached_property
    def stencil_matrix(self):
        """``D``: sparse (N-1) x (N+1) map from samples to ``S_1..S_{N-1}``."""
        import scipy.sparse as sp

        n = self.n
        rows = np.repeat(np.arange(n - 1), 4)
        centre = np.repeat(np.arange(1, n), 4)
        cols = np.clip(centre + np.tile(STENCIL_OFFSETS, n - 1), 0, n)
        vals = np.tile(STENCIL_WEIGHTS, n - 1)
        return sp.csr_matrix((vals, (rows, cols)), shape=(n - 1, n + 1))

    @cached_property
    def quadratic_matrix(self):
        """The paper's ``A`` (Eq. 22): sparse (N-1) x (N-1), bandwidth four.

        ``f = theta^T A theta + b^T theta + const`` over ``theta_1..theta_{N-1}``.
        """
        d_free = self.stencil_matrix[:, 1:self.n]
        return (d_free.T @ d_free).tocsr()

    def quadratic_banded(self) -> np.ndarray:
        """``A`` in LAPACK upper banded storage, shape (5, N-1) (``ab[4-d, d:] = diag_d``)."""
        a = self.quadratic_matrix
        m = a.shape[0]
        ab = np.zeros((5, m))
        for d in range(5):
            ab[4 - d, d:] = a.diagonal(d)
        return ab

    @cached_property
    def linear_term(self) -> np.ndarray:
        """The paper's ``b`` (Eq. 23) for every joint, shape (N-1, J)."""
        d = self.stencil_matrix
        ends = d[:, [0, self.n]] @ self.values[[0, -1]]
        return 2.0 * (d[:, 1:self.n].T @ ends)

    @cached_property
    def constraint_matrix(self):
        """``dg/dtheta``: sparse (L+2) x (N-1) selection of the constrained samples."""
        import scipy.sparse as sp

        m = self.constraint_index.size
        return sp.csr_matrix(
            (np.ones(m), (np.arange(m), self.constraint_index - 1)), shape=(m, self.n - 1)
        )
