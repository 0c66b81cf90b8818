"""The parallel robot: a Pinocchio tree, its loop closures and their kinematics.

Notation (paper Section II): q is the configuration (nq), v its velocity (nv),
x = (q, v) the state, Phi(q) = 0 the loop closures, Phi_q their Jacobian and
F(x) = (Phi(q), J(q) v) = 0 the state manifold X (Eqs. 1-4).

Constraint rows.  A point closure gives 3 equations, the world position of
point a minus that of point b; a frame closure gives 6, the same 3 plus
-R_a log3(R_a^T R_b), the relative rotation in world axes.  Planar mechanisms
closed by 3D points have rows that are identically zero, and any mechanism may
have redundant rows, so the package never assumes independence: at load time
the rank of Phi_q is found with an SVD (:func:`parallel_lqr.linalg.numerical_rank`)
over assembled configurations and a rank-revealing (pivoted) QR selects that
many independent rows.  Every quantity below uses the selected rows only.

Velocity rows.  J(q) is the relative velocity Jacobian of the closure points in
world axes (linear rows, plus angular rows for frame closures).  For point
closures J = Phi_q, exactly Eq. (10) of the paper.  For frame closures J and
Phi_q are equal on the manifold (R_a = R_b there), row by row, because both
express the rotation in world axes: the rows selected on Phi_q are then
independent rows of J as well.  (With the rotation in a closure frame's own
axes, a planar mechanism whose plane is not the world's xy plane kept the wrong
angular row of J: Gepetto's 5bar_linkage lost its loop's rotation constraint.)

Lie-group state.  With ball joints (Pinocchio's spherical joint: a unit
quaternion, nq 4, nv 3) the configuration space is not a vector space, so
nothing here adds or subtracts configurations: x1 (-) x0 (a vector of R^{2 nv},
:meth:`ParallelRobot.state_difference`), x (+) dx
(:meth:`ParallelRobot.state_integrate`) and interpolation go through
Pinocchio's ``difference``, ``integrate`` and ``interpolate``.  Every tangent
vector, Jacobian column, tangent basis and weight lives in the velocity space
(2 nv coordinates), and a finite-difference perturbation along a tangent
vector dx is ``state_integrate(x, eps * dx)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy.linalg

from parallel_lqr.assembly import solve_assembly
from parallel_lqr.description import (
    LoopClosureSpec,
    RobotDescription,
    load_description,
)
from parallel_lqr.errors import (
    AssemblyError,
    DynamicsError,
    RobotDescriptionError,
    did_you_mean,
)
from parallel_lqr.joints import (
    UNITS,
    joint_kind,
    random_configuration,
    replace_joints,
    universal_names,
)
from parallel_lqr.linalg import min_norm_solve, numerical_rank
from parallel_lqr.urdf import build_model, check_urdf, read_urdf

ASSEMBLY_TOL = 1e-10
"""Residual norm below which a configuration counts as assembled [m, rad]."""

ASSEMBLED_POSE = "assembled"
"""Name of the pose of a description without poses: an assembled configuration
found from the URDF zero (:meth:`ParallelRobot.find_assembly`)."""

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True)
class LoopClosure:
    """A loop closure resolved against the Pinocchio model.

    Attributes
    ----------
    spec:
        The closure as written in the description.
    frame_a, frame_b:
        Ids of the operational frames added at the two closure points.
    rows:
        Indices of this closure's equations in the full residual.
    """

    spec: LoopClosureSpec
    frame_a: int
    frame_b: int
    rows: tuple[int, ...]

    @property
    def size(self) -> int:
        return 3 if self.spec.type == "point" else 6


@dataclass(frozen=True)
class KinematicsSolution:
    """The result of one kinematics solve (:meth:`ParallelRobot.assemble`,
    :meth:`ParallelRobot.forward_kinematics`).

    Attributes
    ----------
    q:
        The configuration (nq) [rad or m].
    iterations:
        Gauss-Newton iterations taken (one constraint Jacobian each).
    residual:
        Norm of the loop-closure residual at ``q`` [m or rad].
    """

    q: np.ndarray
    iterations: int
    residual: float


def load_robot(path: str | Path) -> ParallelRobot:
    """Load a parallel robot from its YAML description, or a shipped robot by name.

    Parameters
    ----------
    path:
        The YAML file (native or Gepetto dialect; its URDF is found relative
        to it), or the name of a shipped robot such as ``"five_bar"``
        (:func:`parallel_lqr.registry.shipped_robots`).

    Returns
    -------
    ParallelRobot

    Raises
    ------
    RobotDescriptionError
        When the YAML, the URDF or their combination is malformed.
    """
    return ParallelRobot(load_description(path))


class ParallelRobot:
    """A robot with closed kinematic chains, built from a :class:`RobotDescription`.

    Parameters
    ----------
    description:
        The validated description.
    urdf_xml:
        URDF text to use instead of reading ``description.urdf`` (used to
        build plants with altered parameters).

    Attributes
    ----------
    model, data:
        Pinocchio model of the spanning tree, and a data object for it.
    closures:
        The resolved loop closures.
    actuated_names:
        Actuated joint names; the action u follows this order.
    S:
        Actuation matrix (nv x nu): generalized forces = S u.
    """

    def __init__(self, description: RobotDescription, urdf_xml: str | None = None) -> None:
        self.description = description
        self.name = description.name
        self.model = _build_model(description, urdf_xml)
        self.model.gravity.linear = np.asarray(description.gravity, dtype=float)
        self.joint_names: tuple[str, ...] = tuple(
            self.model.names[j] for j in range(1, self.model.njoints)
        )
        self._check_joints()
        self.actuated_names = description.actuated
        self.actuated_v = self._actuated_indices()
        self.actuated_q = np.array(
            [self.model.joints[self.model.getJointId(n)].idx_q for n in self.actuated_names], int
        )
        self.passive_v = np.array(
            [i for i in range(self.model.nv) if i not in set(self.actuated_v.tolist())], dtype=int
        )
        for joint, limit in description.effort_limits.items():  # the YAML's, over the URDF's
            self.model.effortLimit[self.model.joints[self.model.getJointId(joint)].idx_v] = limit
        self.S = np.zeros((self.model.nv, len(self.actuated_v)))
        self.S[self.actuated_v, np.arange(len(self.actuated_v))] = 1.0
        self.closures = self._add_closure_frames()
        self.data = self.model.createData()
        self.n_constraints = sum(c.size for c in self.closures)
        self._from_zero: KinematicsSolution | AssemblyError | None = None
        self.rows, self.constraint_rank = self._select_rows()
        self._state_rows = np.concatenate([self.rows, self.n_constraints + self.rows])
        self._points_only = all(c.size == 3 for c in self.closures)
        self._frame_parents = self._closure_frame_parents()
        self._zero_v = np.zeros(self.model.nv)
        # the selected rows of each point closure, for drift (a slice when contiguous)
        selected = set(self.rows.tolist())
        self._drift_rows = []
        for c in self.closures:
            local = [i for i in range(c.size) if c.rows[0] + i in selected]
            contiguous = bool(local) and local == list(range(local[0], local[-1] + 1))
            at = slice(local[0], local[-1] + 1) if contiguous else np.array(local, dtype=int)
            self._drift_rows.append((c.frame_a, c.frame_b, at))
        # (frame a, frame b, first row, size) per closure, for the per-step drift check
        self._closure_frames = [(c.frame_a, c.frame_b, c.rows[0], c.size) for c in self.closures]
        self._split_at, self._x_shape = self.model.nq, (self.model.nq + self.model.nv,)
        if self.nv - self.constraint_rank <= 0:
            raise RobotDescriptionError(
                description.path,
                "loop_closures",
                f"the loop closures remove all {self.nv} degrees of freedom of the tree "
                f"(constraint rank {self.constraint_rank}); at least one must remain",
            )
        self.end_effector = self._end_effector_frame()
        self._poses: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ sizes
    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def nu(self) -> int:
        return int(self.S.shape[1])

    @property
    def nx(self) -> int:
        """Size of a state vector x = (q, v), nq + nv."""
        return self.nq + self.nv

    @property
    def ndx(self) -> int:
        """Size of a tangent vector of the state space, 2 nv."""
        return 2 * self.nv

    @cached_property
    def velocity_names(self) -> tuple[str, ...]:
        """One label per velocity coordinate: the joint name, ``joint:x|y|z`` for a ball."""
        out: list[str] = []
        for name, joint in zip(self.joint_names, self.model.joints[1:], strict=True):
            out += [name] if joint.nv == 1 else [f"{name}:{a}" for a in "xyz"[: joint.nv]]
        return tuple(out)

    @cached_property
    def velocity_joints(self) -> tuple[str, ...]:
        """The joint name of each velocity coordinate (nv entries)."""
        out: list[str] = []
        for name, joint in zip(self.joint_names, self.model.joints[1:], strict=True):
            out += [name] * joint.nv
        return tuple(out)

    @cached_property
    def configuration_names(self) -> tuple[str, ...]:
        """One label per configuration coordinate: ``joint:qx|qy|qz|qw`` for a ball."""
        out: list[str] = []
        for name, joint in zip(self.joint_names, self.model.joints[1:], strict=True):
            out += [name] if joint.nq == 1 else [f"{name}:q{a}" for a in "xyzw"[: joint.nq]]
        return tuple(out)

    # ------------------------------------------------------------------ units
    @cached_property
    def joint_units(self) -> dict[str, dict[str, str]]:
        """Joint name -> units of its position, velocity, acceleration and effort
        (rad, rad/s, rad/s^2, N m for revolute and ball joints; m, m/s, m/s^2, N
        for prismatic ones)."""
        return {
            name: dict(UNITS[joint_kind(joint)])
            for name, joint in zip(self.joint_names, self.model.joints[1:], strict=True)
        }

    def velocity_units(self, quantity: str = "position") -> tuple[str, ...]:
        """The unit of ``quantity`` (position, velocity, acceleration, effort) for
        each velocity coordinate (nv entries)."""
        return tuple(self.joint_units[j][quantity] for j in self.velocity_joints)

    @property
    def actuator_units(self) -> tuple[str, ...]:
        """The unit of each action component: N m (revolute) or N (prismatic)."""
        return tuple(self.joint_units[j]["effort"] for j in self.actuated_names)

    def position_limits(self) -> dict[str, tuple[float, float]]:
        """URDF position limits (lower, upper) of the one-degree-of-freedom joints
        that have finite ones [rad or m]; ball joints and continuous joints have none."""
        out = {}
        low, high = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for name, joint in zip(self.joint_names, self.model.joints[1:], strict=True):
            if joint.nq != 1:
                continue
            lo, hi = float(low[joint.idx_q]), float(high[joint.idx_q])
            if np.isfinite(lo) and np.isfinite(hi) and max(abs(lo), abs(hi)) < 1e10 and lo < hi:
                out[name] = (lo, hi)
        return out

    # ------------------------------------------------------ Lie-group state
    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """q1 (-) q0: the velocity (nv) that takes q0 to q1 in unit time."""
        return pin.difference(self.model, self._check_q(q0), self._check_q(q1))

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q (+) dq: q moved along the tangent vector dq (nv) for unit time."""
        return pin.integrate(self.model, self._check_q(q), np.asarray(dq, dtype=float))

    def state_difference(self, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
        """x1 (-) x0 in R^{2 nv}: (difference of configurations, v1 - v0)."""
        q0, v0 = self.split(x0)
        q1, v1 = self.split(x1)
        return np.concatenate([pin.difference(self.model, q0, q1), v1 - v0])

    def state_integrate(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        """x (+) dx: configuration integrated along dx[:nv], velocity plus dx[nv:]."""
        q, v = self.split(x)
        dx = np.asarray(dx, dtype=float)
        if dx.shape != (self.ndx,):
            raise DynamicsError(f"expected a tangent vector of shape ({self.ndx},), got {dx.shape}")
        n = self.nv
        return np.concatenate([pin.integrate(self.model, q, dx[:n]), v + dx[n:]])

    def state_integrate_jacobians(
        self, x: np.ndarray, dx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians of x (+) dx with respect to x and to dx, in tangent coordinates.

        Both are (2 nv x 2 nv): Pinocchio's ``dIntegrate`` in the configuration
        block, the identity in the velocity block (vector addition).
        """
        q, _ = self.split(x)
        n = self.nv
        dx = np.asarray(dx, dtype=float)
        d_x, d_dx = np.eye(2 * n), np.eye(2 * n)
        d_x[:n, :n] = pin.dIntegrate(self.model, q, dx[:n], pin.ArgumentPosition.ARG0)
        d_dx[:n, :n] = pin.dIntegrate(self.model, q, dx[:n], pin.ArgumentPosition.ARG1)
        return d_x, d_dx

    def state_interpolate(self, x0: np.ndarray, x1: np.ndarray, s: float) -> np.ndarray:
        """The state a fraction s in [0, 1] of the way from x0 to x1 (geodesic in q)."""
        q0, v0 = self.split(x0)
        q1, v1 = self.split(x1)
        return np.concatenate(
            [pin.interpolate(self.model, q0, q1, float(s)), v0 + float(s) * (v1 - v0)]
        )

    def state_transport(self, x: np.ndarray) -> np.ndarray:
        """Extra term of the error dynamics along a moving reference (2 nv x 2 nv).

        For e = x (-) x_ref(t) with x_ref moving at velocity v, de/dt =
        (g_x + C) e + g_u du to first order, with C = d/dh dIntegrate_q(q, h v)
        at h = 0 in the (q, q) block: -[omega]x for a ball joint turning at
        omega, zero for revolute and prismatic joints (and at rest).
        """
        q, v = self.split(x)
        n = self.nv
        out = np.zeros((self.ndx, self.ndx))
        if self.nq == n or not np.any(v):
            return out
        h = 1e-6
        arg0 = pin.ArgumentPosition.ARG0
        plus = pin.dIntegrate(self.model, q, h * v, arg0)
        minus = pin.dIntegrate(self.model, q, -h * v, arg0)
        out[:n, :n] = (plus - minus) / (2 * h)
        return out

    @property
    def state_dim(self) -> int:
        """Generic dimension d_X of the state manifold, 2 (nv - rank Phi_q)."""
        return 2 * (self.nv - self.constraint_rank)

    @property
    def passive_names(self) -> tuple[str, ...]:
        return tuple(self.velocity_names[i] for i in self.passive_v)

    # -------------------------------------------------------------- kinematics
    def _kinematics(self, q: np.ndarray) -> None:
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)

    def residual(self, q: np.ndarray) -> np.ndarray:
        """Loop-closure residual Phi(q), independent rows only [m, rad]."""
        q = self._check_q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self._residual_full()[self.rows]

    def _residual_full(self) -> np.ndarray:
        out = np.empty(self.n_constraints)
        for c in self.closures:
            ma, mb = self.data.oMf[c.frame_a], self.data.oMf[c.frame_b]
            out[c.rows[0] : c.rows[0] + 3] = ma.translation - mb.translation
            if c.size == 6:
                # world axes, like the rows of J: a subset of the rows then
                # means the same equations for Phi_q and for J
                out[c.rows[0] + 3 : c.rows[0] + 6] = -ma.rotation @ pin.log3(
                    ma.rotation.T @ mb.rotation
                )
        return out

    def constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Exact Jacobian Phi_q of :meth:`residual` (rank x nv)."""
        q = self._check_q(q)
        self._kinematics(q)
        return self._phi_q_full()[self.rows]

    def _phi_q_full(self) -> np.ndarray:
        out = np.empty((self.n_constraints, self.nv))
        for c in self.closures:
            ja = pin.getFrameJacobian(self.model, self.data, c.frame_a, LWA)
            jb = pin.getFrameJacobian(self.model, self.data, c.frame_b, LWA)
            r = c.rows[0]
            out[r : r + 3] = ja[:3] - jb[:3]
            if c.size == 6:
                ra, rb = self.data.oMf[c.frame_a].rotation, self.data.oMf[c.frame_b].rotation
                rel = ra.T @ rb
                log = pin.log3(rel)
                # d log3(R_a^T R_b) = Jlog3 (w_b - R_rel^T w_a), angular rates in local axes;
                # d(-R_a log) = [R_a log]x w_a - R_a d log, in world axes
                d_log = pin.Jlog3(rel) @ (rb.T @ jb[3:] - rel.T @ ra.T @ ja[3:])
                out[r + 3 : r + 6] = pin.skew(ra @ log) @ ja[3:] - ra @ d_log
        return out

    def velocity_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Velocity constraint Jacobian J(q): J v = 0 on the manifold (rank x nv)."""
        q = self._check_q(q)
        self._kinematics(q)
        return self._velocity_jacobian_full()[self.rows]

    def _velocity_jacobian_full(self) -> np.ndarray:
        out = np.empty((self.n_constraints, self.nv))
        for c in self.closures:
            ja = pin.getFrameJacobian(self.model, self.data, c.frame_a, LWA)
            jb = pin.getFrameJacobian(self.model, self.data, c.frame_b, LWA)
            out[c.rows[0] : c.rows[0] + c.size] = (ja - jb)[: c.size]
        return out

    def drift(self, x: np.ndarray) -> float:
        """||F(x)||, the norm of :meth:`state_constraint` (equal to rounding): the
        per-step drift check of a simulation, without forming F for point closures."""
        if not self._points_only or x.shape != self._x_shape or type(x) is not np.ndarray:
            drift = self.state_constraint(x)
            return math.sqrt(drift @ drift)
        model, data, nq = self.model, self.data, self._split_at
        pin.forwardKinematics(model, data, x[:nq], x[nq:])
        total = 0.0
        for fa, fb, rows in self._drift_rows:
            p = (
                pin.updateFramePlacement(model, data, fa).translation
                - pin.updateFramePlacement(model, data, fb).translation
            )[rows]
            w = (
                pin.getFrameVelocity(model, data, fa, LWA).linear
                - pin.getFrameVelocity(model, data, fb, LWA).linear
            )[rows]
            total += p @ p + w @ w
        return math.sqrt(total)

    def state_constraint(self, x: np.ndarray) -> np.ndarray:
        """F(x) = (Phi(q), J(q) v), Eq. (3).

        One forward-kinematics pass gives both halves: the closure frames'
        placements (Phi) and their relative velocity, which is J v (the rows
        of J are those velocities, Eq. 10) without forming J.  This is the
        drift check of every simulation step.
        """
        q, v = self.split(x)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        nc = self.n_constraints
        full = np.empty(2 * nc)
        for fa, fb, r, size in self._closure_frames:
            ma = pin.updateFramePlacement(model, data, fa)
            mb = pin.updateFramePlacement(model, data, fb)
            va = pin.getFrameVelocity(model, data, fa, LWA)
            vb = pin.getFrameVelocity(model, data, fb, LWA)
            full[r : r + 3] = ma.translation - mb.translation
            if size == 6:
                # world axes, as in _residual_full
                full[r + 3 : r + 6] = -ma.rotation @ pin.log3(ma.rotation.T @ mb.rotation)
                full[nc + r : nc + r + 6] = (va - vb).vector
            else:
                full[nc + r : nc + r + 3] = va.linear - vb.linear
        return full[self._state_rows]

    def state_constraint_jacobian(self, x: np.ndarray) -> np.ndarray:
        """F_x = [[Phi_q, 0], [d(J v)/dq, J]], Eq. (10), (2 rank x 2 nv)."""
        q, v = self.split(x)
        # the kinematics derivatives fill the joint Jacobians too (the same numbers as
        # computeJointJacobians): the synthesis calls this at every knot
        pin.computeForwardKinematicsDerivatives(self.model, self.data, q, v, self._zero_v)
        pin.updateFramePlacements(self.model, self.data)
        r, n = self.constraint_rank, self.nv
        fx = np.zeros((2 * r, 2 * n))
        jac = self._velocity_jacobian_full()[self.rows]
        fx[r:, n:] = jac
        # point closures only: Phi_q is J, row for row (the same subtraction)
        fx[:r, :n] = jac if self._points_only else self._phi_q_full()[self.rows]
        fx[r:, :n] = self._velocity_derivative_full()[self.rows]
        return fx

    def _velocity_derivative_full(self) -> np.ndarray:
        """d(J v)/dq, after computeForwardKinematicsDerivatives and computeJointJacobians.

        Pinocchio's LOCAL_WORLD_ALIGNED *frame* velocity derivative is not the
        derivative of the world velocity of the frame origin (checked against
        finite differences), so the linear rows use the point velocity
        derivatives and the angular rows rotate the LOCAL ones.
        """
        out = np.empty((self.n_constraints, self.nv))
        for c in self.closures:
            r = c.rows[0]
            out[r : r + c.size] = self._frame_velocity_dq(c.frame_a, c.size)
            out[r : r + c.size] -= self._frame_velocity_dq(c.frame_b, c.size)
        return out

    def _frame_velocity_dq(self, fid: int, size: int) -> np.ndarray:
        joint, placement = self._frame_parents[fid]
        lin = pin.getPointVelocityDerivatives(self.model, self.data, joint, placement, LWA)[0]
        if size == 3:
            return lin
        dv_local = pin.getFrameVelocityDerivatives(self.model, self.data, fid, LOCAL)[0]
        w_local = pin.getFrameVelocity(self.model, self.data, fid, LOCAL).angular
        j_local = pin.getFrameJacobian(self.model, self.data, fid, LOCAL)
        rot = self.data.oMf[fid].rotation
        # d(R w)/dq = R (dw/dq - [w]x J_w), angular rates in local axes
        ang = rot @ (dv_local[3:] - pin.skew(w_local) @ j_local[3:])
        return np.vstack([lin, ang])

    def singularity_measure(self, q: np.ndarray) -> float:
        """Smallest singular value of Phi_r, the constraint Jacobian on the passive joints.

        It vanishes at forward singularities, where the passive joints can move
        with the actuators locked.  ``inf`` for a robot without passive
        joints or without loops.
        """
        phi_r = self.constraint_jacobian(q)[:, self.passive_v]
        if phi_r.size == 0:
            return float("inf")
        return float(np.linalg.svd(phi_r, compute_uv=False).min(initial=np.inf))

    def singularity_sign(self, q: np.ndarray) -> float:
        """Sign-carrying measure: det Phi_r when square, else the smallest singular value."""
        phi_r = self.constraint_jacobian(q)[:, self.passive_v]
        if phi_r.shape[0] == phi_r.shape[1] and phi_r.size:
            return float(np.linalg.det(phi_r))
        return self.singularity_measure(q)

    # -------------------------------------------------------------- projection
    def project_configuration(
        self, q: np.ndarray, *, tol: float = 1e-12, max_iter: int = 100
    ) -> np.ndarray:
        """Nearest assembled configuration to ``q`` (Gauss-Newton, minimum-norm steps).

        Minimum-norm steps (least squares on Phi_q) keep the iteration well
        defined at forward singularities, where Phi_r drops rank.  The same
        iteration with its count and residual: :meth:`assemble`.

        Raises
        ------
        AssemblyError
            When the residual stays above :data:`ASSEMBLY_TOL`.
        """
        return self.assemble(q, tol=tol, max_iter=max_iter).q

    def assemble(
        self, q: np.ndarray, *, tol: float = 1e-12, max_iter: int = 100
    ) -> KinematicsSolution:
        """:meth:`project_configuration`, returning the iterations taken and the residual.

        Raises
        ------
        AssemblyError
            When the residual stays above :data:`ASSEMBLY_TOL`.
        """
        q = np.array(self._check_q(q), dtype=float)
        sol = self._gauss_newton(q, None, tol, max_iter)
        if sol.residual > ASSEMBLY_TOL:
            raise AssemblyError(
                self.description.path,
                None,
                f"the loop closures could not be assembled: the residual stayed at "
                f"{sol.residual:.3g} (tolerance {ASSEMBLY_TOL:g})",
                residual=sol.residual,
            )
        return sol

    def forward_kinematics(
        self,
        q_actuated: np.ndarray,
        q_guess: np.ndarray | None = None,
        *,
        tol: float = 1e-12,
        max_iter: int = 50,
    ) -> KinematicsSolution:
        """Closed-loop forward kinematics: actuated joints in, assembled configuration out.

        The actuated coordinates are fixed at ``q_actuated`` and the passive
        ones solved from Phi(q) = 0 by Gauss-Newton on the passive columns
        Phi_r of the constraint Jacobian (minimum-norm steps, halved until the
        residual decreases), starting from ``q_guess`` (default: the first
        pose).  The assembly branch found is the one Newton's method reaches
        from the guess.

        Parameters
        ----------
        q_actuated:
            Actuated joint values (nu) [rad or m], in ``actuated_names`` order.
        q_guess:
            Starting configuration (nq).
        tol:
            Residual norm at which to stop [m, rad].
        max_iter:
            Iteration limit.

        Raises
        ------
        AssemblyError
            When the residual stays above :data:`ASSEMBLY_TOL` (the actuated
            input is outside the workspace, or the guess too far).
        """
        q = np.array(self.pose() if q_guess is None else self._check_q(q_guess), dtype=float)
        values = np.asarray(q_actuated, dtype=float).ravel()
        if values.shape != (self.nu,):
            raise DynamicsError(
                f"expected {self.nu} actuated joint values ({', '.join(self.actuated_names)}), "
                f"got shape {np.shape(q_actuated)}"
            )
        q[self.actuated_q] = values
        sol = self._gauss_newton(q, self.passive_v, tol, max_iter)
        if sol.residual > ASSEMBLY_TOL:
            raise AssemblyError(
                self.description.path,
                None,
                f"forward kinematics did not converge: residual {sol.residual:.3g} after "
                f"{sol.iterations} iterations",
                residual=sol.residual,
            )
        return sol

    def _gauss_newton(
        self, q: np.ndarray, columns: np.ndarray | None, tol: float, max_iter: int
    ) -> KinematicsSolution:
        """Minimum-norm Gauss-Newton on Phi(q) = 0 over velocity ``columns`` (all if None).

        Steps are tangent vectors, applied with Pinocchio's ``integrate`` when
        the configuration holds quaternions (nq != nv).
        """
        vector = self.nq == self.nv
        res = self.residual(q)
        norm = float(np.linalg.norm(res))
        it = 0
        while norm >= tol and it < max_iter:
            jac = self.constraint_jacobian(q)
            step = min_norm_solve(jac if columns is None else jac[:, columns], res)
            alpha = 1.0
            while True:
                if not vector:
                    full = step if columns is None else np.zeros(self.nv)
                    if columns is not None:
                        full[columns] = step
                    trial = pin.integrate(self.model, q, -alpha * full)
                else:
                    trial = q.copy()
                    if columns is None:
                        trial -= alpha * step
                    else:
                        trial[columns] -= alpha * step
                trial_res = self.residual(trial)
                trial_norm = float(np.linalg.norm(trial_res))
                if trial_norm < norm or alpha < 1e-4:
                    break
                alpha *= 0.5
            q, res, norm = trial, trial_res, trial_norm
            it += 1
        return KinematicsSolution(q, it, norm)

    def closure_residuals(self, q: np.ndarray) -> dict[str, float]:
        """Residual norm of each loop closure at q, every row counted [m, rad]."""
        pin.framesForwardKinematics(self.model, self.data, self._check_q(q))
        full = self._residual_full()
        return {
            c.spec.name: float(np.linalg.norm(full[c.rows[0] : c.rows[0] + c.size]))
            for c in self.closures
        }

    def find_assembly(
        self, guess: np.ndarray | None = None, *, restarts: int = 30, seed: int = 0
    ) -> KinematicsSolution:
        """An assembled configuration from a poor guess (default: the URDF zero).

        Gauss-Newton first (:meth:`assemble`); where it stalls, damped least
        squares with restarts (:func:`parallel_lqr.assembly.solve_assembly`),
        which gets past the stationary points of ||Phi||^2 that a URDF zero
        often sits on.  Deterministic for a given ``seed``.

        Raises
        ------
        AssemblyError
            When no start reaches :data:`ASSEMBLY_TOL`; the message lists the
            closures that stay open, with their residuals.
        """
        q0 = pin.neutral(self.model) if guess is None else np.array(self._check_q(guess))

        # every row, not only the independent ones: those are chosen on assembled samples,
        # which a model that Gauss-Newton cannot assemble did not provide
        def residual_all(q: np.ndarray) -> np.ndarray:
            pin.framesForwardKinematics(self.model, self.data, q)
            return self._residual_full()

        def jacobian_all(q: np.ndarray) -> np.ndarray:
            self._kinematics(q)
            return self._phi_q_full()

        first = self._gauss_newton(q0, None, 1e-12, 100)
        first_full = float(np.linalg.norm(residual_all(first.q)))
        if first_full <= ASSEMBLY_TOL:
            return KinematicsSolution(first.q, first.iterations, first_full)
        start = first.q if first_full < float(np.linalg.norm(residual_all(q0))) else q0

        result = solve_assembly(
            residual_all,
            jacobian_all,
            lambda q, dq: pin.integrate(self.model, q, dq),
            start,
            self.nv,
            restarts=restarts,
            random_start=lambda rng: random_configuration(self.model, rng),
            seed=seed,
        )
        # polish: a Gauss-Newton pass from the best point found, kept if it helps
        sol = self._gauss_newton(result.q, None, 1e-12, 50)
        full = float(np.linalg.norm(residual_all(sol.q)))
        if full > result.residual:
            sol = KinematicsSolution(result.q, 0, result.residual)
        else:
            sol = KinematicsSolution(sol.q, sol.iterations, full)
        iterations = first.iterations + result.iterations + sol.iterations
        if sol.residual > ASSEMBLY_TOL:
            open_ = sorted(self.closure_residuals(sol.q).items(), key=lambda kv: -kv[1])
            listed = ", ".join(f"{n} ({r:.3g})" for n, r in open_ if r > ASSEMBLY_TOL)
            raise AssemblyError(
                self.description.path,
                None,
                f"the loop closures could not be assembled from "
                f"{'the URDF zero' if guess is None else 'the guess'}: after "
                f"{result.restarts} restarts of damped least squares the residual stayed at "
                f"{sol.residual:.3g} (tolerance {ASSEMBLY_TOL:g}); closures still open: {listed}",
                residual=sol.residual,
            )
        return KinematicsSolution(sol.q, iterations, sol.residual)

    def _zero_assembly(self) -> KinematicsSolution:
        """:meth:`find_assembly` from the URDF zero, computed once (its failure too)."""
        cached = self._from_zero
        if cached is None:
            try:
                cached = self.find_assembly()
            except AssemblyError as exc:
                cached = exc
            self._from_zero = cached
        if isinstance(cached, AssemblyError):
            raise cached
        return cached

    def project_state(self, x: np.ndarray) -> np.ndarray:
        """Project a state onto X: configuration by Gauss-Newton, then v onto null(J)."""
        q, v = self.split(x)
        q = self.project_configuration(q)
        j = self.velocity_jacobian(q)
        v = v - min_norm_solve(j, j @ v)
        return np.concatenate([q, v])

    # ------------------------------------------------------------------- poses
    @property
    def pose_names(self) -> tuple[str, ...]:
        return tuple(self.description.poses)

    def default_pose_name(self) -> str | None:
        """The first pose of the description, or None when it has none."""
        return self.pose_names[0] if self.pose_names else None

    @property
    def default_pose_label(self) -> str:
        """The default pose's name for reports: :data:`ASSEMBLED_POSE` without poses."""
        return self.default_pose_name() or ASSEMBLED_POSE

    def configuration(
        self, values: dict[str, float | tuple[float, ...]] | None = None
    ) -> np.ndarray:
        """Configuration vector from joint values by name; others take their URDF zero.

        A one-degree-of-freedom joint takes a number [rad or m], a ball joint a
        rotation vector of 3 numbers [rad].
        """
        q = pin.neutral(self.model)
        for joint, value in (values or {}).items():
            if joint not in self.joint_names:
                raise DynamicsError(
                    f"unknown joint {joint!r}{did_you_mean(joint, self.joint_names)}; "
                    f"joints are: {', '.join(self.joint_names)}"
                )
            model_joint = self.model.joints[self.model.getJointId(joint)]
            iq = model_joint.idx_q
            problem = _value_problem(model_joint.nq, value)
            if problem:
                raise DynamicsError(f"joint {joint!r}: {problem}")
            if model_joint.nq == 1:
                q[iq] = value
            else:
                quat = pin.Quaternion(pin.exp3(np.asarray(value, dtype=float)))
                q[iq : iq + 4] = quat.coeffs()
        return q

    def pose(self, name: str | None = None) -> np.ndarray:
        """The named pose, projected onto the loop closures (cached).

        ``None`` takes the first pose of the description.  A description
        without poses has one, :data:`ASSEMBLED_POSE` ("assembled"): an
        assembled configuration found from the URDF zero by
        :meth:`find_assembly`.  A pose whose guess Gauss-Newton cannot
        assemble is handed to :meth:`find_assembly` too.
        """
        if name is None:
            name = self.default_pose_name()
        if name is None or (name == ASSEMBLED_POSE and name not in self.description.poses):
            return self._zero_assembly().q.copy()
        if name not in self.description.poses:
            raise RobotDescriptionError(
                self.description.path,
                "poses",
                f"no pose named {name!r}{did_you_mean(name, self.pose_names)}; poses are: "
                f"{', '.join(self.pose_names) or f'(none: {ASSEMBLED_POSE!r} is found from zero)'}",
            )
        if name not in self._poses:
            values = self.description.poses[name].joints
            for joint in values:
                if joint not in self.joint_names:
                    kind = self.description.joint_types.get(joint, "")
                    hint = (
                        f" ({joint!r} is a universal joint: "
                        f"{' and '.join(universal_names(joint, kind))})"
                        if kind.startswith("universal_")
                        else ""
                    )
                    raise RobotDescriptionError(
                        self.description.path,
                        f"poses.{name}.{joint}",
                        f"unknown joint{hint or did_you_mean(joint, self.joint_names)}; "
                        f"joints are: {', '.join(self.joint_names)}",
                    )
                nq = self.model.joints[self.model.getJointId(joint)].nq
                problem = _value_problem(nq, values[joint])
                if problem:
                    raise RobotDescriptionError(
                        self.description.path, f"poses.{name}.{joint}", problem
                    )
            try:
                guess = self.configuration(values)
                try:
                    self._poses[name] = self.project_configuration(guess)
                except AssemblyError:
                    self._poses[name] = self.find_assembly(guess).q
            except AssemblyError as exc:
                raise AssemblyError(
                    self.description.path, f"poses.{name}", exc.reason, exc.residual
                ) from None
        return self._poses[name].copy()

    def state(self, q: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """Stack a state x = (q, v); v defaults to rest."""
        return np.concatenate([q, np.zeros(self.nv) if v is None else v])

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        if x.shape != self._x_shape:
            raise DynamicsError(f"expected a state of shape ({self.nx},), got {x.shape}")
        return x[: self._split_at], x[self._split_at :]

    def scaled(self, mass: float = 1.0, length: float = 1.0) -> ParallelRobot:
        """A copy with every mass multiplied by ``mass`` and every length by ``length``.

        A plant for model-error studies: the controller keeps the nominal
        model, the simulation integrates this one.  The length scale is
        uniform (joint placements, centres of mass, frames and closure points),
        so the same joint angles stay assembled; inertias scale as mass x
        length^2.  For other changes, load a second description as the plant.
        """
        if mass <= 0 or length <= 0:
            raise DynamicsError(f"scales must be positive, got mass {mass}, length {length}")
        other = ParallelRobot(self.description)
        model = other.model
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            model.inertias[i] = pin.Inertia(
                inertia.mass * mass, inertia.lever * length, inertia.inertia * mass * length**2
            )
            placement = model.jointPlacements[i]
            model.jointPlacements[i] = pin.SE3(placement.rotation, placement.translation * length)
        for frame in model.frames:
            frame.placement = pin.SE3(
                frame.placement.rotation, frame.placement.translation * length
            )
        other.data = model.createData()
        other._poses = dict(self._poses)
        other._frame_parents = other._closure_frame_parents()  # the scaled placements
        return other

    def _closure_frame_parents(self) -> dict[int, tuple[int, pin.SE3]]:
        """(parent joint, placement in it) of every closure frame."""
        frames = self.model.frames
        return {
            fid: (frames[fid].parentJoint, frames[fid].placement.copy())
            for c in self.closures
            for fid in (c.frame_a, c.frame_b)
        }

    # ---------------------------------------------------------------- frames
    def frame_id(self, name: str) -> int:
        """Id of a frame of the model, with the valid names in the error."""
        if not self.model.existFrame(name):
            names = sorted({f.name for f in self.model.frames if not f.name.startswith("closure:")})
            raise DynamicsError(f"unknown frame {name!r}; frames are: {', '.join(names)}")
        return int(self.model.getFrameId(name))

    def frame_placement(self, name: str | int, q: np.ndarray) -> pin.SE3:
        """World placement of a frame at q."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        pin.framesForwardKinematics(self.model, self.data, self._check_q(q))
        return self.data.oMf[fid].copy()

    def frame_position(self, name: str | int, q: np.ndarray) -> np.ndarray:
        """World position of a frame's origin at q [m]."""
        return self.frame_placement(name, q).translation.copy()

    # ------------------------------------------------------------ actuators
    def effort_limits(self) -> np.ndarray:
        """Effort limits of the actuated joints, in the order of u [N m or N]: the URDF's,
        or the YAML's ``effort_limits`` where it gives one.

        Raises
        ------
        RobotDescriptionError
            Naming the URDF and the actuated joints whose ``effort`` limit is
            missing, zero or not finite.
        """
        values = np.asarray(self.model.effortLimit, dtype=float)[self.actuated_v]
        bad = [
            f"{name} ({value:g})"
            for name, value in zip(self.actuated_names, values, strict=True)
            if not (np.isfinite(value) and value > 0)
        ]
        if bad:
            raise RobotDescriptionError(
                self.description.urdf,
                "effort",
                f"the actuated joint(s) {', '.join(bad)} need a positive, finite "
                '<limit effort="..."/> in the URDF (or an effort_limits entry in the YAML)',
            )
        return values

    # ------------------------------------------------------------- internals
    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise DynamicsError(f"expected a configuration of shape ({self.nq},), got {q.shape}")
        return q

    def _check_joints(self) -> None:
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            spherical = joint.shortname() == "JointModelSpherical"
            if not spherical and (joint.nq != 1 or joint.nv != 1):
                raise RobotDescriptionError(
                    self.description.urdf,
                    f"joint {self.model.names[j]}",
                    f"joint type {joint.shortname()} is not supported; use revolute, "
                    "prismatic or fixed joints (one degree of freedom each), or spherical and "
                    "universal joints through the description's joint_types",
                )

    def _actuated_indices(self) -> np.ndarray:
        key = "name_mot" if self.description.dialect == "gepetto" else "actuated"
        out = []
        for i, name in enumerate(self.actuated_names):
            if name not in self.joint_names:
                fixed = [f.name for f in self.model.frames if f.type == pin.FrameType.FIXED_JOINT]
                hint = (
                    " (it is a fixed joint, which has no degree of freedom)"
                    if name in fixed
                    else ""
                )
                raise RobotDescriptionError(
                    self.description.path,
                    f"{key}[{i}]",
                    f"unknown joint {name!r}{hint}; "
                    f"movable joints are: {', '.join(self.joint_names)}",
                )
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nv != 1:
                raise RobotDescriptionError(
                    self.description.path,
                    f"{key}[{i}]",
                    f"joint {name!r} is a ball joint ({joint.nv} degrees of freedom); "
                    "an actuated joint must be revolute or prismatic",
                )
            out.append(joint.idx_v)
        return np.array(out, dtype=int)

    def _add_closure_frames(self) -> list[LoopClosure]:
        closures = []
        row = 0
        valid = sorted(
            {
                f.name
                for f in self.model.frames
                if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
            }
        )
        for i, spec in enumerate(self.description.loop_closures):
            key = (
                f"closed_loop[{i}]"
                if self.description.dialect == "gepetto"
                else f"loop_closures[{i}]"
            )
            ids = []
            for side, frame, offset in (
                ("a", spec.frame_a, spec.offset_a),
                ("b", spec.frame_b, spec.offset_b),
            ):
                if not self.model.existFrame(frame):
                    raise RobotDescriptionError(
                        self.description.path,
                        f"{key}.frame_{side}" if self.description.dialect == "native" else key,
                        f"unknown frame {frame!r}; links and frames are: {', '.join(valid)}",
                    )
                parent = self.model.frames[self.model.getFrameId(frame)]
                placement = parent.placement * pin.SE3(np.eye(3), np.asarray(offset))
                fid = self.model.addFrame(
                    pin.Frame(
                        f"closure:{spec.name}:{side}",
                        parent.parentJoint,
                        self.model.getFrameId(frame),
                        placement,
                        pin.FrameType.OP_FRAME,
                    )
                )
                ids.append(fid)
            if self.model.frames[ids[0]].parentJoint == self.model.frames[ids[1]].parentJoint:
                raise RobotDescriptionError(
                    self.description.path,
                    key,
                    f"frames {spec.frame_a!r} and {spec.frame_b!r} are on the same rigid body; "
                    "a loop closure must join two different bodies",
                )
            size = 3 if spec.type == "point" else 6
            closures.append(LoopClosure(spec, ids[0], ids[1], tuple(range(row, row + size))))
            row += size
        return closures

    def _select_rows(self) -> tuple[np.ndarray, int]:
        """Independent constraint rows: SVD rank on the manifold, then pivoted QR.

        The rank that matters is the one on assembled configurations (off the
        manifold Phi_q can have more independent rows), so the samples are the
        description's poses and random configurations, projected with every
        row; random unassembled configurations are the fallback when nothing
        assembles.
        """
        if not self.closures:
            return np.zeros(0, dtype=int), 0
        self.rows = np.arange(self.n_constraints)
        rng = np.random.default_rng(0)
        guesses = []
        for pose in self.description.poses.values():
            if set(pose.joints) <= set(self.joint_names):  # bad names are reported by pose()
                try:
                    guesses.append(self.configuration(pose.joints))
                except DynamicsError:  # a bad value, reported by pose() too
                    pass
        guesses += [self._random_configuration(rng) for _ in range(4)]
        samples = []
        for guess in guesses:
            try:
                q = self.project_configuration(guess, max_iter=50)
            except (AssemblyError, DynamicsError):
                continue
            samples.append(q)
            # a few assembled neighbours, to see the generic rank near this one
            for _ in range(2):
                try:
                    near = pin.integrate(self.model, q, 0.05 * rng.standard_normal(self.nv))
                    samples.append(self.project_configuration(near, max_iter=50))
                except AssemblyError:
                    pass
        if not samples:  # nothing assembles by Gauss-Newton: the robust solver, from zero
            try:
                q = self._zero_assembly().q
                samples = [q]
                for _ in range(2):
                    near = pin.integrate(self.model, q, 0.05 * rng.standard_normal(self.nv))
                    try:
                        samples.append(self.project_configuration(near, max_iter=50))
                    except AssemblyError:
                        pass
            except AssemblyError:  # reported by pose() when it is asked for
                samples = [self._random_configuration(rng) for _ in range(6)]
        best_rank, best_jac = -1, None
        for q in samples:
            self._kinematics(q)
            jac = self._phi_q_full()
            rank = numerical_rank(np.linalg.svd(jac, compute_uv=False))
            if rank > best_rank:
                best_rank, best_jac = rank, jac
        _, _, piv = scipy.linalg.qr(best_jac.T, pivoting=True, mode="economic")
        return np.sort(piv[:best_rank]), best_rank

    def _random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        return random_configuration(self.model, rng)

    def _end_effector_frame(self) -> int | None:
        name = self.description.end_effector
        if name is not None:
            if not self.model.existFrame(name):
                valid = sorted(
                    {f.name for f in self.model.frames if not f.name.startswith("closure:")}
                )
                raise RobotDescriptionError(
                    self.description.path,
                    "end_effector",
                    f"unknown frame {name!r}; frames are: {', '.join(valid)}",
                )
            return int(self.model.getFrameId(name))
        return self._default_end_effector()

    def _default_end_effector(self) -> int:
        """With no ``end_effector`` in the YAML: the frame whose name says it is one
        (containing "effector", as Gepetto's models name it), else the frame
        farthest from the world origin at the URDF zero configuration (the tip of
        an arm, the foot of a leg).  Frames that close loops, or are named after
        one (Gepetto's ``closedloop1_A_frame``), are not candidates."""
        closing = {n for c in self.description.loop_closures for n in (c.frame_a, c.frame_b)}
        frames = [
            (i, f)
            for i, f in enumerate(self.model.frames)
            if i > 0
            and not f.name.startswith("closure:")
            and not any(f.name.startswith(name) for name in closing)
            and f.name != "universe"
        ]
        named = [i for i, f in frames if "effector" in f.name.lower()]
        if named:
            return named[0]
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, pin.neutral(self.model))
        # ties (a joint and its link at one point) go to the later frame, the link
        distance = {i: round(float(np.linalg.norm(data.oMf[i].translation)), 9) for i, _ in frames}
        return max(frames, key=lambda item: (distance[item[0]], item[0]))[0]

    def __repr__(self) -> str:
        return (
            f"ParallelRobot({self.name!r}, nq={self.nq}, nu={self.nu}, "
            f"closures={len(self.closures)}, rank={self.constraint_rank}, d_X={self.state_dim})"
        )


def _build_model(description: RobotDescription, urdf_xml: str | None) -> pin.Model:
    path = description.urdf
    if urdf_xml is None:
        urdf_xml = read_urdf(path)
    check_urdf(path, urdf_xml)
    # URDF 'continuous' joints become unbounded revolute joints with two
    # coordinates (cos, sin) in Pinocchio; this package keeps one angle per joint.
    urdf_xml = re.sub(r'type\s*=\s*"continuous"', 'type="revolute"', urdf_xml)
    model = build_model(path, urdf_xml)
    replaced = description.joint_types
    if replaced:
        key = "joint_name" if description.dialect == "gepetto" else "joint_types"
        names = [model.names[j] for j in range(1, model.njoints)]
        for i, joint in enumerate(replaced):
            if joint not in names:
                where = f"{key}[{i}]" if description.dialect == "gepetto" else f"{key}.{joint}"
                raise RobotDescriptionError(
                    description.path,
                    where,
                    f"unknown joint {joint!r}; movable URDF joints are: {', '.join(names)}",
                )
        model = replace_joints(model, replaced)
    if model.nv == 0:
        raise RobotDescriptionError(path, None, "the URDF has no movable joint")
    return model


def _value_problem(nq: int, value: object) -> str:
    """What is wrong with a pose value for a joint of nq coordinates ('' when nothing)."""
    if nq == 1 and not np.isscalar(value):
        return f"expected one number for this one-degree-of-freedom joint, got {value!r}"
    if nq != 1 and np.shape(value) != (3,):
        return f"expected a rotation vector [rx, ry, rz] (rad) for this ball joint, got {value!r}"
    return ""
