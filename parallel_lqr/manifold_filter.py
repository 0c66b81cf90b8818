"""What every filter on the state manifold shares: noise model, discretisation, prediction.

Every filter keeps its estimate x^ on the manifold X and its covariance and
corrections in the tangent space: with U an orthonormal basis of ker F_x
(Eq. 15), the error is e = U^T (x (-) x^) in R^{d_X}, and the filter works on

    e_{k+1} = Phi e_k + noise,   Phi = expm(A~ T),   A~ = U_dot^T U + U^T g_x U
    y_k - h(x^_k) = C~ e_k + w,  C~ = H U,           H = dh/dx (tangent)

the same A~ as the LQR's (Eqs. 20, 29) with exact g_x from
:mod:`parallel_lqr.dynamics`.  One step of every filter (:class:`ManifoldFilter`):

* predict: x^- = RK4 of g(x^, u_applied) over each control period, projected
  onto X (the plant's integrator);
* correct, when a measurement arrives: x^+ = Pi_X(x^- (+) U L (y - h(x^-))),
  with L the Kalman gain in tangent coordinates.

Process noise is a white acceleration noise on every velocity coordinate,
W = diag(0, sigma_a^2 I) [rad^2/s^3], carried to the tangent space as U^T W U
and discretised exactly (Van Loan).  The filters themselves are in
:mod:`parallel_lqr.kalman`, :mod:`parallel_lqr.ekf` and :mod:`parallel_lqr.naive`.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, ControllerError
from parallel_lqr.integration import rk4_step
from parallel_lqr.sensors import Sensors, sensors_for

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


PROCESS_NOISE = 0.5
"""Default acceleration noise intensity sigma_a [rad/s^2 / sqrt(Hz)] on every joint."""

FORCE_NOISE = 0.0
"""Default white force noise intensity sigma_f [N / sqrt(Hz)] at the end effector (off:
the filters estimate the force itself, see :data:`FORCE_WALK`)."""

FORCE_WALK = 200.0
"""Default random-walk intensity [N / s / sqrt(Hz)] of the estimated end-effector force:
the filters carry the force at the end effector (where test cases A and B push) as a
state, so that a push is estimated and predicted instead of drifting the estimate
along the weakly observable singular motion; ``None`` leaves it out.  Tuned by hand
on case A (a white force or joint noise alone loses the pose under the 15 N pushes)."""

PROJECTION_TOL = 1e-12
"""Drift ||F(x)|| below which a predicted or corrected estimate is kept as it is."""


# ------------------------------------------------------------ discretisation
def process_noise_matrix(robot: ParallelRobot, sigma: float) -> np.ndarray:
    """W = diag(0, sigma^2 I) (2 nv x 2 nv): white acceleration noise [rad^2/s^3]."""
    w = np.zeros((robot.ndx, robot.ndx))
    w[robot.nv :, robot.nv :] = sigma**2 * np.eye(robot.nv)
    return w


def force_noise_matrix(
    robot: ParallelRobot, x: np.ndarray, u: np.ndarray, sigma: float, frame: str | None = None
) -> np.ndarray:
    """G_f sigma^2 G_f^T: white world-axis force noise [N^2/Hz] at the end effector.

    G_f = dg/df, exact: g is affine in the external force, so each column is
    g(x, u, {frame: e_i}) - g(x, u).
    """
    dyn = dynamics_of(robot)
    frame = frame if frame is not None else robot.end_effector
    base = dyn.g(x, u)
    cols = [dyn.g(x, u, {frame: np.eye(3)[i]}) - base for i in range(3)]
    g_f = np.column_stack(cols)
    return sigma**2 * g_f @ g_f.T


def discretize(a: np.ndarray, w: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q_d) of e_dot = A e + white noise of intensity W over dt (Van Loan);
    batched over leading axes."""
    n = a.shape[-1]
    block = np.zeros((*a.shape[:-2], 2 * n, 2 * n))
    block[..., :n, :n] = -a
    block[..., :n, n:] = w
    block[..., n:, n:] = np.swapaxes(a, -1, -2)
    e = scipy.linalg.expm(block * dt)
    phi = np.swapaxes(e[..., n:, n:], -1, -2)
    qd = phi @ e[..., :n, n:]
    return phi, 0.5 * (qd + np.swapaxes(qd, -1, -2))


