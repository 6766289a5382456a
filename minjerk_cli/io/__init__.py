"""Readers: input files in, model objects out.

Knot files (YAML, CSV, ROS ``JointTrajectory``), robot descriptions (URDF,
MoveIt ``joint_limits.yaml``), configurations, trajectory CSVs, and the unit
factors between a table's units and SI.  Every reader opens its file through
:mod:`minjerk_cli.io.files` and its YAML through the bounded loader of
:mod:`minjerk_cli.io.yaml`; none imports the planner.
"""

__all__: list[str] = []
