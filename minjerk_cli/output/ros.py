"""A trajectory as the YAML of a ROS ``trajectory_msgs/JointTrajectory`` message.

The field layout of the message (``joint_names``, then ``points`` with
``positions``, ``velocities``, ``accelerations``, ``effort`` and
``time_from_start: {sec, nanosec}``), written without depending on ROS, so
``ros2 topic pub`` or a launch file can load it.  ROS positions are SI
(radians for revolute joints, metres for prismatic ones): the caller passes
the factor from the table's units (:func:`minjerk_cli.io.units.si_scale`), and
positions, velocities and accelerations are all multiplied by it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from minjerk_cli.output.files import atomic_open

__all__ = ["DIGITS", "time_from_start", "write_ros", "write_ros_stream"]

#: Digits kept in the YAML (round-trips a float64).
DIGITS = 17


def _seq(row: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.{DIGITS}g}" for v in row) + "]"


def _quoted(text: str) -> str:
    """A YAML single-quoted scalar (a quote inside is doubled)."""
    return "'" + str(text).replace("'", "''") + "'"


def time_from_start(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split times [s] into whole seconds and nanoseconds (builtin_interfaces/Duration)."""
    ns = np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return ns // 1_000_000_000, ns % 1_000_000_000


def write_ros_stream(fh, times: np.ndarray, samples: np.ndarray, derivatives: dict[str, np.ndarray],
                     joints: tuple[str, ...], frame_id: str = "", scale: float = 1.0) -> None:
    """Write the JointTrajectory YAML to an open text stream.

    Parameters
    ----------
    times : ndarray, shape (K,)
        [s] from the start.
    samples : ndarray, shape (K, J)
        Positions [units].
    derivatives : dict with ``velocity`` and ``acceleration`` arrays (K, J)
    joints : tuple of str
    scale : float
        Factor from the table's units to SI.
    """
    sec, nsec = time_from_start(times)
    fh.write("# trajectory_msgs/JointTrajectory, written by minjerk\n")
    fh.write(f"header:\n  stamp: {{sec: 0, nanosec: 0}}\n  frame_id: {_quoted(frame_id)}\n")
    fh.write("joint_names: [" + ", ".join(_quoted(j) for j in joints) + "]\n")
    fh.write("points:\n")
    pos, vel, acc = samples, derivatives["velocity"], derivatives["acceleration"]
    if scale != 1.0:
        pos, vel, acc = pos * scale, vel * scale, acc * scale
    for k in range(times.size):
        fh.write(f"  - positions: {_seq(pos[k])}\n"
                 f"    velocities: {_seq(vel[k])}\n"
                 f"    accelerations: {_seq(acc[k])}\n"
                 f"    effort: []\n"
                 f"    time_from_start: {{sec: {int(sec[k])}, nanosec: {int(nsec[k])}}}\n")


def write_ros(path: str | Path, times: np.ndarray, samples: np.ndarray, derivatives: dict[str, np.ndarray],
              joints: tuple[str, ...], frame_id: str = "", scale: float = 1.0) -> None:
    """Write the JointTrajectory YAML atomically to ``path`` (see :func:`write_ros_stream`)."""
    with atomic_open(path) as fh:
        write_ros_stream(fh, times, samples, derivatives, joints, frame_id, scale)
