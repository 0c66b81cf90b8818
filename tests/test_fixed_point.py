"""The tangent-space problem at a fixed point: A~ and B~ in a basis, and their invariants."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.preload import holding_equilibrium


def test_linearisation_in_a_tangent_basis(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    lin = dynamics_of(five_bar).derivatives(eq.x, eq.u)
    a, b, basis = tangent_linearization(five_bar, eq.x, eq.u)
    np.testing.assert_allclose(lin.in_basis(basis)[0], a)
    np.testing.assert_allclose(lin.in_basis(basis)[1], b)
    # U spans the tangent space: g_x maps it into itself at a fixed point
    np.testing.assert_allclose(basis @ a, lin.g_x @ basis, atol=1e-9)


def test_open_loop_poles_do_not_depend_on_the_basis(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    a, _, basis = tangent_linearization(five_bar, eq.x, eq.u)
    rot = scipy.linalg.qr(np.random.default_rng(0).standard_normal((4, 4)))[0]
    a2, _, _ = tangent_linearization(five_bar, eq.x, eq.u, basis @ rot)
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(a)), np.sort_complex(np.linalg.eigvals(a2)), atol=1e-9
    )
