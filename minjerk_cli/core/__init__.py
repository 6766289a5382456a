"""Numerical machinery shared by the solvers and the planner.

Solvers import from here and never from each other: the piecewise
factorization of the discrete problem (``piecewise``), the bounded quadratic
and knot bands (``bounded``), equilibration and banded storage (``linalg``),
exact quadrature of continuous forms (``quadrature``), the Platt-Barr network's
system, RK4 propagators and runs (``network_system``, ``network_rk4``,
``network_runs``), the scoring of every trajectory (``metrics``), resampling
(``resample``), the knot-time optimizer (``retime`` with ``retime_spline``,
``retime_limits``, ``retime_optimize``) and its grid snapping (``snap``).
Nothing here prints, formats or knows about reports.
"""

__all__: list[str] = []
