"""Reports about a robot at a pose, as plain JSON-ready dictionaries."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from parallel_lqr.dynamics import EQUILIBRIUM_TOL, dynamics_of
from parallel_lqr.errors import NotStabilizableError, ParallelLQRError
from parallel_lqr.fixed_point import split_linearization
from parallel_lqr.idle import find_idle_motions
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.observability import observability
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.registry import shipped_robots
from parallel_lqr.robot import ParallelRobot, load_robot
from parallel_lqr.settle import rest_along_idle
from parallel_lqr.stabilizability import stabilizability
from parallel_lqr.weights import default_weights


def check_report(
    robot: ParallelRobot | str | Path, pose: str | None = None, sensors: str | None = None
) -> dict[str, Any]:
    """What ``parallel-lqr check`` prints: sizes, assembled pose, residual, singularity.

    Parameters
    ----------
    robot:
        A robot, or the path of its YAML description.
    pose:
        Pose name; default the first pose, else the URDF zero configuration.
    sensors:
        Sensors of the observability test (:func:`parallel_lqr.sensors.sensors_for`;
        default the description's, else encoders on the actuated joints).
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
    report["units"] = {
        "joints": {j: dict(u) for j, u in robot.joint_units.items()},
        "actuators": dict(zip(robot.actuated_names, robot.actuator_units, strict=True)),
    }
    where = f"pose {name!r}" if name is not None else "its zero configuration"
    report["idle"] = find_idle_motions(robot).as_dict()
    # nearly idle rods that gravity moves are settled first, as holding_equilibrium does
    eq_min = dynamics_of(robot).equilibrium(rest_along_idle(robot, q).q, check=False)
    equilibrium: dict[str, Any] = {
        "holds": eq_min.holds,
        "u0": eq_min.u_min.tolist() if eq_min.holds else None,
        "acceleration_residual": eq_min.residual,
        "tolerance": eq_min.tolerance,
        "relative_tolerance": EQUILIBRIUM_TOL,
        "unique": eq_min.unique,
        "family_dim": eq_min.family_dim,
    }
    report["equilibrium"] = equilibrium
    if not eq_min.holds:
        equilibrium["best_action"] = eq_min.u.tolist()
        equilibrium["diagnosis"] = str(dynamics_of(robot).equilibrium_error(eq_min, where))
        report["lqr"] = None
        report["effort"] = effort_report(robot, None)
        report["observability"] = None
        return report
    report["lqr"] = lqr_report(robot, name)
    report["effort"] = effort_report(robot, np.asarray(report["lqr"]["u0"]))
    # the pose's name (None: the zero configuration), so that the held state is the
    # settled one that lqr_report uses, nearly idle rods hanging
    report["observability"] = observability_report(robot, name, sensors)
    return report


PLACEHOLDER_FACTOR = 10.0
"""An effort limit looks like a placeholder when holding the pose needs more than
this many times it (or when it is missing, not positive, not finite, or exactly 1,
the value URDF exporters often write by default)."""


def effort_report(robot: ParallelRobot, holding: np.ndarray | None) -> dict[str, Any]:
    """URDF effort limits of the actuators, the holding action's needs and the margin.

    Parameters
    ----------
    robot:
        The robot.
    holding:
        The holding action the controller would hold [N m or N], or ``None``
        when no action holds the pose.

    Returns
    -------
    dict
        ``limits``, ``holding`` and ``margin`` (limit - |holding|), each a
        mapping actuator -> value (``None`` for a missing or non-finite
        limit); ``placeholders``, the actuators whose limit looks like a
        placeholder (:data:`PLACEHOLDER_FACTOR`); ``exceeded``, those whose
        limit the holding action exceeds; ``warnings``, one sentence each.
    """
    names = robot.actuated_names
    units = robot.actuator_units
    raw = np.asarray(robot.model.effortLimit, dtype=float)[robot.actuated_v]
    limits = {n: (float(v) if np.isfinite(v) else None) for n, v in zip(names, raw, strict=True)}
    need = None if holding is None else np.abs(np.asarray(holding, dtype=float))
    placeholders, exceeded, warnings = [], [], []
    for i, name in enumerate(names):
        limit, unit = raw[i], units[i]
        needed = None if need is None else float(need[i])
        if not np.isfinite(limit) or limit <= 0 or limit == 1.0:
            placeholders.append(name)
        elif needed is not None and needed > PLACEHOLDER_FACTOR * limit:
            placeholders.append(name)
        if needed is not None and np.isfinite(limit) and needed > limit:
            exceeded.append(name)
        if name in placeholders:
            what = f"holding needs {needed:.4g} {unit}" if needed is not None else "no holding need"
            warnings.append(
                f"{name}: effort limit {limit:g} {unit} looks like a placeholder ({what}); "
                "set the URDF <limit effort=...> to the actuator's real limit"
            )
        elif name in exceeded:
            warnings.append(
                f"{name}: holding needs {needed:.4g} {unit}, "
                f"above the effort limit {limit:g} {unit}"
            )
    return {
        "limits": limits,
        "holding": None if need is None else dict(zip(names, need.tolist(), strict=True)),
        "margin": None
        if need is None
        else {
            n: (None if limits[n] is None else limits[n] - float(need[i]))
            for i, n in enumerate(names)
        },
        "placeholders": placeholders,
        "exceeded": exceeded,
        "warnings": warnings,
    }


def observability_report(
    robot: ParallelRobot, pose: str | np.ndarray | None, sensors: str | None = None
) -> dict[str, Any]:
    """The dual PBH test at the held pose (a name, ``None`` for the first pose or the
    zero configuration, or a configuration): ``{sensors, margin, unobservable_modes}``."""
    eq = holding_equilibrium(robot, pose)
    try:
        return observability(robot, eq, sensors=sensors).as_dict()
    except ParallelLQRError as exc:  # sensors that do not fit the robot
        return {"sensors": [], "margin": None, "unobservable_modes": [], "error": str(exc)}


def lqr_report(robot: ParallelRobot, pose: str | np.ndarray) -> dict[str, Any]:
    """Poles of the tangent-space linearisation at the held pose, open and closed loop."""
    eq = holding_equilibrium(robot, pose)
    split = split_linearization(robot, eq.x, eq.u)
    d = split.n_controlled
    out: dict[str, Any] = {
        "u0": eq.u.tolist(),
        "preload": eq.preload.tolist(),
        # nearly idle motions that gravity moves settle first (holding_equilibrium)
        "moved_along_idle": float(
            np.abs(
                pin.difference(
                    robot.model,
                    robot.pose(pose) if not isinstance(pose, np.ndarray) else pose,
                    eq.x[: robot.nq],
                )
            ).max()
        ),
        "controllability_margin": stabilizability(split.A, split.B).margin,
        "open_loop_poles": _pairs(np.linalg.eigvals(split.A)),
        "idle_poles": _pairs(np.linalg.eigvals(split.A_full[d:, d:])),
        "coupled_idle_coordinates": split.n_coupled,
        "weights": default_weights(robot),
    }
    try:
        result = FixedPointLQR(robot, eq).result
    except NotStabilizableError as exc:
        out["closed_loop_poles"] = None
        out["error"] = str(exc)
        return out
    # the split the design settled on (it may keep coupled idle modes)
    out["controllability_margin"] = result.stabilizability.margin
    out["open_loop_poles"] = _pairs(result.open_loop_poles)
    out["idle_poles"] = _pairs(result.idle_poles)
    out["coupled_idle_coordinates"] = result.n_coupled
    out["closed_loop_poles"] = _pairs(result.poles)
    out["full_closed_loop_max_real"] = float(result.full_poles.real.max())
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
