"""Reports about a robot at a pose, as plain JSON-ready dictionaries."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.robot import ParallelRobot, load_robot


def check_report(robot: ParallelRobot | str | Path, pose: str | None = None) -> dict[str, Any]:
    """What ``parallel-lqr check`` prints: sizes, assembled pose, residual, singularity.

    Parameters
    ----------
    robot:
        A robot, or the path of its YAML description.
    pose:
        Pose name; default the first pose, else the URDF zero configuration.
    """
    if not isinstance(robot, ParallelRobot):
        robot = load_robot(robot)
    name = pose if pose is not None else robot.default_pose_name()
    q = robot.pose(name)
    report: dict[str, Any] = {
        "name": robot.name,
        "nq": robot.nq,
        "nv": robot.nv,
        "nu": robot.nu,
        "n_constraints": robot.n_constraints,
        "constraint_rank": robot.constraint_rank,
        "state_dim": robot.state_dim,
        "pose": name if name is not None else "zero",
        "configuration": {j: float(q[i]) for i, j in enumerate(robot.joint_names)},
        "residual": float(np.linalg.norm(robot.residual(q))),
        "singularity_measure": robot.singularity_measure(q),
    }
    return report
