"""The implementations the package's own are compared with in the benchmarks.

Each solves the same problem another way: kinematics by
``scipy.optimize.least_squares`` on the same residual, and by Pinocchio's
proximal iteration (its closed-kinematic-chain example, on the closures as
``RigidConstraintModel`` objects); forward dynamics by one call of
Pinocchio's ``constraintDynamics``, the floor of what g can cost.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin
import scipy.optimize

from parallel_lqr.robot import KinematicsSolution, ParallelRobot

__all__ = [
    "ProximalProjector",
    "pinocchio_constraint_dynamics",
    "pinocchio_constraint_dynamics_derivatives",
    "pinocchio_forward_kinematics",
    "scipy_forward_kinematics",
    "scipy_projection",
]


def _least_squares_method(m: int, n: int) -> str:
    return "lm" if m >= n else "trf"  # MINPACK's LM needs at least as many residuals as unknowns


def scipy_projection(robot: ParallelRobot, q: np.ndarray) -> KinematicsSolution:
    """Assemble ``q`` with ``scipy.optimize.least_squares`` on the same residual and Jacobian."""
    sol = scipy.optimize.least_squares(
        robot.residual,
        np.asarray(q, dtype=float),
        jac=robot.constraint_jacobian,
        method=_least_squares_method(robot.constraint_rank, robot.nq),
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    return KinematicsSolution(sol.x, int(sol.njev or 0), float(np.linalg.norm(sol.fun)))


def scipy_forward_kinematics(
    robot: ParallelRobot, q_actuated: np.ndarray, q_guess: np.ndarray
) -> KinematicsSolution:
    """Forward kinematics by ``scipy.optimize.least_squares`` on the passive joints."""
    q = np.array(q_guess, dtype=float)
    q[robot.actuated_v] = q_actuated
    passive = robot.passive_v

    def full(p: np.ndarray) -> np.ndarray:
        out = q.copy()
        out[passive] = p
        return out

    sol = scipy.optimize.least_squares(
        lambda p: robot.residual(full(p)),
        q[passive],
        jac=lambda p: robot.constraint_jacobian(full(p))[:, passive],
        method=_least_squares_method(robot.constraint_rank, passive.size),
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    return KinematicsSolution(full(sol.x), int(sol.njev or 0), float(np.linalg.norm(sol.fun)))


class ProximalProjector:
    """Pinocchio's proximal projection onto loop closures (its closed-kinematic-chain example).

    The closures are ``pin.RigidConstraintModel`` objects between the two
    closure frames (``CONTACT_3D`` for points, ``CONTACT_6D`` for frames).
    Each iteration factorises the regularised KKT matrix [[-mu I, J], [J^T,
    rho I]] with ``pin.ContactCholeskyDecomposition`` and takes the step it
    gives, with a proximal (augmented-Lagrangian) update of the multipliers
    y.  With rho = 1e-10 this is a minimum-norm Gauss-Newton step, and the
    mu regularisation keeps it defined where J has zero rows (a planar loop
    closed by a 3D point).

    Parameters
    ----------
    model:
        A Pinocchio model.
    closures:
        ``(type, frame_a, frame_b)`` per closure: ``"point"`` or ``"frame"``
        and the two frame ids of ``model``.
    mu, rho:
        Proximal and primal regularisation.
    """

    def __init__(
        self,
        model: pin.Model,
        closures: Sequence[tuple[str, int, int]],
        *,
        mu: float = 1e-4,
        rho: float = 1e-10,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.mu, self.rho = mu, rho
        self.cmodels = []
        for kind, fa, fb in closures:
            a, b = model.frames[fa], model.frames[fb]
            contact = pin.ContactType.CONTACT_3D if kind == "point" else pin.ContactType.CONTACT_6D
            self.cmodels.append(
                pin.RigidConstraintModel(
                    contact,
                    model,
                    a.parentJoint,
                    a.placement,
                    b.parentJoint,
                    b.placement,
                    pin.ReferenceFrame.LOCAL,
                )
            )
        self.cdatas = [c.createData() for c in self.cmodels]
        self._point = [kind == "point" for kind, _, _ in closures]
        self.dim = sum(int(c.residualSize()) for c in self.cmodels)
        self.kkt = pin.ContactCholeskyDecomposition(model, self.data, self.cmodels, self.cdatas)
        self._m = np.eye(model.nv) * rho

    @classmethod
    def for_robot(cls, robot: ParallelRobot, model: pin.Model | None = None) -> ProximalProjector:
        """The projector of a robot's closures, on its model or on a reduced copy of it."""
        model = robot.model if model is None else model
        closures = [
            (
                c.spec.type,
                model.getFrameId(robot.model.frames[c.frame_a].name),
                model.getFrameId(robot.model.frames[c.frame_b].name),
            )
            for c in robot.closures
        ]
        return cls(model, closures)

    def residual(self, q: np.ndarray) -> np.ndarray:
        """The closures' residual in Pinocchio's convention (relative placement c1Mc2)."""
        pin.computeJointJacobians(self.model, self.data, q)
        parts = []
        for point, cm, cd in zip(self._point, self.cmodels, self.cdatas, strict=True):
            cm.calc(self.model, self.data, cd)
            parts.append(cd.c1Mc2.translation if point else pin.log6(cd.c1Mc2).vector)
        return np.concatenate(parts)

    def solve(
        self, q: np.ndarray, *, tol: float = 1e-12, max_iter: int = 100
    ) -> KinematicsSolution:
        """Iterate from ``q`` until the residual norm is below ``tol``."""
        model, data = self.model, self.data
        q = np.array(q, dtype=float)
        y = np.zeros(self.dim)
        rhs = np.zeros(self.dim + model.nv)
        it = 0
        c = self.residual(q)
        while float(np.linalg.norm(c)) >= tol and it < max_iter:
            data.M = self._m
            self.kkt.compute(model, data, self.cmodels, self.cdatas, self.mu)
            rhs[: self.dim] = -c - self.mu * y
            dz = self.kkt.solve(rhs)
            q = pin.integrate(model, q, -dz[self.dim :])
            y = dz[: self.dim]
            it += 1
            c = self.residual(q)
        return KinematicsSolution(q, it, float(np.linalg.norm(c)))


