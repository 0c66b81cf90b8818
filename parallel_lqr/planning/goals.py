"""Goal terms of the planner: residuals scaled by their tolerance (|r| <= 1: met).

* :class:`FrameGoal`: a frame's position, velocity, height or speed at a
  given time.
* :class:`ModeVisit`: the sign of det Phi_r, which changes at each
  forward-singularity crossing, must reach a given value inside a window.
* :class:`ModeStay`: that sign must keep a given value over a whole window
  (no crossing there).
* :class:`JointRange`: a path constraint on a joint.

Any object with a ``residuals(robot, rollout)`` method is a goal term
(:class:`GoalTerm`); :func:`goal_function` turns a list of them, or one
callable, into the single residual function the optimiser minimises.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from parallel_lqr.errors import TrajectoryError
from parallel_lqr.planning.kinematics import frame_motion, up_direction
from parallel_lqr.planning.rollout import GRID_TOL, Rollout

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

DIVERGED = 1e6
"""Residual value returned for a rollout that left the manifold or overflowed."""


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
        k = grid_index(rollout, self.time)
        if k is None:  # the rollout diverged before this instant
            return np.full(self.size, DIVERGED)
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
            up = up_direction(robot)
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
            return np.array([DIVERGED])
        start = t[0] if self.start is None else self.start
        stop = t[-1] if self.stop is None else self.stop
        inside = (t >= start - GRID_TOL) & (t <= stop + GRID_TOL)
        if not inside.any():
            inside[int(np.argmin(np.abs(t - start)))] = True
        sign0 = np.sign(rollout.signs[0]) or 1.0
        depth = float(np.max(self.mode * sign0 * rollout.signs[inside]))
        return np.array([max(0.0, self.margin - depth) / self.tol])


@dataclass(frozen=True)
class ModeStay:
    """The motion must stay in an assembly mode, by a margin, over a whole time window.

    The path-constraint counterpart of :class:`ModeVisit`: the residual is
    max(0, margin - min_t mode * sign0 * det Phi_r(t)) / tol over the window,
    so with ``tol < margin`` a met term (|r| <= 1) means the sign never
    changes inside the window.  Windows of one mode between the intended
    crossings keep a plan from dithering on the locus (a pair of extra
    crossings costs nothing to :class:`ModeVisit` alone).

    Attributes
    ----------
    mode:
        +1 (the starting mode) or -1 (the other one), as in :class:`ModeVisit`.
    start, stop:
        The window [s]; ``None`` for the start and the end of the motion.
    margin:
        How far from the locus det Phi_r must stay [its units: m^2 for the
        five-bar].
    tol:
        Tolerance on the margin [same units]; below ``margin``.
    """

    mode: int
    start: float | None = None
    stop: float | None = None
    margin: float = 0.1
    tol: float = 0.05

    def __post_init__(self) -> None:
        if self.mode not in (-1, 1):
            raise TrajectoryError(f"ModeStay.mode must be +1 or -1, got {self.mode!r}")
        if not 0 < self.tol < self.margin:
            raise TrajectoryError(
                f"ModeStay needs 0 < tol < margin (so a met term allows no crossing), got "
                f"margin {self.margin}, tol {self.tol}"
            )

    def residuals(self, robot: ParallelRobot, rollout: Rollout) -> np.ndarray:
        if rollout.diverged:
            return np.array([DIVERGED])
        t = rollout.times
        start = t[0] if self.start is None else self.start
        stop = t[-1] if self.stop is None else self.stop
        inside = (t >= start - GRID_TOL) & (t <= stop + GRID_TOL)
        if not inside.any():
            return np.zeros(1)
        sign0 = np.sign(rollout.signs[0]) or 1.0
        depth = float(np.min(self.mode * sign0 * rollout.signs[inside]))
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
        joint = robot.model.joints[robot.model.getJointId(self.joint)]
        if joint.nq != 1:
            raise TrajectoryError(
                f"JointRange: {self.joint!r} is a ball joint; a range needs a joint with "
                "one coordinate (revolute or prismatic)"
            )
        if rollout.diverged:
            return np.array([DIVERGED])
        idx = joint.idx_q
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


def goal_function(goal: Goal) -> Callable[[ParallelRobot, Rollout], np.ndarray]:
    """One residual function (robot, rollout) -> residuals from goal terms or a callable.

    Raises
    ------
    TrajectoryError
        When a term has no ``residuals`` method.
    """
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


def grid_index(rollout: Rollout, t: float | None) -> int | None:
    """Index of the grid point at time t (None: the end); None if the rollout stopped first."""
    times = rollout.times
    if t is None:
        return None if rollout.diverged else times.size - 1
    k = int(np.argmin(np.abs(times - t)))
    if rollout.diverged and t > times[-1] + GRID_TOL:
        return None
    return k
