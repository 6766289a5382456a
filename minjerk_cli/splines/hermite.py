"""The minimum-jerk quintic through knots some of which carry a velocity or an acceleration.

Between two knots the minimizer of ``int theta'''^2 dt`` is a quintic
(theta^(6) = 0), so each piece is fixed by position, velocity and
acceleration at its two ends: the quintic Hermite form.  With the positions
given, the jerk integral is a quadratic in the knot velocities and
accelerations, block tridiagonal (one 2 x 2 block per knot, coupled only to
its neighbours), and a velocity or acceleration the user gives is simply not
an unknown.  Where a knot's derivatives are free, minimizing over them gives
the natural conditions (continuous jerk, snap and crackle: the C4 spline of
:mod:`minjerk_cli.splines.quintic`); a given velocity releases crackle, a
given acceleration releases the jerk.  One sparse solve per pattern of given
states, every joint with that pattern a right-hand side.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from minjerk_cli.core.linalg import lapack, spd_banded_solve
from minjerk_cli.errors import NumericalError

__all__ = ["hermite_basis", "jerk_gram", "min_jerk_pieces", "natural_states", "piece_coefficients"]


@cache
def hermite_basis() -> np.ndarray:
    """Power-basis coefficients of the six quintic Hermite functions on [0, 1], shape (6, 6).

    Row ``m`` holds the coefficients of ``s^0 .. s^5`` of the function whose
    value, first and second derivative at s = 0 and s = 1 are the unit vector
    ``e_m`` in the order (p0, v0, a0, p1, v1, a1).

    Examples
    --------
    >>> b = hermite_basis()
    >>> [round(float(np.polyval(b[3][::-1], 1.0)), 12), round(float(np.polyval(b[3][::-1], 0.0)), 12)]
    [1.0, 0.0]
    """
    powers = np.arange(6)
    rows = []
    for s in (0.0, 1.0):
        for order in range(3):
            falling = np.array([np.prod(np.arange(c - order + 1, c + 1)) if c >= order else 0.0 for c in powers])
            rows.append(falling * np.where(powers >= order, s ** np.maximum(powers - order, 0), 0.0))
    # the exact coefficients are multiples of 1/2: rounding removes what the inversion lost (the
    # knot states amplify a 1e-14 error in the basis by the conditioning of uneven spacing)
    return np.round(2.0 * np.linalg.inv(np.array(rows)).T) / 2.0


@cache
def jerk_gram() -> np.ndarray:
    """``G[m, n] = int_0^1 H_m'''(s) H_n'''(s) ds`` for the Hermite functions, shape (6, 6)."""
    third = np.array([np.polynomial.polynomial.polyder(row, 3) for row in hermite_basis()])
    gram = np.empty((6, 6))
    for m in range(6):
        for n in range(6):
            prod = np.polynomial.polynomial.polymul(third[m], third[n])
            gram[m, n] = np.polynomial.polynomial.polyval(1.0, np.polynomial.polynomial.polyint(prod))
    return np.round(gram)  # integers (the entries of the jerk Gram of the quintic Hermite basis)


#: The power of a piece's duration d in each entry of its form, plus 5: entry (m, n) scales as d^(e_m + e_n - 5).
_FORM_POWER = np.add.outer([0, 1, 2, 0, 1, 2], [0, 1, 2, 0, 1, 2])
#: The power of the piece's duration each Hermite state (p0, v0, a0, p1, v1, a1) carries on the unit interval.
_HERMITE_POWER = np.diagonal(_FORM_POWER) / 2.0


def _piece_forms(durations: np.ndarray) -> np.ndarray:
    """Each piece's jerk integral as a quadratic form in its end states (p, v, a, p, v, a), (P, 6, 6)."""
    inverse = durations[:, None] ** np.arange(-5.0, 0.0)  # d^-5 .. d^-1
    return jerk_gram()[None] * inverse[:, _FORM_POWER]


