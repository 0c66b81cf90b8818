"""Tangent space of the state manifold: orthonormal bases U with F_x U = 0 (Eq. 15)."""

from __future__ import annotations

import numpy as np

from parallel_lqr.robot import RANK_TOL


def null_space(a: np.ndarray, *, rtol: float = RANK_TOL) -> np.ndarray:
    """Orthonormal basis of the null space of ``a``, from its SVD.

    Singular values below ``rtol * max(1, sigma_max)`` count as zero, so
    redundant or vanishing constraint rows do not shrink the space.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, sv, vt = np.linalg.svd(a)
    rank = int(np.sum(sv > rtol * max(1.0, sv[0] if sv.size else 0.0)))
    return vt[rank:].T.copy()


def tangent_basis(f_x: np.ndarray) -> np.ndarray:
    """Orthonormal basis U (2 nv x d_X) of the tangent space, null space of F_x."""
    return null_space(f_x)