def kalman_gain(p: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """L = P C^T (C P C^T + R)^-1 (the gain on the innovation, a-priori P)."""
    s = c @ p @ c.T + r
    return np.linalg.solve(s, c @ p).T


# ------------------------------------------------------------------ filters
class ManifoldFilter:
    """What every filter shares: the sensors, the prediction with g, the estimate on X.

    :meth:`update` is the protocol :func:`parallel_lqr.simulation.simulate`
    calls each control period (:class:`parallel_lqr.simulation.Estimator`).
    """

    name = "kalman"

    def __init__(self, robot: ParallelRobot, sensors: Any) -> None:
        self.robot = robot
        self.sensors = sensors if isinstance(sensors, Sensors) else sensors_for(robot, sensors)
        self._dyn = dynamics_of(robot)
        self._add = robot.state_integrate if robot.nq != robot.nv else None
        self._x = np.zeros(robot.nx)
        self._t: float | None = None
        self._frame = robot.end_effector
        self._directions = np.zeros((3, 0))  # world directions of the estimated force
        self._phi = np.zeros(0)  # estimated force along them [N]

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate x^ (on X)."""
        return self._x

    @property
    def force(self) -> np.ndarray:
        """The estimated world force at the end effector [N] (zero when not estimated)."""
        return self._directions @ self._phi

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Start from the estimate ``x0`` (projected onto X) at time ``t`` [s]."""
        self._x = self.robot.project_state(np.asarray(x0, dtype=float))
        self._t = float(t)
        self._phi = np.zeros(self._directions.shape[1])
        return self._x

    def due(self, t: float) -> bool:
        """Whether the sensors sample at time ``t`` [s]."""
        n = t * self.sensors.rate
        return abs(n - round(n)) < 1e-6

    def measure(self, x: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray | None:
        """The sensors' noisy reading of the true state at ``t``, or None between samples."""
        return self.sensors.read(x, rng) if self.due(t) else None

    def predict(self, u: np.ndarray, dt: float) -> np.ndarray:
        """x^- : one RK4 step of g(x^, u) over ``dt`` [s], projected onto X."""
        external = {self._frame: self.force} if self._phi.size else None
        field_ = partial(_field, self._dyn.g, np.asarray(u, dtype=float), external)
        x = rk4_step(field_, 0.0, self._x, dt, self._add)
        drift = self.robot.state_constraint(x)
        if float(drift @ drift) > PROJECTION_TOL**2:
            x = self.robot.project_state(x)
        self._x = x
        return x

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        """Predict from the last time to ``t`` with the applied action ``u`` (None: no
        prediction), then correct with the reading ``y`` (None: none); returns x^(t)."""
        if self._t is None:
            raise ControllerError("reset the filter with an initial estimate first")
        if u is not None and t > self._t + 1e-12:
            self.predict(u, t - self._t)
        self._t = t
        if y is not None:
            self.correct(np.asarray(y, dtype=float), t)
        return self._x

    def _retract(self, dx: np.ndarray) -> np.ndarray:
        x = self.robot.state_integrate(self._x, dx) if self._add else self._x + dx
        try:
            return self.robot.project_state(x)
        except AssemblyError:  # a wild correction: keep the prediction
            return self._x


def _field(g: Any, u: np.ndarray, external: Any, t: float, x: np.ndarray) -> np.ndarray:
    return g(x, u, external)


def force_directions(
    robot: ParallelRobot,
    states: Sequence[np.ndarray],
    actions: Sequence[np.ndarray],
    bases: Sequence[np.ndarray],
    frame: str | int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """World directions F (3 x r) of an end-effector force that moves the robot, and the
    tangent input matrices U^T G_f F at each state ((N, d_X, r)).

    G_f = dg/df is exact (g is affine in the force: g(x, u, {frame: e_i}) - g(x, u)).
    Directions that move nothing at any of the states (the normal of a planar robot's
    plane) are left out, so that the force estimate stays observable.
    """
    dyn = dynamics_of(robot)
    frame = frame if frame is not None else robot.end_effector
    g_t = []
    for x, u, basis in zip(states, actions, bases, strict=True):
        base = dyn.g(x, u)
        cols = [dyn.g(x, u, {frame: np.eye(3)[i]}) - base for i in range(3)]
        g_t.append(basis.T @ np.column_stack(cols))
    g_t = np.array(g_t)
    _, sv, vt = np.linalg.svd(g_t.reshape(-1, 3), full_matrices=False)
    keep = sv > 1e-9 * max(sv[0], 1e-300)
    directions = vt[keep].T
    return directions, g_t @ directions
