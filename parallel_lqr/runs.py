"""What the runs of both test cases share.

The settings both cases take (:class:`RunOptions`), the controllers and
plants a case runs (:func:`make_plant`), the effort check
made up front (:func:`check_effort`), the errors and actions by unit and the
estimation errors a report carries, the reports' common base
(:class:`RunReport`), and the files a run keeps, also when it is stopped
(:func:`keep_partial`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import (
    ControllerError,
    DynamicsError,
    EffortLimitError,
    ParallelLQRError,
    RobotDescriptionError,
)
from parallel_lqr.joints import format_quantity
from parallel_lqr.mujoco import MujocoOptions, MujocoPlant
from parallel_lqr.plant import PinocchioPlant, Plant
from parallel_lqr.robot import ParallelRobot
from parallel_lqr.simulation import Disturbance, SimulationResult, partial_result

CONTROLLERS = ("lqr", "ct")
"""The controllers of the test cases: the tangent-space LQR and computed torque."""


PLANTS = ("pinocchio", "mujoco")
"""Plants a case can run on: the package's own, or MuJoCo (:mod:`parallel_lqr.mujoco`)."""


@dataclass(frozen=True)
class RunOptions:
    """The settings both test cases take (:class:`~parallel_lqr.hold.HoldOptions`,
    :class:`~parallel_lqr.track.TrackOptions` add their own).

    Attributes
    ----------
    seed:
        Seed of the push magnitudes.
    max_force:
        Largest push magnitude [N]; ``None``: the robot's default for the case.
    width:
        Push duration [s].
    rate:
        Controller rate [Hz].
    controller:
        ``"lqr"`` (the tangent-space LQR of the case) or ``"ct"`` (computed torque).
    effort_limit:
        Saturate at the URDF effort limits.
    plant:
        ``"pinocchio"`` (the package's plant) or ``"mujoco"``.
    mujoco:
        MuJoCo settings (joint friction, armature, actuator delay, softness)
        when ``plant`` is ``"mujoco"``; they travel with campaign trials.
    joint_limits:
        URDF position limits in the run: ``"report"``, ``"stop"`` or
        ``"ignore"`` (:class:`~parallel_lqr.simulation.SimulationOptions`).
    sensors:
        Output feedback (LQG): ``"actuated"``, ``"all"`` or a sensors file
        (:func:`parallel_lqr.sensors.sensors_for`); None feeds back the
        full state.
    estimator:
        ``"kalman"`` (the tangent-space Kalman filter of the case) or ``"naive"``
        (forward kinematics); used with ``sensors``.
    """

    seed: int = 0
    max_force: float | None = None
    width: float = 0.1
    rate: float = 1000.0
    controller: str = "lqr"
    effort_limit: bool = False
    plant: str = "pinocchio"
    mujoco: MujocoOptions = MujocoOptions()
    joint_limits: str = "report"
    sensors: str | None = None
    estimator: str = "kalman"


def make_plant(
    robot: ParallelRobot,
    plant: str,
    options: MujocoOptions,
    *,
    rate: float,
    limited: bool,
) -> Plant:
    """The plant a case asks for, built on ``robot`` (which may carry a model error).

    ``limited`` says whether the simulator saturates at the URDF effort
    limits; MuJoCo's ``ctrlrange`` follows it, so both plants get the same torques.
    """
    if plant == "pinocchio":
        return PinocchioPlant(robot)
    if plant == "mujoco":
        return MujocoPlant(robot, replace(options, ctrl_limited=limited), rate=rate)
    raise DynamicsError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")


class RunReport:
    """What the reports of both cases share: the controller, divergence, extra keys."""

    options: Any
    result: SimulationResult
    estimation: dict[str, Any] | None
    files: tuple[Path, ...]

    @property
    def controller(self) -> str:
        return self.options.controller

    @property
    def diverged_at(self) -> float | None:
        """Time the run diverged [s], or None."""
        return self.result.diverged_at

    def _with_extras(self, out: dict[str, Any]) -> dict[str, Any]:
        """``out`` with the estimation figures and the files written, when there are any."""
        if self.estimation is not None:
            out.update(self.estimation)
        if self.files:
            out["files"] = [str(f) for f in self.files]
        return out


def check_effort(robot: ParallelRobot, needed: np.ndarray, what: str, way_out: str) -> np.ndarray:
    """The URDF effort limits, after checking that ``needed`` (per actuator) fits in them.

    Parameters
    ----------
    needed:
        The force each actuator needs [N m or N].
    what:
        What needs it, for the message ("holding 'upright'").
    way_out:
        How to run without the limits, for the message.

    Raises
    ------
    EffortLimitError
        Naming each actuated joint over its limit, the needed and allowed
        values, and ``way_out``; also when a limit is missing or zero.
    """
    units = robot.actuator_units
    try:
        limits = robot.effort_limits()
    except RobotDescriptionError as exc:
        raw = np.asarray(robot.model.effortLimit, dtype=float)[robot.actuated_v]
        raise EffortLimitError(
            f"{exc}; {what} needs {format_quantity(needed, units)}; {way_out}",
            needed,
            raw,
            list(robot.actuated_names),
        ) from None
    over = [i for i in range(robot.nu) if abs(needed[i]) > limits[i] * (1 + 1e-9)]
    if over:
        items = ", ".join(
            f"{robot.actuated_names[i]} {abs(needed[i]):.4g} {units[i]} "
            f"> {limits[i]:.4g} {units[i]}"
            for i in over
        )
        raise EffortLimitError(
            f"{robot.name}: {what} needs more than the URDF effort limits ({items}); fix "
            f"<limit effort> in {robot.description.urdf.name} or {way_out}",
            np.abs(needed),
            limits,
            [robot.actuated_names[i] for i in over],
        )
    return limits


