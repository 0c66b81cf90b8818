"""Single shooting on a piecewise-linear torque profile.

A torque profile u(t) (:class:`~parallel_lqr.planning.rollout.TorqueProfile`)
with M knots uniformly spaced over [0, tf], each entry within +-bound, is
integrated from x_start and tuned until the motion meets the goal terms.
scipy's ``least_squares`` (trust-region reflective, bounds on the knots)
minimises their squares plus a small penalty on the knots.  Whatever it
returns is feasible by construction; the goal is what may or may not be met
(:attr:`PlanResult.success`).

* Its Jacobian costs one rollout, whatever the number of knots: the
  sensitivities dx_k/dz come with the rollout
  (:func:`~parallel_lqr.planning.rollout.integrate_with_sensitivities`) and the
  goal terms are differentiated along them.
* For speed the search integrates with a coarser step (``search_dt``, 5 ms
  for the throw); the result is then integrated again with ``dt`` (1 ms) and
  the goal re-checked, and, if the finer rollout misses it, the optimiser is
  run again at ``dt`` from there.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

from parallel_lqr.errors import TrajectoryError
from parallel_lqr.planning.crossings import sign_gradients, singularity_crossings
from parallel_lqr.planning.goals import DIVERGED, Goal, GoalTerm, goal_function
from parallel_lqr.planning.rollout import (
    Rollout,
    TorqueProfile,
    check_grid,
    check_state,
    integrate,
    integrate_with_sensitivities,
)
from parallel_lqr.trajectory import Trajectory

if TYPE_CHECKING:
    from parallel_lqr.planning.feedback import Feedback
    from parallel_lqr.robot import ParallelRobot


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
        The optimised torque profile (the nominal knots; with a feedback the
        reference's actions are those applied, knots plus the law).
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
        """max |u| along the reference [N m or N]."""
        return float(np.abs(self.trajectory.actions).max())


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
    feedback: Feedback | None = None,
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
        Actuator bound |u| <= bound [N m or N], a number or one per actuator;
        default the URDF effort limits of the actuated joints.
    initial:
        Initial knot values (M, nu) [N m or N]; default zeros.  Clipped to the bound.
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
        Cap on the optimiser's iterations (scipy's ``max_nfev``) per stage; 0
        integrates the initial knots as they are.
    progress:
        Show a tqdm progress bar of the rollouts.
    meta:
        Extra entries for the trajectory's metadata.
    feedback:
        Closed-loop shooting: roll every motion out under the knots plus this
        stabilising law around a guess path (:mod:`~parallel_lqr.planning.feedback`),
        with the applied actions clipped to the bound; the reference records
        the actions applied, so it is still an exact forward-dynamics solution
        (the open-loop rollout of its own actions).  Default: open loop, the
        knots alone.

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
    x_start = check_state(robot, x_start)
    if duration <= 0:
        raise TrajectoryError(f"duration must be positive, got {duration} s")
    if n_knots < 2:
        raise TrajectoryError(f"n_knots must be at least 2, got {n_knots}")
    search_dt = dt if search_dt is None else search_dt
    spacing = duration / (n_knots - 1)
    for step, name in ((dt, "dt"), (search_dt, "search_dt")):
        if step <= 0:
            raise TrajectoryError(f"{name} must be positive, got {step} s")
        check_grid(spacing, step, f"the knot spacing (duration / (n_knots - 1) = {spacing:g} s)")
    limit = actuator_bound(robot, bound)
    if feedback is not None:
        feedback.check(robot)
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
    terms = goal_function(goal)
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
        return np.where(np.isfinite(r), r, DIVERGED)

    def residuals(z: np.ndarray, step: float) -> np.ndarray:
        rollout = roll(z, step)
        r = np.concatenate([goal_residuals(rollout), sqrt_w * z])
        tick(step, r)
        return r

    def jacobian(z: np.ndarray, step: float) -> np.ndarray:
        # Sensitivities dx_k/dz from one rollout, then the goal terms differentiated
        # along them (first-order perturbed rollouts): no rollout per parameter.
        du = du_dp(step)
        rollout, sens, du = integrate_with_sensitivities(
            robot,
            x_start,
            profile_of(z),
            duration,
            step,
            du,
            feedback=feedback,
            bound=None if feedback is None else limit,
            with_actions=True,
        )
        r0 = goal_residuals(rollout)
        tick(step, np.concatenate([r0, sqrt_w * z]))
        jac = np.zeros((r0.size, n_par))
        if not rollout.diverged and sens is not None:
            m = rollout.times.size
            ds = sign_gradients(robot, rollout.states)
            for j in range(n_par):
                dx = sens[:, :, j]
                eps = 1e-6 / max(1.0, float(np.abs(dx).max()))
                if robot.nq == robot.nv:
                    moved = rollout.states + eps * dx
                else:  # tangent sensitivities move the states along the retraction
                    moved = np.array(
                        [
                            robot.state_integrate(x, eps * d)
                            for x, d in zip(rollout.states, dx, strict=True)
                        ]
                    )
                perturbed = Rollout(
                    rollout.times,
                    moved,
                    rollout.actions + eps * du[:m, :, j],
                    rollout.signs + eps * np.einsum("ki,ki->k", ds, dx[:, : robot.nv]),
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

    def roll(z: np.ndarray, step: float) -> Rollout:
        if feedback is None:
            return integrate(robot, x_start, profile_of(z), duration, step)
        return integrate(
            robot, x_start, profile_of(z), duration, step, feedback=feedback, bound=limit
        )

    def worst(rollout: Rollout) -> float:
        if rollout.diverged:
            return np.inf
        return float(np.abs(goal_residuals(rollout)).max(initial=0.0))

    try:
        if max_iterations == 0:  # only integrate the initial knots and score them
            z, message = z0, "no iterations asked for: the initial knots, integrated"
            final = roll(z, dt)
        else:
            sol = solve(z0, search_dt)
            z, message = np.clip(sol.x, -1.0, 1.0), str(sol.message)
            final = roll(z, dt)
        if max_iterations and search_dt != dt and worst(final) > 1.0:
            # the fine rollout misses the goal the coarse one met: continue at dt
            sol = solve(z, dt)
            z, message = np.clip(sol.x, -1.0, 1.0), f"{message}; refined at dt: {sol.message}"
            final = roll(z, dt)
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
        "planner": (
            "single shooting, piecewise-linear torques, RK4 + projection"
            if feedback is None
            else "closed-loop single shooting: piecewise-linear torques plus a discrete "
            "LQR around the guess path (each torque set from the state one step earlier), "
            "RK4 + projection; the applied torques are recorded"
        ),
        "shooting": "open-loop" if feedback is None else "closed-loop",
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
        robot.configuration_names,
        robot.actuated_names,
        info,
    ).for_robot(robot)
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
        Actuator bound [N m or N] (one per actuator).
    initial:
        Initial knot values (n_knots, nu) [N m or N].
    options:
        Further keyword arguments of :func:`plan_shooting` (seed, steps, ...).
    description:
        One paragraph on the task, for the metadata.
    stages:
        Consecutive sub-problems that split the motion (e.g. one swing through
        the singular locus each, rest to rest).  When given, :meth:`solve`
        plans them one after the other, each from the state where the last
        one ended, chains their knots (a junction knot is shared) into the
        initial knots of the whole motion, and then runs :func:`plan_shooting`
        once over the whole motion from there with this problem's goal.  Their
        knot counts must add up: sum(n_knots - 1) + 1 = ``n_knots``.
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
    stages: tuple[ShootingProblem, ...] = ()

    def solve(self, robot: ParallelRobot, *, progress: bool = False, **overrides) -> PlanResult:
        """Run :func:`plan_shooting` on this problem; ``overrides`` replace options.

        With :attr:`stages`, the stages first (see there); the result counts
        the rollouts and the time of all of them.
        """
        options = {**self.options, **overrides}
        meta = {"task": self.name, "description": self.description, **options.pop("meta", {})}
        if not self.stages:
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
        started = time.perf_counter()
        if sum(stage.n_knots - 1 for stage in self.stages) + 1 != self.n_knots:
            raise TrajectoryError(
                f"the stages' knots ({', '.join(str(st.n_knots) for st in self.stages)}) do "
                f"not add up to the {self.n_knots} knots of the whole motion"
            )
        stage_overrides = {k: v for k, v in overrides.items() if k != "seed"}
        x, knots, evaluations = self.x_start, [], 0
        for k, stage in enumerate(self.stages):
            part = replace(stage, x_start=x).solve(robot, progress=progress, **stage_overrides)
            evaluations += part.evaluations
            knots.append(part.profile.values if k == 0 else part.profile.values[1:])
            x = part.trajectory.states[-1]
        options["perturbation"] = 0.0  # the chained knots are the start, not a guess to shake
        whole = None
        for iterations in (0, options.pop("max_iterations", 50)):
            # the chained motion as it is; polished over the whole motion if it misses
            whole = plan_shooting(
                robot,
                self.x_start,
                self.goal,
                self.duration,
                self.n_knots,
                bound=self.bound,
                initial=np.vstack(knots) if whole is None else whole.profile.values,
                progress=progress,
                meta={**meta, "stages": len(self.stages)},
                max_iterations=iterations,
                **options,
            )
            evaluations += whole.evaluations
            if whole.success:
                break
        return replace(whole, evaluations=evaluations, wall_time=time.perf_counter() - started)

    def with_options(self, **options) -> ShootingProblem:
        """A copy with some options replaced."""
        return replace(self, options={**self.options, **options})


def actuator_bound(robot: ParallelRobot, bound: float | np.ndarray | None) -> np.ndarray:
    """The bound |u| <= bound per actuator [N m or N]: ``bound`` broadcast, or the URDF limits.

    Raises
    ------
    TrajectoryError
        When a bound is not positive and finite.
    """
    if bound is None:
        limit = robot.effort_limits()
    else:
        limit = np.broadcast_to(np.asarray(bound, dtype=float), (robot.nu,)).copy()
    if not np.all(np.isfinite(limit)) or np.any(limit <= 0):
        raise TrajectoryError(
            f"the actuator bound must be positive and finite, got {limit.tolist()} "
            f"(for {', '.join(robot.actuated_names)})"
        )
    return limit


def _progress_bar(progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm  # third-party, imported only when a bar is shown

    return tqdm(desc="shooting", unit="rollout", mininterval=0.5)
