"""Tangent-space Kalman filters: the steady-state gain at a fixed point, the gain schedule
along a reference.

:class:`SteadyStateKalman` holds L from the dual discrete Riccati equation
(DARE) at a fixed point; :class:`TrajectoryKalman` runs the dual Riccati
equation forwards along a reference (the LQR's backwards).  Both carry the
end-effector force as a random-walk state along the directions that move the
robot, and both refuse a robot whose sensors fail the dual PBH test
(:mod:`parallel_lqr.observability`).  The shared prediction on the manifold is
:class:`~parallel_lqr.manifold_filter.ManifoldFilter`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from parallel_lqr.errors import ControllerError, NotObservableError
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.manifold_filter import (
    FORCE_NOISE,
    FORCE_WALK,
    PROCESS_NOISE,
    ManifoldFilter,
    discretize,
    force_directions,
    force_noise_matrix,
    kalman_gain,
    process_noise_matrix,
)
from parallel_lqr.observability import (
    Observability,
    observability_along,
    observability_report,
    refuse_unobservable,
    tangent_along,
)

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


def filter_dare(phi: np.ndarray, c: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The stabilizing a-priori covariance P of the dual DARE
    P = Phi P Phi^T - Phi P C^T (C P C^T + R)^-1 C P Phi^T + Q.

    scipy's ``solve_discrete_are(Phi^T, C^T, Q, R)`` first; when it refuses (its
    pencil has eigenvalues too close to the unit circle, as happens at a 1 ms period
    with slow modes), the structure-preserving doubling algorithm, which converges
    quadratically to the same solution.  Raises ``ValueError`` if neither does.
    """
    try:
        p = scipy.linalg.solve_discrete_are(phi.T, c.T, q, r)
    except (np.linalg.LinAlgError, ValueError):
        a, g, h = phi.T.copy(), c.T @ np.linalg.solve(r, c), q.copy()
        eye = np.eye(a.shape[0])
        for _ in range(200):
            w = eye + g @ h
            w_a = np.linalg.solve(w, a)
            h_new = h + a.T @ h @ w_a
            g = g + a @ np.linalg.solve(w, g) @ a.T
            a = a @ w_a
            done = np.abs(h_new - h).max() <= 1e-14 * max(1.0, np.abs(h_new).max())
            h = 0.5 * (h_new + h_new.T)
            if done:
                break
        p = h
    p = 0.5 * (p + p.T)
    s = c @ p @ c.T + r
    residual = phi @ p @ phi.T - phi @ p @ c.T @ np.linalg.solve(s, c @ p @ phi.T) + q - p
    if not np.isfinite(p).all() or np.abs(residual).max() > 1e-6 * max(1.0, np.abs(p).max()):
        raise ValueError("no stabilizing solution found")
    return p


@dataclass(frozen=True)
class KalmanResult:
    """A steady-state tangent-space Kalman filter, for inspection.

    Attributes
    ----------
    L:
        Gain in tangent coordinates (d_X x m): e^+ = e^- + L (y - h(x^-)).
    P:
        A-priori error covariance, the stabilizing solution of the dual DARE (d_X x d_X).
    Phi, C, Q, R:
        The discrete tangent-space problem at the sensor period.
    U:
        Tangent basis (2 nv x d_X).
    poles:
        Eigenvalues of the error dynamics (I - L C) Phi (inside the unit circle).
    dt:
        Sensor period [s].
    observability:
        The dual PBH report.
    A:
        The continuous-time error dynamics the filter was designed on: A~, with the
        force's random walk appended ([[A~, U^T G_f F], [0, 0]], d_X + r square).
    directions:
        World directions F (3 x r) of the estimated end-effector force (r = 0: none).
    x0, u0:
        The fixed point (nx) and its action (nu).
    """

    L: np.ndarray
    P: np.ndarray
    Phi: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    U: np.ndarray
    poles: np.ndarray
    dt: float
    observability: Observability
    A: np.ndarray | None = None
    directions: np.ndarray | None = None
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None