def units_of(robot: ParallelRobot) -> dict[str, Any]:
    """Units of each joint (position, velocity, acceleration, effort) and each actuator."""
    return {
        "joints": {j: dict(u) for j, u in robot.joint_units.items()},
        "actuators": dict(zip(robot.actuated_names, robot.actuator_units, strict=True)),
    }


def by_unit(values: np.ndarray, units: Sequence[str]) -> dict[str, float]:
    """Largest |value| among the columns of each unit: {"rad": ..., "m": ...}."""
    out: dict[str, float] = {}
    for unit in dict.fromkeys(units):
        mask = np.array([u == unit for u in units])
        out[unit] = float(np.abs(values[..., mask]).max()) if values.size else 0.0
    return out


def by_unit_fields(
    robot: ParallelRobot, res: SimulationResult, refs: np.ndarray, keep: np.ndarray | None = None
) -> dict[str, Any]:
    """Errors (in the velocity coordinates: q (-) q_ref) and actions by unit, and the units.

    ``keep`` (a mask over the nv coordinates) restricts the errors to the joints
    a score counts (:func:`score_hold` leaves out the joints of idle motions).
    """
    nq = robot.nq
    refs = np.broadcast_to(refs, res.states.shape)
    if nq == robot.nv:
        err = res.states[:, :nq] - refs[:, :nq]
    else:
        err = np.array(
            [robot.difference(r[:nq], x[:nq]) for x, r in zip(res.states, refs, strict=True)]
        )
    q_units = robot.velocity_units("position")
    if keep is not None and not keep.all():
        err = err[:, keep]
        q_units = tuple(u for u, k in zip(q_units, keep, strict=True) if k)
    return {
        "max_error_by_unit": by_unit(err, q_units),
        "final_error_by_unit": by_unit(err[-1:], q_units),
        "max_action_by_unit": by_unit(res.actions, robot.actuator_units),
        "units": units_of(robot),
    }


def joint_errors(robot: ParallelRobot, states: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """Largest joint error of each state against a reference state (one, or one per state)
    [rad or m]: |q - q_ref|, or |q (-) q_ref| (Pinocchio's ``difference``) with ball joints."""
    nq = robot.nq
    refs = np.broadcast_to(x_ref, states.shape)
    if nq == robot.nv:
        return np.abs(states[:, :nq] - refs[:, :nq]).max(axis=1)
    return np.array(
        [np.abs(robot.difference(r[:nq], x[:nq])).max() for x, r in zip(states, refs, strict=True)]
    )


def estimation_summary(robot: ParallelRobot, res: SimulationResult, est: Any) -> dict | None:
    """The estimator, its sensors and the largest and final estimation errors [rad]
    (max over joints of |q^ (-) q|), next to the tracking error; None without one."""
    if est is None or res.estimates is None:
        return None
    ok = np.isfinite(res.estimates).all(axis=1)
    err = joint_errors(robot, res.estimates[ok], res.states[ok]) if ok.any() else np.array([])
    return {
        "estimator": est.name,
        "sensors": list(est.sensors.names),
        "max_estimation_error": float(err.max()) if err.size else float("nan"),
        "final_estimation_error": float(err[-1]) if err.size else float("nan"),
    }


def check_controller(name: str) -> None:
    if name not in CONTROLLERS:
        raise ControllerError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")


def keep_partial(exc: BaseException, stem: Path) -> None:
    """Save the record a stopped simulation attached to ``exc`` as ``stem``.npz/.csv.

    The files are named on ``exc.kept`` (the record and the paths) for the
    command line to report; a failed save never replaces the interrupt.
    """
    res = partial_result(exc)
    if res is None or len(res.times) == 0:
        return
    try:
        files = save_run(res, stem)
    except (ParallelLQRError, OSError):
        return
    with contextlib.suppress(AttributeError, TypeError):
        exc.kept = (res, files)  # type: ignore[attr-defined]


def save_run(res: SimulationResult, stem: Path) -> list[Path]:
    return [res.save(stem.with_suffix(".npz")), res.save(stem.with_suffix(".csv"))]


def run_animation(robot: ParallelRobot, res: SimulationResult, path: str | Path) -> Path:
    from parallel_lqr.viewer import write_animation

    return write_animation(robot, res.times, res.states, path, forces=res.forces)


def push_rows(pushes: Sequence[Disturbance]) -> list[list[float]]:
    return [[d.start, d.duration, d.force[0]] for d in pushes]
