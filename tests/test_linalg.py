"""``dynamics._linalg.solve_inplace`` against ``numpy.linalg.solve`` (LAPACK).

Reference: ``numpy.linalg.solve`` (LAPACK ``gesv``, LU with partial
pivoting), run on the same seeded random systems; the pivot ratio is checked
on matrices whose elimination can be done by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from discwalker.dynamics._linalg import solve_inplace

EPS = np.finfo(float).eps


def solve(A, b):
    """``solve_inplace`` on copies: returns ``(x, pivot_ratio, A_after)``."""
    A2, x = np.array(A, dtype=float), np.array(b, dtype=float)
    ratio = solve_inplace(A2, x)
    return x, ratio, A2


def close_to_lapack(A, x, ref):
    # forward error bound of a backward-stable solve: a few eps times cond(A)
    bound = 50 * EPS * np.linalg.cond(A) * max(np.abs(ref).max(), 1.0)
    return np.abs(x - ref).max() <= bound


@pytest.mark.parametrize("n", range(1, 9))
def test_one_right_hand_side_matches_numpy(n):
    g = np.random.default_rng(100 + n)
    for _ in range(50):
        A = g.normal(size=(n, n))
        b = g.normal(size=n)
        x, ratio, _ = solve(A, b)
        ref = np.linalg.solve(A, b)
        assert close_to_lapack(A, x, ref), (A, x, ref)
        assert 0.0 < ratio <= 1.0


@pytest.mark.parametrize("n,k", [(2, 1), (3, 2), (4, 4), (8, 3)])
def test_columns_of_a_2d_right_hand_side_match_numpy(n, k):
    g = np.random.default_rng(200 + 10 * n + k)
    for _ in range(30):
        A = g.normal(size=(n, n))
        B = g.normal(size=(n, k))
        X, _, _ = solve(A, B)
        ref = np.linalg.solve(A, B)
        assert X.shape == (n, k) and close_to_lapack(A, X, ref)
        # the 2-D path gives each column the same answer as the 1-D path
        for j in range(k):
            np.testing.assert_array_equal(X[:, j], solve(A, B[:, j])[0])


def test_the_solution_replaces_b_and_a_is_overwritten():
    g = np.random.default_rng(3)
    A = g.normal(size=(4, 4))
    A0 = A.copy()
    b = g.normal(size=4)
    x = b.copy()
    solve_inplace(A, x)
    assert not np.array_equal(A, A0)  # destroyed (holds the LU factors)
    np.testing.assert_allclose(A0 @ x, b, atol=1e-12)


def test_pivoting_handles_a_zero_leading_entry():
    # without row exchanges the first pivot would be 0
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    b = np.array([1.0, 2.0, 3.0])
    x, ratio, _ = solve(A, b)
    np.testing.assert_array_equal(x, [3.0, 1.0, 2.0])
    assert ratio == 1.0


def test_pivot_ratio_is_the_smallest_pivot_over_the_largest_entry():
    # diagonal: the pivots are the diagonal entries
    x, ratio, _ = solve(np.diag([4.0, -2.0, 0.5]), np.ones(3))
    assert ratio == 0.5 / 4.0
    np.testing.assert_array_equal(x, [0.25, -0.5, 2.0])
    # [[1, 2], [3, 4]]: rows exchanged (pivot 3), then 2 - (1/3) 4 = 2/3; largest entry 4
    _, ratio, _ = solve([[1.0, 2.0], [3.0, 4.0]], [1.0, 1.0])
    assert ratio == pytest.approx((2.0 / 3.0) / 4.0, rel=1e-15)
    # nearly singular: the ratio says so
    _, ratio, _ = solve([[1.0, 1.0], [1.0, 1.0 + 1e-12]], [1.0, 2.0])
    assert ratio == pytest.approx(1e-12, rel=1e-3)


@pytest.mark.parametrize(
    "A",
    [
        np.zeros((3, 3)),
        np.array([[1.0, 2.0], [2.0, 4.0]]),  # second row twice the first
        np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 2.0]]),  # row 3 = row 1 + row 2
    ],
)
def test_singular_matrix_returns_zero(A):
    _, ratio, _ = solve(A, np.ones(len(A)))
    assert ratio == 0.0
    _, ratio, _ = solve(A, np.ones((len(A), 2)))
    assert ratio == 0.0
