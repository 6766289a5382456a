"""Shared, library-independent references for the tests.

Everything here is built from the *definition* of the discrete problem of
Simon (1993), Eq. (20), never from the library's matrices:

* samples ``theta_0..theta_N`` on the ``h`` grid, knots at sample indices
  ``n_1 = 0 < n_2 < ... < n_L = N``;
* the stencil ``S_i = -theta(i-2) + 2 theta(i-1) - 2 theta(i+1) + theta(i+2)``
  for ``i = 1..N-1`` with the rest extension ``theta(-1) = theta(0)``,
  ``theta(N+1) = theta(N)``;
* fixed samples ``0, 1, 2 = phi_1``, ``N-2, N-1, N = phi_L`` and each interior
  knot sample = its value; minimize ``sum S_i^2`` over the others.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_KNOTS = ROOT / "sample_knots"
PUMA = SAMPLE_KNOTS / "puma560.yaml"

#: (offset, weight) of the stencil S_i, straight from the definition above.
STENCIL = ((-2, -1), (-1, 2), (1, -2), (2, 1))


# ---------------------------------------------------------------------------
# tables


def make_table(knot_index, values, h: float = 0.1, source: str = "test.yaml"):
    """A Knots table with knots at the given sample indices (values (L,) or (L, J))."""
    from minjerk_cli.model.knots import Knots

    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    return Knots(
        name="t", units="deg", joints=tuple(f"q{j + 1}" for j in range(values.shape[1])), values=values,
        times=np.asarray(knot_index, dtype=np.int64) * h, sample_period=h, source=source,
    )


def make_problem(knot_index, values, h: float = 0.1):
    """The library's Problem for a table built by :func:`make_table`."""
    from minjerk_cli.model.problem import Problem

    return Problem.from_knots(make_table(knot_index, values, h))


# ---------------------------------------------------------------------------
# the discrete problem, from its definition


def ref_stencil(theta: np.ndarray) -> np.ndarray:
    """S_1..S_{N-1} by explicit index arithmetic with the rest extension."""
    theta = np.asarray(theta, dtype=float)
    n = theta.shape[0] - 1
    out = np.zeros((n - 1,) + theta.shape[1:])
    for i in range(1, n):
        for off, w in STENCIL:
            k = min(max(i + off, 0), n)  # theta(-1) = theta(0), theta(N+1) = theta(N)
            out[i - 1] += w * theta[k]
    return out


def ref_stencil_matrix(n: int) -> np.ndarray:
    """Dense (N-1) x (N+1) matrix of S_1..S_{N-1} over theta_0..theta_N."""
    d = np.zeros((n - 1, n + 1))
    for i in range(1, n):
        for off, w in STENCIL:
            d[i - 1, min(max(i + off, 0), n)] += w
    return d


def ref_fixed(knot_index, values):
    """Fixed sample indices (ascending, unique) and their values, shape (F,), (F, J)."""
    knot_index = [int(k) for k in knot_index]
    values = np.asarray(values, dtype=float)
    n = knot_index[-1]
    first, last = values[0], values[-1]
    pairs = [(0, first), (1, first), (2, first)]
    pairs += [(k, values[j]) for j, k in enumerate(knot_index) if 0 < j < len(knot_index) - 1]
    pairs += [(n - 2, last), (n - 1, last), (n, last)]
    index = np.array([p[0] for p in pairs])
    assert np.all(np.diff(index) > 0), "test tables must keep the fixed samples distinct"
    return index, np.array([p[1] for p in pairs])


