"""Choosing the holding action at an equilibrium, singular ones included (the preload).

:func:`holding_equilibrium` is the entry point: the equilibrium a controller
should hold at a pose, with the pose's preload from the description, the
caller's, or the robust default below.

At a forward singularity the actions that hold the robot still form a family
u = u_min + N s (:meth:`ConstrainedDynamics.equilibrium`).  The minimum-norm
member (s = 0) leaves an unstable mode uncontrollable; a preload makes it
controllable, and its size and sign set the region of attraction, which the
linearisation does not show (it is symmetric in s).  So the default is chosen
by simulating pushes:

* magnitude: the largest |s| whose holding torques use at most ``fraction``
  (default one half) of the URDF effort limits, leaving the rest for feedback;
* sign: the one that recovers from the larger push, found by bisection on
  simulated pushes (:func:`recoverable_push`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.dynamics import Equilibrium, dynamics_of
from parallel_lqr.errors import NotStabilizableError
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.settle import rest_along_idle
from parallel_lqr.simulation import Disturbance, SimulationOptions, simulate

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

_DEFAULTS: weakref.WeakKeyDictionary[ParallelRobot, dict[Any, Equilibrium]] = (
    weakref.WeakKeyDictionary()
)
"""Default choices already made, per robot (weakly: they go with the robot) and pose."""


def holding_equilibrium(
    robot: ParallelRobot,
    pose: str | np.ndarray | None = None,
    preload: float | np.ndarray | None = None,
) -> Equilibrium:
    """The holding equilibrium at a pose, with the action a controller should hold.

    Where the holding action is unique this is it.  At a forward singularity
    the actions form a family (:meth:`ConstrainedDynamics.equilibrium`) and
    the member is, in this order: ``preload`` if given (0 gives the
    minimum-norm action), the pose's ``preload`` in the description, or the
    robust default of :func:`choose_holding_action` (computed once per robot
    and pose by simulated pushes, then remembered here).

    A named pose of a robot with nearly idle motions that gravity moves (a
    rod whose centre of mass is off its spin axis) is first moved along them,
    with the actuated joints held, to a minimum of the potential energy
    (:func:`parallel_lqr.settle.rest_along_idle`): no actuator can hold them
    elsewhere.  Exactly idle motions, and robots without any, keep the pose as
    it is.

    Parameters
    ----------
    robot:
        The robot.
    pose:
        A pose name, a configuration (projected onto the loop closures), or
        ``None`` for the description's first pose.
    preload:
        Coordinates along the family directions [N m].

    Returns
    -------
    Equilibrium

    Raises
    ------
    EquilibriumError
        When no action holds the robot at the pose (:data:`~parallel_lqr.dynamics.EQUILIBRIUM_TOL`).
    """
    name: str | None = None
    where = None
    if pose is None or isinstance(pose, str):
        name = pose or robot.default_pose_name()
        q = rest_along_idle(robot, robot.pose(name)).q
        where = f"pose {name!r}" if name is not None else "its zero configuration"
        if preload is None and name in robot.description.poses:
            preload = robot.description.poses[name].preload
    else:
        q = robot.project_configuration(pose)
    eq = dynamics_of(robot).equilibrium(q, preload=preload, where=where)
    if preload is None and not eq.unique:
        chosen = _DEFAULTS.setdefault(robot, {})
        key = name if name is not None else tuple(np.round(q, 12))
        if key not in chosen:
            chosen[key] = choose_holding_action(robot, q).equilibrium
        eq = chosen[key]
    return eq


@dataclass(frozen=True)
class PreloadChoice:
    """The chosen holding action and how it was found.

    Attributes
    ----------
    equilibrium:
        The equilibrium with the chosen action.
    candidates:
        Preload tried -> largest recovered push [N].
    margin:
        Largest recovered push at the chosen preload [N].
    """

    equilibrium: Equilibrium
    candidates: dict[float, float]
    margin: float


def headroom_preload(robot: ParallelRobot, eq: Equilibrium, fraction: float = 0.5) -> float:
    """Largest |s| (along the first family direction) with |u_min + n s| <= fraction * effort."""
    if eq.unique:
        return 0.0
    limit = robot.effort_limits()
    n = eq.family[:, 0]
    bound = fraction * limit
    s_max = np.inf
    for ui, ni, bi in zip(eq.u_min, n, bound, strict=True):
        if abs(ni) > 1e-12:
            s_max = min(s_max, (bi - abs(ui)) / abs(ni))
    return float(max(s_max, 0.0))


def recoverable_push(
    robot: ParallelRobot,
    eq: Equilibrium,
    *,
    direction: tuple[float, float, float] = (-1.0, 0.0, 0.0),
    width: float = 0.2,
    max_force: float = 60.0,
    settle: float = 2.0,
    tol: float = 0.5,
    effort_limit: bool = True,
) -> float:
    """Largest push (force at the end effector for ``width`` s) the fixed-point LQR recovers from.

    Bisection on the magnitude: a push counts as recovered when the run does
    not diverge and the joint error is below 1e-2 rad ``settle`` s after it.
    """
    try:
        ctrl = FixedPointLQR(robot, eq)
    except NotStabilizableError:
        return 0.0

    def recovered(force: float) -> bool:
        push = Disturbance(0.1, width, tuple(force * np.asarray(direction)))
        options = SimulationOptions(
            disturbances=[push], effort_limit=effort_limit, raise_on_divergence=False
        )
        res = simulate(robot, ctrl, eq.x, 0.1 + width + settle, options)
        if res.diverged_at is not None:
            return False
        return float(np.abs(res.states[-1, : robot.nq] - eq.x[: robot.nq]).max()) < 1e-2

    low, high = 0.0, max_force
    if recovered(high):
        return high
    while high - low > tol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if recovered(mid) else (low, mid)
    return low


def choose_holding_action(
    robot: ParallelRobot, q: np.ndarray, *, fraction: float = 0.5, **push: float
) -> PreloadChoice:
    """The robust default holding action at q (see the module docstring)."""
    eq = dynamics_of(robot).equilibrium(q)
    if eq.unique:
        return PreloadChoice(eq, {}, float("nan"))
    magnitude = headroom_preload(robot, eq, fraction)
    candidates = {}
    for s in (magnitude, -magnitude):
        member = dynamics_of(robot).equilibrium(q, preload=s)
        candidates[s] = recoverable_push(robot, member, **push)  # type: ignore[arg-type]
    best = max(candidates, key=lambda s: candidates[s])
    chosen = dynamics_of(robot).equilibrium(q, preload=best)
    return PreloadChoice(replace(chosen), candidates, candidates[best])
