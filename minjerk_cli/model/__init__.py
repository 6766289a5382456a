"""The data model: knot tables, limits, the discrete problem, results, scores and trajectories.

The bottom layer.  Every type here validates itself on construction with the
shared validators of :mod:`minjerk_cli.model.validate`, so a reader, the
Python API and the numerics all hold the same checked data.  Nothing here
reads files, computes a solution or writes output.
"""

__all__: list[str] = []
