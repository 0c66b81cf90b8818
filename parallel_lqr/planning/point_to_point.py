"""Point-to-point tasks for any robot: from rest at one pose to rest at another.

:func:`point_to_point_task` builds a
:class:`~parallel_lqr.planning.shooting.ShootingProblem` that moves a robot
from rest at a start configuration to rest at a target configuration (or with
its end effector at a target point), crossing the forward-singularity locus a
given number of times.  The guess of the torque knots is the inverse dynamics
along a kinematic guess path, least squares in [S, J^T] (u, lambda) = M a + h;
single shooting on the forward dynamics then makes it feasible (the inverse
dynamics itself has no bounded solution on the locus, which is why it is only
a guess).  The path is the straight one between the poses when that crosses
the locus as often as asked; else it swings through one forward-singular
configuration near it (:func:`_guess_segments`), passing it at speed, along
the direction it arrives from, as the five-bar's throw passes with momentum.

The mode bookkeeping is the sign of det Phi_r: each crossing flips it, so the
number N of crossings must have the parity of sign(start) * sign(target).
:class:`~parallel_lqr.planning.goals.ModeStay` terms hold each stretch between
two expected crossings in its mode, so that the plan crosses exactly N times:
with visits alone (:class:`~parallel_lqr.planning.goals.ModeVisit`) a pair of
extra crossings costs nothing, and the 3-RRR's first plans dithered on the
locus with up to 19 crossings.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, PlanningError, TrajectoryError
from parallel_lqr.joints import format_quantity
from parallel_lqr.planning.feedback import SHOOTING_MODES, guess_reference, lqr_feedback
from parallel_lqr.planning.goals import FrameGoal, JointRange, ModeStay
from parallel_lqr.planning.kinematics import _kin_data, frame_motion
from parallel_lqr.planning.rollout import Rollout, TorqueProfile
from parallel_lqr.planning.shooting import PlanResult, ShootingProblem, actuator_bound
from parallel_lqr.singularities import find_singular_poses, nearest_singular_configuration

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
    shooting: str = "closed-loop",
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
        A forward-singular configuration for the guess path to swing through
        (default: where the straight path crosses the locus, else the nearest
        singular configuration to its middle, else the nearest pose
        :func:`~parallel_lqr.singularities.find_singular_poses` finds); only
        used when N > 0 and the straight path does not cross N times.
    seed:
        Seed of the perturbation of the initial knots.
    max_iterations:
        Cap on the optimiser's iterations per stage.
    shooting:
        ``"closed-loop"`` (default): roll out under the knots plus a discrete
        LQR around the guess path (:mod:`~parallel_lqr.planning.feedback`),
        which keeps light or unstable parts near the guess while the knots are
        tuned (the reference records the applied actions, so it still solves
        the dynamics); ``"open-loop"``: under the torque knots alone.  Open
        loop misses Cassie's crouch (its light foot crank swings out of its
        limits) and the acrobot's balance-to-balance motion; closed loop plans
        both, and every shipped robot's reference.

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
    if shooting not in SHOOTING_MODES:
        raise TrajectoryError(
            f"unknown shooting {shooting!r}; valid choices are: {', '.join(SHOOTING_MODES)}"
        )
    limit = actuator_bound(robot, bound)
    dyn = dynamics_of(robot)
    holds = []
    for name, q in (("start", q0), ("target", q1)):
        eq = dyn.equilibrium(q)
        over = np.abs(eq.u) > limit * (1 + 1e-9)
        if over.any():
            names = [robot.actuated_names[i] for i in np.flatnonzero(over)]
            units = [robot.actuator_units[i] for i in np.flatnonzero(over)]
            pairs = list(zip(np.abs(eq.u[over]), limit[over], units, strict=True))
            needs = ", ".join(f"{u:.4g} {unit}" for u, _, unit in pairs)
            bounds = ", ".join(f"{b:.4g} {unit}" for _, b, unit in pairs)
            raise PlanningError(
                f"holding the {name} needs {needs} on {', '.join(names)}, beyond {bounds}",
                "limits",
            )
        holds.append(eq.u)
    s0, s1 = robot.singularity_sign(q0), robot.singularity_sign(q1)
    if not (np.isfinite(s0) and np.isfinite(s1)):  # no loop (or no passive joint)
        if crossings:
            raise PlanningError(
                f"{int(crossings)} crossing(s) are not possible: {robot.name} has no loop "
                "closure with passive joints, so no forward singularity",
                "no crossing possible",
            )
        s0 = s1 = 1.0  # one mode everywhere: nothing to cross, nothing to keep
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
    n_knots, search_dt = knot_grid(duration)
    segments = _guess_segments(robot, q0, q1, n_cross, singular, seed)
    edges = _segment_knots(robot, segments, n_knots)
    per_knot = int(round(duration / (n_knots - 1) / search_dt))
    times, path = _guess_path(robot, segments, duration, search_dt, [e * per_knot for e in edges])
    initial = _inverse_dynamics_guess(robot, times, path, n_knots)
    initial[0], initial[-1] = holds
    initial = np.clip(initial, -limit, limit)
    feedback = None
    if shooting == "closed-loop":
        actions = TorqueProfile(np.linspace(0.0, duration, n_knots), initial).sample(times)
        feedback = lqr_feedback(robot, guess_reference(robot, times, path, actions))
    limits = _limit_terms(robot, q0, q1)
    if end_effector is not None:
        frame = robot.model.frames[robot.end_effector].name
        final: list = [FrameGoal(frame, position=tuple(map(float, end_effector))), RestGoal()]
        what = f"the end effector at ({', '.join(f'{c:.4g}' for c in end_effector)}) m"
    else:
        final = [ConfigurationGoal(tuple(map(float, q1)))]
        what = "the target configuration"
    options = {
        "seed": seed,
        "fixed_knots": (0, n_knots - 1),
        "perturbation": 1e-3,
        "dt": 1e-3,
        "search_dt": search_dt,
        "effort_weight": 1e-4,
        "max_iterations": max_iterations,
        "meta": {"requested_crossings": n_cross},
        "feedback": feedback,
    }
    stages = []
    spacing = duration / (n_knots - 1)
    for m, seg in enumerate(segments if len(segments) > 1 else []):
        k0, k1 = edges[m], edges[m + 1]
        eq = dyn.equilibrium(seg[-1], check=False)
        if m < len(segments) - 1 and (not eq.holds or np.any(np.abs(eq.u) > limit)):
            stages = []  # a turning point that cannot be held at rest: plan in one piece
            break
        knots = initial[k0 : k1 + 1].copy()
        knots[-1] = np.clip(eq.u, -limit, limit) if m < len(segments) - 1 else initial[-1]
        window = slice(k0 * per_knot, k1 * per_knot + 1)
        stage_goal = _mode_terms(
            robot,
            times[window] - times[window][0],
            path[window],
            1,
            robot.singularity_sign(seg[0]),
            robot.singularity_sign(seg[-1]),
        )
        last = m == len(segments) - 1
        stage_goal += limits + (final if last else [ConfigurationGoal(tuple(map(float, seg[-1])))])
        stages.append(
            ShootingProblem(
                name=f"point_to_point_stage_{m + 1}",
                x_start=robot.state(seg[0]),
                goal=tuple(stage_goal),
                duration=(k1 - k0) * spacing,
                n_knots=k1 - k0 + 1,
                bound=limit,
                initial=knots,
                options={
                    **options,
                    "feedback": None
                    if feedback is None
                    else feedback.window(k0 * spacing, k1 * spacing),
                    "fixed_knots": (0, k1 - k0),
                    "meta": {"requested_crossings": 1, "stage": m + 1},
                },
            )
        )
    if stages:
        # the stages' own windows, in the whole motion's time and modes, so that chained
        # stages that each meet their goal meet this one too
        modes: list = []
        for m, stage in enumerate(stages):
            t0, sign = edges[m] * spacing, (-1) ** m
            modes += [
                replace(term, mode=term.mode * sign, start=term.start + t0, stop=term.stop + t0)
                for term in stage.goal
                if isinstance(term, ModeStay)
            ]
    elif not np.isfinite(robot.singularity_sign(q0)):
        modes = []  # no loop: a single mode, no term needed
    else:
        modes = _mode_terms(robot, times, path, n_cross, s0, s1)
    goal: list = modes + limits + final
    return ShootingProblem(
        name="point_to_point",
        x_start=robot.state(q0),
        goal=tuple(goal),
        duration=float(duration),
        n_knots=n_knots,
        bound=limit,
        initial=initial,
        options=options,
        description=(
            f"{robot.name}: from rest to rest at {what} in {duration:g} s, "
            f"{n_cross} forward-singularity crossing(s), {shooting} shooting"
            + (f", planned in {len(stages)} swings, then as a whole" if stages else "")
        ),
        stages=tuple(stages),
    )


def _segment_knots(robot: ParallelRobot, segments: list[list[np.ndarray]], n_knots: int):
    """Knot index where each segment starts, and the last knot: segment lengths in
    proportion to their lengths, at least two knot intervals each (when there is room)."""
    lengths = np.array(
        [
            sum(
                float(np.linalg.norm(robot.difference(a, b)))
                for a, b in zip(seg[:-1], seg[1:], strict=True)
            )
            for seg in segments
        ]
    )
    intervals = n_knots - 1
    shares = lengths / lengths.sum() if lengths.sum() > 0 else np.full(len(segments), 1.0)
    shares = shares / shares.sum()
    edges = [0]
    for m in range(1, len(segments)):
        low = edges[-1] + min(2, max(1, intervals // len(segments)))
        high = intervals - 2 * (len(segments) - m)
        edges.append(int(np.clip(round(float(np.cumsum(shares)[m - 1]) * intervals), low, high)))
    edges.append(intervals)
    return edges


CROSSING_STEP = 0.5
"""Smallest reach [rad or m] of a swing past a singular pose, where the guess path turns back
(:func:`_turning_point`; the reach is otherwise twice the distance from the start)."""


def _guess_segments(
    robot: ParallelRobot,
    q0: np.ndarray,
    q1: np.ndarray,
    n_cross: int,
    singular: np.ndarray | None,
    seed: int,
) -> list[list[np.ndarray]]:
    """The guess path as rest-to-rest segments, each a list of waypoints.

    The straight path q0 -> q1 (geodesic, projected) when it crosses the
    locus ``n_cross`` times.  Otherwise the path swings through one singular
    pose qs, along the direction it arrives from (so it crosses the locus
    transversally, moving): q0 -> qs -> beyond, beyond -> qs -> before, ...,
    -> qs -> q1, turning back at rest on either side of qs as deep in each mode
    as the start (:func:`_turning_point`).
    qs is, in this order: ``singular``, a crossing of the straight path, the
    nearest singular configuration to the path's middle (same working mode),
    or the nearest of a global search.

    Raises
    ------
    PlanningError
        ``"no crossing possible"`` when no forward singularity is found.
    """
    if n_cross == 0:
        return [[q0, q1]]
    on_path = _path_crossings(robot, q0, q1)
    if len(on_path) == n_cross:
        return [[q0, q1]]
    qs, named = singular, None
    if qs is None and on_path:
        qs = on_path[0]
    if qs is None:
        named = _named_swing(robot, q0)
        if named is not None:
            qs, named = named
    middle = robot.integrate(q0, 0.5 * robot.difference(q0, q1))
    if qs is None:
        try:
            qs = nearest_singular_configuration(robot, robot.project_configuration(middle))
        except AssemblyError:
            qs = None
    if qs is None:
        search = find_singular_poses(robot, samples=16, seed=seed, max_poses=8)
        if not search.poses:
            raise PlanningError(
                f"no crossing possible: the search found no forward singularity of "
                f"{robot.name} (smallest singularity measure {search.smallest_measure:.3g})",
                "no crossing possible",
            )
        qs = min(
            (np.asarray(p.configuration) for p in search.poses),
            key=lambda q: float(np.linalg.norm(robot.difference(middle, q))),
        )
    qs = np.asarray(qs, dtype=float)
    toward = robot.difference(q0, qs)  # the direction the path arrives from
    norm = float(np.linalg.norm(toward))
    if norm < 1e-9:  # starting on the locus: leave along the singular set's normal
        toward = _sign_gradient(robot, qs)
        norm = float(np.linalg.norm(toward))
    unit = toward / max(norm, 1e-300)
    depth = abs(robot.singularity_sign(q0))
    reach = max(2.0 * norm, CROSSING_STEP)
    beyond = _turning_point(robot, qs, unit, depth, reach, -np.sign(robot.singularity_sign(q0)))
    before = _turning_point(robot, qs, -unit, depth, reach, np.sign(robot.singularity_sign(q0)))
    beyond = qs if beyond is None else beyond
    if named is not None:  # the user's own pose across the locus: turn back at rest there
        beyond = named
    before = q0 if before is None else before
    segments, here = [], q0
    for k in range(n_cross):
        last = k == n_cross - 1
        there = q1 if last else (beyond if k % 2 == 0 else before)
        segments.append([here, qs, there])
        here = there
    return segments


def _named_swing(robot: ParallelRobot, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """A swing across the locus to a pose of the YAML: (where it crosses, the pose).

    The nearest named pose on the other side of the locus whose straight path
    from ``q0`` crosses it exactly once, and that crossing; None when there is
    none.  A pose the user wrote across the locus is a turning point the
    mechanism can rest at, reached along a path that stays in the working mode;
    on the 3-RRR, ``home -> home`` twice through the nearest singular
    configuration of ``home`` missed its first swing at the 20 N m bound, and
    through the crossing on the way to its pose ``twisted`` it plans in 1.6 s
    with 4.4 N m.
    """
    side = np.sign(robot.singularity_sign(q0))
    best = None
    for name in robot.pose_names:
        try:
            q = robot.pose(name)
        except AssemblyError:
            continue
        if np.sign(robot.singularity_sign(q)) != -side:
            continue
        distance = float(np.linalg.norm(robot.difference(q0, q)))
        if best is not None and distance >= best[0]:
            continue
        crossing = _path_crossings(robot, q0, q)
        if len(crossing) == 1:
            best = (distance, crossing[0], q)
    return None if best is None else (best[1], best[2])


def _turning_point(
    robot: ParallelRobot,
    qs: np.ndarray,
    direction: np.ndarray,
    depth: float,
    reach: float,
    mode: float,
) -> np.ndarray | None:
    """Where a swing through ``qs`` along ``direction`` turns back at rest.

    The first of eight points out to ``reach`` [rad or m] (projected onto the
    closures) where |det Phi_r| is back to ``depth`` (the start's): as deep in
    the mode as the swing started, so the motion has room to stop there
    before the locus pulls it back (a swing turning close to the locus dithers
    on it).  Only points with det Phi_r of the sign ``mode`` count; None when
    the first is not one.
    """
    found = None
    for t in np.linspace(reach / 8, reach, 8):
        try:
            q = robot.project_configuration(robot.integrate(qs, t * direction), max_iter=40)
        except AssemblyError:
            break
        sign = robot.singularity_sign(q)
        if np.sign(sign) != mode:
            break
        found = q
        if abs(sign) >= depth:
            break
    return found


def _path_crossings(robot: ParallelRobot, q0: np.ndarray, q1: np.ndarray, samples: int = 64):
    """Where the straight path q0 -> q1 (projected) crosses the locus: singular configurations.

    Sign changes of det Phi_r between samples, each refined by bisection.
    """

    def at(s: float) -> np.ndarray | None:
        try:
            return robot.project_configuration(
                robot.integrate(q0, s * robot.difference(q0, q1)), max_iter=40
            )
        except AssemblyError:
            return None

    grid = np.linspace(0.0, 1.0, samples + 1)
    configs = [at(s) for s in grid]
    signs = [np.sign(robot.singularity_sign(q)) if q is not None else 0.0 for q in configs]
    out = []
    for k in range(samples):
        if signs[k] == 0.0 or signs[k + 1] == 0.0 or signs[k] == signs[k + 1]:
            continue
        a, b = grid[k], grid[k + 1]
        for _ in range(40):
            m = 0.5 * (a + b)
            q = at(m)
            if q is None:
                break
            if np.sign(robot.singularity_sign(q)) == signs[k]:
                a = m
            else:
                b = m
        q = at(0.5 * (a + b))
        if q is not None:
            out.append(q)
    return out


def _sign_gradient(robot: ParallelRobot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d(det Phi_r)/dq in tangent coordinates (nv), by central differences."""
    eye = np.eye(robot.nv)
    return np.array(
        [
            robot.singularity_sign(robot.integrate(q, h * e))
            - robot.singularity_sign(robot.integrate(q, -h * e))
            for e in eye
        ]
    ) / (2 * h)


def _guess_path(
    robot: ParallelRobot,
    segments: list[list[np.ndarray]],
    duration: float,
    step: float,
    bounds: list[int],
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Configurations on the grid of ``step`` along the segments: times (N,), q (N x nq).

    Each segment is piecewise geodesic through its waypoints, projected onto
    the closures, and timed by its own minimum-jerk profile (rest to rest),
    from grid step ``bounds[m]`` to ``bounds[m + 1]``; a singular pose in the
    middle of a segment is passed at speed.
    """
    lengths = [
        [
            float(np.linalg.norm(robot.difference(a, b)))
            for a, b in zip(seg[:-1], seg[1:], strict=True)
        ]
        for seg in segments
    ]
    n_steps = int(round(duration / step))
    times = np.arange(n_steps + 1) * step
    qs: list[np.ndarray] = []
    prev = segments[0][0]
    for m, seg in enumerate(segments):
        cum = np.concatenate([[0.0], np.cumsum(lengths[m])])
        k0, k1 = int(bounds[m]), int(bounds[m + 1])
        span = max(k1 - k0, 1)
        for k in range(k0 if m == 0 else k0 + 1, k1 + 1):
            tau = (k - k0) / span
            s = cum[-1] * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
            i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 2)
            frac = 0.0 if cum[i + 1] == cum[i] else (s - cum[i]) / (cum[i + 1] - cum[i])
            q = robot.integrate(seg[i], frac * robot.difference(seg[i], seg[i + 1]))
            try:
                q = robot.project_configuration(q, max_iter=30)
            except AssemblyError:
                q = prev
            qs.append(q)
            prev = q
    return times, qs


def _inverse_dynamics_guess(
    robot: ParallelRobot, times: np.ndarray, path: list[np.ndarray], n_knots: int
) -> np.ndarray:
    """Knot actions (n_knots, nu) [N m or N] of the inverse dynamics along a guess path.

    Velocities and accelerations by differences on the path's grid; actions
    from [S, J^T] (u, lambda) = rnea(q, v, a) in least squares (bounded where
    the path crosses the locus, though not exact there, which is why it is only
    a guess).
    """
    step = float(times[1] - times[0])
    v = np.array(
        [robot.difference(a, b) / step for a, b in zip(path[:-1], path[1:], strict=True)]
        + [np.zeros(robot.nv)]
    )
    v[0] = 0.0
    a = np.gradient(v, step, axis=0)
    knot_times = np.linspace(0.0, float(times[-1]), n_knots)
    model, data = robot.model, robot.model.createData()
    out = np.zeros((n_knots, robot.nu))
    for m, t in enumerate(knot_times):
        k = int(round(t / step))
        q = path[k]
        rhs = pin.rnea(model, data, q, v[k], a[k])
        forces = np.hstack([robot.S, robot.constraint_jacobian(q).T])
        out[m] = np.linalg.lstsq(forces, rhs, rcond=None)[0][: robot.nu]
    return out


MODE_MARGIN = 0.05
"""Depth into a mode that a plan keeps between crossings, as a fraction of |det Phi_r| at
its ends."""


def _mode_terms(
    robot: ParallelRobot,
    times: np.ndarray,
    path: list[np.ndarray],
    n_cross: int,
    s0: float,
    s1: float,
) -> list[ModeStay]:
    """One :class:`ModeStay` per stretch between crossings, so the plan crosses exactly N times.

    The crossings are expected where the guess path crosses (else evenly
    spaced); each stretch keeps its mode from a quarter of the way after one
    crossing to a quarter of the way before the next, so a crossing can move
    within its gap but the motion cannot dither on the locus.
    """
    duration = float(times[-1])
    signs = np.array([robot.singularity_sign(q) for q in path])
    nz = np.flatnonzero(signs != 0.0)
    expected = [
        float(times[a] + (times[b] - times[a]) * signs[a] / (signs[a] - signs[b]))
        for a, b in zip(nz[:-1], nz[1:], strict=True)
        if np.sign(signs[a]) != np.sign(signs[b])
    ]
    if len(expected) != n_cross:
        expected = [duration * (k + 1) / (n_cross + 1) for k in range(n_cross)]
    ends = [0.0, *expected, duration]
    depths = [abs(s) for s in (s0, s1) if s != 0.0]
    margin = MODE_MARGIN * (min(depths) if depths else 1.0)
    terms = []
    for k in range(n_cross + 1):
        before = ends[k] - ends[k - 1] if k > 0 else np.inf
        after = ends[k + 2] - ends[k + 1] if k < n_cross else np.inf
        gap_start = 0.25 * min(ends[k + 1] - ends[k], before) if k > 0 else 0.0
        gap_stop = 0.25 * min(ends[k + 1] - ends[k], after) if k < n_cross else 0.0
        terms.append(
            ModeStay(
                (-1) ** k,
                start=ends[k] + gap_start,
                stop=ends[k + 1] - gap_stop,
                margin=margin,
                tol=0.5 * margin,
            )
        )
    return terms


def _limit_terms(robot: ParallelRobot, q0: np.ndarray, q1: np.ndarray) -> list[JointRange]:
    """A :class:`JointRange` for each joint with URDF position limits that start and target
    respect (a target outside them is the user's choice; the plan is then not held to them)."""
    terms = []
    for name, (lo, hi) in robot.position_limits().items():
        idx = robot.model.joints[robot.model.getJointId(name)].idx_q
        if lo <= q0[idx] <= hi and lo <= q1[idx] <= hi:
            terms.append(JointRange(name, lo, hi, tol=0.01 * (hi - lo)))
    return terms


def plan_summary(robot: ParallelRobot, plan: PlanResult, problem: ShootingProblem) -> dict:
    """The figures of a plan, as plain numbers: what ``parallel-lqr plan --json`` prints.

    Keys: ``success``, ``duration`` [s], ``singularity_crossings`` [s],
    ``requested_crossings``, ``max_action`` and ``bound`` [N m or N],
    ``max_action_by_unit`` ({"N m": ..., "N": ...}, largest |u| over the
    actuators of each unit), ``actuator_units`` (the unit of each actuator:
    N m revolute, N prismatic),
    ``goal_residuals`` (scaled: |r| <= 1 meets a term), ``worst_goal_residual``,
    ``end_effector_final_position`` [m], ``end_effector_final_speed`` [m/s],
    ``rollouts``, ``wall_time`` [s], ``message``.
    """
    traj = plan.trajectory
    units = robot.actuator_units
    residuals = np.asarray(plan.goal_residuals, dtype=float)
    out: dict = {
        "success": bool(plan.success),
        "description": problem.description,
        "duration": float(traj.duration),
        "singularity_crossings": [round(float(t), 4) for t in plan.crossings],
        "requested_crossings": problem.options.get("meta", {}).get("requested_crossings"),
        "max_action": float(np.abs(traj.actions).max()),
        "max_action_by_unit": _by_unit(np.abs(traj.actions).max(axis=0), units),
        "bound": [float(b) for b in problem.bound],
        "actuator_units": dict(zip(robot.actuated_names, units, strict=True)),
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


def _by_unit(peaks: np.ndarray, units: tuple[str, ...]) -> dict[str, float]:
    """Largest of ``peaks`` (one per actuator) among the actuators of each unit."""
    return {
        unit: float(max(p for p, u in zip(peaks, units, strict=True) if u == unit))
        for unit in dict.fromkeys(units)
    }


def plan_failure(
    plan: PlanResult, problem: ShootingProblem, units: tuple[str, ...] | None = None
) -> str | None:
    """Why a plan misses its goal, in one sentence (None when it meets it).

    Names the actuator bound when the actions reach it (in ``units``, one per
    actuator, as :attr:`ParallelRobot.actuator_units`; bare numbers without), the
    crossings when another number happened than was asked for, else the worst
    goal residual.
    """
    if plan.success:
        return None
    worst = float(np.abs(plan.goal_residuals).max(initial=0.0))
    actions = np.abs(plan.trajectory.actions)
    at_bound = bool(np.any(actions.max(axis=0) >= problem.bound * (1 - 1e-3)))
    wanted = problem.options.get("meta", {}).get("requested_crossings")
    if wanted is not None and len(plan.crossings) != wanted:
        return (
            f"no plan found: {len(plan.crossings)} forward-singularity crossing(s) happened, "
            f"{wanted} asked for (try a longer --duration, more --iterations or another "
            f"--seed)"
        )
    if at_bound:
        bound = (
            ", ".join(f"{b:.4g}" for b in problem.bound)
            if units is None
            else format_quantity(problem.bound, units)
        )
        return (
            f"no plan found within the limits: the actions reach the bound "
            f"({bound}) "
            f"and the goal is still missed "
            f"(worst residual {worst:.3g}, 1 meets it; try a longer --duration)"
        )
    return (
        f"no plan found: the goal is missed (worst residual {worst:.3g}, 1 meets it) after "
        f"{plan.evaluations} rollouts (try a longer --duration or more --iterations)"
    )