def _seen_forces(a: np.ndarray, g_f: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The force combinations (r x r') the sensors can tell apart at steady state.

    A constant force f is unobservable when some error e gives A~ e + G_f f = 0 and
    C~ e = 0 (the dual PBH test at lambda = 0 of the augmented system), e.g. a force
    the singular pose takes without any motion of the encoders' joints; those
    combinations are left out of the estimate, so the filter stays detectable.
    """
    d, r = g_f.shape
    block = np.block([[a, g_f], [c, np.zeros((c.shape[0], r))]])
    _, sv, vt = np.linalg.svd(block)
    scale = max(1.0, float(sv[0]))
    null = vt[np.concatenate([sv, np.zeros(d + r - sv.size)]) <= 1e-7 * scale]
    if not null.size:
        return np.eye(r)
    hidden = np.linalg.svd(null[:, d:], full_matrices=True)
    rank = int(np.sum(hidden[1] > 1e-9))
    return hidden[2][rank:].T


def _augment(a: np.ndarray, w: np.ndarray, g_f: np.ndarray, walk: float) -> tuple:
    """The error dynamics with the force as a random-walk state: [[A, G_f], [0, 0]]."""
    *lead, d, _ = a.shape
    r = g_f.shape[-1]
    a_aug = np.zeros((*lead, d + r, d + r))
    a_aug[..., :d, :d] = a
    a_aug[..., :d, d:] = g_f
    w_aug = np.zeros((*lead, d + r, d + r))
    w_aug[..., :d, :d] = w
    w_aug[..., d:, d:] = walk**2 * np.eye(r)
    return a_aug, w_aug


class SteadyStateKalman(ManifoldFilter):
    """Tangent-space Kalman filter with the steady-state gain at a fixed point.

    The filter's state is the tangent error e (d_X) and, unless ``force_walk`` is
    None, the end-effector force along the directions that move the robot
    (:func:`force_directions`, r of them) as a random walk:
    ``[e; f]_dot = [[A~, U^T G_f], [0, 0]] [e; f] + noise``.

    Parameters
    ----------
    robot:
        The robot (the filter's model).
    x0, u0:
        The fixed point (an :class:`~parallel_lqr.dynamics.Equilibrium` as ``x0`` alone).
    sensors:
        A :class:`Sensors`, or a choice for :func:`sensors_for`.
    process_noise:
        Acceleration noise sigma_a [rad/s^2 / sqrt(Hz)] on every joint.
    force_noise:
        White force noise sigma_f [N / sqrt(Hz)] at the end effector.
    force_walk:
        Random-walk intensity [N / s / sqrt(Hz)] of the estimated end-effector
        force; None: no force estimate.

    Raises
    ------
    NotObservableError
        When the dual PBH test fails, naming the mode and a sensor that would see it.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        x0: Any,
        u0: np.ndarray | None = None,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        force_noise: float = FORCE_NOISE,
        force_walk: float | None = FORCE_WALK,
    ) -> None:
        super().__init__(robot, sensors)
        if u0 is None and hasattr(x0, "u"):
            x0, u0 = x0.x, x0.u
        x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
        a, _, basis = tangent_linearization(robot, x0, u0)
        c = self.sensors.jacobian(x0) @ basis
        report = observability_report(robot, x0, a, c, basis, self.sensors)
        refuse_unobservable(report, f"Kalman filter of {robot.name}")
        dt = 1.0 / self.sensors.rate
        w_full = process_noise_matrix(robot, process_noise)
        if force_noise:
            w_full = w_full + force_noise_matrix(robot, x0, u0, force_noise)
        w = basis.T @ w_full @ basis
        d = a.shape[0]
        if force_walk is not None and self._frame is not None:
            self._directions, g_f = force_directions(robot, [x0], [u0], [basis], self._frame)
            seen = _seen_forces(a, g_f[0], c)
            self._directions, g_f = self._directions @ seen, g_f @ seen
            a, w = _augment(a, w, g_f[0], force_walk)
            c = np.hstack([c, np.zeros((c.shape[0], self._directions.shape[1]))])
        phi, qd = discretize(a, w, dt)
        r = self.sensors.R
        try:
            p = filter_dare(phi, c, qd, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise NotObservableError(
                f"Kalman filter of {robot.name}: the dual Riccati equation has no "
                f"stabilizing solution ({exc})"
            ) from None
        gain = kalman_gain(p, c, r)
        poles = np.linalg.eigvals((np.eye(a.shape[0]) - gain @ c) @ phi)
        self.result = KalmanResult(
            gain, p, phi, c, qd, r, basis, poles, dt, report, a, self._directions, x0, u0
        )
        self._correction = basis @ gain[:d]  # 2 nv x m
        self._force_gain = gain[d:]
        self.reset(x0)

    @property
    def covariance(self) -> np.ndarray:
        """U P U^T, the a-priori covariance of the state in R^{2 nv} (tangent space at x0)."""
        u = self.result.U
        d = u.shape[1]
        return u @ self.result.P[:d, :d] @ u.T

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        innovation = y - self.sensors.h(self._x)
        if self._phi.size:
            self._phi = self._phi + self._force_gain @ innovation
        self._x = self._retract(self._correction @ innovation)
        return self._x


@dataclass(frozen=True)
class TrajectoryKalmanResult:
    """The gain schedule of a :class:`TrajectoryKalman` at the reference knots.

    Attributes
    ----------
    times:
        Knot times (N,) [s] (spaced at the sensor period).
    L:
        Gains (N, d_X + r, m): tangent error first, then the force along its r directions.
    P:
        A-priori covariances (N, d_X + r, d_X + r) of the forward dual Riccati recursion.
    U:
        The continuous tangent basis (N, 2 nv, d_X).
    observability:
        The frozen-time dual PBH report of the worst knot.
    timings:
        Wall time [s] of the synthesis: ``linearisation`` (skipped when an LQR's is
        reused), ``riccati`` and ``total``.
    A:
        The continuous-time error dynamics at the knots (N, d_X + r, d_X + r), the
        force's random walk appended as in :class:`KalmanResult`.
    C:
        Measurement matrices [H(x_ref) U, 0] at the knots (N, m, d_X + r).
    directions:
        World directions F (3 x r) of the estimated end-effector force.
    """

    times: np.ndarray
    L: np.ndarray
    P: np.ndarray
    U: np.ndarray
    observability: Observability
    timings: dict[str, float] = field(default_factory=dict)
    A: np.ndarray | None = None
    C: np.ndarray | None = None
    directions: np.ndarray | None = None


class TrajectoryKalman(ManifoldFilter):
    """Tangent-space Kalman filter along a reference: the dual Riccati recursion forwards.

    The error e = U(t)^T (x (-) x_ref(t)) follows the LQR's A~(t) (Eq. 29),
    with the end-effector force as a random-walk state as in
    :class:`SteadyStateKalman`; the recursion P_{k+1} = Phi_k (I - L_k C_k)
    P_k Phi_k^T + Q_k (Phi_k, Q_k exact over each knot interval with A~ at its
    midpoint, C_k = H(x_ref) U_k) starts from the steady-state P at the first
    knot when it is a held equilibrium, else from Q_0.  Beyond the reference
    the last gain is held.

    Parameters
    ----------
    robot, reference:
        The robot and the reference (knots at the sensor period).
    sensors, process_noise, force_noise, force_walk:
        As for :class:`SteadyStateKalman`.
    lqr:
        A :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` along the same reference,
        whose basis and A~ are reused (else they are computed here).
    """

    def __init__(
        self,
        robot: ParallelRobot,
        reference: Trajectory,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        force_noise: float = FORCE_NOISE,
        force_walk: float | None = FORCE_WALK,
        lqr: Any = None,
    ) -> None:
        import time

        start = time.perf_counter()
        super().__init__(robot, sensors)
        times = reference.times
        dt = 1.0 / self.sensors.rate
        steps = np.diff(times)
        if not np.allclose(steps, dt, rtol=1e-6, atol=1e-12):
            raise ControllerError(
                f"the reference's knots must be spaced at the sensor period {dt:g} s "
                f"(got {steps.min():g} to {steps.max():g} s); resample it or change the rate"
            )
        if lqr is not None:
            a_all, u_all = lqr.result.A, lqr.result.U
        else:
            a_all, u_all = tangent_along(robot, reference)
        t_lin = time.perf_counter()
        report = observability_along(robot, reference, self.sensors, linearization=(a_all, u_all))
        refuse_unobservable(report, f"trajectory Kalman filter of {robot.name}")
        c_all = np.array([self.sensors.jacobian(x) for x in reference.states]) @ u_all
        w = process_noise_matrix(robot, process_noise)
        w_knots = np.array(
            [
                w + force_noise_matrix(robot, x, u, force_noise) if force_noise else w
                for x, u in zip(reference.states, reference.actions, strict=True)
            ]
        )
        w_all = np.swapaxes(u_all, 1, 2) @ w_knots @ u_all
        n, d = times.size, robot.state_dim
        if force_walk is not None and self._frame is not None:
            self._directions, g_f = force_directions(
                robot, reference.states, reference.actions, u_all, self._frame
            )
            seen = _seen_forces(a_all[0], g_f[0], c_all[0])
            self._directions, g_f = self._directions @ seen, g_f @ seen
            a_all, w_all = _augment(a_all, w_all, g_f, force_walk)
            zeros = np.zeros((n, c_all.shape[1], self._directions.shape[1]))
            c_all = np.concatenate([c_all, zeros], axis=2)
        t_riccati = time.perf_counter()
        phi, qd = discretize(0.5 * (a_all[:-1] + a_all[1:]), 0.5 * (w_all[:-1] + w_all[1:]), dt)
        r = self.sensors.R
        n_aug = a_all.shape[1]
        p = qd[0]
        x0, u0 = reference.states[0], reference.actions[0]
        if np.linalg.norm(x0[robot.nq :]) < 1e-9 and np.linalg.norm(self._dyn.g(x0, u0)) < 1e-7:
            phi0, q0 = discretize(a_all[0], w_all[0], dt)
            try:
                p = filter_dare(phi0, c_all[0], q0, r)
            except (np.linalg.LinAlgError, ValueError):
                p = qd[0]
        p_all = np.empty((n, n_aug, n_aug))
        l_all = np.empty((n, n_aug, self.sensors.size))
        eye = np.eye(n_aug)
        for k in range(n):
            p_all[k] = p = 0.5 * (p + p.T)
            l_all[k] = gain = kalman_gain(p, c_all[k], r)
            if k < n - 1:
                post = (eye - gain @ c_all[k]) @ p
                p = phi[k] @ post @ phi[k].T + qd[k]
        if not np.isfinite(p_all).all():
            raise ControllerError("the filter's Riccati recursion is not finite")
        end = time.perf_counter()
        timings = {"linearisation": t_lin - start, "riccati": end - t_riccati, "total": end - start}
        self.result = TrajectoryKalmanResult(
            times, l_all, p_all, u_all, report, timings, a_all, c_all, self._directions
        )
        self.reference = reference
        self._corrections = u_all @ l_all[:, :d]  # (N, 2 nv, m)
        self._force_gains = l_all[:, d:]
        self._t0, self._n = float(times[0]), n
        self.reset(reference.states[0], float(times[0]))

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        k = min(max(int(round((t - self._t0) * self.sensors.rate)), 0), self._n - 1)
        innovation = y - self.sensors.h(self._x)
        if self._phi.size:
            self._phi = self._phi + self._force_gains[k] @ innovation
        self._x = self._retract(self._corrections[k] @ innovation)
        return self._x
