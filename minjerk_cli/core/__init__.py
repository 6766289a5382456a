"""Numerical machinery shared by the solvers.

Solvers import from here and never from each other: the piecewise
factorization of the discrete problem (:mod:`.piecewise`), the bounded
quadratic and knot bands (:mod:`.bounded`), equilibration and banded storage
(:mod:`.linalg`) and exact quadrature of continuous forms
(:mod:`.quadrature`).  Nothing here prints, formats or knows about reports.
"""

__all__: list[str] = []
