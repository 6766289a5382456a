"""The retimed quintic spline in Hermite form, and how it moves with the knot durations.

The C4 quintic through the knots, at rest at both ends (the spline of
:mod:`minjerk_cli.core.retime_spline`), written by its velocity ``v`` and
acceleration ``a`` at every knot: on a piece of duration ``h`` the quintic
with end states ``(y0, v0, a0)`` and ``(y1, v1, a1)`` is fixed, and the
states minimize the summed jerk cost (half the integral of the squared
jerk), a convex quadratic in them whose stationarity is the continuity of
snap and jerk at every interior knot.  Its Hessian is banded (three
off-diagonals), positive definite and the same for every joint: one
Cholesky factorization.

Because each piece's cost holds only its own duration, the change of the
whole spline with any duration is one more solve with that factor:
:meth:`HermiteSpline.state_sensitivity` for every duration at once
(forward), :meth:`HermiteSpline.pull_back` for a weighted sum of
quantities (adjoint).  The optimizer of :mod:`minjerk_cli.core.retime_sqp`
gets its exact constraint gradients from here at the cost of a spline
build, where differencing took one build per knot.

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.linalg import lapack
from minjerk_cli.errors import NumericalError

# the private names are the interface of this module to the other retime modules
__all__ = ["HermiteSpline", "_HERMITE"]

#: Scaled Taylor coefficients ``b_q = c_q h^q`` (q = 0..5) of a piece from ``(delta, V0, A0, V1, A1)``
#: with ``delta = y1 - y0``, ``V = v h``, ``A = a h^2`` (``b_0`` is ``y0``, outside this map): the
#: quintic Hermite basis.
_HERMITE = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.5, 0.0, 0.0],
    [10.0, -6.0, -1.5, -4.0, 0.5],
    [-15.0, 8.0, 1.5, 7.0, -1.0],
    [6.0, -3.0, -0.5, -3.0, 0.5],
])
#: ``int_0^1 f f^T ds`` for the jerk basis ``f = (6, 24 s, 60 s^2)`` of ``(b_3, b_4, b_5)``.
_JERK_GRAM = np.array([[36.0, 72.0, 120.0], [72.0, 192.0, 360.0], [120.0, 360.0, 720.0]])
#: A piece's jerk integral is ``h^-5 w^T P w`` in ``w = (delta, V0, A0, V1, A1)``.
_PIECE = _HERMITE[3:].T @ _JERK_GRAM @ _HERMITE[3:]
#: Powers of h in ``w = S(h) u``, ``u = (delta, v0, a0, v1, a1)``.
_POWER = np.array([0, 1, 2, 1, 2])
# Half-bandwidth of the state system in the unknowns (v_1, a_1, v_2, a_2, ...).
_KD = 3


def _piece_hessian(h: np.ndarray, derivative: bool = False) -> np.ndarray:
    """``P_ij h^(e_i + e_j - 5)`` (or its h-derivative), shape (n, 5, 5): a piece's jerk integral in ``u``."""
    expo = _POWER[:, None] + _POWER[None, :] - 5
    hh = h[:, None, None]
    if derivative:
        return _PIECE * expo * hh ** (expo - 1)
    return _PIECE * hh**expo