def min_jerk_pieces(times: np.ndarray, values: np.ndarray, velocity: np.ndarray,
                    acceleration: np.ndarray) -> np.ndarray:
    """Velocity and acceleration at every knot of the least-jerk quintic through the knots.

    Parameters
    ----------
    times : ndarray, shape (L,)
        Knot times [s], increasing.
    values : ndarray, shape (L, K)
        Knot positions [units].
    velocity, acceleration : ndarray, shape (L, K)
        Given states [units/s, units/s^2]; NaN where free.  The end rows
        are normally given (the boundary states).

    Returns
    -------
    ndarray, shape (L, 3, K)
        Position, velocity and acceleration at every knot; the given ones
        unchanged, the free ones minimizing ``int theta'''^2 dt``.

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0]); x = np.array([[0.0], [1.0], [0.0]])
    >>> v = np.array([[0.0], [np.nan], [0.0]]); a = v.copy()
    >>> states = min_jerk_pieces(t, x, v, a)
    >>> abs(float(states[1, 1, 0])) < 1e-12, round(float(states[1, 2, 0]), 6)
    (True, -6.666667)
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    n_knots, n_cols = values.shape
    forms = _piece_forms(np.diff(times))
    base = 3 * np.arange(n_knots - 1)
    index = base[:, None] + np.arange(6)[None, :]  # global state index of each piece's (p, v, a, p, v, a)
    rows = np.broadcast_to(index[:, :, None], forms.shape).ravel()
    cols = np.broadcast_to(index[:, None, :], forms.shape).ravel()
    whole = sp.csr_matrix((forms.ravel(), (rows, cols)), shape=(3 * n_knots, 3 * n_knots))
    states = np.stack([values, velocity, acceleration], axis=1)  # (L, 3, K)
    flat = states.reshape(3 * n_knots, n_cols).copy()
    free = np.isnan(flat)
    patterns, which = np.unique(free.T, axis=0, return_inverse=True)
    for p, pattern in enumerate(patterns):
        cols_p = np.flatnonzero(which.ravel() == p)
        unknown = np.flatnonzero(pattern)
        if unknown.size == 0:
            continue
        known = np.flatnonzero(~pattern)
        rhs = -(whole[unknown][:, known] @ flat[np.ix_(known, cols_p)])
        solution = splu(whole[unknown][:, unknown].tocsc()).solve(np.asarray(rhs))
        flat[np.ix_(unknown, cols_p)] = solution.reshape(unknown.size, cols_p.size)
    return flat.reshape(n_knots, 3, n_cols)


def natural_states(times: np.ndarray, values: np.ndarray, start: tuple[np.ndarray, np.ndarray],
                   end: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Position, velocity and acceleration at every knot of the C4 quintic through the knots, (L, 3, K).

    Parameters
    ----------
    times : ndarray, shape (L,)
        Knot times [s], increasing.
    values : ndarray, shape (L, K)
        Knot positions [units].
    start, end : tuple of ndarray (K,)
        ``(velocity, acceleration)`` at the first and the last knot.

    Notes
    -----
    The interior states minimize the jerk integral (what
    :func:`min_jerk_pieces` gives with none of them given): a block
    tridiagonal system in 2 x 2 blocks, symmetrically scaled to a unit
    diagonal and solved by banded Cholesky, every column a right-hand side.

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0]); x = np.array([[0.0], [1.0], [0.0]])
    >>> rest = (np.zeros(1), np.zeros(1))
    >>> states = natural_states(t, x, rest, rest)
    >>> abs(float(states[1, 1, 0])) < 1e-12, round(float(states[1, 2, 0]), 6)
    (True, -6.666667)
    """
    n_knots, n_cols = values.shape
    states = np.empty((n_knots, 3, n_cols))
    states[:, 0] = values
    states[0, 1], states[0, 2] = start
    states[-1, 1], states[-1, 2] = end
    inner = n_knots - 2
    if inner <= 0:
        return states
    forms = _piece_forms(times[1:] - times[:-1])  # (P, 6, 6) over (p0, v0, a0, p1, v1, a1)
    diag = forms[:-1, 4:, 4:] + forms[1:, 1:3, 1:3]  # (L-2, 2, 2): knot i's own block
    # the right-hand side: minus each piece's coupling of its end states (v0, a0, v1, a1) to its end
    # positions, the right end's rows of piece i-1 and the left end's of piece i meeting at knot i
    coupling = forms[:, _STATE_ROWS, _POSITION_COLUMNS] @ np.stack([values[:-1], values[1:]], axis=1)  # (P, 4, K)
    rhs = -(coupling[:-1, 2:] + coupling[1:, :2])
    rhs[0] -= forms[0, 4:, 1:3] @ states[0, 1:]
    rhs[-1] -= forms[-1, 1:3, 4:] @ states[-1, 1:]
    # symmetrically scaled to a unit diagonal, the system and its refinement step in the scaled unknowns
    scale = 1.0 / np.sqrt(np.diagonal(diag, axis1=1, axis2=2))  # (L-2, 2): (v, a) of each knot
    own = diag * scale[:, :, None] * scale[:, None, :]
    upper = forms[1:-1, 1:3, 4:] * scale[:-1, :, None] * scale[1:, None, :]  # (L-3, 2, 2): knot i with i+1
    size = 2 * inner
    ab = np.zeros((4, size), order="F")  # LAPACK upper band storage, kd = 3: ab[3 + i - j, j] = A[i, j]
    ab[3] = 1.0
    ab[2, 1::2] = own[:, 0, 1]
    ab[1, 2::2] = upper[:, 0, 0]  # (v_i, v_{i+1})
    ab[2, 2::2] = upper[:, 1, 0]  # (a_i, v_{i+1})
    ab[0, 3::2] = upper[:, 0, 1]  # (v_i, a_{i+1})
    ab[1, 3::2] = upper[:, 1, 1]  # (a_i, a_{i+1})
    rhs *= scale[:, :, None]
    x, info = spd_banded_solve(ab, np.array(rhs.reshape(size, n_cols), order="F"))  # a copy: rhs is used again
    if info != 0:
        raise NumericalError(f"the quintic's knot states: the banded system is not positive definite "
                             f"(LAPACK info {info}; knot times too unevenly spaced?)")
    y = x.reshape(inner, 2, n_cols)
    # one step of iterative refinement: the residual is the jump of jerk and snap at the knots, which
    # the plain solve leaves at about 1e-10 of their size where the spacing varies
    residual = rhs - own @ y
    residual[:-1] -= upper @ y[1:]
    residual[1:] -= upper.transpose(0, 2, 1) @ y[:-1]
    correction, _ = _band_solve_factored(ab, np.asfortranarray(residual.reshape(size, n_cols)))
    y += correction.reshape(inner, 2, n_cols)
    y *= scale[:, :, None]
    states[1:-1, 1:] = y
    return states


