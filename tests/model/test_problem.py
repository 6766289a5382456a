"""The discrete problem: stencil, quadratic form (Eqs. 21-23) and constraints (Eq. 20)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PUMA, make_problem, ref_stencil, ref_stencil_matrix

from minjerk_cli.io.knot_file import load_knots
from minjerk_cli.model.problem import Problem, jerk_stencil


def equal_table(n_knots: int, m: int, joints: int = 2, seed: int = 0) -> Problem:
    rng = np.random.default_rng(seed)
    return make_problem(np.arange(n_knots) * m, rng.uniform(-90, 90, (n_knots, joints)))


# ---------------------------------------------------------------------------
# Eq. (22): the matrix A


def paper_diagonals(size: int) -> dict[int, np.ndarray]:
    """The diagonals of A exactly as printed in Eq. (22), for an (N-1) x (N-1) A."""
    diag = np.full(size, 10.0)
    diag[[0, -1]] = 5.0
    diag[[1, -2]] = 9.0
    first = np.full(size - 1, -4.0)
    first[[0, -1]] = -2.0
    return {0: diag, 1: first, 2: np.full(size - 2, -4.0), 3: np.full(size - 3, 4.0), 4: np.full(size - 4, -1.0)}


@pytest.mark.parametrize("n_knots, m", [(2, 12), (3, 5), (4, 5), (8, 10), (5, 7)])
def test_quadratic_matrix_is_eq22(n_knots, m):
    p = equal_table(n_knots, m)
    size = p.n - 1
    dense = p.quadratic_matrix.toarray()
    assert dense.shape == (size, size)
    np.testing.assert_array_equal(dense, dense.T)
    expected = paper_diagonals(size)
    for d in range(size):
        got = np.diagonal(dense, d)
        if d in expected:
            np.testing.assert_array_equal(got, expected[d], err_msg=f"diagonal {d}")
        else:
            assert not got.any(), f"A has entries on diagonal {d} (bandwidth must be four)"


@pytest.mark.parametrize("n_knots, m", [(3, 5), (8, 10)])
def test_quadratic_banded_storage(n_knots, m):
    p = equal_table(n_knots, m)
    size = p.n - 1
    ab = p.quadratic_banded()
    assert ab.shape == (5, size)
    for d, diag in paper_diagonals(size).items():
        np.testing.assert_array_equal(ab[4 - d, d:], diag)
        assert not ab[4 - d, :d].any()


def test_quadratic_matrix_does_not_depend_on_spacing():
    equal = make_problem([0, 6, 12, 18], np.zeros(4))
    unequal = make_problem([0, 3, 11, 18], np.zeros(4))
    np.testing.assert_array_equal(equal.quadratic_matrix.toarray(), unequal.quadratic_matrix.toarray())


# ---------------------------------------------------------------------------
# Eq. (23): the vector b


@pytest.mark.parametrize("n_knots, m", [(2, 10), (3, 5), (8, 10)])
def test_linear_term_is_eq23(n_knots, m):
    p = equal_table(n_knots, m, joints=3, seed=4)
    phi1, phil = p.values[0], p.values[-1]
    b = p.linear_term
    assert b.shape == (p.n - 1, 3)
    expected = np.zeros((p.n - 1, 3))
    expected[:4] = np.outer([-4.0, -4.0, 6.0, -2.0], phi1)
    expected[-4:] += np.outer([-2.0, 6.0, -4.0, -4.0], phil)
    np.testing.assert_allclose(b, expected, rtol=1e-15, atol=1e-12)


def test_linear_term_ignores_interior_knots():
    a = make_problem([0, 10, 20, 30], [1.0, 50.0, -70.0, 3.0])
    b = make_problem([0, 10, 20, 30], [1.0, -5.0, 8.0, 3.0])
    np.testing.assert_array_equal(a.linear_term, b.linear_term)


# ---------------------------------------------------------------------------
# the stencil and f = theta^T A theta + b^T theta + const


@pytest.mark.parametrize("n", [5, 6, 7, 12, 70])
def test_jerk_stencil_matches_definition(n):
    rng = np.random.default_rng(n)
    theta = rng.normal(size=(n + 1, 3, 2))
    got = jerk_stencil(theta)
    assert got.shape == (n - 1, 3, 2)
    np.testing.assert_allclose(got, ref_stencil(theta), rtol=0, atol=1e-12)


def test_jerk_stencil_of_rest_ramp_and_cubic():
    flat = np.full((21, 2), 7.5)
    assert not jerk_stencil(flat).any()
    k = np.arange(21.0)[:, None]
    ramp = k * np.array([[1.0, -2.0]])
    s = jerk_stencil(ramp)
    assert not s[1:-1].any()  # no jerk inside
    # i = 1 reaches theta(-1) = theta(0): -0 + 2*0 - 2*2 + 3 = -1 per unit slope
    np.testing.assert_array_equal(s[0], [-1.0, 2.0])
    # i = N-1 reaches theta(N+1) = theta(N): -17 + 2*18 - 2*20 + 20 = -1
    np.testing.assert_array_equal(s[-1], [-1.0, 2.0])
    # a cubic k^3 has third derivative 6, so S_i = 2 * 6 away from the ends
    cubic = k**3 * np.array([[1.0, 0.5]])
    np.testing.assert_array_equal(jerk_stencil(cubic)[1:-1], np.tile([[12.0, 6.0]], (17, 1)))


def test_stencil_matrix_matches_definition():
    p = equal_table(3, 6)
    np.testing.assert_array_equal(p.stencil_matrix.toarray(), ref_stencil_matrix(p.n))


@pytest.mark.parametrize("n_knots, m, seed", [(2, 9, 0), (3, 5, 1), (8, 10, 2), (4, 25, 3)])
def test_quadratic_form_equals_sum_of_squared_stencil(n_knots, m, seed):
    p = equal_table(n_knots, m, joints=2, seed=seed)
    a = p.quadratic_matrix.toarray()
    b = p.linear_term
    rng = np.random.default_rng(seed + 100)
    for _ in range(5):
        theta = rng.uniform(-200, 200, (p.n + 1, 2))
        theta[0], theta[-1] = p.values[0], p.values[-1]
        inner = theta[1:-1]
        const = 2.0 * (p.values[0] ** 2 + p.values[-1] ** 2)  # S_1, S_2, S_{N-2}, S_{N-1} at inner = 0
        quad = np.einsum("ij,ik,kj->j", inner, a, inner) + np.einsum("ij,ij->j", b, inner) + const
        direct = np.sum(ref_stencil(theta) ** 2, axis=0)
        np.testing.assert_allclose(quad, direct, rtol=1e-12)
        np.testing.assert_allclose(np.sum(jerk_stencil(theta) ** 2, axis=0), direct, rtol=1e-12)


# ---------------------------------------------------------------------------
# constraints and grid


def test_constraints_in_sample_order():
    values = np.array([[1.0, -1.0], [2.0, -2.0], [3.0, -3.0], [4.0, -4.0], [5.0, -5.0]])
    p = make_problem([0, 4, 9, 13, 20], values)
    assert p.n == 20 and p.n_knots == 5 and p.n_joints == 2
    np.testing.assert_array_equal(p.constraint_index, [1, 2, 4, 9, 13, 18, 19])
    np.testing.assert_array_equal(
        p.constraint_values, [values[0], values[0], values[1], values[2], values[3], values[4], values[4]]
    )
    np.testing.assert_array_equal(p.fixed_index, [0, 1, 2, 4, 9, 13, 18, 19, 20])
    np.testing.assert_array_equal(p.fixed_values[[0, -1]], values[[0, -1]])
    np.testing.assert_array_equal(p.fixed_values[1:-1], p.constraint_values)
    expected_free = [k for k in range(21) if k not in (0, 1, 2, 4, 9, 13, 18, 19, 20)]
    np.testing.assert_array_equal(p.free_index, expected_free)
    np.testing.assert_array_equal(p.interval_samples, [4, 5, 4, 7])
    np.testing.assert_allclose(p.times, np.arange(21) * 0.1)
    # dg/dtheta selects theta_k (column k - 1 over theta_1..theta_{N-1})
    c = p.constraint_matrix.toarray()
    assert c.shape == (7, 19)
    expected = np.zeros((7, 19))
    expected[np.arange(7), np.array([1, 2, 4, 9, 13, 18, 19]) - 1] = 1.0
    np.testing.assert_array_equal(c, expected)


def test_two_knot_constraints():
    p = make_problem([0, 5], [[3.0], [8.0]])
    np.testing.assert_array_equal(p.constraint_index, [1, 2, 3, 4])
    np.testing.assert_array_equal(p.constraint_values[:, 0], [3, 3, 8, 8])
    assert p.free_index.size == 0


def test_puma_problem_shape():
    p = Problem.from_knots(load_knots(PUMA))
    assert (p.n, p.n_knots, p.n_joints) == (70, 8, 6)
    np.testing.assert_array_equal(p.knot_index, np.arange(8) * 10)
    assert p.constraint_index.size == 8 + 2  # L + 2 constraints, 81 neurons = 71 + 10
    assert p.n + 1 + p.constraint_index.size == 81