def ref_kkt(knot_index, values) -> np.ndarray:
    """Dense KKT solve of min sum S_i^2 s.t. the fixed samples; returns (N+1, J).

    The stationarity rows are ``2 D^T D theta + C^T lam = 0`` over all N+1
    samples, the constraint rows ``C theta = v``.  One step of iterative
    refinement with the residual in extended precision keeps the answer
    accurate on the ill-conditioned grids (condition ~ M^6).
    """
    n = int(knot_index[-1])
    index, fixed = ref_fixed(knot_index, values)
    d = ref_stencil_matrix(n)
    c = np.zeros((index.size, n + 1))
    c[np.arange(index.size), index] = 1.0
    size = n + 1 + index.size
    kkt = np.zeros((size, size))
    kkt[: n + 1, : n + 1] = 2.0 * d.T @ d  # integer entries: exact
    kkt[: n + 1, n + 1:] = c.T
    kkt[n + 1:, : n + 1] = c
    rhs = np.zeros((size, fixed.shape[1]))
    rhs[n + 1:] = fixed
    x = np.linalg.solve(kkt, rhs)
    kkt_long = kkt.astype(np.longdouble)
    for _ in range(3):
        residual = (rhs.astype(np.longdouble) - kkt_long @ x.astype(np.longdouble)).astype(float)
        x = x + np.linalg.solve(kkt, residual)
    return x[: n + 1]


def ref_cost(theta: np.ndarray, h: float) -> np.ndarray:
    """1/2 sum_{i=1}^{N-1} (S_i / (2 h^3))^2 h, by a plain loop over i."""
    theta = np.asarray(theta, dtype=float)
    n = theta.shape[0] - 1
    total = np.zeros(theta.shape[1:])
    for i in range(1, n):
        s = 0.0
        for off, w in STENCIL:
            s = s + w * theta[min(max(i + off, 0), n)]
        total = total + 0.5 * (s / (2.0 * h**3)) ** 2 * h
    return total


# ---------------------------------------------------------------------------
# a high-precision sample-basis solve (banded LDL^T in mpmath)


def _gram_bands(n: int, free: np.ndarray, p: int = 4):
    """Integer bands of G = D_free^T D_free and the integer map -D_free^T D_fixed.

    Built from the stencil definition with index arrays (no dense matrices),
    so it scales to N = 35000.
    """
    import scipy.sparse as sp

    rows, cols, vals = [], [], []
    for off, w in STENCIL:
        i = np.arange(1, n)
        rows.append(i - 1)
        cols.append(np.clip(i + off, 0, n))
        vals.append(np.full(i.size, float(w)))
    d = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n - 1, n + 1)).tocsc()  # duplicates (the rest extension) are summed
    mask = np.ones(n + 1, dtype=bool)
    mask[free] = False
    fixed = np.flatnonzero(mask)
    d_free, d_fixed = d[:, free], d[:, fixed]
    gram = (d_free.T @ d_free).todia()
    bands = []
    for k in range(p + 1):
        diag = gram.diagonal(k)
        assert np.all(diag == np.rint(diag))
        bands.append([int(v) for v in diag])
    assert all(not gram.diagonal(k).any() for k in range(p + 1, min(p + 4, free.size)))
    coupling = (-(d_free.T @ d_fixed)).tocsr()
    return bands, coupling, fixed


