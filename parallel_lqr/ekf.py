"""The extended Kalman filter on the state manifold, relinearised at every estimate.

The general case, dearer than the fixed gains of :mod:`parallel_lqr.kalman`:
the covariance is carried from one tangent basis to the next, and corrections
lie in the tangent space at the prediction.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.manifold_filter import (
    PROCESS_NOISE,
    ManifoldFilter,
    discretize,
    kalman_gain,
    process_noise_matrix,
)
from parallel_lqr.tangent import tangent_basis

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


class ExtendedKalmanFilter(ManifoldFilter):
    """Extended Kalman filter on X, relinearised at every estimate.

    The covariance is held as Sigma in a tangent basis U(x^) (P = U Sigma U^T,
    so F_x P = 0), carried from U_k to U_{k+1} by U_{k+1}^T expm(g_x dt) U_k;
    corrections U L (y - h) lie in the tangent space at the prediction.

    Parameters
    ----------
    robot, sensors, process_noise:
        As for :class:`SteadyStateKalman`.
    x0:
        Initial estimate.
    sigma0:
        Initial standard deviation of the error along every tangent direction.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        x0: np.ndarray,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        sigma0: float = 1e-2,
    ) -> None:
        super().__init__(robot, sensors)
        self._w = process_noise_matrix(robot, process_noise)
        self._sigma0 = sigma0
        self._u = np.zeros((robot.nx, robot.state_dim))
        self._s = np.zeros((robot.state_dim, robot.state_dim))
        self._action = np.zeros(robot.nu)
        self.reset(x0)

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        x = super().reset(x0, t)
        self._u = tangent_basis(self.robot.state_constraint_jacobian(x))
        self._s = self._sigma0**2 * np.eye(self._u.shape[1])
        return x

    @property
    def covariance(self) -> np.ndarray:
        """U Sigma U^T (2 nv x 2 nv), in the tangent space at the estimate."""
        return self._u @ self._s @ self._u.T

    @property
    def basis(self) -> np.ndarray:
        return self._u

    def predict(self, u: np.ndarray, dt: float) -> np.ndarray:
        x_old, u_old = self._x, self._u
        g_x = self._dyn.derivatives(x_old, u).g_x
        if self.robot.nq != self.robot.nv:
            g_x = g_x + self.robot.state_transport(x_old)
        phi_full, q_full = discretize(g_x, self._w, dt)
        x = super().predict(u, dt)
        u_new = tangent_basis(self.robot.state_constraint_jacobian(x))
        phi = u_new.T @ phi_full @ u_old
        self._s = phi @ self._s @ phi.T + u_new.T @ q_full @ u_new
        self._u = u_new
        return x

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        u_basis, s = self._u, self._s
        c = self.sensors.jacobian(self._x) @ u_basis
        r = self.sensors.R
        gain = kalman_gain(s, c, r)
        self.last_correction = u_basis @ gain @ (y - self.sensors.h(self._x))
        joseph = np.eye(s.shape[0]) - gain @ c
        s = joseph @ s @ joseph.T + gain @ r @ gain.T
        x = self._retract(self.last_correction)
        # carry Sigma to the basis at the corrected (projected) estimate
        u_new = tangent_basis(self.robot.state_constraint_jacobian(x))
        rot = u_new.T @ u_basis
        self._s = rot @ s @ rot.T
        self._s = 0.5 * (self._s + self._s.T)
        self._u, self._x = u_new, x
        return x
