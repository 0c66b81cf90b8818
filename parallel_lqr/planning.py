"""Dynamically feasible reference trajectories by single shooting.

A reference x0(t), u0(t) for the trajectory LQR (paper Eq. 7) must satisfy the
loop closures F(x) = 0 (Eq. 3) and the dynamics x_dot = g(x, u) (Eq. 6) at
every instant, forward singularities included.  Planners that invert the
dynamics cannot produce such references across a forward singularity (the
inverse dynamics has no bounded solution there), so this module only ever
integrates the *forward* dynamics: a torque profile u(t) is chosen, the state
is integrated from x_start, and the profile is tuned until the motion reaches
a goal.  Whatever the optimiser returns is feasible by construction; the goal
is what may or may not be met (:attr:`PlanResult.success`).

* The torque profile (:class:`TorqueProfile`) is piecewise linear through M
  knots, uniformly spaced over [0, tf], each entry held within +-bound.  A
  piecewise-linear profile stays within the bound everywhere, and, with knots
  on the integration grid, it is reproduced *exactly* by the linear
  interpolation of :meth:`Trajectory.at` between the stored 1 ms samples, so
  the stored reference is the integrated motion, not an approximation of it.
* The integrator is classical RK4 with a fixed step, the state projected back
  onto the manifold after each step (:meth:`ParallelRobot.project_state`).  It
  is private to this module for now.
* The goal is a list of terms, each returning residuals scaled by their
  tolerance (|r| <= 1 means met): :class:`FrameGoal` (a frame's position,
  velocity, height or speed at a given time), :class:`ModeVisit` (the sign
  of det Phi_r, which changes at each forward-singularity crossing, must reach
  a given value inside a time window) and :class:`JointRange` (a path
  constraint on a joint).  scipy's ``least_squares`` (trust-region
  reflective, bounds on the knots) minimises their squares plus a small
  penalty on the knots.
* Its Jacobian costs one rollout, whatever the number of knots: the
  sensitivities dx_k/dz are integrated along the rollout from the exact
  g_x, g_u (:meth:`ConstrainedDynamics.derivatives`) through the RK4 stages
  and the projection, and the goal terms are differentiated along them.
* For speed the search integrates with a coarser step (``search_dt``, 5 ms
  for the throw); the result is then integrated again with ``dt`` (1 ms) and
  the goal re-checked, and, if the finer rollout misses it, the optimiser is
  run again at ``dt`` from there.

:func:`singularity_crossings` finds where a trajectory crosses the
forward-singularity locus, and :func:`throw_task` is the five-bar
weight-throwing problem in the spirit of the paper's Fig. 6 (Section VI-B).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin
import scipy.optimize

from parallel_lqr.errors import AssemblyError, DynamicsError, TrajectoryError
from parallel_lqr.robot import LWA
from parallel_lqr.trajectory import Trajectory

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

GRID_TOL = 1e-9
"""Tolerance [s] when checking that times fall on an integration grid."""

_DIVERGED = 1e6
"""Residual value returned for a rollout that left the manifold or overflowed."""


# --------------------------------------------------------------------- records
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
        """u(t), linear between knots, held outside [t0, tM] [N m]."""
        return self.sample(np.array([t]))[0]

    def sample(self, times: np.ndarray) -> np.ndarray:
        """u at many times (N,) -> (N, nu) [N m]."""
        times = np.asarray(times, dtype=float)
        return np.column_stack(
            [np.interp(times, self.times, self.values[:, j]) for j in range(self.nu)]
        )

    @property
    def peak(self) -> float:
        """max |u| over the profile (reached at a knot) [N m]."""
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
        Actuator forces (N, nu) [N m], the profile sampled on the grid.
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


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`plan_shooting`.

    Attributes
    ----------
    trajectory:
        The reference x0(t), u0(t) integrated with the fine step ``dt``;
        ``meta`` records the planner settings, the goal residuals and the
        crossings.
    profile:
        The optimised torque profile.
    crossings:
        Times of the forward-singularity crossings [s]
        (:func:`singularity_crossings`).
    cost:
        0.5 * sum of squared residuals (goal and effort penalty) of the final
        rollout.
    goal_residuals:
        The goal terms' residuals, scaled by their tolerances, on the final
        rollout.
    success:
        True when every goal residual is at most 1 in magnitude.
    evaluations:
        Number of rollouts integrated (all steps included).
    wall_time:
        Planning time [s].
    message:
        The optimiser's termination message.
    seed:
        Seed of the random perturbation of the initial knots.
    """

    trajectory: Trajectory
    profile: TorqueProfile
    crossings: tuple[float, ...]
    cost: float
    goal_residuals: np.ndarray
    success: bool
    evaluations: int
    wall_time: float
    message: str
    seed: int

    @property
    def peak_action(self) -> float:
        """max |u| along the reference [N m]."""
        return float(np.abs(self.trajectory.actions).max())


