"""Every place a peak can sit on the retimed spline, as one flat list, with exact gradients.

For the optimizer of :mod:`minjerk_cli.core.retime_sqp`: the candidates of
:func:`minjerk_cli.core.retime_limits._candidate_ratios` (every knot, and
the roots of the next derivative inside every piece) of the limited joints,
each with its piece, joint, order and place, so that the ratio
``r = (|theta^(p)| / limit_p)^(1/p)`` of any subset can be differentiated
in the durations exactly: through the Hermite form of
:mod:`minjerk_cli.core.retime_hermite`, forward for a few rows
(:meth:`Candidates.jacobian`) or backward for a weighted sum of all of them
(:meth:`Candidates.pull_back`).

At an interior root the derivative's own slope is zero, so the place may be
held fixed while the durations move: the gradient is exact there.  A slot
without a root, or clipped to a piece end, is held at its place; it is never
the peak, and one clipped to an end repeats the knot there (``repeat``).

Pure numerics: no file I/O, no printing.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.retime_hermite import _HERMITE, HermiteSpline
from minjerk_cli.core.retime_limits import _critical_points, _horner

# the private names are the interface of this module to the other retime modules
__all__ = ["Candidates", "ExactLimits"]

_ORDERS = (1, 2, 3)
# A slot this close to a piece end is the knot candidate there.
_END = 1e-12


#: ``q! / (q - p)!`` and ``q - p`` for orders p = 0..5 and powers q = 0..5 (0 and 0 below p).
_FALLING = np.array([[float(np.prod(np.arange(q - p + 1, q + 1))) if q >= p else 0.0 for q in range(6)]
                     for p in range(6)])
_EXPONENT = np.array([[max(q - p, 0) for q in range(6)] for p in range(6)])
#: Newton steps that follow a root of the next derivative to a nearby spline.
_FOLLOW_STEPS = 2


def _basis(order: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``q! / (q - p)! s^(q - p)`` for q = 0..5 (0 below p): the order-p derivative of ``s^q``, shape (C, 6)."""
    return _FALLING[order] * s[:, None] ** _EXPONENT[order]


