"""Task data: the five-bar weight throw, in the spirit of the paper's Fig. 6 (Section VI-B).

:func:`throw_task` builds the :class:`~parallel_lqr.planning.shooting.ShootingProblem`
that produced the stored reference ``robots/five_bar/throw.npz``
(``robots/five_bar/make_throw.py``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import TrajectoryError
from parallel_lqr.planning.goals import FrameGoal, JointRange, ModeVisit
from parallel_lqr.planning.kinematics import lowest_configuration
from parallel_lqr.planning.shooting import ShootingProblem, actuator_bound

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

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
    hold = dynamics_of(robot).equilibrium(q_start).u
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
        bound=actuator_bound(robot, None),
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
