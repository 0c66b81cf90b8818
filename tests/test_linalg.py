"""The shared numerics: one rank rule, null spaces, minimum-norm solves."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr.linalg import RANK_TOL, index_order, min_norm_solve, null_space, numerical_rank


def test_rank_counts_singular_values_above_the_relative_tolerance():
    assert numerical_rank(np.array([10.0, 1.0, 0.5 * RANK_TOL * 10.0])) == 2
    assert numerical_rank(np.array([10.0, 1.0, 2.0 * RANK_TOL * 10.0])) == 3
    assert numerical_rank(np.array([])) == 0


def test_rank_tolerance_stays_absolute_for_small_matrices():
    # max(1, sigma_max): tiny rows (a planar closure's zero rows, scaled) do not count
    assert numerical_rank(np.array([1e-3, 1e-9])) == 1


def test_null_space_is_orthonormal_and_annihilated():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((3, 7))
    a = np.vstack([a, a[0] + a[1], np.zeros(7)])  # a redundant row and a zero row
    n = null_space(a)
    assert n.shape == (7, 4)
    np.testing.assert_allclose(n.T @ n, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(a @ n, 0.0, atol=1e-12)


def test_null_space_of_no_rows_is_the_whole_space():
    np.testing.assert_array_equal(null_space(np.zeros((0, 3))), np.eye(3))


def test_min_norm_solve_matches_the_pseudo_inverse_regular_and_rank_deficient():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((2, 5))
    b = rng.standard_normal(2)
    np.testing.assert_allclose(min_norm_solve(a, b), np.linalg.pinv(a) @ b, atol=1e-12)
    singular = np.vstack([a[0], 2.0 * a[0]])
    rhs = singular @ rng.standard_normal(5)
    np.testing.assert_allclose(
        min_norm_solve(singular, rhs), np.linalg.pinv(singular) @ rhs, atol=1e-10
    )
    assert min_norm_solve(np.zeros((0, 4)), np.zeros(0)).shape == (4,)


def test_rank_of_a_stack_is_one_rank_per_matrix():
    rng = np.random.default_rng(2)
    mats = rng.standard_normal((3, 4, 5))
    mats[1, 3] = mats[1, 0] + mats[1, 1]  # one dependent row
    sv = np.linalg.svd(mats, compute_uv=False)
    np.testing.assert_array_equal(numerical_rank(sv), [4, 3, 4])
    assert [numerical_rank(s) for s in sv] == [4, 3, 4]


def test_index_order_products_sum_in_index_order_bit_for_bit():
    # the order the exported C laws use: ((0 + a_i0 x_0) + a_i1 x_1) + ..., each product
    # rounded; BLAS (numpy's default for a contiguous matrix) does not keep it
    rng = np.random.default_rng(0)
    for rows, cols in ((2, 10), (3, 7), (1, 16), (1, 4), (4, 33)):
        for _ in range(300):
            a = rng.standard_normal((rows, cols)) * 10.0 ** rng.uniform(-3, 3, (rows, cols))
            x = rng.standard_normal(cols) * 10.0 ** rng.uniform(-3, 3, cols)
            expected = []
            for i in range(rows):
                acc = 0.0
                for j in range(cols):
                    acc += float(a[i, j]) * float(x[j])
                expected.append(acc)
            view = index_order(a)
            assert np.array_equal(view[:rows], a) and not view[rows:].any()
            assert np.array_equal((view @ x)[:rows], expected)
            out = np.empty(view.shape[0])
            np.matmul(view, x, out=out)
            assert np.array_equal(out[:rows], expected)


def test_index_order_refuses_a_vector():
    with pytest.raises(ValueError, match=r"expects a matrix, got shape \(3,\)"):
        index_order(np.zeros(3))


def test_index_order_on_a_stack_gives_index_order_matrices():
    rng = np.random.default_rng(1)
    stack = rng.standard_normal((4, 1, 9)) * 10.0 ** rng.uniform(-3, 3, (4, 1, 9))
    x = rng.standard_normal(9)
    views = index_order(stack)
    assert views.shape == (4, 2, 9)
    for k in range(4):
        acc = 0.0
        for j in range(9):
            acc += float(stack[k, 0, j]) * float(x[j])
        assert (views[k] @ x)[0] == acc
