"""The extended Kalman filter on the manifold."""

from __future__ import annotations

import numpy as np

from parallel_lqr.ekf import ExtendedKalmanFilter

from .helpers import lqr_states, perturbed_state


def test_the_extended_filter_keeps_covariance_and_corrections_in_the_tangent_space(
    five_bar, upright
):
    states, actions = lqr_states(five_bar, upright, perturbed_state(five_bar, upright.x, 0.02), 60)
    kf = ExtendedKalmanFilter(five_bar, upright.x, "actuated")
    rng = np.random.default_rng(1)
    for k in range(1, 60):
        x_hat_minus = kf.predict(actions[k - 1], 1e-3)
        f_minus = five_bar.state_constraint_jacobian(x_hat_minus)
        kf.correct(kf.sensors.read(states[k], rng), k * 1e-3)
        scale = max(1.0, np.abs(kf.last_correction).max())
        assert np.abs(f_minus @ kf.last_correction).max() <= 1e-12 * scale
        f_x = five_bar.state_constraint_jacobian(kf.estimate)
        assert np.abs(f_x @ kf.covariance).max() <= 1e-12 * np.abs(kf.covariance).max()
        assert np.linalg.norm(five_bar.state_constraint(kf.estimate)) < 1e-10
