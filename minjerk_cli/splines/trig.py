"""The minimum-jerk trigonometric spline (Simon & Isik; reference [33] of Simon 1993).

On each knot interval ``[t_j, t_{j+1}]`` (duration ``d_j``) the trajectory is a
trigonometric polynomial in the scaled time ``tau = tau_end (t - t_j) / d_j``,

    theta(tau) = a_0 + sum_{k=1}^{3} (a_k cos k tau + b_k sin k tau) + a_4 cos 4 tau + b_4 sin 4 tau,

whose value and first three time derivatives at both ends are prescribed.
Those 8 conditions give the coefficients through one fixed *end-condition
matrix* ``E`` (rows: value and tau-derivatives 1..3 at ``tau = 0`` and at
``tau = tau_end``; columns: basis functions), the same for every segment
because tau is scaled per segment (a time derivative of order k is the
tau-derivative times ``(tau_end / d_j)^k``).  So every segment is computed on
its own, with no global interpolation system.

The data at the knots are the knot values (passed exactly), zero velocity,
acceleration and jerk at both ends, and velocity, acceleration and jerk at
every interior knot; both neighbouring segments use the same knot data, so
the spline is C3.  Those interior derivatives, and the segment's free
coefficient (the basis has 9 functions for 8 conditions), are chosen to
minimize ``int theta'''(t)^2 dt``: a linear least-squares problem whose
normal equations are block tridiagonal (3 x 3 blocks, one per interior knot),
solved as one banded Cholesky factorization with every joint a right-hand
side.  The free coefficient only touches its own segment, so it is
eliminated in closed form (a fixed projection of the 8 x 9 solve) before
assembly.

Choice of the basis and of tau_end
----------------------------------
Condition numbers of ``E`` (2-norm; for the 8 x 9 matrix, ratio of extreme
singular values) after Ruiz row/column equilibration, which removes the
arbitrary units of tau, of the coefficients and of the derivative orders
(measured with :func:`end_matrix_condition`; the raw and the
``tau_end^k``-row-scaled figures are in ``docs/trig_spline.md``):

=================  ======  ======  ======  ======  ======  ======  ======  ======  ======
tau_end            0.5     1       pi/4    pi/2    2       2.5     3       pi      2 pi
=================  ======  ======  ======  ======  ======  ======  ======  ======  ======
cos 4 tau          6.0e5   3.6e3   1.2e4   sing.   51      5.9     11      sing.   sing.
sin 4 tau          1.3e6   1.5e4   sing.   96      68      36      3.7     3.2     sing.
cos 4 tau + sin 4  2.4e5   2.1e3   1.0e4   94      18      5.4     3.7     3.4     sing.
=================  ======  ======  ======  ======  ======  ======  ======  ======  ======

Every basis degenerates like ``tau_end^-7`` as ``tau_end -> 0`` (the
harmonics become indistinguishable from polynomials) and is singular at
``2 pi``; ``cos 4 tau`` alone is singular at ``pi/2`` and ``pi``, ``sin 4
tau`` alone at ``pi/4``.  Conditioning alone would pick ``tau_end`` near
``pi``, but the jerk cost of the spline grows with ``tau_end`` (the fixed
harmonics oscillate more per segment): on the PUMA sample it is within 1 %
of its small-``tau_end`` limit at ``tau_end = 1``, +2.5 % at ``pi/2``, +6 %
at 2.5, and 1.2-2.3 times it at ``pi``.

The default is **both fourth harmonics on** ``tau_end = pi/2``: condition
number 94 (1.6e3 unscaled), safely away from every singularity, and within
2.5 % of the lowest cost the basis can reach.  The 9-function space contains
both 8-function ones, so its optimum is never worse than theirs (on the PUMA
sample up to 9 % lower than ``sin 4 tau`` alone on the same interval), and
its continuous costs are within 8.2 % of the paper's Table 2 trig column
(``sin 4 tau`` alone on ``[0, pi/2]``: 18 %).
``docs/trig_spline.md`` has the measurements, including why the paper's
figures look like grid (discrete) costs of an 8-function spline.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

__all__ = ["DEFAULT_FOURTH", "DEFAULT_TAU_END", "FOURTH_HARMONIC", "MAX_CONDITION", "ORDER", "RUIZ_SWEEPS", "TrigSpline", "basis_derivative", "basis_functions", "end_matrix", "end_matrix_condition", "jerk_gram", "segment_maps"]

#: The fourth-harmonic variants: name -> list of (harmonic k, kind) beyond
#: the constant and the first three harmonics.
FOURTH_HARMONIC = {
    "cos4": (("cos", 4),),
    "sin4": (("sin", 4),),
    "cos4+sin4": (("cos", 4), ("sin", 4)),
}
#: Default variant and scaling (see the module docstring for why).
DEFAULT_FOURTH = "cos4+sin4"
DEFAULT_TAU_END = 0.5 * math.pi
#: Above this the end-condition matrix is treated as singular.
MAX_CONDITION = 1e10
#: Highest derivative order the end conditions prescribe.
ORDER = 3
#: Sweeps of Ruiz equilibration of the 8 x B end matrix (converged well before).
RUIZ_SWEEPS = 30


def basis_functions(fourth: str = DEFAULT_FOURTH) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Harmonics, phases and names of a basis.

    Every basis function is ``cos(k tau - phase)``: ``phase = 0`` for a cosine,
    ``pi/2`` for a sine; the constant is ``k = 0``.

    Parameters
    ----------
    fourth : {"cos4", "sin4", "cos4+sin4"}
        Which fourth-harmonic term(s) to include.

    Returns
    -------
    k : ndarray of float, shape (B,)
        Harmonic of each function.
    phase : ndarray of float, shape (B,)
        Phase [rad].
    names : list of str, length B
        ``"1"``, ``"cos 1tau"``, ``"sin 1tau"``, ...
    """
    if fourth not in FOURTH_HARMONIC:
        raise ValueError(f"unknown fourth-harmonic variant {fourth!r}; expected one of {', '.join(FOURTH_HARMONIC)}")
    terms = [("const", 0)] + [(kind, k) for k in (1, 2, 3) for kind in ("cos", "sin")] + list(FOURTH_HARMONIC[fourth])
    k = np.array([float(h) for _, h in terms])
    phase = np.array([0.5 * math.pi if kind == "sin" else 0.0 for kind, _ in terms])
    names = ["1" if kind == "const" else f"{kind} {h}tau" for kind, h in terms]
    return k, phase, names


