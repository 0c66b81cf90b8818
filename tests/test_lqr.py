"""Tangent-space LQR against closed-form cases and invariants."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import NotStabilizableError
from parallel_lqr.lqr import FixedPointLQR, lqr_full_state, zero_order_hold
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.weights import weights


def test_full_state_lqr_is_not_stabilizable_as_section_iii_says(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    q, r = weights(five_bar)
    with pytest.raises(
        NotStabilizableError, match="full-state LQR: the linearisation is not stabilizable"
    ):
        lqr_full_state(five_bar, eq.x, eq.u, q, r)


@pytest.mark.parametrize("pose", ["home", "upright"])
def test_tangent_lqr_stabilizes_home_and_the_singular_upright_pose(five_bar, pose):
    ctrl = FixedPointLQR(five_bar, holding_equilibrium(five_bar, pose))
    res = ctrl.result
    assert np.all(res.poles.real < 0)
    assert res.K.shape == (2, 4) and res.U.shape == (8, 4)
    np.testing.assert_allclose(res.U.T @ res.U, np.eye(4), atol=1e-12)
    # the Riccati solution solves the CARE
    care = (
        res.S @ res.A
        + res.A.T @ res.S
        - res.S @ res.B @ np.linalg.solve(res.R, res.B.T @ res.S)
        + res.Q
    )
    assert np.abs(care).max() < 1e-6 * np.abs(res.S).max()
    np.testing.assert_allclose(ctrl(res.x0), res.u0)


def test_discrete_gain_converges_to_the_continuous_one_as_the_rate_grows(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    k_c = FixedPointLQR(five_bar, eq).result.K
    errors = [
        np.abs(FixedPointLQR(five_bar, eq, rate=rate).result.K - k_c).max()
        for rate in (50, 500, 5000)
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-2 * np.abs(k_c).max()
    assert np.all(np.abs(FixedPointLQR(five_bar, eq, rate=1000).result.poles) < 1)


def test_zero_order_hold_of_a_double_integrator():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    ad, bd = zero_order_hold(a, b, 0.1)
    np.testing.assert_allclose(ad, [[1, 0.1], [0, 1]])
    np.testing.assert_allclose(bd, [[0.005], [0.1]])
