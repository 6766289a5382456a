"""Serializers of model objects: CSV trajectories, JSON reports (atomic), ROS YAML and PNG plots.

Every file goes through :mod:`minjerk_cli.output.files` (a temporary name,
then a rename) and every folder through :mod:`minjerk_cli.output.folder` (a
staged set published as a unit).  Plotting lives in the package
:mod:`minjerk_cli.output.plots`, which imports matplotlib (Agg backend) only
when a plot is made.
"""

__all__: list[str] = []
