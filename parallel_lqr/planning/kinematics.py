"""Frame motion and the lowest assembled pose, the kinematics the planning goals use."""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
import scipy.optimize

from parallel_lqr.errors import TrajectoryError
from parallel_lqr.robot import LWA

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


def frame_motion(
    robot: ParallelRobot, frame: str | int, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World position [m] and linear velocity [m/s] of a frame's origin at state x."""
    q, v = robot.split(x)
    fid = frame if isinstance(frame, int) else robot.frame_id(frame)
    data = _kin_data(robot)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    jac = pin.getFrameJacobian(robot.model, data, fid, LWA)
    return data.oMf[fid].translation.copy(), jac[:3] @ v


_KIN_DATA: weakref.WeakKeyDictionary[ParallelRobot, pin.Data] = weakref.WeakKeyDictionary()


def _kin_data(robot: ParallelRobot) -> pin.Data:
    """A Pinocchio data object of this module's own, so that callers' data stay untouched."""
    if robot not in _KIN_DATA:
        _KIN_DATA[robot] = robot.model.createData()
    return _KIN_DATA[robot]


def up_direction(robot: ParallelRobot) -> np.ndarray:
    """Unit vector against gravity (z if the model has no gravity)."""
    g = np.asarray(robot.model.gravity.linear, dtype=float)
    norm = float(np.linalg.norm(g))
    return -g / norm if norm > 0 else np.array([0.0, 0.0, 1.0])


def lowest_configuration(
    robot: ParallelRobot,
    frame: str = "end_effector",
    guess: np.ndarray | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> np.ndarray:
    """The assembled configuration that puts a frame lowest (along gravity).

    Minimises the frame's height over Phi(q) = 0, within optional joint
    bounds, with SLSQP from ``guess`` (default: the first pose), then projects
    the result onto the closures.  Bounds on passive joints pick a working
    mode: without them the optimum of a five-bar is the workspace corner with
    both legs stretched, a serial singularity of both legs.

    Parameters
    ----------
    robot:
        The robot.
    frame:
        The frame to lower.
    guess:
        Starting configuration (projected first).
    bounds:
        Joint name -> (lower, upper) [rad or m].

    Raises
    ------
    AssemblyError
        When the optimum does not assemble.
    TrajectoryError
        For unknown joints or when SLSQP fails.
    """
    up = up_direction(robot)
    q0 = robot.pose() if guess is None else robot.project_configuration(guess)
    box = [(None, None)] * robot.nq
    for joint, (lo, hi) in (bounds or {}).items():
        if joint not in robot.joint_names:
            raise TrajectoryError(
                f"lowest_configuration: unknown joint {joint!r}; joints are: "
                f"{', '.join(robot.joint_names)}"
            )
        idx = robot.model.joints[robot.model.getJointId(joint)].idx_q
        box[idx] = (float(lo), float(hi))
        q0[idx] = float(np.clip(q0[idx], lo, hi))

    def height(q: np.ndarray) -> float:
        return float(up @ robot.frame_position(frame, q))

    res = scipy.optimize.minimize(
        height,
        q0,
        method="SLSQP",
        bounds=box,
        constraints=[{"type": "eq", "fun": robot.residual, "jac": robot.constraint_jacobian}],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    if not res.success:
        raise TrajectoryError(
            f"the lowest configuration of {frame!r} was not found: SLSQP said {res.message!r}"
        )
    return robot.project_configuration(res.x)
