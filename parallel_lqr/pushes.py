"""The test cases' default pushes, scaled to the robot.

Case A's (:func:`default_push`): the magnitude, frame and direction of the
robot's YAML ``push`` key, else a tenth of its weight along the horizontal
direction its end effector moves most (:func:`horizontal_push_direction`).
Case B's (:func:`default_track_push`): a fixed share of case A's, as in the paper.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from parallel_lqr.robot import ParallelRobot
from parallel_lqr.scale import robot_scale, scaled_push
from parallel_lqr.tangent import null_space


def default_push(robot: ParallelRobot) -> tuple[float, str | None, tuple[float, float, float]]:
    """The robot's default pushes: largest magnitude [N], frame (None: end effector), direction.

    The YAML's ``push`` key wins; otherwise the magnitude is a tenth of the
    robot's weight (:func:`parallel_lqr.scale.scaled_push`) and the direction
    is :func:`horizontal_push_direction`.
    """
    given = robot.description.push
    max_force = given.get("max_force", scaled_push(robot_scale(robot)))
    frame = given.get("frame")
    if "direction" in given:
        return float(max_force), frame, tuple(given["direction"])
    return float(max_force), frame, horizontal_push_direction(robot, frame)


def horizontal_push_direction(
    robot: ParallelRobot, frame: str | None = None
) -> tuple[float, float, float]:
    """The horizontal unit vector along which ``frame`` (default: the end effector) moves most.

    Horizontal is perpendicular to gravity; the direction is the largest
    singular direction of the frame's velocity over the tangent space at the
    first pose, projected on the horizontal plane, so that a planar mechanism
    is pushed in its plane, whatever its orientation.
    """
    q = robot.pose()
    gravity = np.asarray(robot.description.gravity, dtype=float)
    if np.linalg.norm(gravity) > 0:
        plane = null_space(gravity[None, :] / np.linalg.norm(gravity))  # 3 x 2
    else:
        plane = np.eye(3)[:, :2]
    fid = robot.end_effector if frame is None else robot.frame_id(frame)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    jac = pin.getFrameJacobian(robot.model, robot.data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    motion = plane.T @ jac @ null_space(robot.velocity_jacobian(q))
    if motion.size == 0 or not np.any(motion):
        return tuple(plane[:, 0].tolist())  # type: ignore[return-value]
    left = np.linalg.svd(motion)[0][:, 0]
    direction = plane @ left
    direction = direction * np.sign(direction[np.argmax(np.abs(direction))])
    return tuple(float(c) for c in direction)  # type: ignore[return-value]


TRACK_PUSH_RATIO = 2.0 / 3.0
"""Case B's largest push over case A's in the paper: 10 N over 15 N on the five-bar."""


def default_track_push(robot: ParallelRobot) -> float:
    """Case B's default largest push [N]: :data:`TRACK_PUSH_RATIO` of case A's
    (:func:`default_push`), so the paper's 10 N on the five-bar, and pushes scaled to
    the robot elsewhere (a fifteenth of its weight when its YAML gives no push)."""
    return default_push(robot)[0] * 2.0 / 3.0  # exactly 10.0 from 15.0
