"""The size and weight of a robot, and the default LQR weights and pushes that follow them.

A robot that is not the five-bar of the paper should get a meaningful run
without tuning.  Its scales are

* mass m [kg], the sum of the masses of the model;
* size L [m], the largest distance between joint origins at its first pose;
* torque tau = m g L [N m] and time T = sqrt(L / g) [s] (g = |gravity|, or
  9.81 m/s^2 without gravity).

The paper's weights k_q = 300, k_v = 10, k_u = 2 were chosen for the five-bar
(m = 3 kg, L = 1.873 m), and the rule gives it exactly those.  Keeping k_u,
the default weights of another robot are those weights rescaled so that its
LQR problem, written in its own units of torque (tau) and time (T), is the
five-bar's::

    k_q = 300 (tau / tau_5)^2,    k_v = 10 (tau / tau_5)^2 (T / T_5)^2,    k_u = 2

(a cost on q weighs like the cost on the torque that holds q; a cost on v like
the cost on the torque times the time it acts).  The default largest push of
``stabilize`` is a tenth of the robot's weight, 0.1 m g.  (The paper's case A
pushes the five-bar with up to half its weight, 15 N, at a forward singularity:
a stress test, which the five-bar's YAML states explicitly as its ``push``.)  The YAML's
``weights`` and ``push`` keys override both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

REFERENCE_MASS = 3.0
"""Mass of the five-bar, the robot the paper's weights were tuned on [kg]."""

REFERENCE_SIZE = 1.8733027932175448
"""Size of the five-bar at its first pose (joint origins, :func:`robot_size`) [m],
to the last digit, so that the rule gives the five-bar the paper's weights exactly."""

REFERENCE_WEIGHTS = {"k_q": 300.0, "k_v": 10.0, "k_u": 2.0}
"""The paper's weights, on the five-bar."""

PUSH_FRACTION = 0.1
"""Default largest push as a fraction of the robot's weight."""

STANDARD_GRAVITY = 9.81


@dataclass(frozen=True)
class RobotScale:
    """Mass [kg], size [m], gravity [m/s^2], torque [N m] and time [s] scales of a robot."""

    mass: float
    size: float
    gravity: float

    @property
    def torque(self) -> float:
        return self.mass * self.gravity * self.size

    @property
    def time(self) -> float:
        return math.sqrt(self.size / self.gravity)


def robot_size(robot: ParallelRobot, q: np.ndarray) -> float:
    """Largest distance between joint origins at q (at least 1 mm) [m]."""
    pin.forwardKinematics(robot.model, robot.data, q)
    points = np.array([robot.data.oMi[j].translation for j in range(robot.model.njoints)])
    spread = points.max(axis=0) - points.min(axis=0)
    return max(float(np.linalg.norm(spread)), 1e-3)


def robot_scale(robot: ParallelRobot, q: np.ndarray | None = None) -> RobotScale:
    """The scales of a robot at q (default: its first pose)."""
    q = robot.pose() if q is None else q
    mass = float(sum(robot.model.inertias[j].mass for j in range(1, robot.model.njoints)))
    g = float(np.linalg.norm(robot.description.gravity)) or STANDARD_GRAVITY
    return RobotScale(max(mass, 1e-9), robot_size(robot, q), g)


_FIVE_BAR = RobotScale(REFERENCE_MASS, REFERENCE_SIZE, STANDARD_GRAVITY)


def scaled_weights(scale: RobotScale) -> dict[str, float]:
    """The paper's weights rescaled to a robot of these scales (module docstring)."""
    torque = (scale.torque / _FIVE_BAR.torque) ** 2
    time = (scale.time / _FIVE_BAR.time) ** 2
    return {
        "k_q": REFERENCE_WEIGHTS["k_q"] * torque,
        "k_v": REFERENCE_WEIGHTS["k_v"] * torque * time,
        "k_u": REFERENCE_WEIGHTS["k_u"],
    }


def scaled_push(scale: RobotScale) -> float:
    """The default largest push: :data:`PUSH_FRACTION` of the robot's weight [N]."""
    return PUSH_FRACTION * scale.mass * scale.gravity
