"""Classical RK4 on the network's linear system, and the step it tolerates.

For a linear system one RK4 step is the affine map ``y -> R y + Q f`` with
``R = I + hJ + (hJ)^2/2 + (hJ)^3/6 + (hJ)^4/24`` and ``Q = h (I + hJ/2 +
(hJ)^2/6 + (hJ)^3/24)``; k steps are the k-th power of that map.
:class:`RK4Powers` squares R repeatedly (dense: powers of R have no sparsity
left), so a run of 10^9 steps costs about 30 matrix squarings and still equals
step-by-step RK4.  :class:`RK4Stepper` steps one step at a time with sparse
products, for networks too large to hold R.
"""

from __future__ import annotations

import numpy as np

from minjerk_cli.core.network_system import Network

__all__ = ["RK4Powers", "RK4Stepper", "RK4_REAL_LIMIT", "rk4_stability_limit"]

#: |1 + z + z^2/2 + z^3/6 + z^4/24| = 1 on the negative real axis at z = -RK4_REAL_LIMIT.
RK4_REAL_LIMIT = 2.785293563405282


def rk4_stability_limit(rate: float) -> float:
    """Largest stable RK4 step for a decay rate ``rate`` (eigenvalue -rate)."""
    return RK4_REAL_LIMIT / rate


class RK4Powers:
    """Powers ``R^(2^p)`` of the one-step RK4 matrix, shared by every run of a problem.

    One step is ``y -> R y + Q f``; ``2^p`` steps are ``y -> R^(2^p) y + F_p``
    with ``F_{p+1} = F_p + R^(2^p) F_p`` (kept per forcing by :meth:`advance`).
    """

    def __init__(self, net: Network, step: float):
        hj = step * net.jac.toarray()
        eye = np.eye(net.size)
        hj2 = hj @ hj
        poly = eye + hj / 2.0 + hj2 / 6.0 + (hj2 @ hj) / 24.0  # P(hJ)
        self.powers = [eye + hj @ poly]  # R
        self.one_step = step * poly      # Q

    def bind(self, forcing: np.ndarray) -> _BoundPowers:
        """A propagator for one forcing (size, K); the powers of R are shared."""
        return _BoundPowers(self, forcing)

    def power(self, p: int) -> np.ndarray:
        """``R^(2^p)``, squaring as needed."""
        while len(self.powers) <= p:
            self.powers.append(self.powers[-1] @ self.powers[-1])
        return self.powers[p]


class _BoundPowers:
    def __init__(self, powers: RK4Powers, forcing: np.ndarray):
        self.powers = powers
        self.offsets = [powers.one_step @ forcing]

    def advance(self, y: np.ndarray, steps: int) -> np.ndarray:
        """State after ``steps`` RK4 steps from ``y`` (size, K)."""
        p = 0
        while steps:
            if steps & 1:
                while len(self.offsets) <= p:
                    q = len(self.offsets) - 1
                    self.offsets.append(self.offsets[q] + self.powers.power(q) @ self.offsets[q])
                y = self.powers.power(p) @ y + self.offsets[p]
            steps >>= 1
            p += 1
        return y


class RK4Stepper:
    """Plain sparse RK4, one step at a time (for networks too large to power)."""

    def __init__(self, net: Network, step: float, forcing: np.ndarray | None = None):
        self.net = net
        self.jac = net.jac
        self.step = step
        self.forcing = forcing

    def bind(self, forcing: np.ndarray) -> RK4Stepper:
        """A stepper for one forcing (size, K)."""
        return RK4Stepper(self.net, self.step, forcing)

    def advance(self, y: np.ndarray, steps: int) -> np.ndarray:
        """State after ``steps`` RK4 steps from ``y`` (size, K)."""
        h, jac, f = self.step, self.jac, self.forcing
        for _ in range(steps):
            k1 = jac @ y + f
            k2 = jac @ (y + 0.5 * h * k1) + f
            k3 = jac @ (y + 0.5 * h * k2) + f
            k4 = jac @ (y + h * k3) + f
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return y
