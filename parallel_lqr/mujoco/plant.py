"""MuJoCo as the plant of a closed-loop simulation.

:class:`MujocoPlant` is a :class:`~parallel_lqr.plant.Plant` that integrates a
robot with MuJoCo instead of the package's own RK4-and-projection plant: the
controller still sees x = (q, v) in the package's joint order (through
:class:`~parallel_lqr.mujoco.model.StateMap`), its action goes to the
``motor`` actuators, and pushes go on the bodies through ``xfrc_applied``.
MuJoCo keeps the loops closed with its own soft equality constraints
(``solref``/``solimp``), so the simulator records the drift ||F(x)|| but
never projects.  Joint friction, armature and actuator delay, which the
package's plant does not model, are MuJoCo options
(:class:`~parallel_lqr.mujoco.options.MujocoOptions`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.dynamics import External
from parallel_lqr.errors import MujocoError
from parallel_lqr.mujoco.model import MujocoModel
from parallel_lqr.mujoco.options import MujocoOptions

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


class MujocoPlant:
    """A robot simulated by MuJoCo, stepped one control period at a time.

    Parameters
    ----------
    robot:
        The robot (the plant is built from its model; a controller built on
        another copy of the same description sees the same coordinates).
    options:
        MuJoCo settings; ``options.timestep`` (if set) must divide the
        control period.
    rate:
        Control rate [Hz] the plant is stepped at.
    substeps:
        MuJoCo steps per control period when ``options.timestep`` is not set.

    Attributes
    ----------
    name:
        ``"mujoco"``.
    robot:
        The robot it was built from (its coordinates are the states').
    engine:
        The :class:`~parallel_lqr.mujoco.model.MujocoModel` (MjModel, MjData, maps).

    A :class:`~parallel_lqr.plant.Plant`: :meth:`project` returns the state
    unchanged, since MuJoCo keeps the loops closed itself.
    """

    name = "mujoco"

    def __init__(
        self,
        robot: ParallelRobot,
        options: MujocoOptions | None = None,
        *,
        rate: float = 1000.0,
        substeps: int = 1,
    ) -> None:
        if not rate > 0 or substeps < 1:
            raise MujocoError(f"rate must be positive and substeps >= 1, got {rate}, {substeps}")
        options = options or MujocoOptions()
        period = 1.0 / rate
        timestep = options.timestep or period / substeps
        steps = period / timestep
        if abs(steps - round(steps)) > 1e-9 * steps:
            raise MujocoError(
                f"the MuJoCo timestep {timestep:g} s must divide the control period {period:g} s"
            )
        self.robot = robot
        self.options = replace(options, timestep=timestep)
        self.rate = float(rate)
        self.steps_per_period = int(round(steps))
        self.engine = MujocoModel(robot, self.options)
        self.nq, self.nv, self.nu = robot.nq, robot.nv, robot.nu
        self.nx = robot.nx

    # ---------------------------------------------------------------- protocol
    @property
    def settings(self) -> dict[str, Any]:
        """MuJoCo's version, the step and every option (JSON-ready, recorded in runs)."""
        return {
            "robot": self.robot.name,
            "mujoco_version": self.engine.mujoco.__version__,
            "rate": self.rate,
            "steps_per_period": self.steps_per_period,
            **self.options.as_dict(),
        }

    def reset(self, x0: np.ndarray) -> np.ndarray:
        """Start from ``x0`` projected onto the manifold (package order); returns it."""
        engine = self.engine
        x = self.robot.project_state(np.asarray(x0, dtype=float))
        engine.mujoco.mj_resetData(engine.model, engine.data)
        engine.set_state(x, np.zeros(self.nu))
        engine.mujoco.mj_forward(engine.model, engine.data)
        return engine.state()

    def step(self, u: np.ndarray, external: External, h: float) -> np.ndarray:
        """Hold action u [N m or N] and the wrenches for ``h`` s (whole MuJoCo steps).

        ``external`` maps frames (names or ids) to world-axis forces (3) or
        wrenches (6) at their origins [N, N m]; they go on the frames' bodies
        through ``xfrc_applied``, recomputed before every MuJoCo step.
        """
        engine, mujoco = self.engine, self.engine.mujoco
        n = int(round(h / self.options.timestep))
        engine.data.ctrl[engine.actuator_ids] = u
        for _ in range(n):
            if external:
                mujoco.mj_kinematics(engine.model, engine.data)
                engine.apply_wrenches(external)
            elif engine.data.xfrc_applied.any():
                engine.data.xfrc_applied[:] = 0.0
            mujoco.mj_step(engine.model, engine.data)
        return engine.state()

    def residual(self, x: np.ndarray) -> float:
        """||F(x)|| of the package's model at a state MuJoCo reached [m, m/s]."""
        return float(np.linalg.norm(self.robot.state_constraint(x)))

    def project(self, x: np.ndarray) -> np.ndarray:
        """``x`` unchanged: MuJoCo keeps the loops closed with its own soft constraints."""
        return x

    def __repr__(self) -> str:
        o = self.options
        return (
            f"MujocoPlant({self.robot.name!r}, timestep={o.timestep:g}, "
            f"integrator={o.integrator}, solimp_d={o.solimp[0]:g})"
        )
