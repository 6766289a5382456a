"""What the joint torques along a plan are: peaks, their ratio to the effort limits, the torque-change cost."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EffortInterval", "TorqueScore"]


@dataclass(frozen=True)
class EffortInterval:
    """A stretch of time where one joint's |torque| exceeds its effort limit.

    Attributes
    ----------
    joint : str
    start, end : float
        First and last sample over the limit [s].
    peak, time : float
        The largest |torque| there [N m or N] and when.
    limit : float
        The effort limit [N m or N].
    """

    joint: str
    start: float
    end: float
    peak: float
    time: float
    limit: float


@dataclass(frozen=True, eq=False)
class TorqueScore:
    """The joint torques of a plan (inverse dynamics at every sample), in SI units.

    Attributes
    ----------
    times : ndarray, shape (N+1,)
        [s].
    torques : ndarray, shape (N+1, J)
        [N m for revolute joints, N for prismatic ones], columns in the knot table's order.
    peak, peak_time : ndarray, shape (J,)
        Largest |torque| and when [N m, s].
    effort : ndarray, shape (J,)
        Effort limits (``inf`` where none).
    ratio : ndarray, shape (J,)
        ``peak / effort`` (0 where no limit).
    torque_rate_cost : ndarray, shape (J,) or None
        ``1/2 int (dtau/dt)^2 dt`` per joint [N^2 m^2/s], from the continuous form (None without one).
    violations : tuple of EffortInterval
        Every interval over an effort limit.
    """

    times: np.ndarray
    torques: np.ndarray
    peak: np.ndarray
    peak_time: np.ndarray
    effort: np.ndarray
    ratio: np.ndarray
    torque_rate_cost: np.ndarray | None
    violations: tuple