def basis_derivative(k: np.ndarray, phase: np.ndarray, tau: np.ndarray, nu: int) -> np.ndarray:
    """``d^nu/dtau^nu cos(k tau - phase)``, shape ``tau.shape + k.shape``."""
    tau = np.asarray(tau, dtype=float)[..., None]
    # 0.0**0 == 1 keeps the constant's value and zeroes its derivatives
    return k**nu * np.cos(k * tau - phase + nu * (0.5 * math.pi))


def end_matrix(tau_end: float, fourth: str = DEFAULT_FOURTH) -> np.ndarray:
    """The end-condition matrix ``E``, shape (8, B), unscaled.

    Row ``4 e + n`` is the n-th tau-derivative (n = 0..3) at ``tau = 0``
    (e = 0) or ``tau = tau_end`` (e = 1); column ``b`` is basis function b.
    """
    k, phase, _ = basis_functions(fourth)
    return np.concatenate(
        [np.stack([basis_derivative(k, phase, t, n) for n in range(ORDER + 1)]) for t in (0.0, tau_end)]
    )


def _equilibration(tau_end: float, fourth: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``E`` and the row and column scales that make it best conditioned.

    Ruiz equilibration (rows and columns alternately divided by the square
    root of their largest entry) approximates the diagonal scaling with the
    smallest condition number.  Row scales only change the units of the
    end data and column scales the units of the coefficients, so neither
    changes a result, only the rounding of the inverse; the scaled condition
    number is therefore the basis' intrinsic one, free of the arbitrary
    units of ``tau``.
    """
    e = end_matrix(tau_end, fourth)
    rows = np.ones(e.shape[0])
    cols = np.ones(e.shape[1])
    for _ in range(RUIZ_SWEEPS):
        scaled = np.abs(rows[:, None] * e * cols[None, :])
        rows /= np.sqrt(scaled.max(axis=1))
        scaled = np.abs(rows[:, None] * e * cols[None, :])
        cols /= np.sqrt(scaled.max(axis=0))
    return e, rows, cols


def end_matrix_condition(tau_end: float, fourth: str = DEFAULT_FOURTH, *, scaled: bool = True) -> float:
    """2-norm condition number of the end-condition matrix.

    Parameters
    ----------
    tau_end : float
        End of the scaled segment time [rad].
    fourth : {"cos4", "sin4", "cos4+sin4"}
        Fourth-harmonic variant.
    scaled : bool
        After the equilibration of :func:`_equilibration` (the default, and
        what the spline inverts) or of the raw matrix.

    Returns
    -------
    float
        ``sigma_max / sigma_min`` (for the 8 x 9 matrix of the 9-function
        basis, over its 8 singular values); ``inf`` when singular.
    """
    e, rows, cols = _equilibration(tau_end, fourth)
    if scaled:
        e = rows[:, None] * e * cols[None, :]
    s = np.linalg.svd(e, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


def _integral_cos(m: np.ndarray, gamma: np.ndarray, tau_end: float) -> np.ndarray:
    """``int_0^tau_end cos(m tau + gamma) dtau``, elementwise, exact."""
    safe = np.where(m == 0, 1.0, m)
    return np.where(m == 0, tau_end * np.cos(gamma), (np.sin(m * tau_end + gamma) - np.sin(gamma)) / safe)


def jerk_gram(tau_end: float, fourth: str = DEFAULT_FOURTH) -> np.ndarray:
    """``G[a, b] = int_0^tau_end f_a'''(tau) f_b'''(tau) dtau``, shape (B, B), in closed form."""
    k, phase, _ = basis_functions(fourth)
    # f''' = k^3 cos(k tau + gamma), gamma = 3 pi/2 - phase; products split into sum and difference harmonics
    amp = k**3
    gamma = 1.5 * math.pi - phase
    ka, kb = k[:, None], k[None, :]
    ga, gb = gamma[:, None], gamma[None, :]
    return 0.5 * amp[:, None] * amp[None, :] * (
        _integral_cos(ka - kb, ga - gb, tau_end) + _integral_cos(ka + kb, ga + gb, tau_end)
    )


@lru_cache(maxsize=16)
def segment_maps(tau_end: float, fourth: str = DEFAULT_FOURTH) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """Fixed maps from a segment's end data to its coefficients.

    The end data ``y`` (shape (8,)) are the value and the tau-derivatives
    1..3 at ``tau = 0`` and at ``tau = tau_end``.

    Parameters
    ----------
    tau_end : float
        End of the scaled segment time [rad].
    fourth : {"cos4", "sin4", "cos4+sin4"}
        Fourth-harmonic variant.

    Returns
    -------
    particular : ndarray, shape (B, 8)
        ``c = particular @ y`` satisfies ``E c = y`` (the inverse of ``E``, or
        its minimum-norm solution for the 8 x 9 matrix).
    null : ndarray, shape (B,), or None
        Unit null vector of ``E`` (9-function basis): ``c + alpha null``
        meets the same end conditions for every ``alpha``.
    free_map : ndarray, shape (8,)
        ``alpha = free_map @ y`` minimizes the segment's jerk integral
        (zeros without a null vector).  It does not depend on the segment's
        duration, which only scales the integral.

    The arrays are shared between calls and read-only.
    """
    e, rows, cols = _equilibration(tau_end, fourth)
    scaled = rows[:, None] * e * cols[None, :]
    u, s, vt = np.linalg.svd(scaled)
    if not s[-1] > s[0] / MAX_CONDITION:
        raise ValueError(
            f"tau_end = {tau_end:g} with basis {fourth!r} makes the end-condition matrix singular "
            f"(condition {s[0] / s[-1]:.2g})"
        )
    particular = cols[:, None] * ((vt[:s.size].T / s) @ u.T) * rows[None, :]
    null, free_map = None, np.zeros(e.shape[0])
    if e.shape[1] > e.shape[0]:
        null = cols * vt[-1]
        null /= np.linalg.norm(null)
        # a deterministic sign, so free coefficients are comparable between runs
        null *= np.sign(null[np.argmax(np.abs(null))])
        gram = jerk_gram(tau_end, fourth)
        free_map = -(null @ gram @ particular) / (null @ gram @ null)
        null.setflags(write=False)
    for a in (particular, free_map):
        a.setflags(write=False)
    return particular, null, free_map


class TrigSpline:
    """Minimum-jerk trigonometric spline through knots, at rest at both ends.

    Parameters
    ----------
    times : ndarray, shape (L,)
        Knot times [s], strictly increasing, ``L >= 2``.
    values : ndarray, shape (L, J) or (L,)
        Knot values [units].
    tau_end : float, optional
        End of the scaled time of every segment [rad] (default pi/2).
    fourth : {"cos4", "sin4", "cos4+sin4"}, optional
        Fourth-harmonic term(s) of the basis (default both).

    Attributes
    ----------
    breakpoints : ndarray, shape (L,)
        The knot times [s].
    knot_derivatives : ndarray, shape (L, 3, J)
        Velocity, acceleration and jerk at every knot [units/s, units/s^2,
        units/s^3]; zero at both ends, chosen by the jerk minimisation.
    free_coefficients : ndarray, shape (L-1, J)
        Coefficient of the end matrix's null vector on every segment
        [units] (zeros for the 8-function bases).
    coefficients : ndarray, shape (L-1, B, J)
        Coefficient of basis function b on segment j [units].
    info : dict
        JSON-serialisable description (basis, tau_end, condition number).

    Notes
    -----
    Outside ``[t_0, t_{L-1}]`` the trajectory is the rest extension: the end
    value held, every derivative zero (the robot is at rest there, as in the
    discrete problem).  :meth:`from_knot_data` builds the spline for given
    knot derivatives and free coefficients instead of the optimal ones.
    """

    def __init__(self, times: np.ndarray, values: np.ndarray, *, tau_end: float = DEFAULT_TAU_END,
                 fourth: str = DEFAULT_FOURTH, _knot_data: tuple | None = None):
        times = np.asarray(times, dtype=float)
        values = np.asarray(values, dtype=float)
        self._squeeze = values.ndim == 1
        if self._squeeze:
            values = values[:, None]
        if times.ndim != 1 or times.size < 2 or values.ndim != 2 or values.shape[0] != times.size:
            raise ValueError(f"need L >= 2 knot times (L,) and values (L, J); got {times.shape} and {values.shape}")
        durations = np.diff(times)
        if not (np.all(np.isfinite(times)) and np.all(durations > 0)):
            raise ValueError("knot times must be finite and strictly increasing")
        if not np.all(np.isfinite(values)):
            raise ValueError("knot values must be finite")
        self.breakpoints = times
        self.tau_end = float(tau_end)
        self.fourth = fourth
        self._k, self._phase, names = basis_functions(fourth)
        self._durations = durations
        self._particular, self._null, self._free_map = segment_maps(self.tau_end, fourth)
        if _knot_data is None:
            self.knot_derivatives = self._optimal_derivatives(values)
            data = self._segment_data(values, self.knot_derivatives)
            self.free_coefficients = np.einsum("i,sij->sj", self._free_map, data)
        else:
            self.knot_derivatives, self.free_coefficients = _knot_data
            data = self._segment_data(values, self.knot_derivatives)
        self.coefficients = np.einsum("bi,sij->sbj", self._particular, data)
        if self._null is not None:
            self.coefficients += self._null[None, :, None] * self.free_coefficients[:, None, :]
        self.info = {
            "method": "minimum-jerk trigonometric spline (Simon & Isik), C3, at rest at both ends",
            "tau_end": self.tau_end,
            "basis": names,
            "end_matrix_condition": end_matrix_condition(self.tau_end, fourth),
            "end_matrix_condition_unscaled": end_matrix_condition(self.tau_end, fourth, scaled=False),
            "free_coefficients_per_segment": 0 if self._null is None else 1,
            "segments": int(times.size - 1),
        }

    @classmethod
    def from_knot_data(cls, times: np.ndarray, values: np.ndarray, knot_derivatives: np.ndarray,
                       free_coefficients: np.ndarray | None = None, *, tau_end: float = DEFAULT_TAU_END,
                       fourth: str = DEFAULT_FOURTH) -> TrigSpline:
        """The spline with given knot derivatives, not the jerk-optimal ones.

        Parameters
        ----------
        times : ndarray, shape (L,)
            Knot times [s].
        values : ndarray, shape (L, J)
            Knot values [units].
        knot_derivatives : ndarray, shape (L, 3, J)
            Velocity, acceleration and jerk at every knot [units/s^k]
            (used as given, ends included).
        free_coefficients : ndarray, shape (L-1, J), optional
            Null-vector coefficient per segment [units] (9-function basis
            only); zero when omitted.
        tau_end, fourth
            As for the constructor.

        Returns
        -------
        TrigSpline
        """
        values = np.asarray(values, dtype=float)
        v2 = values[:, None] if values.ndim == 1 else values
        derivs = np.asarray(knot_derivatives, dtype=float).reshape(v2.shape[0], ORDER, v2.shape[1])
        if free_coefficients is None:
            free = np.zeros((v2.shape[0] - 1, v2.shape[1]))
        else:
            free = np.asarray(free_coefficients, dtype=float).reshape(v2.shape[0] - 1, v2.shape[1])
            if segment_maps(float(tau_end), fourth)[1] is None and np.any(free != 0):
                raise ValueError(f"basis {fourth!r} has no free coefficient")
        return cls(times, values, tau_end=tau_end, fourth=fourth, _knot_data=(derivs.copy(), free.copy()))

    # -- construction -------------------------------------------------------
    def _scales(self) -> np.ndarray:
        """``(d_j / tau_end)^n`` for the 8 end data of every segment, shape (L-1, 8)."""
        n = np.tile(np.arange(ORDER + 1), 2)
        return (self._durations[:, None] / self.tau_end) ** n[None, :]

    def _segment_data(self, values: np.ndarray, derivs: np.ndarray) -> np.ndarray:
        """Tau-derivative end data ``y`` of every segment, shape (L-1, 8, J)."""
        knot = np.concatenate([values[:, None, :], derivs], axis=1)  # (L, 4, J): value, v, a, jerk
        phys = np.concatenate([knot[:-1], knot[1:]], axis=1)  # (L-1, 8, J)
        return self._scales()[:, :, None] * phys

    def _optimal_derivatives(self, values: np.ndarray) -> np.ndarray:
        """Interior knot derivatives minimising ``int theta'''^2 dt``, shape (L, 3, J)."""
        from scipy.linalg import solveh_banded

        n_knots, n_joints = values.shape
        out = np.zeros((n_knots, ORDER, n_joints))
        if n_knots == 2:
            return out
        # segment j's jerk integral is (tau_end/d_j)^5 y^T K y, y = D_j z_j
        gram = jerk_gram(self.tau_end, self.fourth)
        best = self._particular if self._null is None else self._particular + np.outer(self._null, self._free_map)
        k_data = best.T @ gram @ best
        k_data = 0.5 * (k_data + k_data.T)
        scale = self._scales()
        hess = (self.tau_end / self._durations)[:, None, None] ** 5 * scale[:, :, None] * k_data * scale[:, None, :]
        # unknowns: (v, a, jerk) of interior knot i at 3 (i - 1) + m; slots 1..3 of a segment
        # belong to its left knot, 5..7 to its right knot
        n_unknown = ORDER * (n_knots - 2)
        seg = np.arange(n_knots - 1)
        slot_knot = np.concatenate([np.repeat(seg[:, None], 4, axis=1), np.repeat(seg[:, None] + 1, 4, axis=1)], axis=1)
        slot_order = np.tile(np.arange(ORDER + 1), 2)[None, :]
        free = (slot_order > 0) & (slot_knot > 0) & (slot_knot < n_knots - 1)  # (L-1, 8)
        index = np.where(free, ORDER * (slot_knot - 1) + slot_order - 1, -1)
        # upper banded storage; block tridiagonal in 3 x 3 blocks -> 5 superdiagonals
        bw = 2 * ORDER - 1
        ab = np.zeros((bw + 1, n_unknown))
        rhs = np.zeros((n_unknown, n_joints))
        pos_slots = (0, ORDER + 1)
        # a constant has no jerk, so an offset only adds rounding to the right-hand side
        rel = values - values[:1]
        p = np.stack([rel[:-1], rel[1:]], axis=1)  # (L-1, 2, J)
        for a in range(2 * (ORDER + 1)):
            ia = index[:, a]
            ok_a = ia >= 0
            for b in range(2 * (ORDER + 1)):
                ib = index[:, b]
                ok = ok_a & (ib >= 0) & (ia <= ib)
                np.add.at(ab, (bw + ia[ok] - ib[ok], ib[ok]), hess[ok, a, b])
            # known knot values move to the right-hand side
            h_ap = hess[ok_a][:, a, pos_slots]  # (S, 2)
            np.add.at(rhs, ia[ok_a], -np.einsum("sq,sqj->sj", h_ap, p[ok_a]))
        # fewer unknowns than the band is wide (three knots): drop the empty diagonals
        bw_used = min(bw, n_unknown - 1)
        ab = ab[bw - bw_used:]
        bw = bw_used
        # Jacobi scaling: v, a and jerk differ by powers of the knot spacing
        d = 1.0 / np.sqrt(ab[bw])
        for off in range(bw + 1):
            ab[bw - off, off:] *= d[:n_unknown - off] * d[off:]
        u = solveh_banded(ab, rhs * d[:, None], lower=False, check_finite=False)
        out[1:-1] = (u * d[:, None]).reshape(n_knots - 2, ORDER, n_joints)
        return out

    def jerk_cost(self) -> np.ndarray:
        """``1/2 int theta'''(t)^2 dt`` over ``[t_0, t_{L-1}]`` in closed form, per joint [units^2/s^5].

        Uses the exact Gram matrix of the basis functions' third derivatives
        (no quadrature), so it checks quadrature-based costs independently.
        """
        gram = jerk_gram(self.tau_end, self.fourth)
        per_segment = np.einsum("sbj,bc,scj->sj", self.coefficients, gram, self.coefficients)
        out = 0.5 * np.einsum("s,sj->j", (self.tau_end / self._durations) ** 5, per_segment)
        return out[0] if self._squeeze else out

    # -- evaluation ---------------------------------------------------------
    def segment(self, index: np.ndarray, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """Evaluate given segments' formulas at times ``t``, without choosing the segment.

        Lets callers take one-sided limits at a knot exactly: segment
        ``j - 1`` and segment ``j`` evaluated at ``t_j``.

        Parameters
        ----------
        index : ndarray of int, shape (n,) or scalar
            Segment of each time, ``0 <= index < L-1``.
        t : ndarray, shape (n,)
            Times [s]; any value (the formula is extended beyond the segment).
        nu : int
            Derivative order, ``>= 0``.

        Returns
        -------
        ndarray, shape (n, J)
            The nu-th time derivative [units/s^nu] (J = 1 for 1-D values).
        """
        if nu < 0:
            raise ValueError(f"derivative order must be >= 0, got {nu}")
        t = np.atleast_1d(np.asarray(t, dtype=float))
        index = np.broadcast_to(np.asarray(index, dtype=np.int64), t.shape)
        rate = self.tau_end / self._durations[index]
        tau = rate * (t - self.breakpoints[index])
        basis = basis_derivative(self._k, self._phase, tau, nu)  # (n, B)
        coef = self.coefficients
        out = np.zeros(t.shape + coef.shape[2:])
        # one pass per basis function keeps memory at a few (n, J) arrays
        for b in range(coef.shape[1]):
            out += basis[:, b, None] * coef[index, b, :]
        out *= (rate**nu)[:, None]
        return out

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        """The ``nu``-th time derivative at times ``t`` [s].

        Parameters
        ----------
        t : ndarray, shape (n,)
            Times [s]; outside ``[t_0, t_{L-1}]`` the rest extension is returned.
        nu : int
            Derivative order, ``>= 0``.

        Returns
        -------
        ndarray, shape (n, J), or (n,) for 1-D values
            [units/s^nu].
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        edges = self.breakpoints
        index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, edges.size - 2)
        out = self.segment(index, t, nu)
        before, after = t < edges[0], t > edges[-1]
        if before.any() or after.any():
            first, last = self.segment(np.array([0, edges.size - 2]), edges[[0, -1]], nu)
            out[before] = first if nu == 0 else 0.0
            out[after] = last if nu == 0 else 0.0
        return out[:, 0] if self._squeeze else out
