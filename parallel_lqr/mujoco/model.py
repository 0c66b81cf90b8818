"""A robot as a compiled MuJoCo model, with the map between its state and the package's.

MuJoCo orders its coordinates depth-first through the MJCF body tree and
writes ball-joint quaternions as (w, x, y, z); the package orders them as
Pinocchio does, with quaternions (x, y, z, w).  :class:`StateMap` converts
x = (q, v) to (qpos, qvel) and back explicitly, so a controller designed on the
package's model always sees its own joint order.  Both engines take a ball
joint's velocity as the angular velocity in the child frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from parallel_lqr.errors import MujocoError
from parallel_lqr.mujoco.mjcf import Mjcf, robot_mjcf
from parallel_lqr.mujoco.options import MujocoOptions

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

MUJOCO_MIN_VERSION = (4, 0)
"""Lowest MuJoCo release the package is tested with."""


def require_mujoco() -> Any:
    """The ``mujoco`` module, or a :class:`MujocoError` saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise MujocoError(
            "MuJoCo is not installed; install the extra: pip install 'parallel-lqr[mujoco]'"
        ) from None
    version = tuple(int(p) for p in mujoco.__version__.split(".")[:2])
    if version < MUJOCO_MIN_VERSION:
        raise MujocoError(
            f"MuJoCo {mujoco.__version__} is too old (need >= 4.0); "
            "pip install -U 'parallel-lqr[mujoco]'"
        )
    return mujoco


@dataclass(frozen=True)
class StateMap:
    """Index maps between the package's x = (q, v) and MuJoCo's (qpos, qvel).

    Attributes
    ----------
    nq, nv:
        Sizes (the same in both engines).
    qpos_of_q:
        For every scalar coordinate of q (ball quaternions included), its
        index in qpos; quaternions are reordered (x, y, z, w) <-> (w, x, y, z).
    dof_of_v:
        For every velocity coordinate of v, its index in qvel.
    """

    nq: int
    nv: int
    qpos_of_q: np.ndarray
    dof_of_v: np.ndarray

    def to_mujoco(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) of the package state x."""
        qpos = np.empty(self.nq)
        qvel = np.empty(self.nv)
        qpos[self.qpos_of_q] = x[: self.nq]
        qvel[self.dof_of_v] = x[self.nq :]
        return qpos, qvel

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """The package state x of MuJoCo's (qpos, qvel)."""
        return np.concatenate([qpos[self.qpos_of_q], qvel[self.dof_of_v]])

    def velocity_matrix(self, matrix: np.ndarray) -> np.ndarray:
        """An (nv x nv) MuJoCo matrix (mass matrix) in the package's velocity order."""
        return matrix[np.ix_(self.dof_of_v, self.dof_of_v)]

    def velocity_vector(self, vector: np.ndarray) -> np.ndarray:
        """An nv MuJoCo vector (forces, accelerations) in the package's velocity order."""
        return vector[self.dof_of_v]


