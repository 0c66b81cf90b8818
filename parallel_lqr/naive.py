"""The naive estimator: forward kinematics from the actuated angles, the baseline of the filters.

It needs no model of the dynamics, and loses the pose at a forward
singularity, where the passive configuration is not determined by the
actuated one (the tangent-space filters of :mod:`parallel_lqr.kalman` see it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.errors import AssemblyError, ControllerError
from parallel_lqr.manifold_filter import ManifoldFilter

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


class NaiveEstimator(ManifoldFilter):
    """The baseline: forward kinematics from the actuated angles, velocities by differences.

    The passive joints come from :meth:`ParallelRobot.forward_kinematics`
    started at the last estimate; v is the difference of two estimates over
    the period, projected onto null(J).  At a forward singularity the passive
    configuration is not determined by the actuated one, and this estimator
    loses the pose (it keeps the last one when forward kinematics fails).
    """

    name = "naive"

    def __init__(self, robot: ParallelRobot, sensors: Any = None) -> None:
        super().__init__(robot, sensors)
        labels = self.sensors.labels
        missing = [j for j in robot.actuated_names if f"angle:{j}" not in labels]
        if missing:
            raise ControllerError(
                f"the naive estimator needs angle sensors on every actuated joint; "
                f"missing: {', '.join(missing)}"
            )
        self._rows = np.array([labels.index(f"angle:{j}") for j in robot.actuated_names])
        self._last_t = 0.0
        self.failures = 0

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        self._last_t = t
        return super().reset(x0, t)

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        if y is None:
            return self._x
        robot = self.robot
        q_old = self._x[: robot.nq]
        try:
            q = robot.forward_kinematics(np.asarray(y)[self._rows], q_old).q
        except AssemblyError:
            self.failures += 1
            return self._x
        dt = t - self._last_t
        v = robot.difference(q_old, q) / dt if dt > 0 else self._x[robot.nq :]
        self._last_t = t
        j = robot.velocity_jacobian(q)
        v = v - np.linalg.lstsq(j, j @ v, rcond=None)[0]
        self._x = np.concatenate([q, v])
        return self._x
