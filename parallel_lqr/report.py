"""Reports about a robot at a pose, as plain JSON-ready dictionaries."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import NotStabilizableError
from parallel_lqr.lqr import FixedPointLQR, stabilizability, tangent_linearization
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.registry import shipped_robots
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
        "pose": name if name is not None else robot.default_pose_label,
        "configuration": {j: float(q[i]) for i, j in enumerate(robot.configuration_names)},
        "residual": float(np.linalg.norm(robot.residual(q))),
        "singularity_measure": robot.singularity_measure(q),
    }
    eq_min = dynamics_of(robot).equilibrium(q)
    report["equilibrium"] = {
        "u0": eq_min.u_min.tolist(),
        "acceleration_residual": eq_min.residual,
        "unique": eq_min.unique,
        "family_dim": eq_min.family_dim,
    }
    report["lqr"] = lqr_report(robot, name if name is not None else q)
    return report


def lqr_report(robot: ParallelRobot, pose: str | np.ndarray) -> dict[str, Any]:
    """Poles of the tangent-space linearisation at the held pose, open and closed loop."""
    eq = holding_equilibrium(robot, pose)
    a, b, _ = tangent_linearization(robot, eq.x, eq.u)
    out: dict[str, Any] = {
        "u0": eq.u.tolist(),
        "preload": eq.preload.tolist(),
        "controllability_margin": stabilizability(a, b).margin,
        "open_loop_poles": _pairs(np.linalg.eigvals(a)),
        "weights": dict(robot.description.weights),
    }
    try:
        out["closed_loop_poles"] = _pairs(FixedPointLQR(robot, eq).result.poles)
    except NotStabilizableError as exc:
        out["closed_loop_poles"] = None
        out["error"] = str(exc)
    return out


def robots_report() -> list[dict[str, Any]]:
    """What ``parallel-lqr robots`` prints: each shipped robot's sizes, poses and file."""
    rows = []
    for name, path in shipped_robots().items():
        robot = load_robot(path)
        rows.append(
            {
                "name": name,
                "mobility": robot.nv - robot.constraint_rank,
                "actuators": robot.nu,
                "closures": len(robot.closures),
                "poses": list(robot.pose_names),
                "file": str(path),
            }
        )
    return rows


def _pairs(values: np.ndarray) -> list[list[float]]:
    order = np.lexsort((values.imag, values.real))
    return [[float(values[i].real), float(values[i].imag)] for i in order]
