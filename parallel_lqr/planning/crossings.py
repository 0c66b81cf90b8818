"""Crossings of the forward-singularity locus, from the sign of det Phi_r.

det Phi_r (:meth:`ParallelRobot.singularity_sign`) changes sign where a motion
crosses the forward-singularity locus; :func:`singularity_crossings` finds
those instants and :func:`sign_gradients` gives the derivative the planner's
:class:`~parallel_lqr.planning.goals.ModeVisit` term is differentiated with.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.planning.rollout import Rollout

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


def singularity_crossings(robot: ParallelRobot, trajectory: Trajectory | Rollout) -> list[float]:
    """Times where det Phi_r changes sign along a trajectory [s].

    Each crossing is refined by linear interpolation of det Phi_r between the
    two knots that bracket it.  Knots where it is exactly zero are skipped, so
    a touch of the locus without a change of sign is not a crossing.
    """
    times = np.asarray(trajectory.times, dtype=float)
    if isinstance(trajectory, Rollout):
        signs = trajectory.signs
    else:
        signs = np.array([robot.singularity_sign(x[: robot.nq]) for x in trajectory.states])
    nz = np.flatnonzero(signs != 0.0)
    out: list[float] = []
    for a, b in zip(nz[:-1], nz[1:], strict=True):
        sa, sb = signs[a], signs[b]
        if np.sign(sa) != np.sign(sb):
            out.append(float(times[a] + (times[b] - times[a]) * sa / (sa - sb)))
    return out


def sign_gradients(robot: ParallelRobot, states: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d(det Phi_r)/dq at each state (N, nv), by central differences in tangent coordinates.

    The perturbations are q (+) h e_i (Pinocchio's ``integrate``), so the
    gradient pairs with tangent sensitivities, ball joints included.
    """
    nq, nv = robot.nq, robot.nv
    out = np.empty((states.shape[0], nv))
    eye = np.eye(nv)
    vector = nq == nv
    for k, x in enumerate(states):
        q = x[:nq]
        for i in range(nv):
            if vector:
                plus, minus = q + h * eye[i], q - h * eye[i]
            else:
                plus, minus = robot.integrate(q, h * eye[i]), robot.integrate(q, -h * eye[i])
            out[k, i] = (robot.singularity_sign(plus) - robot.singularity_sign(minus)) / (2 * h)
    return out
