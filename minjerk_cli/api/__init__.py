"""Orchestration: plan a table, choose its knot times, fit its duration, score, compare and sweep.

Each module here calls the layers below (readers, numerics, solvers) in the
order a request needs them and returns model objects; none prints or writes
files.  :func:`plan` and :func:`retime` are the entry points.
"""

from __future__ import annotations

from minjerk_cli.api.planner import DEFAULT_METHOD, plan
from minjerk_cli.api.retiming import retime

__all__ = ["DEFAULT_METHOD", "plan", "retime"]
