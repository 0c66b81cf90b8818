"""Idle motions: motions of the mechanism that no actuator can reach and that move nothing else.

Models written by other toolboxes often contain them: a rod between two ball
joints (each ball as three revolutes) spins about the line through the two
ball centres; a body between two coaxial revolutes spins about their common
axis.  They exist at every configuration, unlike the extra mobility of a
forward singularity, and in the tangent linearisation they are marginal modes
(eigenvalues at about 0) that the PBH test correctly finds uncontrollable.

Definition used here (velocities v in the nv-dimensional velocity space, at an
assembled configuration q).  A velocity v is *idle* when

1. it keeps the loop closures, J(q) v = 0;
2. every actuated joint is at rest, S^T v = 0;
3. every body that ends a branch (no child joint, no closure frame) is at
   rest: a passive pendulum at the end of a serial branch is a real degree of
   freedom, not an idle one;
4. every *connection point* is at rest: the origin of every joint (on its axis
   for a revolute, at its centre for a ball) and both points of every point
   closure.  A frame (6D) closure joins two parts of one rigid body, so its
   frame is not a connection point.

Conditions 1-4 make each moving body turn about an axis through the points
where it is attached (a pure rotation with its attachments fixed), while every
other body stays still.  Conditions 1-3 define the linear space K(q) of motions
with the actuators locked; condition 4 is imposed with a tolerance:
:data:`IDLE_TOL` times the robot's size, per unit angular speed, so that
*nearly* idle motions (ball joints whose three axes miss each other by a
fraction of a millimetre in a CAD export) are found too; their coupling is
reported.  The directions of K(q) whose connection points move less than that
are the idle space Z(q).  Its dimension is checked at several assembled
configurations: the generic (smallest) one is the robot's idle dimension, and
at a special configuration where more directions qualify the ``dim`` directions
closest to idle are kept.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from parallel_lqr.errors import AssemblyError, DynamicsError
from parallel_lqr.linalg import RANK_TOL
from parallel_lqr.robot import LWA, ParallelRobot
from parallel_lqr.scale import robot_size
from parallel_lqr.tangent import null_space

IDLE_TOL = 1e-2
"""Largest connection-point speed, relative to (robot size x angular speed), of
a motion counted as idle.  Exactly idle motions are at ~1e-15; Gepetto's
nearly idle rods at ~1e-4; a genuine passive mechanism at ~1."""

IDLE_NEUTRAL = 1e-3
"""Idle modes whose eigenvalue is below this in magnitude [rad/s] are neutral:
left out of the design (in 5 s they move by less than 0.5 %).  Faster idle
modes (a spinning rod whose centre of mass is off its axis is a pendulum) are
coupled to the rest by gravity or inertia and are controlled with the others
(:func:`parallel_lqr.fixed_point.split_linearization`); settling
(:mod:`parallel_lqr.settle`) leaves no idle motion unstable faster than this."""

PART_TOL = 1e-3
"""A joint (body) takes part in the idle motions when its speed (twist) is above
PART_TOL times the largest one."""


@dataclass(frozen=True)
class IdleMotions:
    """The idle motions of a robot.

    Attributes
    ----------
    dim:
        Number of independent idle motions (generic over the sampled configurations).
    joints:
        Joints that move in some idle motion, in model order.
    bodies:
        Links (URDF names) that move in some idle motion.
    coupling:
        Largest connection-point speed of the idle motions at the reference,
        relative to robot size x angular speed (0: exactly idle).
    dims:
        Idle dimension found at each sampled assembled configuration.
    size:
        Characteristic length of the robot used for the tolerance [m].
    """

    dim: int
    joints: tuple[str, ...]
    bodies: tuple[str, ...]
    coupling: float
    dims: tuple[int, ...]
    size: float

    def as_dict(self) -> dict[str, object]:
        """JSON-ready summary (the ``idle`` entry of ``parallel-lqr check --json``)."""
        return {
            "dim": self.dim,
            "joints": list(self.joints),
            "bodies": list(self.bodies),
            "coupling": self.coupling,
            "samples": list(self.dims),
        }


_CACHE: weakref.WeakKeyDictionary[ParallelRobot, IdleMotions] = weakref.WeakKeyDictionary()


class _Rows:
    """The fixed structure of conditions 2-4: leaf bodies and connection points."""

    def __init__(self, robot: ParallelRobot) -> None:
        model = robot.model
        has_child = {int(model.parents[j]) for j in range(1, model.njoints)}
        closure_joints = {
            model.frames[f].parentJoint for c in robot.closures for f in (c.frame_a, c.frame_b)
        }
        actuated = set(robot.actuated_v.tolist())
        self.leaves = [
            j
            for j in range(1, model.njoints)
            if j not in has_child
            and j not in closure_joints
            and not set(range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv))
            <= actuated
        ]
        self.joints = list(range(1, model.njoints))
        self.points = [f for c in robot.closures if c.size == 3 for f in (c.frame_a, c.frame_b)]


def _locked(robot: ParallelRobot, q: np.ndarray, rows: _Rows) -> tuple[np.ndarray, np.ndarray]:
    """K(q) (conditions 1-3) and the connection-point velocity rows C(q) (condition 4)."""
    model, data = robot.model, robot.data
    robot._kinematics(q)
    blocks = [robot._velocity_jacobian_full()[robot.rows], robot.S.T]
    blocks += [pin.getJointJacobian(model, data, j, LWA) for j in rows.leaves]
    k = null_space(np.vstack(blocks))
    c = [pin.getJointJacobian(model, data, j, LWA)[:3] for j in rows.joints]
    c += [pin.getFrameJacobian(model, data, f, LWA)[:3] for f in rows.points]
    return k, np.vstack(c)


def _angular(robot: ParallelRobot, v: np.ndarray) -> np.ndarray:
    """Largest body angular speed of each column of v, after _locked's kinematics [rad/s]."""
    out = np.zeros(v.shape[1])
    for j in range(1, robot.model.njoints):
        w = pin.getJointJacobian(robot.model, robot.data, j, LWA)[3:] @ v
        out = np.maximum(out, np.linalg.norm(w, axis=0))
    return out