class HermiteSpline:
    """The C4 quintic at rest at both ends through ``values`` with piece durations ``durations``.

    Parameters
    ----------
    durations : ndarray, shape (n,)
        Piece durations [s], all > 0.
    values : ndarray, shape (n + 1, J)
        Knot values.

    Attributes
    ----------
    velocity, acceleration : ndarray, shape (n + 1, J)
        At every knot (zero at both ends).
    pieces : ndarray, shape (n, J, 6)
        Taylor coefficients of every piece in its local time (as
        :func:`minjerk_cli.core.retime_spline._pieces`).
    """

    def __init__(self, durations: np.ndarray, values: np.ndarray):
        self.h = np.asarray(durations, dtype=float)
        self.values = np.asarray(values, dtype=float)
        n = self.h.size
        self.n = n
        joints = self.values.shape[1]
        self.velocity = np.zeros((n + 1, joints))
        self.acceleration = np.zeros((n + 1, joints))
        self._delta = self.values[1:] - self.values[:-1]
        if n > 1:
            # the states scaled by the mean neighbouring duration (V = v m, A = a m^2) are of
            # one magnitude whatever the durations
            mean = 0.5 * (self.h[:-1] + self.h[1:])
            self._scale = np.stack([1.0 / mean, 1.0 / mean**2], axis=1).ravel()
            self._factor()
            state = self._solve(-self._state_gradient(_piece_hessian(self.h), self._pieces_u(zero_states=True)))
            self.velocity[1:-1] = state[:, 0]
            self.acceleration[1:-1] = state[:, 1]
        self.pieces = self._taylor()

    # -- the state system ------------------------------------------------------
    def _factor(self) -> None:
        """Cholesky of the scaled Hessian of the summed cost in the interior states (LAPACK ``dpbtrf``)."""
        n = self.n
        block = _piece_hessian(self.h)[:, 1:, 1:]  # (n, 4, 4) over (v0, a0, v1, a1) of each piece
        size = 2 * (n - 1)
        # upper band storage ab[KD + i - j, j] = Q[i, j], padded by knot 0's two states in front
        # and knot n's behind, which are held at rest and cut away
        ab = np.zeros((_KD + 1, size + 4))
        first = 2 * np.arange(n)
        for a in range(4):
            for b in range(a, 4):
                ab[_KD + a - b, first + b] += block[:, a, b]
        ab = ab[:, 2:-2]
        for k in range(_KD + 1):
            ab[_KD - k, k:] *= self._scale[:size - k] * self._scale[k:]
        self._chol, info = lapack().dpbtrf(np.asfortranarray(ab), lower=0, overwrite_ab=1)
        if info != 0:
            raise NumericalError(f"retime: the spline's state system is not positive definite (LAPACK dpbtrf "
                                 f"info={info}); two knot times coincide")

    def _solve(self, rhs: np.ndarray) -> np.ndarray:
        """``Q^-1 rhs`` for per-knot rows ``rhs`` of shape (n - 1, 2, ...), in the unscaled states."""
        shape = rhs.shape
        flat = rhs.reshape(2 * (self.n - 1), -1) * self._scale[:, None]
        x, info = lapack().dpbtrs(self._chol, np.asfortranarray(flat), lower=0, overwrite_b=1)
        if info != 0:
            raise NumericalError(f"retime: the spline's back-substitution failed (LAPACK dpbtrs info={info})")
        return (x * self._scale[:, None]).reshape(shape)

    def _pieces_u(self, zero_states: bool = False) -> np.ndarray:
        """``u = (delta, v0, a0, v1, a1)`` of every piece, shape (n, 5, J)."""
        v, a = self.velocity, self.acceleration
        u = np.zeros((self.n, 5, self.values.shape[1]))
        u[:, 0] = self._delta
        if not zero_states:
            u[:, 1], u[:, 2], u[:, 3], u[:, 4] = v[:-1], a[:-1], v[1:], a[1:]
        return u

    def _state_gradient(self, hess: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``sum over pieces of hess[states, :] @ u``, gathered per interior knot: (n - 1, 2, J)."""
        per_piece = np.einsum("kij,kjq->kiq", hess[:, 1:, :], u)  # (n, 4, J): v0, a0, v1, a1
        return per_piece[1:, :2] + per_piece[:-1, 2:]

    def _taylor(self) -> np.ndarray:
        y, v, a, h = self.values, self.velocity, self.acceleration, self.h[:, None]
        w = np.stack([y[1:] - y[:-1], v[:-1] * h, a[:-1] * h * h, v[1:] * h, a[1:] * h * h], axis=-1)
        out = np.empty((self.n, y.shape[1], 6))
        out[..., 0] = y[:-1]
        out[..., 1:] = (w @ _HERMITE[1:].T) / h[..., None] ** np.arange(1, 6)
        return out

    # -- derivatives with respect to the durations ------------------------------
    def _duration_partials(self) -> np.ndarray:
        """d(cost gradient in piece k's states v0, a0, v1, a1) / d h_k at fixed states: (n, 4, J)."""
        return np.einsum("kij,kjq->kiq", _piece_hessian(self.h, derivative=True)[:, 1:, :], self._pieces_u())

    def state_sensitivity(self, directions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """How every knot's velocity and acceleration move with the durations.

        ``directions`` (n, q) are changes of the durations (None: every
        duration alone, q = n).  Returns ``dv``, ``da`` of shape (n + 1, J, q):
        the derivatives along each direction.
        """
        n, joints = self.n, self.values.shape[1]
        count = n if directions is None else directions.shape[1]
        dv = np.zeros((n + 1, joints, count))
        da = np.zeros((n + 1, joints, count))
        if n < 2:
            return dv, da
        partial = self._duration_partials()
        # duration m moves the gradient at knot m (piece m's start) and at knot m + 1 (its end)
        if directions is None:
            rhs = np.zeros((n - 1, 2, joints, n))
            m = np.arange(n - 1)
            rhs[m, :, :, m + 1] = -partial[m + 1, :2]
            rhs[m, :, :, m] = -partial[m, 2:]
        else:
            rhs = -(np.einsum("ksj,kq->ksjq", partial[1:, :2], directions[1:])
                    + np.einsum("ksj,kq->ksjq", partial[:-1, 2:], directions[:-1]))
        state = self._solve(rhs)
        dv[1:-1], da[1:-1] = state[:, 0], state[:, 1]
        return dv, da

    def pull_back(self, gv: np.ndarray, ga: np.ndarray, gh: np.ndarray) -> np.ndarray:
        """The gradient in the durations of a quantity with these partials at fixed knot states.

        ``gv``, ``ga`` (n + 1, J): partials in every knot's velocity and
        acceleration; ``gh`` (n,): in the durations with the states held.
        Returns shape (n,): the total derivative once the states follow the
        durations (one more solve with the same factor: the system is symmetric).
        """
        grad = np.array(gh, dtype=float)
        if self.n < 2:
            return grad
        w = self._solve(np.stack([gv[1:-1], ga[1:-1]], axis=1))  # the adjoint states (n - 1, 2, J)
        partial = self._duration_partials()
        grad[1:] -= np.einsum("ksj,ksj->k", w, partial[1:, :2])
        grad[:-1] -= np.einsum("ksj,ksj->k", w, partial[:-1, 2:])
        return grad