def pinocchio_forward_kinematics(
    robot: ParallelRobot, q_actuated: np.ndarray, q_guess: np.ndarray
) -> KinematicsSolution:
    """Forward kinematics with Pinocchio's proximal projection on a reduced model.

    Pinocchio holds joints by locking them: ``pin.buildReducedModel`` bakes
    the actuated values into the tree, and the proximal iteration of
    :class:`ProximalProjector` solves the passive joints.  The reduced model
    is rebuilt at each call, since the locked values change.
    """
    q = np.array(q_guess, dtype=float)
    q[robot.actuated_v] = q_actuated
    locked = [robot.model.getJointId(name) for name in robot.actuated_names]
    reduced = pin.buildReducedModel(robot.model, locked, q)
    sol = ProximalProjector.for_robot(robot, reduced).solve(q[robot.passive_v])
    q[robot.passive_v] = sol.q
    return KinematicsSolution(q, sol.iterations, float(np.linalg.norm(robot.residual(q))))


def _constraint_vectors(
    robot: ParallelRobot,
) -> tuple[pin.StdVec_RigidConstraintModel, pin.StdVec_RigidConstraintData]:
    """The robot's closures as Pinocchio's own vectors, the fastest way to pass them
    (a Python list is converted at every call)."""
    models = pin.StdVec_RigidConstraintModel()
    datas = pin.StdVec_RigidConstraintData()
    for c in ProximalProjector.for_robot(robot).cmodels:
        models.append(c)
        datas.append(c.createData())
    return models, datas


def pinocchio_constraint_dynamics(
    robot: ParallelRobot,
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Joint accelerations by ``pin.constraintDynamics`` on the robot's closures.

    Returns ``accel(x, tau)``.  One C++ call per evaluation: the floor of
    what an evaluation of g can cost on this machine (the proximal solver
    runs with mu = 1e-8; mu = 0 gives NaN on planar loops closed by 3D
    points).
    """
    model = robot.model
    data = model.createData()
    cmodels, cdatas = _constraint_vectors(robot)
    pin.initConstraintDynamics(model, data, cmodels, cdatas)
    settings = pin.ProximalSettings(1e-12, 1e-8, 10)  # mu = 0 gives NaN on planar loops
    nq = robot.nq

    def accel(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.constraintDynamics(model, data, x[:nq], x[nq:], tau, cmodels, cdatas, settings)

    return accel


def pinocchio_constraint_dynamics_derivatives(
    robot: ParallelRobot,
) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Pinocchio's ``constraintDynamics`` followed by ``computeConstraintDynamicsDerivatives``.

    Returns ``derivatives(x, tau) -> (ddq/dq, ddq/dv, ddq/dtau)``.  Its ddq/dq
    is wrong for a closure between two moving bodies (see docs/theory.md);
    the benchmarks use it only as the cost of one fused C++ derivative.
    """
    model = robot.model
    data = model.createData()
    cmodels, cdatas = _constraint_vectors(robot)
    pin.initConstraintDynamics(model, data, cmodels, cdatas)
    settings = pin.ProximalSettings(1e-12, 1e-8, 10)
    nq = robot.nq

    def derivatives(x: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, v = x[:nq], x[nq:]
        pin.constraintDynamics(model, data, q, v, tau, cmodels, cdatas, settings)
        pin.computeConstraintDynamicsDerivatives(model, data, cmodels, cdatas, settings)
        return data.ddq_dq, data.ddq_dv, data.ddq_dtau

    return derivatives
