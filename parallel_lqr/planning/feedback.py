"""Stabilising feedback for closed-loop shooting.

Open-loop single shooting integrates the forward dynamics under the torque
knots alone.  On a robot with a light, fast subsystem (Cassie's foot crank) or
an unstable one (an acrobot balancing), a small change of a knot then moves the
end of the motion by a lot, and the search cannot steer it.  Closed-loop
shooting rolls the motion out under the knots *plus* a stabilising law around a
guess path (:class:`Feedback`), on the rollout's grid t_k = k h:

    u_(k+1) = clip(u_nom(t_(k+1)) - K_x,k (x_k (-) x_g(t_k)) - K_u,k (u_k - u_nom(t_k)), +-bound),

and records the actions it applied.  Each action is set from the state one
step earlier, so it is known before the step that uses it: the actions stay
piecewise linear between grid points, and the recorded reference (x_k, u_k) is
an exact forward-dynamics solution, reproduced by the open-loop rollout of its
own actions (:func:`~parallel_lqr.planning.rollout.integrate` with a
:class:`~parallel_lqr.planning.rollout.TorqueProfile` through them).  The
feedback only shapes the search: the reference a controller tracks is (x_k, u_k)
as recorded.

The gains are the discrete-time LQR of exactly that law, on the tangent-space
linearisation along the guess (paper Eqs. 29, 33) with the current action
deviation as an extra state.  A continuous design would not do: a light foot
crank puts the continuous closed-loop poles at thousands of rad/s, which a law
acting one 5 ms step late turns unstable.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError, PlanningError, TrajectoryError
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import continuous_basis
from parallel_lqr.weights import Weight, weights

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

SHOOTING_MODES = ("open-loop", "closed-loop")
"""How :func:`~parallel_lqr.planning.point_to_point.point_to_point_task` rolls motions out."""


@dataclass(frozen=True)
class Feedback:
    """The linearisation along a guess path, from which the law of a rollout is designed.

    The law of a closed-loop rollout on the grid t_k = k h is

        u_(k+1) = u_nom(t_(k+1)) - K_x,k (x_k (-) x_g(t_k)) - K_u,k (u_k - u_nom(t_k)),

    the discrete-time LQR of the linearisation with the actions linear between
    grid points and set one step ahead: the state (tangent coordinates
    xi = U^T dx) is augmented with the current action deviation, so the design
    is exact for the rollout's own action representation (:meth:`on_grid`).

    Attributes
    ----------
    times:
        Knot times (N,) [s], increasing, from 0.
    states:
        Guess states x_g at the knots (N, nx), on the state manifold.
    basis:
        Tangent bases U at the knots (N, 2 nv, d).
    A, B:
        Tangent-space linearisation at the knots (N, d, d) [1/s] and (N, d, nu)
        (paper Eq. 29).
    Q, R:
        Weights of the state (2 nv, 2 nv) and of the actions (nu, nu), per second.
    """

    times: np.ndarray
    states: np.ndarray
    basis: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    _designs: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0):
            raise TrajectoryError(
                f"a feedback needs at least 2 strictly increasing knot times, got {times.size}"
            )
        n = times.size
        arrays = {"states": 2, "basis": 3, "A": 3, "B": 3}
        for name, ndim in arrays.items():
            value = np.asarray(getattr(self, name), dtype=float)
            if value.ndim != ndim or value.shape[0] != n:
                raise TrajectoryError(
                    f"the feedback's {name} needs one entry per knot time ({n}), got shape "
                    f"{value.shape}"
                )
            if not np.all(np.isfinite(value)):
                raise TrajectoryError(f"the feedback's {name} must be finite")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "times", times)

    def check(self, robot: ParallelRobot) -> None:
        """Raise :class:`TrajectoryError` unless the sizes fit ``robot``."""
        if self.states.shape[1] != robot.nx or self.B.shape[2] != robot.nu:
            raise TrajectoryError(
                f"the feedback has states of size {self.states.shape[1]} and "
                f"{self.B.shape[2]} actions; {robot.name} needs {robot.nx} and {robot.nu}"
            )

    def on_grid(self, robot: ParallelRobot, n_steps: int, dt: float):
        """The law on the grid t_k = k dt, k = 0..n: guess states (n + 1, nx), state
        gains K_x (n + 1, nu, 2 nv) and action gains K_u (n + 1, nu, nu).

        The linearisation is interpolated linearly between knots (held past the
        last one) and discretised exactly over each step with the action linear
        in it (first-order hold); the Riccati recursion runs backwards from the
        stationary discrete solution at the end (the state cost alone when
        there is none).
        """
        self.check(robot)
        key = (int(n_steps), float(dt))
        if key not in self._designs:
            self._designs[key] = self._design(robot, int(n_steps), float(dt))
        return self._designs[key]

    def _design(self, robot: ParallelRobot, n: int, h: float):
        grid = h * np.arange(n + 1)
        states = self._sample(robot, grid)
        basis = _interp(self.times, self.basis, grid)
        mid = grid[:-1] + 0.5 * h
        a = _interp(self.times, self.A, mid)
        b = _interp(self.times, self.B, mid)
        d, nu = a.shape[1], b.shape[2]
        q_t = np.swapaxes(basis, 1, 2) @ self.Q @ basis
        # first-order hold: x(h) = Phi x + (G1 - G2) u_k + G2 u_(k+1), from one exponential
        block = np.zeros((n, d + 2 * nu, d + 2 * nu))
        block[:, :d, :d], block[:, :d, d : d + nu] = a, b
        block[:, d : d + nu, d + nu :] = np.eye(nu) / h
        e = scipy.linalg.expm(block * h)
        phi, g1, g2 = e[:, :d, :d], e[:, :d, d : d + nu], e[:, :d, d + nu :]
        az = np.zeros((n, d + nu, d + nu))
        az[:, :d, :d], az[:, :d, d:] = phi, g1 - g2
        bz = np.zeros((n, d + nu, nu))
        bz[:, :d], bz[:, d:] = g2, np.eye(nu)
        qz = np.zeros((n + 1, d + nu, d + nu))
        qz[:, :d, :d] = h * 0.5 * (q_t + np.swapaxes(q_t, 1, 2))
        rz = h * self.R
        try:
            s = scipy.linalg.solve_discrete_are(az[-1], bz[-1], qz[-1], rz)
        except (ValueError, np.linalg.LinAlgError):
            s = qz[-1]
        gains = np.zeros((n + 1, nu, d + nu))
        for k in range(n - 1, -1, -1):
            bs = bz[k].T @ s
            gains[k] = np.linalg.solve(rz + bs @ bz[k], bs @ az[k])
            s = qz[k] + az[k].T @ s @ (az[k] - bz[k] @ gains[k])
            s = 0.5 * (s + s.T)
        gains[n] = gains[n - 1]
        if not np.all(np.isfinite(gains)):
            raise PlanningError(
                f"closed-loop shooting: the feedback of {robot.name} along the guess is not "
                "finite; plan open loop instead",
                "no feedback",
            )
        k_x = gains[:, :, :d] @ np.swapaxes(basis, 1, 2)
        return states, k_x, gains[:, :, d:]

    def _sample(self, robot: ParallelRobot, grid: np.ndarray) -> np.ndarray:
        idx = np.clip(np.searchsorted(self.times, grid, side="right") - 1, 0, self.times.size - 2)
        w = np.clip((grid - self.times[idx]) / (self.times[idx + 1] - self.times[idx]), 0.0, 1.0)
        if robot.nq == robot.nv:
            return self.states[idx] + w[:, None] * (self.states[idx + 1] - self.states[idx])
        return np.array(
            [
                robot.state_interpolate(self.states[i], self.states[i + 1], s)
                for i, s in zip(idx, w, strict=True)
            ]
        )

    def window(self, start: float, stop: float) -> Feedback:
        """The part from ``start`` to ``stop`` [s] (the knots inside), in time from ``start``."""
        inside = np.flatnonzero((self.times >= start - 1e-9) & (self.times <= stop + 1e-9))
        if inside.size < 2:
            raise TrajectoryError(
                f"the window [{start:g}, {stop:g}] s holds fewer than 2 feedback knots"
            )
        take = slice(int(inside[0]), int(inside[-1]) + 1)
        return replace(
            self,
            times=self.times[take] - self.times[take][0],
            states=self.states[take],
            basis=self.basis[take],
            A=self.A[take],
            B=self.B[take],
            _designs={},
        )


def _interp(times: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Values (N, ...) linear between knot times, held outside, at the times ``at``."""
    idx = np.clip(np.searchsorted(times, at, side="right") - 1, 0, times.size - 2)
    w = np.clip((at - times[idx]) / (times[idx + 1] - times[idx]), 0.0, 1.0)
    w = w.reshape((-1,) + (1,) * (values.ndim - 1))
    return values[idx] + w * (values[idx + 1] - values[idx])


