"""MuJoCo as a second physics engine: MJCF export and a plant for the simulator.

Install with ``pip install 'parallel-lqr[mujoco]'``.  Writing MJCF text
(:func:`robot_mjcf`) needs only Pinocchio; compiling it (:class:`MujocoModel`)
and simulating (:class:`MujocoPlant`) import ``mujoco`` when they are built,
and raise :class:`~parallel_lqr.errors.MujocoError` with the install command
when it is missing.

Modules, in import order: :mod:`~parallel_lqr.mujoco.options` (the settings),
:mod:`~parallel_lqr.mujoco.mjcf` (the MJCF writer), :mod:`~parallel_lqr.mujoco.model`
(the compiled model and the state map), :mod:`~parallel_lqr.mujoco.plant` (the
simulator's plant).
"""

from parallel_lqr.mujoco.mjcf import Mjcf, robot_mjcf
from parallel_lqr.mujoco.model import MujocoModel, StateMap, require_mujoco
from parallel_lqr.mujoco.options import INTEGRATORS, MujocoOptions
from parallel_lqr.mujoco.plant import MujocoPlant

__all__ = [
    "INTEGRATORS",
    "Mjcf",
    "MujocoModel",
    "MujocoOptions",
    "MujocoPlant",
    "StateMap",
    "require_mujoco",
    "robot_mjcf",
]
