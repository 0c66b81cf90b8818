"""Computed-torque control in the actuated-joint space: the baseline of the paper.

a_d = a_ref + Kp (q_ref - q) + Kd (v_ref - v) on the actuated joints, and the
actuator forces from the constrained inverse dynamics
(:meth:`ConstrainedDynamics.inverse_dynamics`).  Near a forward singularity
that inverse problem is ill-posed and the demanded forces grow without bound,
which is the failure the tangent-space LQR avoids.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


class ComputedTorque:
    """Computed-torque controller tracking a reference on the actuated joints.

    Parameters
    ----------
    robot:
        The robot.
    reference:
        A :class:`~parallel_lqr.trajectory.Trajectory`, or a fixed state (2 nv,).
    omega:
        Closed-loop natural frequency of each actuated joint [rad/s].
    zeta:
        Damping ratio.

    Attributes
    ----------
    last_condition:
        Condition number of the last inverse-dynamics solve (grows without
        bound at a forward singularity).
    """

    def __init__(
        self,
        robot: ParallelRobot,
        reference: Trajectory | np.ndarray,
        *,
        omega: float = 20.0,
        zeta: float = 1.0,
    ) -> None:
        if omega <= 0 or zeta <= 0:
            raise ControllerError(f"omega and zeta must be positive, got {omega}, {zeta}")
        self.robot = robot
        self.reference = reference
        self._dyn = dynamics_of(robot)
        self.kp = omega**2
        self.kd = 2 * zeta * omega
        self.last_condition = 1.0
        self._iq, self._iv = robot.actuated_q, robot.nq + robot.actuated_v
        if not hasattr(reference, "at"):
            x_ref = np.asarray(reference, dtype=float)
            robot.split(x_ref)
            self._fixed = x_ref
        else:
            self._fixed = None
            times = reference.times
            v_act = reference.states[:, self._iv]
            # reference accelerations of the actuated joints, by differences of v
            self._acc = np.gradient(v_act, times, axis=0)

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        if self._fixed is not None:
            x_ref, a_ref = self._fixed, np.zeros(self.robot.nu)
        else:
            x_ref, _ = self.reference.at(t)
            k, w = self.reference.locate(t)
            a_ref = self._acc[k] + w * (self._acc[k + 1] - self._acc[k])
        a_d = (
            a_ref
            + self.kp * (x_ref[self._iq] - x[self._iq])
            + self.kd * (x_ref[self._iv] - x[self._iv])
        )
        inv = self._dyn.inverse_dynamics(x, a_d)
        self.last_condition = inv.condition
        return inv.u