class Candidates:
    """The limited peak candidates of one spline.

    Parameters
    ----------
    spline : HermiteSpline
    inv_limit : ndarray, shape (3, J)
        1/limit per order and joint, 0 where there is none.

    Attributes
    ----------
    ratio : ndarray, shape (C,)
        ``(|theta^(p)| inv_limit)^(1/p)`` at each candidate.
    piece, joint, order : ndarray of int, shape (C,)
    place : ndarray, shape (C,)
        ``s = tau / d`` in the piece.
    slot : ndarray of int, shape (C,)
        Which root of the piece (-1: the knot).
    repeat : ndarray of bool, shape (C,)
        A slot at a piece end (the knot candidate there has the same value),
        or a rest end.
    rest : ndarray of bool, shape (C,)
        The velocity or acceleration at a rest end (zero by construction).
    """

    def __init__(self, spline: HermiteSpline, inv_limit: np.ndarray):
        self.spline = spline
        pieces, d = spline.pieces, spline.h
        n, joints = pieces.shape[0], pieces.shape[1]
        polys, slots = _critical_points(pieces, d)
        # knots: the start of every piece and the end of the last, then the slots
        knot_piece = np.concatenate([np.arange(n), [n - 1]])
        knot_place = np.concatenate([np.zeros(n), [1.0]])
        parts = []
        for p, poly, slot in zip(_ORDERS, polys, slots, strict=True):
            limited = np.flatnonzero(inv_limit[p - 1] > 0.0)
            if limited.size == 0:
                continue
            count = slot.shape[-1]
            inv_d = d[:, None] ** -float(p)
            at_knots = (np.concatenate([poly[:, :, 0], _horner(poly[-1:], np.ones((1, 1)))])
                        * np.concatenate([inv_d, inv_d[-1:]]))
            inside = _horner(poly[:, :, None, :], slot) * inv_d[:, :, None]  # (n, J, S)
            value = np.concatenate([at_knots, np.moveaxis(inside, -1, 0).reshape(count * n, joints)])
            piece = np.concatenate([knot_piece, np.tile(np.arange(n), count)])
            place = np.concatenate([np.broadcast_to(knot_place[:, None], (n + 1, joints)),
                                    np.moveaxis(slot, -1, 0).reshape(count * n, joints)])
            repeat = np.zeros(place.shape, dtype=bool)
            repeat[n + 1:] = (place[n + 1:] <= _END) | (place[n + 1:] >= 1.0 - _END)
            rest = np.zeros(place.shape, dtype=bool)
            if p < 3:
                rest[[0, n]] = True  # zero, up to rounding at the end
            repeat |= rest
            rows = value.shape[0]
            slot_of = np.concatenate([np.full(n + 1, -1), np.repeat(np.arange(count), n)])
            parts.append((np.full(rows * limited.size, p), np.repeat(piece, limited.size),
                          np.tile(limited, rows), place[:, limited].ravel(), repeat[:, limited].ravel(),
                          value[:, limited].ravel(), np.repeat(slot_of, limited.size), rest[:, limited].ravel()))
        self.order, self.piece, self.joint, self.place, self.repeat, self.value, self.slot, self.rest = (
            np.concatenate([part[i] for part in parts]) for i in range(8))
        scale = inv_limit[self.order - 1, self.joint]
        self.ratio = (np.abs(self.value) * scale) ** (1.0 / self.order)

    @classmethod
    def following(cls, spline: HermiteSpline, inv_limit: np.ndarray, template: Candidates,
                  index: np.ndarray) -> Candidates:
        """The candidates ``template[index]`` on a nearby spline of the same knots, their roots followed.

        Only these candidates are evaluated, each root moved by Newton's
        method from its place on the template's spline: what a difference of
        gradients along them needs, at a fraction of a full evaluation.
        """
        out = cls.__new__(cls)
        out.spline = spline
        out.order, out.piece, out.joint, out.slot = (a[index] for a in (template.order, template.piece,
                                                                         template.joint, template.slot))
        out.repeat, out.rest = template.repeat[index], template.rest[index]
        out.place = template.place[index].copy()
        h = spline.h[out.piece]
        scaled = spline.pieces[out.piece, out.joint] * h[:, None] ** np.arange(6)
        # a root of the next derivative moves little with the spline: Newton from where it was
        root = np.flatnonzero((out.slot >= 0) & ~out.repeat)
        if root.size:
            place, order, coef = out.place[root], out.order[root], scaled[root]
            for _ in range(_FOLLOW_STEPS):
                slope = np.einsum("cq,cq->c", coef, _basis(order + 1, place))
                curve = np.einsum("cq,cq->c", coef, _basis(order + 2, place))
                with np.errstate(divide="ignore", invalid="ignore"):
                    moved = place - slope / curve
                place = np.where(np.isfinite(moved) & (np.abs(moved - place) < 1e-3), np.clip(moved, 0.0, 1.0), place)
            out.place[root] = place
        out.value = np.einsum("cq,cq->c", scaled, _basis(out.order, out.place)) / h**out.order
        out.ratio = (np.abs(out.value) * inv_limit[out.order - 1, out.joint]) ** (1.0 / out.order)
        return out

    def _local_partials(self, index: np.ndarray):
        """d theta^(p) / d (v_k, a_k, v_{k+1}, a_{k+1}) and / d h_k (states held), each (len(index),)."""
        k, j, p = self.piece[index], self.joint[index], self.order[index]
        h = self.spline.h[k]
        weights = _basis(p, self.place[index]) @ _HERMITE  # d theta^(p) h^p / d (delta, V0, A0, V1, A1)
        inv = h ** (-p.astype(float))
        v, a = self.spline.velocity, self.spline.acceleration
        dv0, da0 = weights[:, 1] * h * inv, weights[:, 2] * h * h * inv
        dv1, da1 = weights[:, 3] * h * inv, weights[:, 4] * h * h * inv
        dh = (-p * self.value[index] / h
              + inv * (weights[:, 1] * v[k, j] + 2.0 * weights[:, 2] * a[k, j] * h
                       + weights[:, 3] * v[k + 1, j] + 2.0 * weights[:, 4] * a[k + 1, j] * h))
        return dv0, da0, dv1, da1, dh

    def _ratio_slope(self, index: np.ndarray) -> np.ndarray:
        """d r / d theta^(p) = r / (p theta^(p)), 0 where the value is 0."""
        y = self.value[index]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = self.ratio[index] / (self.order[index] * y)
        return np.where(y != 0.0, out, 0.0)

    def jacobian(self, index: np.ndarray, sensitivity, directions: np.ndarray | None = None) -> np.ndarray:
        """Derivatives of ``r[index]`` along duration changes, shape (len(index), q).

        ``sensitivity`` is :meth:`HermiteSpline.state_sensitivity` of the same
        spline along ``directions`` (n, q); None is every duration alone
        (q = n: the Jacobian in the durations).
        """
        dv, da = sensitivity
        k, j = self.piece[index], self.joint[index]
        dv0, da0, dv1, da1, dh = self._local_partials(index)
        rows = (dv0[:, None] * dv[k, j] + da0[:, None] * da[k, j]
                + dv1[:, None] * dv[k + 1, j] + da1[:, None] * da[k + 1, j])
        if directions is None:
            rows[np.arange(index.size), k] += dh
        else:
            rows += dh[:, None] * directions[k]
        return rows * self._ratio_slope(index)[:, None]

    def pull_back(self, index: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """The gradient in the durations of ``sum weight * r[index]``, shape (n,)."""
        slope = weight * self._ratio_slope(index)
        k, j = self.piece[index], self.joint[index]
        dv0, da0, dv1, da1, dh = self._local_partials(index)
        n = self.spline.n
        gv = np.zeros((n + 1, self.spline.values.shape[1]))
        ga = np.zeros_like(gv)
        gh = np.zeros(n)
        np.add.at(gv, (k, j), slope * dv0)
        np.add.at(gv, (k + 1, j), slope * dv1)
        np.add.at(ga, (k, j), slope * da0)
        np.add.at(ga, (k + 1, j), slope * da1)
        np.add.at(gh, k, slope * dh)
        return self.spline.pull_back(gv, ga, gh)


class ExactLimits:
    """Limit constraints ``1 - r >= 0`` in log-durations for SLSQP, with exact Jacobians.

    One constraint per candidate of a limited joint but the rest ends: all of
    them rather than a working set, and the same number whatever the
    durations, as SLSQP needs.  Value and Jacobian come from one spline
    build each (cached by ``x``), the Jacobian from
    :meth:`HermiteSpline.state_sensitivity`.
    """

    def __init__(self, values: np.ndarray, inv_limit: np.ndarray):
        self.values, self.inv_limit = values, inv_limit
        self._key = None

    def _at(self, x: np.ndarray):
        key = x.tobytes()
        if key != self._key:
            spline = HermiteSpline(np.exp(x), self.values)
            candidates = Candidates(spline, self.inv_limit)
            self._key, self._point, self._jac = key, (spline, candidates, np.flatnonzero(~candidates.rest)), None
        return self._point

    def value(self, x: np.ndarray) -> np.ndarray:
        # not -log r, although that is linear along the uniform scaling: a small ratio (a
        # velocity crossing zero) gets a huge, erratic gradient, and SLSQP then fails
        _, candidates, index = self._at(x)
        return 1.0 - candidates.ratio[index]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        spline, candidates, index = self._at(x)
        if self._jac is None:
            self._jac = -candidates.jacobian(index, spline.state_sensitivity()) * spline.h[None, :]
        return self._jac