#: A piece's rows of its end velocities and accelerations (v0, a0, v1, a1), against its end positions.
_STATE_ROWS = np.array([1, 2, 4, 5])[:, None]
_POSITION_COLUMNS = np.array([0, 3])[None, :]


def _band_solve_factored(factor: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, int]:
    """Solve with a banded Cholesky factor :func:`spd_banded_solve` left in ``ab``."""
    x, info = lapack().dpbtrs(factor, rhs, lower=0, overwrite_b=1)
    return x, int(info)


def piece_coefficients(times: np.ndarray, states: np.ndarray) -> np.ndarray:
    """scipy ``PPoly`` coefficients (highest power first) of the quintic pieces, shape (6, L-1, K).

    Parameters
    ----------
    times : ndarray, shape (L,)
    states : ndarray, shape (L, 3, K)
        Position, velocity and acceleration at every knot.
    """
    d = times[1:] - times[:-1]
    ends = np.concatenate([states[:-1], states[1:]], axis=1)  # (P, 6, K)
    ends *= (d[:, None] ** _HERMITE_POWER)[:, :, None]  # the states in units of the unit interval
    # coefficient of tau^(5 - r), tau = t - t_i, highest power first: the basis reversed, then 1/d^(5 - r)
    local = _reversed_basis() @ ends
    local *= (d[:, None] ** -np.arange(5.0, -1.0, -1.0))[:, :, None]
    return np.ascontiguousarray(local.transpose(1, 0, 2))



@cache
def _reversed_basis() -> np.ndarray:
    """``hermite_basis().T`` with its rows reversed: row r gives the coefficient of s^(5 - r)."""
    return np.ascontiguousarray(hermite_basis().T[::-1])
