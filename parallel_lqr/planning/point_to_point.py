"""Point-to-point tasks for any robot: from rest at one pose to rest at another.

:func:`point_to_point_task` builds a
:class:`~parallel_lqr.planning.shooting.ShootingProblem` that moves a robot
from rest at a start configuration to rest at a target configuration (or with
its end effector at a target point), crossing the forward-singularity locus a
given number of times.  The guess of the torque knots is the inverse dynamics
along a kinematic path through a forward-singular pose (found by
:func:`parallel_lqr.singularities.find_singular_poses`), least squares in
[S, J^T] (u, lambda) = M a + h; single shooting on the forward dynamics then
makes it feasible (the inverse dynamics itself has no bounded solution on the
locus, which is why it is only a guess).

The mode bookkeeping is the sign of det Phi_r: each crossing flips it, so the
number N of crossings must have the parity of sign(start) * sign(target);
:class:`~parallel_lqr.planning.goals.ModeVisit` terms ask for each visit to
the other side.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, PlanningError, TrajectoryError
from parallel_lqr.planning.goals import FrameGoal, ModeVisit
from parallel_lqr.planning.kinematics import _kin_data, frame_motion
from parallel_lqr.planning.rollout import Rollout
from parallel_lqr.planning.shooting import PlanResult, ShootingProblem, actuator_bound
from parallel_lqr.singularities import find_singular_poses

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

KNOT_SPACING = 0.1
"""Target spacing of the torque knots [s]."""

SEARCH_DT = 5e-3
"""Integration step while searching [s]."""


@dataclass(frozen=True)
class ConfigurationGoal:
    """Reach a configuration at rest at the end of the motion.

    Residuals (q(tf) (-) q_target) / tol and v(tf) / velocity_tol, in tangent
    coordinates (Pinocchio's ``difference``), so ball joints count by angle.

    Attributes
    ----------
    configuration:
        Target configuration (nq,).
    tol:
        Tolerance on each tangent coordinate [rad or m].
    velocity_tol:
        Tolerance on each velocity at the end [rad/s or m/s]; ``None``: the
        final velocity is free.
    """

    configuration: tuple[float, ...]
    tol: float = 0.01
    velocity_tol: float | None = 0.05

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        size = robot.nv * (1 + (self.velocity_tol is not None))
        if rollout.diverged:
            return np.full(size, 1e6)
        q, v = robot.split(rollout.states[-1])
        out = [robot.difference(np.asarray(self.configuration), q) / self.tol]
        if self.velocity_tol is not None:
            out.append(v / self.velocity_tol)
        return np.concatenate(out)

    def __repr__(self) -> str:
        values = ", ".join(f"{c:.4g}" for c in self.configuration)
        return (
            f"ConfigurationGoal(configuration=({values}), tol={self.tol:g}, "
            f"velocity_tol={self.velocity_tol})"
        )


@dataclass(frozen=True)
class RestGoal:
    """Zero joint velocity at the end of the motion (residuals v(tf) / tol)."""

    tol: float = 0.05

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        if rollout.diverged:
            return np.full(robot.nv, 1e6)
        return robot.split(rollout.states[-1])[1] / self.tol


def end_effector_configuration(
    robot: ParallelRobot,
    position: np.ndarray,
    guess: np.ndarray,
    *,
    frame: str | int | None = None,
    tol: float = 1e-6,
    max_iter: int = 200,
) -> np.ndarray:
    """An assembled configuration with the end effector at ``position`` [m], near ``guess``.

    Gauss-Newton with minimum-norm steps on [Phi(q); p(q) - position], so the
    solution stays close to the guess (its working and assembly modes).

    Raises
    ------
    PlanningError
        ``reason = "unreachable"`` when the residual stays above ``tol`` [m].
    """
    fname = robot.end_effector if frame is None else frame
    if fname is None:
        raise PlanningError(
            f"{robot.name} has no end-effector frame; give a target pose instead", "unreachable"
        )
    target = np.asarray(position, dtype=float).ravel()
    if target.shape != (3,):
        raise TrajectoryError(f"the end-effector target needs 3 coordinates, got {target.size}")
    fid = fname if isinstance(fname, int) else robot.frame_id(fname)
    data = _kin_data(robot)
    q = np.array(guess, dtype=float)
    err = np.inf
    for _ in range(max_iter):
        pin.computeJointJacobians(robot.model, data, q)
        pin.updateFramePlacements(robot.model, data)
        p = data.oMf[fid].translation
        jac_p = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        r = np.concatenate([robot.residual(q), p - target])
        err = float(np.abs(r).max())
        if err < tol * 1e-3:
            break
        jac = np.vstack([robot.constraint_jacobian(q), jac_p])
        step = np.linalg.lstsq(jac, -r, rcond=1e-10)[0]
        norm = float(np.linalg.norm(step))
        if norm > 0.3:  # trust region [rad, m]: keep to the guess's branch
            step *= 0.3 / norm
        q = robot.integrate(q, step)
    if err > tol:
        reached = robot.frame_position(fname, q)
        raise PlanningError(
            f"the end effector cannot reach ({', '.join(f'{c:.4g}' for c in target)}) m from "
            f"this start: the nearest point found is ({', '.join(f'{c:.4g}' for c in reached)}) m "
            f"(the closures or the target missed by {err:.3g})",
            "unreachable",
        )
    try:
        return robot.project_configuration(q)
    except AssemblyError as exc:
        raise PlanningError(f"the target does not assemble: {exc}", "unreachable") from None


def knot_grid(duration: float) -> tuple[int, float]:
    """Number of knots and search step for a motion of ``duration`` [s].

    Knots about :data:`KNOT_SPACING` apart, on a grid of :data:`SEARCH_DT`
    (else of 1 ms).

    Raises
    ------
    TrajectoryError
        When the duration is not a positive multiple of 1 ms.
    """
    if not np.isfinite(duration) or duration <= 0:
        raise TrajectoryError(f"the duration must be positive, got {duration} s")
    if abs(duration * 1e3 - round(duration * 1e3)) > 1e-6:
        raise TrajectoryError(f"the duration must be a multiple of 1 ms, got {duration} s")
    base = max(2, int(round(duration / KNOT_SPACING)))
    for step in (SEARCH_DT, 1e-3):
        for m in sorted(range(2, 4 * base + 1), key=lambda m: abs(m - base)):
            spacing = duration / m / step
            if abs(spacing - round(spacing)) < 1e-6:
                return m + 1, step
    raise TrajectoryError(f"no knot grid for a duration of {duration} s")  # pragma: no cover


def point_to_point_task(
    robot: ParallelRobot,
    start: np.ndarray,
    target: np.ndarray | None = None,
    *,
    duration: float,
    end_effector: np.ndarray | None = None,
    crossings: int | None = None,
    bound: float | np.ndarray | None = None,
    singular: np.ndarray | None = None,
    seed: int = 0,
    max_iterations: int = 30,
) -> ShootingProblem:
    """A motion from rest at ``start`` to rest at ``target`` (or at ``end_effector``).

    Parameters
    ----------
    robot:
        Any robot of the package.
    start:
        Assembled start configuration (nq,).
    target:
        Assembled target configuration (nq,); or give ``end_effector``.
    duration:
        Motion length [s], a multiple of 1 ms.
    end_effector:
        Target position of the end-effector frame (3,) [m], instead of
        ``target``: the goal is then that position at rest.
    crossings:
        Number N of forward-singularity crossings; default the fewest the
        modes of start and target allow (0 or 1).
    bound:
        Actuator bound [N m or N], a number or one per actuator; default the
        URDF effort limits.
    singular:
        A forward-singular configuration for the guess path (default: the
        nearest one :func:`~parallel_lqr.singularities.find_singular_poses`
        finds); only used when N > 0.
    seed:
        Seed of the perturbation of the initial knots.
    max_iterations:
        Cap on the optimiser's iterations per stage.

    Raises
    ------
    PlanningError
        ``"unreachable"`` (the end-effector target), ``"limits"`` (holding
        the start or the target needs more than the bound) or ``"no crossing
        possible"`` (no forward singularity, or N of the wrong parity).
    """
    if (target is None) == (end_effector is None):
        raise TrajectoryError(
            "give exactly one of a target configuration and an end-effector point"
        )
    q0 = robot.project_configuration(np.asarray(start, dtype=float))
    if end_effector is not None:
        q1 = end_effector_configuration(robot, end_effector, q0)
    else:
        q1 = robot.project_configuration(np.asarray(target, dtype=float))
    limit = actuator_bound(robot, bound)
    dyn = dynamics_of(robot)
    holds = []
    for name, q in (("start", q0), ("target", q1)):
        eq = dyn.equilibrium(q)
        over = np.abs(eq.u) > limit * (1 + 1e-9)
        if over.any():
            names = [robot.actuated_names[i] for i in np.flatnonzero(over)]
            needs = ", ".join(f"{abs(u):.4g}" for u in eq.u[over])
            bounds = ", ".join(f"{b:.4g}" for b in limit[over])
            raise PlanningError(
                f"holding the {name} needs {needs} on {', '.join(names)}, beyond {bounds}",
                "limits",
            )
        holds.append(eq.u)
    s0, s1 = robot.singularity_sign(q0), robot.singularity_sign(q1)
    same = np.sign(s0) == np.sign(s1) or s1 == 0.0
    least = 0 if same else 1
    n_cross = least if crossings is None else int(crossings)
    if n_cross < 0:
        raise TrajectoryError(f"the number of crossings must be >= 0, got {n_cross}")
    if n_cross % 2 != least:
        side = "the same" if same else "the other"
        raise PlanningError(
            f"{n_cross} crossing(s) are not possible: the target is on {side} side of the "
            f"forward-singularity locus (det Phi_r {s0:.3g} at the start, {s1:.3g} at the "
            f"target), so the number of crossings must be {'even' if same else 'odd'}",
            "no crossing possible",
        )
    waypoints = [q0]
    if n_cross:
        if singular is None:
            search = find_singular_poses(robot, samples=16, seed=seed, max_poses=8)
            if not search.poses:
                raise PlanningError(
                    f"no crossing possible: the search found no forward singularity of "
                    f"{robot.name} (smallest singularity measure {search.smallest_measure:.3g})",
                    "no crossing possible",
                )
            middle = robot.integrate(q0, 0.5 * robot.difference(q0, q1))
            singular = min(
                (np.asarray(p.configuration) for p in search.poses),
                key=lambda q: float(np.linalg.norm(robot.difference(middle, q))),
            )
        qs = np.asarray(singular, dtype=float)
        beyond = robot.integrate(qs, 0.5 * robot.difference(q0, qs))
        try:
            beyond = robot.project_configuration(beyond)
        except AssemblyError:
            beyond = q0
        for k in range(n_cross):
            waypoints.append(qs)
            if k < n_cross - 1:
                waypoints.append(beyond if k % 2 == 0 else q0)
    waypoints.append(q1)
    n_knots, search_dt = knot_grid(duration)
    initial = _inverse_dynamics_guess(robot, waypoints, duration, n_knots, search_dt)
    initial[0], initial[-1] = holds
    initial = np.clip(initial, -limit, limit)
    scale = max(abs(s0), abs(s1), 1e-12)
    goal: list = []
    for k in range(1, n_cross + 1):
        width = duration / (n_cross + 1)
        goal.append(
            ModeVisit(
                (-1) ** k,
                start=(k - 0.5) * width,
                stop=min(duration, (k + 0.5) * width),
                margin=0.1 * scale,
                tol=0.05 * scale,
            )
        )
    if end_effector is not None:
        frame = robot.model.frames[robot.end_effector].name
        goal += [FrameGoal(frame, position=tuple(map(float, end_effector))), RestGoal()]
        what = f"the end effector at ({', '.join(f'{c:.4g}' for c in end_effector)}) m"
    else:
        goal.append(ConfigurationGoal(tuple(map(float, q1))))
        what = "the target configuration"
    return ShootingProblem(
        name="point_to_point",
        x_start=robot.state(q0),
        goal=tuple(goal),
        duration=float(duration),
        n_knots=n_knots,
        bound=limit,
        initial=initial,
        options={
            "seed": seed,
            "fixed_knots": (0, n_knots - 1),
            "perturbation": 1e-3,
            "dt": 1e-3,
            "search_dt": search_dt,
            "effort_weight": 1e-4,
            "max_iterations": max_iterations,
            "meta": {"requested_crossings": n_cross},
        },
        description=(
            f"{robot.name}: from rest to rest at {what} in {duration:g} s, "
            f"{n_cross} forward-singularity crossing(s)"
        ),
    )


def _inverse_dynamics_guess(
    robot: ParallelRobot,
    waypoints: list[np.ndarray],
    duration: float,
    n_knots: int,
    step: float,
) -> np.ndarray:
    """Knot actions (n_knots, nu) [N m] of the inverse dynamics along a path through waypoints.

    The path is piecewise geodesic in q, projected onto the closures, timed by
    one minimum-jerk profile over its whole length (so it passes the inner
    waypoints moving); accelerations by central differences; actions from
    [S, J^T] (u, lambda) = rnea(q, v, a) in least squares.
    """
    lengths = [
        float(np.linalg.norm(robot.difference(a, b)))
        for a, b in zip(waypoints[:-1], waypoints[1:], strict=True)
    ]
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    total = cum[-1]
    times = np.arange(int(round(duration / step)) + 1) * step
    tau = times / duration
    arc = total * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    qs = []
    prev = waypoints[0]
    for s in arc:
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(lengths) - 1)
        frac = 0.0 if lengths[i] == 0 else (s - cum[i]) / lengths[i]
        q = robot.integrate(waypoints[i], frac * robot.difference(waypoints[i], waypoints[i + 1]))
        try:
            q = robot.project_configuration(q, max_iter=30)
        except AssemblyError:
            q = prev
        qs.append(q)
        prev = q
    v = np.array(
        [robot.difference(a, b) / step for a, b in zip(qs[:-1], qs[1:], strict=True)]
        + [np.zeros(robot.nv)]
    )
    v[0] = 0.0
    a = np.gradient(v, step, axis=0)
    knot_times = np.linspace(0.0, duration, n_knots)
    model, data = robot.model, robot.model.createData()
    out = np.zeros((n_knots, robot.nu))
    for m, t in enumerate(knot_times):
        k = int(round(t / step))
        q = qs[k]
        rhs = pin.rnea(model, data, q, v[k], a[k])
        forces = np.hstack([robot.S, robot.constraint_jacobian(q).T])
        out[m] = np.linalg.lstsq(forces, rhs, rcond=None)[0][: robot.nu]
    return out


def plan_summary(robot: ParallelRobot, plan: PlanResult, problem: ShootingProblem) -> dict:
    """The figures of a plan, as plain numbers: what ``parallel-lqr plan --json`` prints.

    Keys: ``success``, ``duration`` [s], ``singularity_crossings`` [s],
    ``requested_crossings``, ``max_action`` and ``bound`` [N m or N],
    ``goal_residuals`` (scaled: |r| <= 1 meets a term), ``worst_goal_residual``,
    ``end_effector_final_position`` [m], ``end_effector_final_speed`` [m/s],
    ``rollouts``, ``wall_time`` [s], ``message``.
    """
    traj = plan.trajectory
    residuals = np.asarray(plan.goal_residuals, dtype=float)
    out: dict = {
        "success": bool(plan.success),
        "description": problem.description,
        "duration": float(traj.duration),
        "singularity_crossings": [round(float(t), 4) for t in plan.crossings],
        "requested_crossings": problem.options.get("meta", {}).get("requested_crossings"),
        "max_action": float(np.abs(traj.actions).max()),
        "bound": [float(b) for b in problem.bound],
        "goal_residuals": residuals.tolist(),
        "worst_goal_residual": float(np.abs(residuals).max(initial=0.0)),
        "end_effector_final_position": None,
        "end_effector_final_speed": None,
        "rollouts": int(plan.evaluations),
        "wall_time": float(plan.wall_time),
        "message": plan.message,
    }
    if robot.end_effector is not None:
        p, v = frame_motion(robot, robot.end_effector, traj.states[-1])
        out["end_effector_final_position"] = [float(c) for c in p]
        out["end_effector_final_speed"] = float(np.linalg.norm(v))
    return out


def plan_failure(plan: PlanResult, problem: ShootingProblem) -> str | None:
    """Why a plan misses its goal, in one sentence (None when it meets it).

    Names the actuator bound when the actions reach it, the crossings when
    fewer happened than were asked for, else the worst goal residual.
    """
    if plan.success:
        return None
    worst = float(np.abs(plan.goal_residuals).max(initial=0.0))
    actions = np.abs(plan.trajectory.actions)
    at_bound = bool(np.any(actions.max(axis=0) >= problem.bound * (1 - 1e-3)))
    wanted = problem.options.get("meta", {}).get("requested_crossings")
    if wanted is not None and len(plan.crossings) < wanted:
        return (
            f"no plan found: {len(plan.crossings)} of the {wanted} forward-singularity "
            f"crossing(s) asked for happened (try a longer --duration or fewer crossings)"
        )
    if at_bound:
        return (
            f"no plan found within the limits: the actions reach the bound "
            f"({', '.join(f'{b:.4g}' for b in problem.bound)}) and the goal is still missed "
            f"(worst residual {worst:.3g}, 1 meets it; try a longer --duration)"
        )
    return (
        f"no plan found: the goal is missed (worst residual {worst:.3g}, 1 meets it) after "
        f"{plan.evaluations} rollouts (try a longer --duration or more --iterations)"
    )