class MujocoModel:
    """A robot compiled by MuJoCo, with its state map and force anchors.

    Parameters
    ----------
    robot:
        The robot.
    options:
        Softness, realism terms, integrator.
    timestep:
        MuJoCo step [s] when ``options.timestep`` is not set.
    mjcf:
        An already written :class:`~parallel_lqr.mujoco.mjcf.Mjcf` to compile.

    Attributes
    ----------
    model, data:
        MuJoCo's ``MjModel`` and ``MjData``.
    mjcf:
        The MJCF it was compiled from.
    state_map:
        :class:`StateMap` between the engines.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        options: MujocoOptions | None = None,
        *,
        timestep: float = 1e-3,
        mjcf: Mjcf | None = None,
    ) -> None:
        mujoco = require_mujoco()
        self.mujoco = mujoco
        self.robot = robot
        self.options = options = options or MujocoOptions()
        self.mjcf = mjcf if mjcf is not None else robot_mjcf(robot, options, timestep=timestep)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.mjcf.xml)
        except ValueError as exc:
            first = str(exc).strip().splitlines()[0]
            raise MujocoError(
                f"MuJoCo does not compile the model of {robot.name}: {first}"
            ) from None
        self.data = mujoco.MjData(self.model)
        self.state_map = self._state_map()
        self.actuator_ids = np.array(
            [
                mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
                for n in self.mjcf.actuators
            ]
        )
        self._anchors: dict[int, tuple[int, np.ndarray]] = {}

    # -------------------------------------------------------------- mapping
    def _state_map(self) -> StateMap:
        mujoco, model = self.mujoco, self.model
        qpos_of_q = np.empty(self.robot.nq, dtype=int)
        dof_of_v = np.empty(self.robot.nv, dtype=int)
        for joint in self.mjcf.joints:
            ids = [
                mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joint.mujoco_names
            ]
            if joint.kind == "ball":
                adr = model.jnt_qposadr[ids[0]]
                qpos_of_q[joint.idx_q : joint.idx_q + 4] = [adr + 1, adr + 2, adr + 3, adr]
                dof = model.jnt_dofadr[ids[0]]
                dof_of_v[joint.idx_v : joint.idx_v + 3] = [dof, dof + 1, dof + 2]
            else:
                for n, jid in enumerate(ids):
                    qpos_of_q[joint.idx_q + n] = model.jnt_qposadr[jid]
                    dof_of_v[joint.idx_v + n] = model.jnt_dofadr[jid]
        if model.nq != self.robot.nq or model.nv != self.robot.nv:
            raise MujocoError(
                f"MuJoCo's model of {self.robot.name} has nq {model.nq}, nv {model.nv}; "
                f"the package's has {self.robot.nq}, {self.robot.nv}"
            )
        return StateMap(self.robot.nq, self.robot.nv, qpos_of_q, dof_of_v)

    def anchor(self, frame: int | str) -> tuple[int, np.ndarray]:
        """MuJoCo body id and local position [m] of a Pinocchio frame's origin."""
        fid = frame if isinstance(frame, int | np.integer) else self.robot.frame_id(frame)
        fid = int(fid)
        if fid not in self._anchors:
            found = self.mjcf.anchors.get(fid)
            if found is None:
                raise MujocoError(
                    f"frame {self.robot.model.frames[fid].name!r} is on a massless link that "
                    "MuJoCo absorbed into its child; forces cannot be applied there exactly"
                )
            body = self.mujoco.mj_name2id(self.model, self.mujoco.mjtObj.mjOBJ_BODY, found.body)
            self._anchors[fid] = (int(body), np.array(found.placement.translation))
        return self._anchors[fid]

    # -------------------------------------------------------------- state
    def set_state(self, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Write the package state x (and the action u) into MuJoCo's data."""
        qpos, qvel = self.state_map.to_mujoco(np.asarray(x, dtype=float))
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        if u is not None:
            self.data.ctrl[self.actuator_ids] = u

    def state(self) -> np.ndarray:
        """The package state x of MuJoCo's current data."""
        return self.state_map.from_mujoco(self.data.qpos, self.data.qvel)

    def apply_wrenches(self, external: dict[Any, np.ndarray] | None) -> None:
        """World-axis wrenches at frame origins, as ``xfrc_applied`` on their bodies.

        MuJoCo applies ``xfrc_applied`` at a body's centre of mass, so the
        torque gets the moment of the force about it: (p - c) x f.  Needs the
        kinematics of the current state (``mj_kinematics``).
        """
        data = self.data
        data.xfrc_applied[:] = 0.0
        for frame, value in (external or {}).items():
            w = np.asarray(value, dtype=float).ravel()
            if w.size == 3:
                w = np.concatenate([w, np.zeros(3)])
            body, local = self.anchor(frame)
            point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ local
            data.xfrc_applied[body, :3] += w[:3]
            data.xfrc_applied[body, 3:] += w[3:] + np.cross(point - data.xipos[body], w[:3])

    # -------------------------------------------------------------- dynamics
    def forward(
        self, x: np.ndarray, u: np.ndarray | None = None, external: dict | None = None
    ) -> None:
        """MuJoCo's forward dynamics at the package state x (results in ``data``)."""
        self.set_state(x, u if u is not None else np.zeros(len(self.actuator_ids)))
        if external:
            self.mujoco.mj_kinematics(self.model, self.data)
        self.apply_wrenches(external)
        self.mujoco.mj_forward(self.model, self.data)

    def acceleration(
        self, x: np.ndarray, u: np.ndarray, external: dict | None = None
    ) -> np.ndarray:
        """MuJoCo's joint accelerations at (x, u), in the package's order [rad/s^2, m/s^2]."""
        self.forward(x, u, external)
        return self.state_map.velocity_vector(self.data.qacc.copy())

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo's joint-space mass matrix at q (armature included), package order."""
        self.forward(np.concatenate([q, np.zeros(self.robot.nv)]))
        full = np.zeros((self.model.nv, self.model.nv))
        self.mujoco.mj_fullM(self.model, self.data, full)
        return self.state_map.velocity_matrix(full)

    def bias_forces(self, x: np.ndarray) -> np.ndarray:
        """MuJoCo's Coriolis, centrifugal and gravity forces at x, package order."""
        self.forward(x)
        return self.state_map.velocity_vector(self.data.qfrc_bias.copy())

    def closure_placements(self, q: np.ndarray) -> list[tuple[pin.SE3, pin.SE3]]:
        """World placements of each closure's two sites at q, in MuJoCo."""
        self.forward(np.concatenate([q, np.zeros(self.robot.nv)]))
        out = []
        for closure in self.robot.closures:
            pair = []
            for fid in (closure.frame_a, closure.frame_b):
                name = self.robot.model.frames[fid].name
                sid = self.mujoco.mj_name2id(self.model, self.mujoco.mjtObj.mjOBJ_SITE, name)
                pair.append(
                    pin.SE3(
                        self.data.site_xmat[sid].reshape(3, 3).copy(),
                        self.data.site_xpos[sid].copy(),
                    )
                )
            out.append((pair[0], pair[1]))
        return out

    def closure_residual(self, q: np.ndarray) -> np.ndarray:
        """Every closure's position error (a - b, world axes) at q, from MuJoCo's sites [m]."""
        return np.concatenate(
            [a.translation - b.translation for a, b in self.closure_placements(q)] or [np.zeros(0)]
        )
