"""Shared numerical linear algebra: one rank decision, null spaces, minimum-norm solves,
and matrix-vector products in a fixed summation order.

Every rank decision of the package (independent loop-closure rows, the
tangent space of the state manifold, the family of holding actions) uses the
same rule: a singular value counts as zero when it is at most
``RANK_TOL * max(1, sigma_max)``.  The ``max(1, .)`` keeps the tolerance
absolute for small matrices, so vanishing rows (the identically zero rows of
a planar mechanism closed by 3D points) do not count whatever their scale.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.linalg.lapack import dposv as _posv

RANK_TOL = 1e-8
"""Relative tolerance on singular values for every numerical rank decision."""


def numerical_rank(singular_values: np.ndarray, rtol: float = RANK_TOL) -> Any:
    """Number of singular values above ``rtol * max(1, sigma_max)``.

    Parameters
    ----------
    singular_values:
        Singular values in descending order (as ``numpy.linalg.svd`` returns
        them); the callers already have them from the SVD they need anyway.
        A stack (..., k) of them, from a batched SVD, gives one rank per matrix.
    rtol:
        Relative tolerance.

    Returns
    -------
    int, or an integer array of the stack's shape without its last axis.
    """
    sv = np.asarray(singular_values, dtype=float)
    if sv.ndim > 1:
        if sv.shape[-1] == 0:
            return np.zeros(sv.shape[:-1], dtype=int)
        return np.sum(sv > rtol * np.maximum(1.0, sv[..., :1]), axis=-1)
    if sv.size == 0:
        return 0
    return int(np.sum(sv > rtol * max(1.0, float(sv[0]))))


def null_space(a: np.ndarray, *, rtol: float = RANK_TOL) -> np.ndarray:
    """Orthonormal basis (n x k) of the null space of ``a`` (m x n), from its SVD.

    Singular values at or below ``rtol * max(1, sigma_max)`` count as zero
    (:func:`numerical_rank`), so redundant or vanishing rows do not shrink the
    space.  A matrix without rows has the whole space as null space.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, sv, vt = np.linalg.svd(a)
    return vt[numerical_rank(sv, rtol) :].T.copy()


def min_norm_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Minimum-norm solution of ``a x = b``: ``a^T (a a^T)^-1 b``.

    A Cholesky solve of the Gram matrix when ``a`` has full row rank and is
    well conditioned (cond(a) below about ``1 / RANK_TOL``), least squares
    (``numpy.linalg.lstsq``, also minimum norm) otherwise, e.g. at a forward
    singularity where the rows of ``a`` lose rank.
    """
    if a.shape[0] == 0:
        return np.zeros(a.shape[1])
    gram = a @ a.T
    chol, y, info = _posv(gram, b, lower=0)
    diag = np.abs(np.diag(chol))
    if info != 0 or diag.min() < RANK_TOL * diag.max():
        return np.linalg.lstsq(a, b, rcond=None)[0]
    return a.T @ y


def index_order(a: np.ndarray) -> np.ndarray:
    """A copy of the matrix ``a`` whose products ``a @ x`` numpy sums in index order.

    numpy hands a contiguous matrix to BLAS, whose summation order depends on the
    library and the processor (OpenBLAS sums in SIMD lanes, with fused multiply-adds
    on processors that have them).  A matrix of two rows or more with a non-unit
    stride in both dimensions is not BLAS-able, and numpy's own matmul loop computes
    ``y_i = ((0 + a_i0 x_0) + a_i1 x_1) + ...``, each product rounded before it is
    added: the order the exported C laws use (:mod:`parallel_lqr.export`), so the
    Python and the C law give the same bits.  (numpy treats a single row as a dot
    product, which goes to BLAS whatever the stride: a one-row matrix gets a second
    row of zeros.)

    Returns
    -------
    A strided view of shape (max(2, rows), cols), every other column of a zeroed
    buffer; its first ``rows`` rows are ``a``, so take the first ``rows`` entries of
    a product.  A stack (..., rows, cols) gives a stack of such views.
    """
    a = np.asarray(a, dtype=float)
    if a.ndim < 2:
        raise ValueError(f"index_order expects a matrix, got shape {a.shape}")
    *lead, rows, cols = a.shape
    buffer = np.zeros((*lead, max(2, rows), 2 * cols))
    view = buffer[..., ::2]
    view[..., :rows, :] = a
    return view