def mp_reference(knot_index, values, dps: int | None = None) -> np.ndarray:
    """The minimizer in the sample basis, solved by banded LDL^T in mpmath.

    Parameters
    ----------
    knot_index : sequence of int
        Knot sample indices, 0 .. N.
    values : ndarray, shape (L, J)
        Knot values (exactly representable numbers are used exactly).
    dps : int, optional
        Decimal digits; default 40 + 6 log10(M_max) (the condition number of
        the normal equations grows like M^6).

    Returns
    -------
    ndarray, shape (N+1, J), rounded to float64 at the end.
    """
    import mpmath

    knot_index = [int(k) for k in knot_index]
    n = knot_index[-1]
    values = np.asarray(values, dtype=float)
    m_max = max(np.diff(knot_index))
    if dps is None:
        dps = int(40 + 6 * math.log10(m_max)) + 1
    fix_index, fix_values = ref_fixed(knot_index, values)
    mask = np.ones(n + 1, dtype=bool)
    mask[fix_index] = False
    free = np.flatnonzero(mask)
    out = np.empty((n + 1, values.shape[1]))
    out[fix_index] = fix_values
    if free.size == 0:
        return out
    bands, coupling, fixed = _gram_bands(n, free)
    assert np.array_equal(fixed, fix_index)
    p = 4
    size = free.size
    joints = values.shape[1]
    with mpmath.workdps(dps):
        mpf = mpmath.mpf
        zero = mpf(0)
        g = [[mpf(v) for v in band] for band in bands]
        fv = [[mpf(float(x)) for x in fix_values[:, j]] for j in range(joints)]
        # right-hand sides: exact integer combinations of the fixed values
        rhs = [[zero] * size for _ in range(joints)]
        indptr, indices, data = coupling.indptr, coupling.indices, coupling.data
        for i in range(size):
            for q in range(indptr[i], indptr[i + 1]):
                w = int(data[q])
                for j in range(joints):
                    rhs[j][i] += w * fv[j][indices[q]]
        # LDL^T: lower[i][t] = L(i, i-p+t); ld[i][t] = L(i, i-p+t) d(i-p+t)
        lower = [None] * size
        ld = [None] * size
        dia = [zero] * size
        for i in range(size):
            lo = max(0, i - p)
            row = [zero] * p
            rowd = [zero] * p
            for jj in range(lo, i):
                s = g[i - jj][jj]
                lj = lower[jj]
                base_j = jj - p
                for kk in range(lo, jj):
                    s -= rowd[kk - i + p] * lj[kk - base_j]
                row[jj - i + p] = s / dia[jj]
                rowd[jj - i + p] = s
            dsum = g[0][i]
            for t in range(lo - i + p, p):
                dsum -= row[t] * rowd[t]
            if dsum <= 0:
                raise AssertionError(f"reduced normal matrix not positive definite at row {i}")
            lower[i], ld[i], dia[i] = row, rowd, dsum
        for j in range(joints):
            z = rhs[j]
            y = [zero] * size
            for i in range(size):  # forward: L z = r
                s = z[i]
                row = lower[i]
                for t in range(max(0, p - i), p):
                    s -= row[t] * y[i - p + t]
                y[i] = s
            x = [zero] * size
            for i in range(size - 1, -1, -1):  # back: D L^T x = z
                s = y[i] / dia[i]
                for k in range(i + 1, min(size, i + p + 1)):
                    s -= lower[k][i - k + p] * x[k]
                x[i] = s
            out[free, j] = [float(v) for v in x]
    return out


# ---------------------------------------------------------------------------
# bit-exact comparison (the CSV writer and reader tests)


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same_bits(got, want):
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    assert np.array_equal(bits(got), bits(want)), np.argwhere(bits(got) != bits(want))[:5]


def joints_of(n: int) -> tuple[str, ...]:
    return tuple(f"j{i + 1}" for i in range(n))


# ---------------------------------------------------------------------------
# files and the command line


@pytest.fixture
def write_file(tmp_path):
    """write_file(name, text) -> Path inside tmp_path."""

    def write(name: str, text: str) -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


def run_minjerk(args, cwd, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run the real CLI (``python -m minjerk_cli``) in ``cwd``."""
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONUNBUFFERED"] = "1"
    env["COLUMNS"] = "132"
    return subprocess.run(
        [sys.executable, "-m", "minjerk_cli", *[str(a) for a in args]],
        cwd=str(cwd), capture_output=True, text=True, timeout=timeout, env=env,
    )


@pytest.fixture(scope="session")
def minjerk():
    """The CLI runner: minjerk(args, cwd) -> CompletedProcess."""
    return run_minjerk


@pytest.fixture
def traj_csv(tmp_path) -> Path:
    """PUMA's exact plan as a trajectory CSV (``minjerk plan --solver exact --out -``, in-process)."""
    from typer.testing import CliRunner

    from minjerk_cli.cli import app

    r = CliRunner().invoke(app, ["plan", str(PUMA), "--solver", "exact", "--out", "-", "-q"])
    assert r.exit_code == 0, r.stderr
    path = tmp_path / "puma.csv"
    path.write_text(r.stdout, encoding="utf-8")
    return path