# ----------------------------------------------------------------- goal terms
class GoalTerm(Protocol):
    """A part of the goal: residuals scaled by their tolerance (|r| <= 1: met)."""

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray: ...


@dataclass(frozen=True)
class FrameGoal:
    """Position, velocity, height or speed of a frame at one instant.

    Every target is optional; each one given adds residuals
    (value - target) / tolerance, or a one-sided hinge for ``min_height`` and
    ``min_speed``.

    Attributes
    ----------
    frame:
        Frame name (e.g. ``"end_effector"``).
    time:
        When [s]; ``None`` for the end of the motion (a time off the grid
        takes the nearest grid point).
    position:
        World position target (3,) [m]; NaN entries are free.
    velocity:
        World linear velocity target of the frame origin (3,) [m/s]; NaN
        entries are free.
    min_height:
        Lower bound on the height, the coordinate along -gravity [m].
    min_speed:
        Lower bound on the speed |velocity| [m/s].
    position_tol:
        Tolerance on positions and height [m].
    velocity_tol:
        Tolerance on velocities and speed [m/s].
    """

    frame: str = "end_effector"
    time: float | None = None
    position: tuple[float, ...] | None = None
    velocity: tuple[float, ...] | None = None
    min_height: float | None = None
    min_speed: float | None = None
    position_tol: float = 0.01
    velocity_tol: float = 0.05

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        k = _grid_index(rollout, self.time)
        if k is None:  # the rollout diverged before this instant
            return np.full(self.size, _DIVERGED)
        pos, vel = frame_motion(robot, self.frame, rollout.states[k])
        out: list[float] = []
        if self.position is not None:
            target = np.asarray(self.position, dtype=float)
            free = np.isnan(target)
            out.extend(np.where(free, 0.0, pos - np.nan_to_num(target)) / self.position_tol)
        if self.velocity is not None:
            target = np.asarray(self.velocity, dtype=float)
            free = np.isnan(target)
            out.extend(np.where(free, 0.0, vel - np.nan_to_num(target)) / self.velocity_tol)
        if self.min_height is not None:
            up = _up(robot)
            out.append(max(0.0, self.min_height - float(up @ pos)) / self.position_tol)
        if self.min_speed is not None:
            out.append(max(0.0, self.min_speed - float(np.linalg.norm(vel))) / self.velocity_tol)
        return np.asarray(out)

    @property
    def size(self) -> int:
        return (
            3 * (self.position is not None)
            + 3 * (self.velocity is not None)
            + (self.min_height is not None)
            + (self.min_speed is not None)
        )


@dataclass(frozen=True)
class ModeVisit:
    """The motion must visit an assembly mode, by a margin, within a time window.

    The mode is the sign of det Phi_r relative to its sign at the start
    (+1: the starting mode, -1: the other one); it flips at every crossing of
    the forward-singularity locus.  The residual is
    max(0, margin - max_t mode * sign0 * det Phi_r(t)) / tol over the window,
    so a visit to the other mode followed by a visit back forces at least two
    crossings.

    Attributes
    ----------
    mode:
        +1 or -1.
    start, stop:
        The window [s]; ``None`` for the start and the end of the motion.
        ``start = stop`` asks for the mode at that instant.
    margin:
        How deep into the mode det Phi_r must go [m^2 for the five-bar];
        keeps the visit from being a grazing touch of the locus.
    tol:
        Tolerance on the margin [same units].
    """

    mode: int
    start: float | None = None
    stop: float | None = None
    margin: float = 0.1
    tol: float = 0.01

    def __post_init__(self) -> None:
        if self.mode not in (-1, 1):
            raise TrajectoryError(f"ModeVisit.mode must be +1 or -1, got {self.mode!r}")
        if self.margin <= 0 or self.tol <= 0:
            raise TrajectoryError(
                f"ModeVisit margin and tol must be positive, got {self.margin}, {self.tol}"
            )

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        t = rollout.times
        if rollout.diverged:
            return np.array([_DIVERGED])
        start = t[0] if self.start is None else self.start
        stop = t[-1] if self.stop is None else self.stop
        inside = (t >= start - GRID_TOL) & (t <= stop + GRID_TOL)
        if not inside.any():
            inside[int(np.argmin(np.abs(t - start)))] = True
        sign0 = np.sign(rollout.signs[0]) or 1.0
        depth = float(np.max(self.mode * sign0 * rollout.signs[inside]))
        return np.array([max(0.0, self.margin - depth) / self.tol])