def _idle_at(
    robot: ParallelRobot, q: np.ndarray, rows: _Rows, size: float, dim: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Idle velocity basis Z(q) (nv x k) and the relative connection speed of each column."""
    k, c = _locked(robot, q, rows)
    if k.shape[1] == 0:
        return k, np.zeros(0)
    # directions of K ordered by how much they move connection points
    _, sv, vt = np.linalg.svd(c @ k)
    sv = np.concatenate([sv, np.zeros(k.shape[1] - sv.size)])
    order = np.argsort(sv)
    cand = k @ vt.T[:, order]
    speed = sv[order] / (size * np.maximum(_angular(robot, cand), 1e-300))
    n = int(np.sum(speed < IDLE_TOL)) if dim is None else dim
    return cand[:, :n], speed[:n]


def idle_joint_mask(robot: ParallelRobot) -> np.ndarray:
    """Boolean mask over the nv velocity coordinates: True for joints of idle motions."""
    idle = find_idle_motions(robot)
    mask = np.zeros(robot.nv, dtype=bool)
    for name in idle.joints:
        joint = robot.model.joints[robot.model.getJointId(name)]
        mask[joint.idx_v : joint.idx_v + joint.nv] = True
    return mask


def idle_velocities(robot: ParallelRobot, q: np.ndarray) -> np.ndarray:
    """Orthonormal basis (nv x dim) of the idle velocities at an assembled configuration q."""
    idle = find_idle_motions(robot)
    if idle.dim == 0:
        return np.zeros((robot.nv, 0))
    z, _ = _idle_at(robot, robot._check_q(q), _Rows(robot), idle.size, idle.dim)
    return np.linalg.qr(z)[0] if z.shape[1] else z


def find_idle_motions(
    robot: ParallelRobot, q: np.ndarray | None = None, *, samples: int = 4, seed: int = 0
) -> IdleMotions:
    """Detect the idle motions of ``robot`` (cached per robot when called with defaults).

    Parameters
    ----------
    robot:
        The robot.
    q:
        Reference configuration (default: the robot's first pose).
    samples:
        Number of other assembled configurations (random perturbations of q,
        projected) at which the dimension is checked.
    seed:
        Seed of those perturbations.
    """
    default = q is None and samples == 4 and seed == 0
    if default and robot in _CACHE:
        return _CACHE[robot]
    q = robot.pose() if q is None else robot.project_configuration(q)
    size = robot_size(robot, q)
    rows = _Rows(robot)
    rng = np.random.default_rng(seed)
    configurations = [q]
    for _ in range(samples):
        try:
            configurations.append(
                robot.project_configuration(
                    pin.integrate(robot.model, q, 0.3 * rng.standard_normal(robot.nv))
                )
            )
        except (AssemblyError, DynamicsError):
            continue
    dims = tuple(_idle_at(robot, c, rows, size)[0].shape[1] for c in configurations)
    dim = min(dims)
    z, speed = _idle_at(robot, q, rows, size, dim)
    joints: list[str] = []
    bodies: list[str] = []
    if dim:
        robot._kinematics(q)
        twists = {
            j: float(np.abs(pin.getJointJacobian(robot.model, robot.data, j, LWA) @ z).max())
            for j in range(1, robot.model.njoints)
        }
        top_twist, top_rate = max(twists.values()), float(np.abs(z).max())
        moving = set()
        # a joint or body takes part when it moves by more than PART_TOL of the
        # largest motion (nearly idle motions drag the rest by ~1e-4)
        for j in range(1, robot.model.njoints):
            if twists[j] > PART_TOL * top_twist:
                moving.add(j)
            joint = robot.model.joints[j]
            if np.abs(z[joint.idx_v : joint.idx_v + joint.nv]).max() > PART_TOL * top_rate:
                joints.append(robot.model.names[j])
        bodies = [
            f.name
            for f in robot.model.frames
            if f.type == pin.FrameType.BODY and f.parentJoint in moving
        ]
    result = IdleMotions(
        dim=dim,
        joints=tuple(joints),
        bodies=tuple(bodies),
        coupling=float(speed.max()) if speed.size else 0.0,
        dims=dims,
        size=size,
    )
    if default:
        _CACHE[robot] = result
    return result


def split_tangent(
    robot: ParallelRobot, x: np.ndarray, basis: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Split a tangent basis U (2 nv x d_X) of the state manifold at x into (U_c, U_i).

    U_i (2 nv x 2 dim) spans the projections onto the tangent space of the idle
    displacements (z, 0) and idle velocities (0, z); U_c (2 nv x (d_X - 2 dim))
    is its orthogonal complement in the tangent space, the modes a controller
    acts on.  Both are orthonormal; [U_c, U_i] is a rotation of U.
    """
    idle = find_idle_motions(robot)
    if idle.dim == 0:
        return basis, basis[:, :0]
    nv = robot.nv
    z = idle_velocities(robot, x[: robot.nq])
    k = z.shape[1]
    w = np.zeros((2 * nv, 2 * k))
    w[:nv, :k] = z
    w[nv:, k:] = z
    left, sv, _ = np.linalg.svd(basis.T @ w, full_matrices=True)
    rank = int(np.sum(sv > RANK_TOL * max(1.0, sv[0])))
    return basis @ left[:, rank:], basis @ left[:, :rank]
