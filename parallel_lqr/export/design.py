"""From a robot and a few options to a C export: the Python side of ``parallel-lqr export --c``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import ControllerError, ExportError
from parallel_lqr.estimation import ESTIMATORS
from parallel_lqr.export.build import CExport, write_c, write_estimator_c
from parallel_lqr.export.estimator import exported_estimator
from parallel_lqr.export.law import exported_law
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import ParallelRobot
from parallel_lqr.sensors import sensors_for
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR
from parallel_lqr.version import __version__
from parallel_lqr.weights import Weight, default_weights


def _weights_text(robot: ParallelRobot, k_q: Any, k_v: Any, k_u: Any) -> str:
    defaults = default_weights(robot)
    parts = []
    for name, value in (("k_q", k_q), ("k_v", k_v), ("k_u", k_u)):
        value = defaults[name] if value is None else value
        if isinstance(value, dict):
            value = "{" + ", ".join(f"{k}: {v:g}" for k, v in value.items()) + "}"
        else:
            value = f"{float(value):g}"
        parts.append(f"{name} = {value}")
    return "weights " + ", ".join(parts) + " (Eqs. 36-37)"


def export_robot(
    robot: ParallelRobot,
    folder: str | Path,
    *,
    pose: str | None = None,
    trajectory: Trajectory | None = None,
    rate: float | None = None,
    k_q: Weight | None = None,
    k_v: Weight | None = None,
    k_u: Weight | None = None,
    prefix: str = "plqr",
    reference_name: str | None = None,
    sensors: Any = None,
    estimator: str = "kalman",
) -> tuple[CExport, dict[str, Any]]:
    """Design a law for ``robot`` and write its C export into ``folder``.

    Parameters
    ----------
    robot:
        The robot.
    folder:
        Output folder for ``<prefix>_law.h`` and ``<prefix>_law.c``.
    pose:
        Hold this pose with the fixed-point law (its holding action and preload
        as :meth:`ParallelRobot.equilibrium` gives them); default ``upright`` if
        the robot has it, else its first pose.
    trajectory:
        Track this reference with the trajectory law instead.
    rate:
        Controller rate [Hz] the law will run at; ``None`` for the
        continuous-time design.  At a pose: the discrete-time design at this
        rate.  Along a trajectory: the gains of ``TrajectoryLQR(..., rate=rate)``,
        the continuous ones when its fastest closed-loop pole allows the rate,
        else the discrete-time design over the knot intervals (the export records
        which, in the header and the summary's ``gains``).
    k_q, k_v, k_u:
        Weights (a number for every joint, or joint name -> weight), as for the
        other commands; default the robot's.
    prefix:
        Prefix of the C names and files.
    reference_name:
        How the header names the reference (its file, say).
    sensors:
        Also export the estimator of the LQG loop on these sensors (``"actuated"``,
        ``"all"``, a sensors file or a :class:`~parallel_lqr.sensors.Sensors`):
        ``<prefix>_estimator.h`` and ``.c``, the linear counterpart of the
        steady-state filter at the pose or of the trajectory filter along the
        reference (:func:`~parallel_lqr.export.estimator.exported_estimator`).
    estimator:
        Which estimator: ``"kalman"`` (the only one with a linear form).

    Returns
    -------
    The export's files and a JSON-ready summary.
    """
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise ControllerError(f"rate must be a positive number of Hz, got {rate}")
    info = [f"Designed by parallel_lqr {__version__}; " + _weights_text(robot, k_q, k_v, k_u) + "."]
    summary: dict[str, Any] = {"robot": robot.name, "folder": str(folder)}
    if trajectory is not None:
        if pose is not None:
            raise ControllerError("give a pose or a trajectory, not both")
        controller: Any = TrajectoryLQR(robot, trajectory, k_q=k_q, k_v=k_v, k_u=k_u, rate=rate)
        source = reference_name or trajectory.meta.get("task") or "a reference"
        info.append(
            f"Reference: {source}, {trajectory.times.size} knots over "
            f"[{trajectory.times[0]:g}, {trajectory.times[-1]:g}] s."
        )
        summary.update(
            law="trajectory",
            knots=int(trajectory.times.size),
            gains="discrete" if controller.discrete else "continuous",
            fastest_pole=controller.fastest_pole,
        )
    else:
        name = pose or ("upright" if "upright" in robot.pose_names else robot.default_pose_name())
        eq = holding_equilibrium(robot, name)
        controller = FixedPointLQR(robot, eq, k_q=k_q, k_v=k_v, k_u=k_u, rate=rate)
        u0 = ", ".join(f"{v:.6g}" for v in eq.u)
        preload = ", ".join(f"{v:.6g}" for v in np.atleast_1d(eq.preload))
        info.append(
            f"Pose {name!r}: holding action u0 = [{u0}]"
            + (f", preload [{preload}] N m" if eq.preload.size else " (unique)")
            + "."
        )
        summary.update(
            law="fixed_point",
            pose=name,
            u0=eq.u.tolist(),
            preload=np.atleast_1d(eq.preload).tolist(),
            gains="continuous" if rate is None else "discrete",
        )
    if estimator not in ESTIMATORS:
        raise ExportError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {estimator!r}")
    if sensors is not None and estimator != "kalman":
        raise ExportError(
            f"the {estimator} estimator has no C export (it needs forward kinematics); "
            "export the Kalman filter (--estimator kalman)"
        )
    if sensors is not None:  # designed before anything is written: a refusal writes nothing
        sensors = sensors_for(robot, sensors)
        if trajectory is not None:
            filt: Any = TrajectoryKalman(robot, trajectory, sensors, lqr=controller)
        else:
            filt = SteadyStateKalman(robot, eq, sensors=sensors)
        tables = exported_estimator(
            filt, lqr=controller if trajectory is not None else None, info=tuple(info)
        )
    export = write_c(exported_law(controller, info=tuple(info)), folder, prefix=prefix)
    if sensors is not None:
        est_export = write_estimator_c(tables, folder, prefix=prefix)
        summary["estimator"] = {
            "kind": tables.kind,
            "sensors": list(sensors.names),
            "rate": tables.rate,
            "n_state": tables.n_state,
            "force_states": tables.n_force,
            "header": str(est_export.header),
            "source": str(est_export.source),
        }
    summary.update(
        rate=rate,
        header=str(export.header),
        source=str(export.source),
        nx=export.law.nx,
        nu=export.law.nu,
    )
    return export, summary
