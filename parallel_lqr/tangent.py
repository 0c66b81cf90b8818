"""Tangent space of the state manifold: orthonormal bases U with F_x U = 0 (Eq. 15)."""

from __future__ import annotations

import numpy as np

from parallel_lqr.linalg import null_space


def tangent_basis(f_x: np.ndarray) -> np.ndarray:
    """Orthonormal basis U (2 nv x d_X) of the tangent space, the null space of F_x."""
    return null_space(f_x)
