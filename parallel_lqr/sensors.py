"""Sensors: the measurement model y = h(x) + w of a parallel robot.

The LQRs of :mod:`parallel_lqr.lqr` and :mod:`parallel_lqr.trajectory_lqr` feed back
the full state x = (q, v).  A real parallel robot measures a few things,
typically its actuated joints:

    y = h(x) + w,   w ~ N(0, R)        (R = diag(noise^2))

(:class:`Sensors`), with H = dh/dx in tangent coordinates.  The passive joints
follow from forward kinematics, which breaks down at a forward singularity; a
model-based filter (:mod:`parallel_lqr.kalman`) does not need it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from parallel_lqr.description import DEFAULT_SENSOR_NOISE, SensorSpec, load_sensors
from parallel_lqr.errors import ControllerError
from parallel_lqr.robot import LWA

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


class Sensors:
    """The measurement model y = h(x) + w of a set of sensors on a robot.

    Parameters
    ----------
    robot:
        The robot.
    specs:
        The sensors (:class:`~parallel_lqr.description.SensorSpec`): angle or
        velocity of one-degree-of-freedom joints, world position of frames.
        They must share one rate.

    Attributes
    ----------
    labels:
        One label per measured component: ``angle:q1``, ``position:ee:x``.
    noise:
        Standard deviation of each component [rad, rad/s, m].
    rate:
        The common sampling rate [Hz].
    """

    def __init__(self, robot: ParallelRobot, specs: Sequence[SensorSpec]) -> None:
        specs = tuple(specs)
        if not specs:
            raise ControllerError("at least one sensor is needed")
        rates = {s.rate for s in specs}
        if len(rates) != 1:
            raise ControllerError(
                f"the sensors must share one rate, got {sorted(rates)} Hz (multi-rate "
                "measurements are not supported yet)"
            )
        self.robot, self.specs, self.rate = robot, specs, float(rates.pop())
        model, nq, nv = robot.model, robot.nq, robot.nv
        pick_x, pick_dx, labels, noise = [], [], [], []
        self._frames: list[tuple[int, int]] = []  # (frame id, first row)
        row = 0
        for s in specs:
            if s.type == "position":
                self._frames.append((robot.frame_id(s.target), row))
                labels += [f"position:{s.target}:{a}" for a in "xyz"]
                noise += [s.noise] * 3
                pick_x += [-1] * 3
                pick_dx += [-1] * 3
                row += 3
                continue
            if s.target not in robot.joint_names:
                raise ControllerError(
                    f"sensor {s.label}: unknown joint {s.target!r}; joints are: "
                    f"{', '.join(robot.joint_names)}"
                )
            joint = model.joints[model.getJointId(s.target)]
            if joint.nq != 1 or joint.nv != 1:
                raise ControllerError(
                    f"sensor {s.label}: {s.type} sensors need a one-coordinate joint "
                    f"(revolute or prismatic); {s.target} has nq = {joint.nq}, nv = {joint.nv}"
                )
            if s.type == "angle":
                pick_x.append(joint.idx_q)
                pick_dx.append(joint.idx_v)
            else:
                pick_x.append(nq + joint.idx_v)
                pick_dx.append(nv + joint.idx_v)
            labels.append(s.label)
            noise.append(s.noise)
            row += 1
        self.labels = tuple(labels)
        self.noise = np.array(noise)
        self.size = row
        self._pick_x = np.array(pick_x)
        self._rows = np.flatnonzero(self._pick_x >= 0)
        self._linear = np.zeros((row, robot.ndx))
        self._linear[self._rows, np.array(pick_dx)[self._rows]] = 1.0

    @property
    def R(self) -> np.ndarray:
        """Measurement noise covariance diag(noise^2)."""
        return np.diag(self.noise**2)

    @property
    def names(self) -> tuple[str, ...]:
        """One label per sensor (``angle:q1``)."""
        return tuple(s.label for s in self.specs)

    def h(self, x: np.ndarray) -> np.ndarray:
        """The noise-free reading of state ``x``."""
        y = np.empty(self.size)
        y[self._rows] = x[self._pick_x[self._rows]]
        if self._frames:
            q = x[: self.robot.nq]
            for fid, row in self._frames:
                y[row : row + 3] = self.robot.frame_position(fid, q)
        return y

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """H = dh/dx in tangent coordinates (size x 2 nv)."""
        if not self._frames:
            return self._linear
        out = self._linear.copy()
        robot = self.robot
        q = x[: robot.nq]
        for fid, row in self._frames:
            jac = pin.computeFrameJacobian(robot.model, robot.data, q, fid, LWA)
            out[row : row + 3, : robot.nv] = jac[:3]
        return out

    def read(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A noisy reading of the true state ``x``."""
        return self.h(x) + self.noise * rng.standard_normal(self.size)


def encoders(
    robot: ParallelRobot,
    joints: Sequence[str] | None = None,
    *,
    noise: float = DEFAULT_SENSOR_NOISE["angle"],
    rate: float = 1000.0,
    velocity_noise: float | None = None,
) -> tuple[SensorSpec, ...]:
    """Angle sensors on ``joints`` (default the actuated ones), plus their velocities
    when ``velocity_noise`` is given."""
    names = robot.actuated_names if joints is None else tuple(joints)
    out = [SensorSpec("angle", j, noise, rate) for j in names]
    if velocity_noise is not None:
        out += [SensorSpec("velocity", j, velocity_noise, rate) for j in names]
    return tuple(out)


def sensors_for(robot: ParallelRobot, choice: str | Path | None = None) -> Sensors:
    """The sensors named on a command line.

    ``None``: the description's ``sensors`` key, else encoders on the actuated
    joints; ``"actuated"``: angles of the actuated joints; ``"all"``: angle and
    velocity of every one-coordinate joint; anything else: a sensors YAML file
    (``sensors:`` list, as in a description).  Noise and rate default to
    :data:`~parallel_lqr.description.DEFAULT_SENSOR_NOISE` and 1 kHz.
    """
    if choice is None:
        specs = robot.description.sensors or encoders(robot)
    elif choice == "actuated":
        specs = encoders(robot)
    elif choice == "all":
        model = robot.model
        joints = [j for j in robot.joint_names if model.joints[model.getJointId(j)].nq == 1]
        specs = encoders(robot, joints, velocity_noise=DEFAULT_SENSOR_NOISE["velocity"])
    else:
        specs = load_sensors(choice)
    return Sensors(robot, specs)
