"""Choosing the holding action at a singular equilibrium (the preload).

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

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.errors import DynamicsError, NotStabilizableError
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.simulation import Disturbance, simulate

if TYPE_CHECKING:
    from parallel_lqr.dynamics import Equilibrium
    from parallel_lqr.robot import ParallelRobot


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
    limit = robot.model.effortLimit[robot.actuated_v]
    if not np.all(np.isfinite(limit)) or np.any(limit <= 0):
        raise DynamicsError(
            f"{robot.description.urdf}: the actuated joints need positive effort limits "
            "to size the preload, or give the preload in the pose"
        )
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
        res = simulate(
            robot,
            ctrl,
            eq.x,
            0.1 + width + settle,
            disturbances=[push],
            effort_limit=effort_limit,
            raise_on_divergence=False,
        )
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
    eq = robot.dynamics.equilibrium(q)
    if eq.unique:
        return PreloadChoice(eq, {}, float("nan"))
    magnitude = headroom_preload(robot, eq, fraction)
    candidates = {}
    for s in (magnitude, -magnitude):
        member = robot.dynamics.equilibrium(q, preload=s)
        candidates[s] = recoverable_push(robot, member, **push)  # type: ignore[arg-type]
    best = max(candidates, key=lambda s: candidates[s])
    chosen = robot.dynamics.equilibrium(q, preload=best)
    return PreloadChoice(replace(chosen), candidates, candidates[best])
