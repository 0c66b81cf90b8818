"""LQR weights: the diagonal Q and R of Eqs. (36)-(37), the robot's defaults, and one check.

:func:`weights` builds Q (on the 2 nv velocity-space coordinates of the state)
and R (on the actions) from per-joint weights; :func:`check_weights` checks
the shapes and definiteness of any Q and R once, up front, for every
controller of :mod:`parallel_lqr.lqr` and :mod:`parallel_lqr.trajectory_lqr`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.errors import ControllerError
from parallel_lqr.scale import robot_scale, scaled_weights

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

Weight = float | Mapping[str, float]


def weights(
    robot: ParallelRobot,
    k_q: Weight | None = None,
    k_v: Weight | None = None,
    k_u: Weight | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Q (2 nv x 2 nv) and R (nu x nu), Eqs. (36)-(37).

    Each weight is a number for every joint, or a mapping joint name -> weight
    (joints left out weigh 0 in Q, 1 in R).  Defaults: :func:`default_weights`.
    """
    defaults = default_weights(robot)
    k_q = defaults["k_q"] if k_q is None else k_q
    k_v = defaults["k_v"] if k_v is None else k_v
    k_u = defaults["k_u"] if k_u is None else k_u
    # weights live in the velocity space: a ball joint's weight applies to its 3 rates
    per_coordinate = np.array([robot.joint_names.index(j) for j in robot.velocity_joints], int)
    q_diag = np.concatenate(
        [
            _per_name(k_q, robot.joint_names, 0.0, "k_q")[per_coordinate],
            _per_name(k_v, robot.joint_names, 0.0, "k_v")[per_coordinate],
        ]
    )
    r_diag = _per_name(k_u, robot.actuated_names, 1.0, "k_u")
    return np.diag(q_diag), np.diag(r_diag)


def default_weights(robot: ParallelRobot) -> dict[str, float]:
    """The robot's default k_q, k_v, k_u: its YAML ``weights``, else the paper's
    weights rescaled to its size and weight (:func:`parallel_lqr.scale.scaled_weights`)."""
    out = scaled_weights(robot_scale(robot))
    out.update(robot.description.weights)
    return out


def _per_name(weight: Weight, names: tuple[str, ...], missing: float, what: str) -> np.ndarray:
    if isinstance(weight, Mapping):
        unknown = [k for k in weight if k not in names]
        if unknown:
            raise ControllerError(
                f"{what}: unknown joint(s) {', '.join(map(repr, unknown))}; "
                f"joints are: {', '.join(names)}"
            )
        return np.array([float(weight.get(n, missing)) for n in names])
    return np.full(len(names), float(weight))


def check_weights(q: np.ndarray, r: np.ndarray, nx: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes and definiteness of Q (PSD) and R (PD), checked once with clear messages."""
    q = np.asarray(q, dtype=float)
    r = np.atleast_2d(np.asarray(r, dtype=float))
    for name, m, n in (("Q", q, nx), ("R", r, nu)):
        if m.shape != (n, n):
            raise ControllerError(f"{name} must be a {n}x{n} matrix, got shape {m.shape}")
        if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12):
            raise ControllerError(f"{name} must be a symmetric matrix")
    if np.linalg.eigvalsh(q).min() < -1e-10 * max(1.0, np.abs(q).max()):
        raise ControllerError("Q must be positive semi-definite")
    if np.linalg.eigvalsh(r).min() <= 0:
        raise ControllerError("R must be positive definite")
    return q, r
