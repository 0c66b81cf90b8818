"""Motions integrated under a torque profile, with their parameter sensitivities.

A :class:`TorqueProfile` is piecewise linear through knots; :func:`integrate`
rolls the forward dynamics x_dot = g(x, u) (paper Eq. 6) out under it with the
shared RK4 step (:func:`parallel_lqr.integration.rk4_step`), projecting the
state back onto the manifold F(x) = 0 (Eq. 3) after every step.

:func:`integrate_with_sensitivities` also returns X_k = dx_k/dp for the
parameters p of the actions.  It applies the same RK4 step to the state
augmented with its variational equation X_dot = g_x X + g_u U, with the exact
g_x, g_u of every stage (:meth:`ConstrainedDynamics.derivatives`): explicit
Runge-Kutta methods commute with differentiation, so this is exactly the
derivative of the discrete step.  The projection after each step contributes
its own derivative (:func:`projection_derivative`).

With ball joints (quaternions in q, nq != nv) :func:`integrate` moves the stages
along the robot's retraction (:meth:`ParallelRobot.state_integrate`), as the
simulator does, and the sensitivities through Pinocchio's ``dIntegrate``
(:func:`_lie_rk4_step`), in tangent coordinates (2 nv rows).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, DynamicsError, TrajectoryError
from parallel_lqr.integration import rk4_step

if TYPE_CHECKING:
    from parallel_lqr.planning.feedback import Feedback
    from parallel_lqr.robot import ParallelRobot

GRID_TOL = 1e-9
"""Tolerance [s] when checking that times fall on an integration grid."""


@dataclass(frozen=True)
class TorqueProfile:
    """Piecewise-linear actuator forces through knots.

    Attributes
    ----------
    times:
        Knot times (M,) [s], strictly increasing.
    values:
        Actuator forces at the knots (M, nu) [N m or N].
    """

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        values = np.asarray(self.values, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0):
            raise TrajectoryError(
                f"a torque profile needs at least 2 strictly increasing knot times, got {times}"
            )
        if values.shape[0] != times.size:
            raise TrajectoryError(
                f"{times.size} knot times but {values.shape[0]} rows of knot values"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @property
    def nu(self) -> int:
        return int(self.values.shape[1])

    def __call__(self, t: float) -> np.ndarray:
        """u(t), linear between knots, held outside [t0, tM] [N m or N]."""
        return self.sample(np.array([t]))[0]

    def sample(self, times: np.ndarray) -> np.ndarray:
        """u at many times (N,) -> (N, nu) [N m or N]."""
        times = np.asarray(times, dtype=float)
        return np.column_stack(
            [np.interp(times, self.times, self.values[:, j]) for j in range(self.nu)]
        )

    @property
    def peak(self) -> float:
        """max |u| over the profile (reached at a knot) [N m or N]."""
        return float(np.abs(self.values).max())


@dataclass(frozen=True)
class Rollout:
    """A motion integrated under a torque profile, on a uniform grid.

    Attributes
    ----------
    times:
        Grid times (N,) [s].
    states:
        States x = (q, v) (N, nx).
    actions:
        Actuator forces (N, nu) [N m or N], the profile sampled on the grid.
    signs:
        det Phi_r at each state (N,) [m^2 for the five-bar]
        (:meth:`ParallelRobot.singularity_sign`).
    diverged:
        True when the integration stopped early (non-finite state or failed
        projection); the arrays then end at the last good state.
    """

    times: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    signs: np.ndarray
    diverged: bool = False


def integrate(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float = 1e-3,
    *,
    feedback: Feedback | None = None,
    bound: np.ndarray | None = None,
) -> Rollout:
    """Integrate the forward dynamics under a torque profile (RK4 + projection).

    Parameters
    ----------
    robot:
        The robot.
    x_start:
        Initial state, on the manifold.
    profile:
        The actuator forces.
    duration:
        Length of the motion [s], a multiple of ``dt``.
    dt:
        Integration step [s]; the profile's knots should lie on its grid for
        the rollout to be exactly reproducible from the sampled actions.
    feedback:
        A stabilising law around a guess path (closed-loop rollout): the
        action at t_k is the profile's plus the law's at the state of t_(k-1),
        clipped to ``bound`` (:mod:`~parallel_lqr.planning.feedback`).  The
        rollout's ``actions`` are those applied, so that the open-loop rollout
        of a profile through them reproduces the motion.
    bound:
        Actuator bound |u| <= bound [N m or N] of the applied actions (with
        ``feedback``; default none).

    Raises
    ------
    TrajectoryError
        When ``duration`` is not a positive multiple of ``dt``.
    DynamicsError
        When ``x_start`` has the wrong shape or is off the state manifold.
    """
    check_grid(duration, dt, "duration")
    x_start = check_state(robot, x_start)
    return _rollout(robot, x_start, profile, duration, dt, None, feedback, bound)[0]


def integrate_with_sensitivities(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float,
    du_dp: np.ndarray,
    *,
    feedback: Feedback | None = None,
    bound: np.ndarray | None = None,
    with_actions: bool = False,
):
    """The rollout of :func:`integrate` and its sensitivities to P action parameters.

    Parameters
    ----------
    robot, x_start, profile, duration, dt, feedback, bound:
        As for :func:`integrate`.
    du_dp:
        Derivative of the profile's grid actions with respect to the
        parameters (N, nu, P) [N m or N per unit of parameter], N = duration /
        dt + 1.
    with_actions:
        Also return the derivative of the applied actions (N', nu, P), which
        with ``feedback`` includes the law's response to the state.

    Returns
    -------
    rollout, sensitivities[, action sensitivities]
        The rollout, and X_k = dx_k/dp (N', 2 nv, P) in tangent
        coordinates, tangent to the state manifold (F_x X_k = 0); N' < N when
        the rollout diverged.  With ball joints the RK4 stages and their
        derivatives go through Pinocchio's ``integrate`` and ``dIntegrate``.

    Raises
    ------
    TrajectoryError
        When ``duration`` is not a multiple of ``dt`` or ``du_dp`` has the
        wrong shape.
    DynamicsError
        When ``x_start`` has the wrong shape or is off the state manifold.
    """
    check_grid(duration, dt, "duration")
    n = int(round(duration / dt)) + 1
    if du_dp.ndim != 3 or du_dp.shape[:2] != (n, robot.nu):
        raise TrajectoryError(
            f"du_dp must have shape ({n}, {robot.nu}, P) (grid points x nu x parameters), "
            f"got {du_dp.shape}"
        )
    x_start = check_state(robot, x_start)
    rollout, sens, du = _rollout(robot, x_start, profile, duration, dt, du_dp, feedback, bound)
    return (rollout, sens, du) if with_actions else (rollout, sens)


def _stage(values: tuple, s: float, h: float):
    """The step-start, midpoint or step-end value for the RK4 stage at offset s [s].

    The profile is linear inside each step when its knots lie on the grid, so
    the midpoint action is the mean of the step's end actions.
    """
    return values[0] if s < 0.25 * h else values[1] if s < 0.75 * h else values[2]


def _rollout(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float,
    du_dp: np.ndarray | None,
    feedback: Feedback | None = None,
    bound: np.ndarray | None = None,
) -> tuple[Rollout, np.ndarray | None, np.ndarray | None]:
    n = int(round(duration / dt))
    times = dt * np.arange(n + 1)
    actions = profile.sample(times)
    nx, nq = robot.nx, robot.nq
    states = np.empty((n + 1, nx))
    signs = np.empty(n + 1)
    dyn = dynamics_of(robot)
    x = np.asarray(x_start, dtype=float)
    states[0], signs[0] = x, robot.singularity_sign(x[:nq])
    ndx = 2 * robot.nv
    sens = None if du_dp is None else np.zeros((n + 1, ndx, du_dp.shape[2]))
    du = None if du_dp is None else np.array(du_dp[: n + 1], dtype=float)
    law = None if feedback is None else _Law(robot, feedback, n, dt, bound)
    if law is not None:
        actions[0] = law.apply(0, actions[0], x, None if du is None else du[0], None)
    # quaternions (ball joints): stages move along the retraction, as in the simulator
    add = robot.state_integrate if robot.nq != robot.nv else None
    for k in range(n):
        if law is not None:  # the law at x_k acts at t_(k+1): known before this step
            d_next = None if du is None else du[k + 1]
            s_k = None if sens is None else sens[k]
            actions[k + 1] = law.apply(k, actions[k + 1], x, d_next, s_k)
        u = (actions[k], 0.5 * (actions[k] + actions[k + 1]), actions[k + 1])
        try:
            if sens is None:
                x = rk4_step(lambda s, y, u=u: dyn.g(y, _stage(u, s, dt)), 0.0, x, dt, add)
            elif add is not None:
                b = (du[k], 0.5 * (du[k] + du[k + 1]), du[k + 1])
                x, tangent = _lie_rk4_step(robot, dyn, x, sens[k], u, b, dt)
                z = np.concatenate([x, tangent.ravel()])
                shape = tangent.shape
                nx_z = nx
            else:
                b = (du[k], 0.5 * (du[k] + du[k + 1]), du[k + 1])
                shape = sens[k].shape

                def variational(s: float, z: np.ndarray, u=u, b=b, shape=shape) -> np.ndarray:
                    lin = dyn.derivatives(z[:nx], _stage(u, s, dt))
                    dz = lin.g_x @ z[nx:].reshape(shape) + lin.g_u @ _stage(b, s, dt)
                    return np.concatenate([lin.xdot, dz.ravel()])

                z = rk4_step(variational, 0.0, np.concatenate([x, sens[k].ravel()]), dt)
                x = z[:nx]
                nx_z = nx
            if not np.all(np.isfinite(x)):
                raise FloatingPointError
            x = robot.project_state(x)
            if sens is not None:
                sens[k + 1] = projection_derivative(robot, x) @ z[nx_z:].reshape(shape)
        except (AssemblyError, FloatingPointError, np.linalg.LinAlgError):
            m = k + 1
            rollout = Rollout(times[:m], states[:m], actions[:m], signs[:m], diverged=True)
            if sens is None:
                return rollout, None, None
            return rollout, sens[:m], du[:m]
        states[k + 1] = x
        signs[k + 1] = robot.singularity_sign(x[:nq])
    return Rollout(times, states, actions, signs), sens, du


class _Law:
    """The feedback of a closed-loop rollout on its grid (:class:`Feedback`):
    u_(k+1) = clip(u_nom,(k+1) - K_x,k (x_k (-) x_g,k) - K_u,k (u_k - u_nom,k))."""

    def __init__(self, robot: ParallelRobot, feedback: Feedback, n: int, dt: float, bound) -> None:
        self.robot = robot
        self.states, self.k_x, self.k_u = feedback.on_grid(robot, n, dt)
        self.bound = None if bound is None else np.asarray(bound, dtype=float)
        self.vector = robot.nq == robot.nv
        self.offset = None  # u_k - u_nom,k, and its derivative
        self.d_offset = None

    def apply(self, k: int, u_nom: np.ndarray, x: np.ndarray, du, sens) -> np.ndarray:
        """The action at t_(k+1) from the state x at t_k; the first call gives u_0, the
        nominal one (the law has no earlier state).  ``du`` (nu, P), the derivative of
        ``u_nom``, becomes that of the applied action, in place; ``sens`` = dx_k/dp."""
        robot = self.robot
        du_nom = None if du is None else du.copy()
        u = np.array(u_nom, dtype=float)
        if self.offset is not None:
            u -= self.k_x[k] @ robot.state_difference(self.states[k], x)
            u -= self.k_u[k] @ self.offset
            if du is not None:
                d_err = sens
                if not self.vector:  # d(x (-) x_g)/dx in tangent coordinates
                    d_err = sens.copy()
                    q_g, q = self.states[k][: robot.nq], x[: robot.nq]
                    jac = pin.dDifference(robot.model, q_g, q, pin.ArgumentPosition.ARG1)
                    d_err[: robot.nv] = jac @ sens[: robot.nv]
                du -= self.k_x[k] @ d_err + self.k_u[k] @ self.d_offset
        if self.bound is not None:
            clipped = np.abs(u) > self.bound
            u = np.clip(u, -self.bound, self.bound)
            if du is not None:
                du[clipped] = 0.0
        self.offset = u - u_nom
        self.d_offset = None if du is None else du - du_nom
        return u


def _lie_rk4_step(
    robot: ParallelRobot,
    dyn,
    x: np.ndarray,
    sens: np.ndarray,
    u: tuple,
    b: tuple,
    h: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step on the Lie group (stages through x (+) dx) and its derivative.

    With y = x (+) w, dy = D_x dx + D_w dw (Pinocchio's ``dIntegrate``, in
    tangent coordinates), so the sensitivities (2 nv x P) follow each stage:
    K_i = g_x(y_i) Y_i + g_u(y_i) B_i, Y_i = D_x X + D_w c_i h K_(i-1).
    """
    stages = ((0.0, 0), (0.5 * h, 1), (0.5 * h, 1), (h, 2))
    ks, dks = [], []
    y, dy = x, sens
    for i, (c, which) in enumerate(stages):
        if i:
            w = c * ks[-1]
            y = robot.state_integrate(x, w)
            d_x, d_w = robot.state_integrate_jacobians(x, w)
            dy = d_x @ sens + d_w @ (c * dks[-1])
        lin = dyn.derivatives(y, u[which])
        ks.append(lin.xdot)
        dks.append(lin.g_x @ dy + lin.g_u @ b[which])
    w = (h / 6.0) * (ks[0] + 2 * ks[1] + 2 * ks[2] + ks[3])
    dw = (h / 6.0) * (dks[0] + 2 * dks[1] + 2 * dks[2] + dks[3])
    d_x, d_w = robot.state_integrate_jacobians(x, w)
    return robot.state_integrate(x, w), d_x @ sens + d_w @ dw


def projection_derivative(robot: ParallelRobot, x: np.ndarray) -> np.ndarray:
    """Derivative (2 nv, 2 nv) of :meth:`ParallelRobot.project_state` at a state on the
    manifold, in tangent coordinates.

    [dq; dv] -> [P dq; (I - J^+ J) dv - J^+ d(J v)/dq P dq], P = I - Phi_q^+ Phi_q,
    which maps any perturbation into the tangent space (F_x X = 0).
    """
    nv, r = robot.nv, robot.constraint_rank
    f_x = robot.state_constraint_jacobian(x)  # (2 r, 2 nv): tangent coordinates
    phi_q, jv_q, j = f_x[:r, :nv], f_x[r:, :nv], f_x[r:, nv:]
    p_q = np.eye(nv) - np.linalg.pinv(phi_q) @ phi_q
    j_pinv = np.linalg.pinv(j)
    out = np.zeros((2 * nv, 2 * nv))
    out[:nv, :nv] = p_q
    out[nv:, :nv] = -j_pinv @ jv_q @ p_q
    out[nv:, nv:] = np.eye(nv) - j_pinv @ j
    return out


def check_state(robot: ParallelRobot, x: np.ndarray) -> np.ndarray:
    """``x`` as a float array, checked to lie on the state manifold (|F(x)| <= 1e-8).

    Raises
    ------
    DynamicsError
        When ``x`` has the wrong shape or is off the manifold.
    """
    x = np.asarray(x, dtype=float)
    robot.split(x)
    residual = float(np.linalg.norm(robot.state_constraint(x)))
    if residual > 1e-8:
        raise DynamicsError(
            f"the start state is not on the state manifold (|F(x)| = {residual:.3g}); "
            "project it first with robot.project_state(x)"
        )
    return x


def check_grid(value: float, step: float, what: str) -> None:
    """Raise :class:`TrajectoryError` unless ``value`` is a positive multiple of ``step`` [s]."""
    n = round(value / step)
    if n < 1 or abs(n * step - value) > GRID_TOL:
        raise TrajectoryError(f"{what} must be a positive multiple of the step {step:g} s")
