"""Dynamically feasible reference trajectories by single shooting.

A reference x0(t), u0(t) for the trajectory LQR (paper Eq. 7) must satisfy the
loop closures F(x) = 0 (Eq. 3) and the dynamics x_dot = g(x, u) (Eq. 6) at
every instant, forward singularities included.  Planners that invert the
dynamics cannot produce such references across a forward singularity (the
inverse dynamics has no bounded solution there), so this package only ever
integrates the *forward* dynamics: a torque profile u(t) is chosen, the state
is integrated from x_start, and the profile is tuned until the motion reaches
a goal.

Modules, in the order they build on each other:

* :mod:`~parallel_lqr.planning.rollout`: :class:`TorqueProfile`, piecewise
  linear through knots (with knots on the integration grid it is reproduced
  *exactly* by the linear interpolation of :meth:`Trajectory.at` between the
  stored samples), and :func:`integrate`, the shared RK4 step
  (:mod:`parallel_lqr.integration`) with a projection onto the manifold after
  each step, optionally with the parameter sensitivities.
* :mod:`~parallel_lqr.planning.kinematics`: :func:`frame_motion` and
  :func:`lowest_configuration`.
* :mod:`~parallel_lqr.planning.crossings`: :func:`singularity_crossings`.
* :mod:`~parallel_lqr.planning.goals`: the goal terms :class:`FrameGoal`,
  :class:`ModeVisit`, :class:`ModeStay`, :class:`JointRange`.
* :mod:`~parallel_lqr.planning.feedback`: :class:`Feedback`, the discrete
  LQR around a guess path under which closed-loop shooting rolls motions out
  (the applied actions are recorded, so the reference still solves the
  dynamics); :func:`lqr_feedback`, :func:`guess_reference`.
* :mod:`~parallel_lqr.planning.shooting`: :func:`plan_shooting`,
  :class:`PlanResult`, :class:`ShootingProblem`.
* :mod:`~parallel_lqr.planning.tasks`: :func:`throw_task`, the five-bar
  weight throw.
* :mod:`~parallel_lqr.planning.point_to_point`: :func:`point_to_point_task`,
  rest to rest between two poses (or to an end-effector point) for any robot,
  with N forward-singularity crossings; :func:`plan_summary`, :func:`plan_failure`.
"""

from parallel_lqr.planning.crossings import singularity_crossings
from parallel_lqr.planning.feedback import (
    SHOOTING_MODES,
    Feedback,
    guess_reference,
    lqr_feedback,
)
from parallel_lqr.planning.goals import (
    FrameGoal,
    Goal,
    GoalTerm,
    JointRange,
    ModeStay,
    ModeVisit,
)
from parallel_lqr.planning.kinematics import frame_motion, lowest_configuration
from parallel_lqr.planning.point_to_point import (
    ConfigurationGoal,
    RestGoal,
    end_effector_configuration,
    plan_failure,
    plan_summary,
    point_to_point_task,
)
from parallel_lqr.planning.rollout import (
    GRID_TOL,
    Rollout,
    TorqueProfile,
    integrate,
    integrate_with_sensitivities,
)
from parallel_lqr.planning.shooting import (
    PlanResult,
    ShootingProblem,
    actuator_bound,
    plan_shooting,
)
from parallel_lqr.planning.tasks import (
    THROW_BEND,
    THROW_BEND_MARGIN,
    THROW_DURATION,
    THROW_SPREAD,
    throw_task,
)

__all__ = [
    "GRID_TOL",
    "SHOOTING_MODES",
    "THROW_BEND",
    "THROW_BEND_MARGIN",
    "THROW_DURATION",
    "THROW_SPREAD",
    "ConfigurationGoal",
    "Feedback",
    "FrameGoal",
    "Goal",
    "GoalTerm",
    "JointRange",
    "ModeStay",
    "ModeVisit",
    "PlanResult",
    "RestGoal",
    "Rollout",
    "ShootingProblem",
    "TorqueProfile",
    "actuator_bound",
    "end_effector_configuration",
    "frame_motion",
    "guess_reference",
    "integrate",
    "integrate_with_sensitivities",
    "lowest_configuration",
    "lqr_feedback",
    "plan_failure",
    "plan_shooting",
    "plan_summary",
    "point_to_point_task",
    "singularity_crossings",
    "throw_task",
]