@dataclass(frozen=True)
class JointRange:
    """A joint must stay within [lower, upper] over a time window (a path constraint).

    Keeping a passive joint away from 0 and pi keeps its leg off its serial
    (inverse) singularity, so the motion stays in one working mode.  The
    residual is the largest violation over the window, over ``tol``.

    Attributes
    ----------
    joint:
        Joint name.
    lower, upper:
        Bounds [rad or m].
    start, stop:
        The window [s]; ``None`` for the start and the end of the motion.
    tol:
        Tolerance on the violation [rad or m].
    """

    joint: str
    lower: float = -np.inf
    upper: float = np.inf
    start: float | None = None
    stop: float | None = None
    tol: float = 0.01

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        if self.joint not in robot.joint_names:
            raise TrajectoryError(
                f"JointRange: unknown joint {self.joint!r}; joints are: "
                f"{', '.join(robot.joint_names)}"
            )
        if rollout.diverged:
            return np.array([_DIVERGED])
        idx = robot.model.joints[robot.model.getJointId(self.joint)].idx_q
        t = rollout.times
        start = t[0] if self.start is None else self.start
        stop = t[-1] if self.stop is None else self.stop
        inside = (t >= start - GRID_TOL) & (t <= stop + GRID_TOL)
        values = rollout.states[inside, idx]
        if values.size == 0:
            return np.zeros(1)
        violation = np.maximum(self.lower - values, values - self.upper).max()
        return np.array([max(0.0, float(violation)) / self.tol])


Goal = Sequence[GoalTerm] | Callable[["ParallelRobot", Rollout], np.ndarray]
"""Goal terms, or one callable (robot, rollout) -> scaled residuals."""