def guess_reference(
    robot: ParallelRobot, times: np.ndarray, path: list[np.ndarray], actions: np.ndarray
) -> Trajectory:
    """The guess path as a reference: configurations, velocities by differences, actions.

    Velocities are central differences of the path (tangent coordinates), zero
    at both ends, each projected onto the velocity constraint J v = 0.
    """
    times = np.asarray(times, dtype=float)
    if len(path) != times.size or actions.shape[0] != times.size:
        raise TrajectoryError(
            f"a guess needs one configuration and one action per time: {times.size} times, "
            f"{len(path)} configurations, {actions.shape[0]} actions"
        )
    step = np.diff(times)
    v = np.zeros((times.size, robot.nv))
    for k in range(1, times.size - 1):
        v[k] = robot.difference(path[k - 1], path[k + 1]) / (step[k - 1] + step[k])
    states = np.array(
        [robot.project_state(robot.state(q, vk)) for q, vk in zip(path, v, strict=True)]
    )
    return Trajectory(
        times, states, actions, robot.configuration_names, robot.actuated_names, {}
    ).for_robot(robot)


def lqr_feedback(
    robot: ParallelRobot,
    guess: Trajectory,
    *,
    k_q: Weight | None = None,
    k_v: Weight | None = None,
    k_u: Weight | None = None,
) -> Feedback:
    """The linearisation along a guess path and the LQR weights, as a :class:`Feedback`.

    The tangent bases are the trajectory LQR's (:func:`continuous_basis`,
    paper Eq. 33) and A~ = U_dot^T U + U^T g_x U, B~ = U^T g_u (Eq. 29); the
    guess need not satisfy the dynamics, since the law only steadies the
    search's rollouts around it.  Default weights: the robot's
    (:func:`~parallel_lqr.weights.weights`).

    Raises
    ------
    PlanningError
        ``reason = "no feedback"`` when the guess leaves the regular part of the
        manifold (the tangent bases are not defined there).
    """
    q_w, r_w = weights(robot, k_q, k_v, k_u)
    try:
        basis, basis_dot = continuous_basis(robot, guess)
    except ControllerError as exc:
        raise PlanningError(
            f"closed-loop shooting: no feedback along the guess path of {robot.name} ({exc}); "
            "plan open loop instead",
            "no feedback",
        ) from None
    derivatives = dynamics_of(robot).derivatives
    g_x = np.empty((guess.times.size, robot.ndx, robot.ndx))
    g_u = np.empty((guess.times.size, robot.ndx, robot.nu))
    for k, (x_k, u_k) in enumerate(zip(guess.states, guess.actions, strict=True)):
        lin = derivatives(x_k, u_k)
        g_x[k], g_u[k] = lin.g_x, lin.g_u
        if robot.nq != robot.nv:  # error dynamics of x (-) x_g(t): the transport term
            g_x[k] += robot.state_transport(x_k)
    u_t = np.swapaxes(basis, 1, 2)
    a = np.swapaxes(basis_dot, 1, 2) @ basis + u_t @ (g_x @ basis)
    return Feedback(guess.times - guess.times[0], guess.states, basis, a, u_t @ g_u, q_w, r_w)