# ----------------------------------------------------------------- kinematics
def frame_motion(
    robot: ParallelRobot, frame: str | int, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World position [m] and linear velocity [m/s] of a frame's origin at state x."""
    q, v = robot.split(x)
    fid = frame if isinstance(frame, int) else robot.frame_id(frame)
    data = _kin_data(robot)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    jac = pin.getFrameJacobian(robot.model, data, fid, LWA)
    return data.oMf[fid].translation.copy(), jac[:3] @ v


_KIN_DATA: weakref.WeakKeyDictionary[ParallelRobot, pin.Data] = weakref.WeakKeyDictionary()


def _kin_data(robot: ParallelRobot) -> pin.Data:
    """A Pinocchio data object of this module's own, so that callers' data stay untouched."""
    if robot not in _KIN_DATA:
        _KIN_DATA[robot] = robot.model.createData()
    return _KIN_DATA[robot]


def _up(robot: ParallelRobot) -> np.ndarray:
    g = np.asarray(robot.model.gravity.linear, dtype=float)
    norm = float(np.linalg.norm(g))
    return -g / norm if norm > 0 else np.array([0.0, 0.0, 1.0])


def lowest_configuration(
    robot: ParallelRobot,
    frame: str = "end_effector",
    guess: np.ndarray | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> np.ndarray:
    """The assembled configuration that puts a frame lowest (along gravity).

    Minimises the frame's height over Phi(q) = 0, within optional joint
    bounds, with SLSQP from ``guess`` (default: the first pose), then projects
    the result onto the closures.  Bounds on passive joints pick a working
    mode: without them the optimum of a five-bar is the workspace corner with
    both legs stretched, a serial singularity of both legs.

    Parameters
    ----------
    robot:
        The robot.
    frame:
        The frame to lower.
    guess:
        Starting configuration (projected first).
    bounds:
        Joint name -> (lower, upper) [rad or m].

    Raises
    ------
    AssemblyError
        When the optimum does not assemble.
    TrajectoryError
        For unknown joints or when SLSQP fails.
    """
    up = _up(robot)
    q0 = robot.pose() if guess is None else robot.project_configuration(guess)
    box = [(None, None)] * robot.nq
    for joint, (lo, hi) in (bounds or {}).items():
        if joint not in robot.joint_names:
            raise TrajectoryError(
                f"lowest_configuration: unknown joint {joint!r}; joints are: "
                f"{', '.join(robot.joint_names)}"
            )
        idx = robot.model.joints[robot.model.getJointId(joint)].idx_q
        box[idx] = (float(lo), float(hi))
        q0[idx] = float(np.clip(q0[idx], lo, hi))

    def height(q: np.ndarray) -> float:
        return float(up @ robot.frame_position(frame, q))

    res = scipy.optimize.minimize(
        height,
        q0,
        method="SLSQP",
        bounds=box,
        constraints=[{"type": "eq", "fun": robot.residual, "jac": robot.constraint_jacobian}],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    if not res.success:
        raise TrajectoryError(
            f"the lowest configuration of {frame!r} was not found: SLSQP said {res.message!r}"
        )
    return robot.project_configuration(res.x)


# ----------------------------------------------------------------- integrator
def _rk4_rollout(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float,
) -> Rollout:
    """Fixed-step RK4 under ``profile``, projecting onto the manifold after each step.

    The profile is linear inside each step when its knots lie on the grid, so
    the midpoint action is the mean of the step's end actions.
    """
    return _rk4(robot, x_start, profile, duration, dt, None)[0]


def _rk4(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float,
    du_dp: np.ndarray | None,
) -> tuple[Rollout, np.ndarray | None]:
    """The RK4 rollout and, when ``du_dp`` is given, its parameter sensitivities.

    ``du_dp`` (N, nu, P) is the derivative of the grid actions with respect
    to P parameters.  The sensitivities X_k = dx_k/dp (N, nx, P) follow the
    same RK4 stages, with the exact g_x, g_u of every stage
    (:meth:`ConstrainedDynamics.derivatives`), and the projection after each
    step contributes its derivative on the manifold,

        [dq; dv] -> [P dq; (I - J^+ J) dv - J^+ d(J v)/dq P dq],  P = I - Phi_q^+ Phi_q,

    which keeps X_k in the tangent space (F_x X_k = 0).
    """
    n = int(round(duration / dt))
    times = dt * np.arange(n + 1)
    actions = profile.sample(times)
    states = np.empty((n + 1, robot.nx))
    signs = np.empty(n + 1)
    nq = robot.nq
    dyn = robot.dynamics
    x = np.asarray(x_start, dtype=float)
    states[0], signs[0] = x, robot.singularity_sign(x[:nq])
    sens = None
    if du_dp is not None:
        sens = np.zeros((n + 1, robot.nx, du_dp.shape[2]))
    half = 0.5 * dt
    for k in range(n):
        u0, u1 = actions[k], actions[k + 1]
        um = 0.5 * (u0 + u1)
        try:
            if sens is None:
                k1 = dyn.g(x, u0)
                k2 = dyn.g(x + half * k1, um)
                k3 = dyn.g(x + half * k2, um)
                k4 = dyn.g(x + dt * k3, u1)
            else:
                xs = sens[k]
                b0, b1 = du_dp[k], du_dp[k + 1]
                bm = 0.5 * (b0 + b1)
                lin = dyn.derivatives(x, u0)
                k1, d1 = lin.xdot, lin.g_x @ xs + lin.g_u @ b0
                lin = dyn.derivatives(x + half * k1, um)
                k2, d2 = lin.xdot, lin.g_x @ (xs + half * d1) + lin.g_u @ bm
                lin = dyn.derivatives(x + half * k2, um)
                k3, d3 = lin.xdot, lin.g_x @ (xs + half * d2) + lin.g_u @ bm
                lin = dyn.derivatives(x + dt * k3, u1)
                k4, d4 = lin.xdot, lin.g_x @ (xs + dt * d3) + lin.g_u @ b1
                ys = xs + (dt / 6.0) * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not np.all(np.isfinite(x)):
                raise FloatingPointError
            x = robot.project_state(x)
            if sens is not None:
                sens[k + 1] = _projection_derivative(robot, x) @ ys
        except (AssemblyError, FloatingPointError, np.linalg.LinAlgError):
            m = k + 1
            rollout = Rollout(times[:m], states[:m], actions[:m], signs[:m], diverged=True)
            return rollout, None if sens is None else sens[:m]
        states[k + 1] = x
        signs[k + 1] = robot.singularity_sign(x[:nq])
    return Rollout(times, states, actions, signs), sens


def _projection_derivative(robot: ParallelRobot, x: np.ndarray) -> np.ndarray:
    """Derivative of :meth:`ParallelRobot.project_state` at a state on the manifold."""
    nq, r = robot.nq, robot.constraint_rank
    f_x = robot.state_constraint_jacobian(x)
    phi_q, jv_q, j = f_x[:r, :nq], f_x[r:, :nq], f_x[r:, nq:]
    p_q = np.eye(nq) - np.linalg.pinv(phi_q) @ phi_q
    j_pinv = np.linalg.pinv(j)
    out = np.zeros((robot.nx, robot.nx))
    out[:nq, :nq] = p_q
    out[nq:, :nq] = -j_pinv @ jv_q @ p_q
    out[nq:, nq:] = np.eye(robot.nv) - j_pinv @ j
    return out


def _sign_gradients(robot: ParallelRobot, states: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d(det Phi_r)/dq at each state (N, nq), by central differences."""
    nq = robot.nq
    out = np.empty((states.shape[0], nq))
    eye = np.eye(nq)
    for k, x in enumerate(states):
        q = x[:nq]
        for i in range(nq):
            out[k, i] = (
                robot.singularity_sign(q + h * eye[i]) - robot.singularity_sign(q - h * eye[i])
            ) / (2 * h)
    return out


def integrate(
    robot: ParallelRobot,
    x_start: np.ndarray,
    profile: TorqueProfile,
    duration: float,
    dt: float = 1e-3,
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
    """
    _check_grid(duration, dt, "duration")
    return _rk4_rollout(robot, _check_state(robot, x_start), profile, duration, dt)


# -------------------------------------------------------------- crossings
def singularity_crossings(robot: ParallelRobot, trajectory: Trajectory | Rollout) -> list[float]:
    """Times where det Phi_r changes sign along a trajectory [s].

    Each crossing is refined by linear interpolation of det Phi_r between the
    two knots that bracket it.  Knots where it is exactly zero are skipped, so
    a touch of the locus without a change of sign is not a crossing.
    """
    times = np.asarray(trajectory.times, dtype=float)
    if isinstance(trajectory, Rollout):
        signs = trajectory.signs
    else:
        signs = np.array([robot.singularity_sign(x[: robot.nq]) for x in trajectory.states])
    nz = np.flatnonzero(signs != 0.0)
    out: list[float] = []
    for a, b in zip(nz[:-1], nz[1:], strict=True):
        sa, sb = signs[a], signs[b]
        if np.sign(sa) != np.sign(sb):
            out.append(float(times[a] + (times[b] - times[a]) * sa / (sa - sb)))
    return out


# ------------------------------------------------------------------- planner
def plan_shooting(
    robot: ParallelRobot,
    x_start: np.ndarray,
    goal: Goal,
    duration: float,
    n_knots: int,
    *,
    bound: float | np.ndarray | None = None,
    initial: np.ndarray | None = None,
    fixed_knots: Sequence[int] = (),
    perturbation: float = 0.0,
    seed: int = 0,
    dt: float = 1e-3,
    search_dt: float | None = None,
    effort_weight: float = 1e-3,
    max_iterations: int = 50,
    progress: bool = False,
    meta: dict | None = None,
) -> PlanResult:
    """Plan a feasible reference by single shooting on a piecewise-linear torque profile.

    Parameters
    ----------
    robot:
        The robot.
    x_start:
        Initial state, on the manifold (e.g. ``robot.state(q)`` for rest).
    goal:
        Goal terms (:class:`FrameGoal`, :class:`ModeVisit`, or any object with
        ``residuals(robot, rollout)``), or one callable (robot, rollout) ->
        residuals; residuals are scaled by their tolerances.
    duration:
        Motion length tf [s].
    n_knots:
        Number M of torque knots, uniformly spaced over [0, tf]; the spacing
        must be a multiple of ``dt`` and of ``search_dt``.
    bound:
        Actuator bound |u| <= bound [N m], a number or one per actuator;
        default the URDF effort limits of the actuated joints.
    initial:
        Initial knot values (M, nu) [N m]; default zeros.  Clipped to the bound.
    fixed_knots:
        Indices of knots kept at their initial values (e.g. ``(0,)`` with the
        holding action, for a start in equilibrium).
    perturbation:
        Standard deviation of a Gaussian perturbation added to the initial
        knots, as a fraction of the bound (breaks symmetries of the guess).
    seed:
        Seed of that perturbation.
    dt:
        Integration step of the returned reference [s].
    search_dt:
        Integration step during the search [s] (default ``dt``).
    effort_weight:
        Weight of the penalty on the knots (scaled by the bound), which picks
        a low-effort profile among those meeting the goal.
    max_iterations:
        Cap on the optimiser's iterations (scipy's ``max_nfev``) per stage.
    progress:
        Show a tqdm progress bar of the rollouts.
    meta:
        Extra entries for the trajectory's metadata.

    Returns
    -------
    PlanResult
        ``success`` tells whether the goal is met on the ``dt`` rollout; the
        reference is feasible either way.

    Raises
    ------
    TrajectoryError
        For inconsistent sizes, steps or bounds, and when scipy fails.
    DynamicsError
        When ``x_start`` has the wrong shape or is off the state manifold.
    """
    started = time.perf_counter()
    x_start = _check_state(robot, x_start)
    if duration <= 0:
        raise TrajectoryError(f"duration must be positive, got {duration} s")
    if n_knots < 2:
        raise TrajectoryError(f"n_knots must be at least 2, got {n_knots}")
    search_dt = dt if search_dt is None else search_dt
    spacing = duration / (n_knots - 1)
    for step, name in ((dt, "dt"), (search_dt, "search_dt")):
        if step <= 0:
            raise TrajectoryError(f"{name} must be positive, got {step} s")
        _check_grid(spacing, step, f"the knot spacing (duration / (n_knots - 1) = {spacing:g} s)")
    limit = _bound(robot, bound)
    knot_times = np.linspace(0.0, duration, n_knots)
    nu = robot.nu
    if initial is None:
        initial = np.zeros((n_knots, nu))
    initial = np.asarray(initial, dtype=float)
    if initial.shape != (n_knots, nu):
        raise TrajectoryError(
            f"initial knots must have shape ({n_knots}, {nu}) (n_knots x nu), got {initial.shape}"
        )
    fixed = np.zeros((n_knots, nu), dtype=bool)
    for m in fixed_knots:
        if not -n_knots <= m < n_knots:
            raise TrajectoryError(f"fixed knot {m} out of range for {n_knots} knots")
        fixed[m] = True
    free = ~fixed.ravel()
    if not free.any():
        raise TrajectoryError("every knot is fixed: nothing is left to optimise")
    rng = np.random.default_rng(seed)
    noise = perturbation * rng.standard_normal(initial.shape)
    z_full = np.clip(initial / limit + np.where(fixed, 0.0, noise), -1.0, 1.0).ravel()
    z0 = z_full[free]
    terms = _goal_callable(goal)
    evaluations = 0
    bar = _progress_bar(progress)
    best = [np.inf]
    n_par = z0.size
    sqrt_w = np.sqrt(effort_weight)
    action_jacobians: dict[float, np.ndarray] = {}

    def profile_of(z: np.ndarray) -> TorqueProfile:
        values = z_full.copy()
        values[free] = z
        return TorqueProfile(knot_times, values.reshape(n_knots, nu) * limit)

    def du_dp(step: float) -> np.ndarray:
        """d(grid actions)/dz (N, nu, P): linear-interpolation weights times the bound."""
        if step not in action_jacobians:
            times = step * np.arange(int(round(duration / step)) + 1)
            weights = np.column_stack(
                [np.interp(times, knot_times, np.eye(n_knots)[m]) for m in range(n_knots)]
            )
            full = np.einsum("km,ab->kamb", weights, np.diag(limit))
            action_jacobians[step] = full.reshape(times.size, nu, n_knots * nu)[:, :, free]
        return action_jacobians[step]

    def tick(step: float, r: np.ndarray) -> None:
        nonlocal evaluations
        evaluations += 1
        if bar is not None:
            best[0] = min(best[0], 0.5 * float(r @ r))
            bar.update(1)
            bar.set_postfix(step=f"{step * 1e3:g} ms", cost=f"{best[0]:.4g}", refresh=False)

    def goal_residuals(rollout: Rollout) -> np.ndarray:
        r = np.asarray(terms(robot, rollout), dtype=float)
        return np.where(np.isfinite(r), r, _DIVERGED)

    def residuals(z: np.ndarray, step: float) -> np.ndarray:
        rollout = _rk4_rollout(robot, x_start, profile_of(z), duration, step)
        r = np.concatenate([goal_residuals(rollout), sqrt_w * z])
        tick(step, r)
        return r

    def jacobian(z: np.ndarray, step: float) -> np.ndarray:
        # Sensitivities dx_k/dz from one rollout, then the goal terms differentiated
        # along them (first-order perturbed rollouts): no rollout per parameter.
        du = du_dp(step)
        rollout, sens = _rk4(robot, x_start, profile_of(z), duration, step, du)
        r0 = goal_residuals(rollout)
        tick(step, np.concatenate([r0, sqrt_w * z]))
        jac = np.zeros((r0.size, n_par))
        if not rollout.diverged and sens is not None:
            m = rollout.times.size
            ds = _sign_gradients(robot, rollout.states)
            for j in range(n_par):
                dx = sens[:, :, j]
                eps = 1e-6 / max(1.0, float(np.abs(dx).max()))
                perturbed = Rollout(
                    rollout.times,
                    rollout.states + eps * dx,
                    rollout.actions + eps * du[:m, :, j],
                    rollout.signs + eps * np.einsum("ki,ki->k", ds, dx[:, : robot.nq]),
                )
                jac[:, j] = (goal_residuals(perturbed) - r0) / eps
        return np.vstack([jac, sqrt_w * np.eye(n_par)])

    def solve(z: np.ndarray, step: float) -> scipy.optimize.OptimizeResult:
        try:
            return scipy.optimize.least_squares(
                residuals,
                z,
                jac=jacobian,
                args=(step,),
                bounds=(-1.0, 1.0),
                method="trf",
                x_scale=1.0,
                xtol=1e-10,
                ftol=1e-10,
                gtol=1e-10,
                max_nfev=max_iterations,
            )
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise TrajectoryError(
                f"single shooting: scipy's least_squares failed ({exc})"
            ) from None

    def worst(rollout: Rollout) -> float:
        if rollout.diverged:
            return np.inf
        return float(np.abs(goal_residuals(rollout)).max(initial=0.0))

    try:
        sol = solve(z0, search_dt)
        z, message = np.clip(sol.x, -1.0, 1.0), str(sol.message)
        final = _rk4_rollout(robot, x_start, profile_of(z), duration, dt)
        if search_dt != dt and worst(final) > 1.0:
            # the fine rollout misses the goal the coarse one met: continue at dt
            sol = solve(z, dt)
            z, message = np.clip(sol.x, -1.0, 1.0), f"{message}; refined at dt: {sol.message}"
            final = _rk4_rollout(robot, x_start, profile_of(z), duration, dt)
        goal_r = goal_residuals(final)
    finally:
        if bar is not None:
            bar.close()
    profile = profile_of(z)
    r_all = np.concatenate([goal_r, sqrt_w * z])
    crossings = tuple(singularity_crossings(robot, final))
    success = worst(final) <= 1.0
    wall = time.perf_counter() - started
    info = {
        "robot": robot.name,
        "planner": "single shooting, piecewise-linear torques, RK4 + projection",
        "duration": float(duration),
        "n_knots": int(n_knots),
        "dt": float(dt),
        "search_dt": float(search_dt),
        "bound": limit.tolist(),
        "seed": int(seed),
        "perturbation": float(perturbation),
        "fixed_knots": [int(m) for m in fixed_knots],
        "effort_weight": float(effort_weight),
        "knot_times": knot_times.tolist(),
        "knot_values": profile.values.tolist(),
        "crossings": list(crossings),
        "goal_residuals": goal_r.tolist(),
        "success": bool(success),
        **(meta or {}),
    }
    trajectory = Trajectory(
        final.times,
        final.states,
        final.actions,
        robot.joint_names,
        robot.actuated_names,
        info,
    )
    return PlanResult(
        trajectory=trajectory,
        profile=profile,
        crossings=crossings,
        cost=0.5 * float(r_all @ r_all),
        goal_residuals=goal_r,
        success=success,
        evaluations=evaluations,
        wall_time=wall,
        message=message,
        seed=int(seed),
    )


@dataclass(frozen=True)
class ShootingProblem:
    """Everything :func:`plan_shooting` needs besides the robot.

    Attributes
    ----------
    name:
        Short task name, for files and metadata.
    x_start:
        Initial state.
    goal:
        Goal terms.
    duration:
        Motion length [s].
    n_knots:
        Number of torque knots.
    bound:
        Actuator bound [N m] (one per actuator).
    initial:
        Initial knot values (n_knots, nu) [N m].
    options:
        Further keyword arguments of :func:`plan_shooting` (seed, steps, ...).
    description:
        One paragraph on the task, for the metadata.
    """

    name: str
    x_start: np.ndarray
    goal: tuple[GoalTerm, ...]
    duration: float
    n_knots: int
    bound: np.ndarray
    initial: np.ndarray
    options: dict = field(default_factory=dict)
    description: str = ""

    def solve(self, robot: ParallelRobot, *, progress: bool = False, **overrides) -> PlanResult:
        """Run :func:`plan_shooting` on this problem; ``overrides`` replace options."""
        options = {**self.options, **overrides}
        meta = {"task": self.name, "description": self.description, **options.pop("meta", {})}
        return plan_shooting(
            robot,
            self.x_start,
            self.goal,
            self.duration,
            self.n_knots,
            bound=self.bound,
            initial=self.initial,
            progress=progress,
            meta=meta,
            **options,
        )

    def with_options(self, **options) -> ShootingProblem:
        """A copy with some options replaced."""
        return replace(self, options={**self.options, **options})


# ------------------------------------------------------------ five-bar throw
THROW_SPREAD = (
    # swing 1: the load rises to y ~ -1.65 m and falls back
    0.0, 0.0, -4.0, -8.0, -8.0, -4.0, 0.0, 2.0, 2.0,
    # swing 2: up to y ~ -1.26 m and back, braked before the legs stretch
    -6.0, -12.0, -14.0, -12.0, -6.0, 0.0, 2.0, 2.0,
    # swing 3: braked, then spread hard: the load passes between the elbows (q3 = pi)
    -4.0, -8.0, -10.0, -16.0, -24.0, -26.0, -26.0, -26.0, -20.0, -5.0,
    # close: the elbows meet below the base (q3 = 0), the crossed arms sweep up, throw
    10.0, 19.0, 19.0, 19.0, 19.0, 19.0, 19.0, 19.0,
)  # fmt: skip
"""Hand-made initial guess of the throw: spread torque s [N m] at 0.1 s knots.

The actions are u = u_hold + (s, -s): s < 0 turns the arms apart (q1 down,
q5 up), which lifts the load; s > 0 closes them.  The planner refines it."""

THROW_DURATION = 3.4
"""Length of the throw [s]."""

THROW_BEND = 0.2
"""Smallest elbow bend |q2|, |q4| of the start pose [rad] (off the serial singularity)."""

THROW_BEND_MARGIN = 0.15
"""Smallest elbow bend kept along the motion [rad] (one working mode throughout)."""


def throw_task(robot: ParallelRobot, *, seed: int = 0) -> ShootingProblem:
    """The five-bar weight-throwing task, in the spirit of the paper's Fig. 6 (Section VI-B).

    * Start: at rest, the load E at the lowest point of the workspace in the
      working mode with the elbows bent outward (q2 > 0, q4 < 0) by at least
      :data:`THROW_BEND`; y_E = -2.004 m, 1 cm above the absolute lowest
      point, the corner where both legs are stretched (a serial singularity
      of both legs, at which the working mode is undetermined).  The first
      knot is pinned to the static holding action, so the start is an
      equilibrium.
    * Motion: three swings of growing amplitude in the spread / close mode of
      the arms.  The third crosses the forward-singularity locus twice: the
      load passes between the elbows while the distal links are aligned
      (q3 = pi, det Phi_r from + to -), then the elbows meet below the base
      with the load above them (q3 = 0, back to +), and the crossed arms
      sweep up.
    * Goal at tf = :data:`THROW_DURATION`: the load at y >= 1.75 m moving at
      >= 3 m/s (the throw), det Phi_r back to its starting sign after a visit
      to the other sign (two crossings at least), the elbows bent by at
      least :data:`THROW_BEND_MARGIN` all along, |u| <= the URDF effort
      limits (150 N m).

    Parameters
    ----------
    robot:
        The five-bar of ``robots/five_bar/five_bar.yaml``.
    seed:
        Seed of the 0.1 % perturbation of the initial knots.

    Raises
    ------
    TrajectoryError
        When ``robot`` is not the five-bar (joints q1, q2, q5, q4 and an
        ``end_effector`` frame).
    """
    needed = {"q1", "q2", "q4", "q5"}
    if not needed <= set(robot.joint_names) or not robot.model.existFrame("end_effector"):
        raise TrajectoryError(
            f"throw_task needs the five-bar (joints q1, q2, q5, q4 and frame 'end_effector'); "
            f"{robot.name} has joints {', '.join(robot.joint_names)}"
        )
    bend = THROW_BEND
    q_start = lowest_configuration(
        robot,
        "end_effector",
        guess=robot.configuration({"q1": -1.5, "q2": 0.4, "q5": -1.64, "q4": -0.4}),
        bounds={"q2": (bend, np.pi - bend), "q4": (-np.pi + bend, -bend)},
    )
    hold = robot.dynamics.equilibrium(q_start).u
    spread = np.asarray(THROW_SPREAD)
    sign = np.ones(robot.nu)
    sign[list(robot.actuated_names).index("q5")] = -1.0
    initial = hold + spread[:, None] * sign
    margin = THROW_BEND_MARGIN
    tf = THROW_DURATION
    goal = (
        FrameGoal("end_effector", min_height=1.75, min_speed=3.0),
        ModeVisit(-1, margin=0.2),
        ModeVisit(+1, start=tf, stop=tf, margin=0.2),
        JointRange("q2", margin, np.pi - margin),
        JointRange("q4", -np.pi + margin, -margin),
    )
    return ShootingProblem(
        name="throw",
        x_start=robot.state(q_start),
        goal=goal,
        duration=tf,
        n_knots=spread.size,
        bound=_bound(robot, None),
        initial=initial,
        options={
            "seed": seed,
            "fixed_knots": (0,),
            "perturbation": 1e-3,
            "dt": 1e-3,
            "search_dt": 5e-3,
            "effort_weight": 1e-3,
            "max_iterations": 30,
        },
        description=(
            "five-bar weight throw (paper Fig. 6): from rest with the load at its lowest "
            "point, three swings of growing amplitude, two crossings of the forward-"
            "singularity locus (q3 = pi, then q3 = 0), the load released high and fast"
        ),
    )


# --------------------------------------------------------------- helpers
def _check_state(robot: ParallelRobot, x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    robot.split(x)
    residual = float(np.linalg.norm(robot.state_constraint(x)))
    if residual > 1e-8:
        raise DynamicsError(
            f"the start state is not on the state manifold (|F(x)| = {residual:.3g}); "
            "project it first with robot.project_state(x)"
        )
    return x


def _check_grid(value: float, step: float, what: str) -> None:
    n = round(value / step)
    if n < 1 or abs(n * step - value) > GRID_TOL:
        raise TrajectoryError(f"{what} must be a positive multiple of the step {step:g} s")


def _bound(robot: ParallelRobot, bound: float | np.ndarray | None) -> np.ndarray:
    if bound is None:
        limit = np.asarray(robot.model.effortLimit, dtype=float)[robot.actuated_v]
    else:
        limit = np.broadcast_to(np.asarray(bound, dtype=float), (robot.nu,)).copy()
    if not np.all(np.isfinite(limit)) or np.any(limit <= 0):
        raise TrajectoryError(
            f"the actuator bound must be positive and finite, got {limit.tolist()} "
            f"(for {', '.join(robot.actuated_names)})"
        )
    return limit


def _goal_callable(goal: Goal) -> Callable[[ParallelRobot, Rollout], np.ndarray]:
    if callable(goal) and not hasattr(goal, "residuals"):
        return lambda robot, rollout: np.atleast_1d(np.asarray(goal(robot, rollout), float))
    terms = [goal] if hasattr(goal, "residuals") else list(goal)  # type: ignore[arg-type]
    for term in terms:
        if not hasattr(term, "residuals"):
            raise TrajectoryError(
                f"goal terms need a residuals(robot, rollout) method; got {type(term).__name__}"
            )
    return lambda robot, rollout: np.concatenate(
        [np.atleast_1d(t.residuals(robot, rollout)) for t in terms] or [np.zeros(0)]
    )


def _grid_index(rollout: Rollout, t: float | None) -> int | None:
    """Index of the grid point at time t (None: the end); None if the rollout stopped first."""
    times = rollout.times
    if t is None:
        return None if rollout.diverged else times.size - 1
    k = int(np.argmin(np.abs(times - t)))
    if rollout.diverged and t > times[-1] + GRID_TOL:
        return None
    return k


def _progress_bar(progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(desc="shooting", unit="rollout", mininterval=0.5)
