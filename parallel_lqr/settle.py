"""Settling nearly idle motions: the pose moved along them to where gravity holds them.

No actuator and no loop force acts along an idle motion z (S^T z = 0, J z = 0),
so a holding equilibrium exists at q only where gravity has no component
along the idle motions, Z(q)^T tau_g(q) = 0 (tau_g = dV/dq, V the potential
energy).  An exactly idle rod feels nothing there.  A nearly idle one (its
centre of mass off its spin axis, or ball joints whose axes miss each other so
that its spin drags the rest) is a pendulum of very low stiffness: gravity
turns it, slowly, and no actuator can stop it.  Before a pose with such motions
can be held, it is moved along them, with the actuated joints held where the
pose puts them, to a minimum of V on that set (the *fibre* of the actuated
coordinates): the rods hang.

The iteration is Newton's method on f(q) = Z^T tau_g with the exact Hessian of
V along the fibre::

    H = -sym(Z^T M(q) A_qa Z),      A_qa = d a / d q  (v = 0, u held),

read from the exact derivatives of the constrained dynamics
(:meth:`~parallel_lqr.dynamics.ConstrainedDynamics.derivatives`).  It holds
because Z^T M a = Z^T (S u + J^T lam - tau_g) = -Z^T tau_g for every u at
rest: the Hessian includes the loop forces' term lam^T Phi_qq, the geometric
stiffness that carrying the robot's weight through the closures gives a rod's
spin, which the derivative of tau_g alone misses (on Gepetto's disney_like it
cancels the gravity term almost exactly: curvatures of 3.6e-7 to 1.9e-3 N m/rad
where tau_g alone gives 6e-3 to 0.12).  Steps are
saddle-free (the Hessian's eigenvalues taken in absolute value, so that each
step goes down V), at most 0.5 rad, with a backtracking line search on V; each
trial is closed onto the loops with the actuated joints held (Gauss-Newton on
the passive columns).  Where f vanishes but some idle motion is unstable with
a growth rate of :data:`~parallel_lqr.idle.IDLE_NEUTRAL` or more (an inverted
rod: a saddle of V, sqrt(-v^T H v / v^T M v) along the eigenvector v of
negative curvature), the iteration steps along that direction and goes on.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.idle import IDLE_NEUTRAL, _locked, _Rows, find_idle_motions, idle_velocities
from parallel_lqr.robot import ASSEMBLY_TOL, ParallelRobot
from parallel_lqr.scale import robot_size

MAX_STEP = 0.5
"""Largest joint change of one settling step [rad]."""

ESCAPE_STEP = 0.1
"""Joint change of the first trial step out of a saddle, along its unstable motion [rad]."""


_CACHE: weakref.WeakKeyDictionary[ParallelRobot, dict[bytes, IdleRest]] = (
    weakref.WeakKeyDictionary()
)


@dataclass(frozen=True)
class IdleRest:
    """A configuration moved along the idle motions to where gravity holds them.

    Attributes
    ----------
    q:
        The settled configuration (assembled, actuated joints as given).
    moved:
        Largest joint change from the given configuration [rad or m].
    torque:
        Largest remaining gravity torque along an idle direction [N m].
    iterations:
        Steps taken.
    unstable_rate:
        Largest growth rate of an idle motion at q with the actuated joints
        held [1/s] (0 at a minimum of the potential energy).
    """

    q: np.ndarray
    moved: float
    torque: float
    iterations: int = 0
    unstable_rate: float = 0.0


def rest_along_idle(
    robot: ParallelRobot, q: np.ndarray, *, tol: float = 1e-14, max_iter: int = 100
) -> IdleRest:
    """Move q along the idle motions, actuated joints held, to a minimum of the potential energy.

    Parameters
    ----------
    robot:
        The robot.
    q:
        An assembled configuration.
    tol:
        Stop when the gravity torque along every idle direction is below tol x
        (robot size x weight) [N m] and no idle motion is unstable
        (module docstring).
    max_iter:
        Newton step limit.

    Returns
    -------
    IdleRest
        ``q`` unchanged for a robot without idle motions, or exactly idle ones.
    """
    q0 = q = robot._check_q(q).copy()
    idle = find_idle_motions(robot)
    if idle.dim == 0:
        return IdleRest(q, 0.0, 0.0)
    # check, the LQR and the observability test settle the same pose: once per robot
    key = q0.tobytes() + np.array([tol, max_iter], dtype=float).tobytes()
    cache = _CACHE.setdefault(robot, {})
    if key not in cache:
        cache[key] = _settle(robot, q0, tol, max_iter)
    found = cache[key]
    return replace(found, q=found.q.copy())


def idle_directions(robot: ParallelRobot, q: np.ndarray) -> np.ndarray:
    """The directions settling moves along at q (nv x dim, orthonormal).

    The actuator-locked motions themselves when there are as many as idle
    motions (nearly idle motions move connection points slightly, and gravity
    must vanish along the exact directions no actuator reaches), else the idle
    velocities (:func:`~parallel_lqr.idle.idle_velocities`).
    """
    dim = find_idle_motions(robot).dim
    if dim == 0:
        return np.zeros((robot.nv, 0))
    k = _locked(robot, robot._check_q(q), _Rows(robot))[0]
    return k if k.shape[1] == dim else idle_velocities(robot, q)


@dataclass(frozen=True)
class IdleStiffness:
    """The potential energy along the idle motions at a configuration, actuated joints held.

    Attributes
    ----------
    directions:
        Z (nv x dim), :func:`idle_directions`.
    torque:
        Z^T tau_g, the gradient of V along them [N m].
    hessian:
        H = -sym(Z^T M A_qa Z), the Hessian of V along them (exact at an
        equilibrium; module docstring) [N m / rad].
    inertia:
        Z^T M Z [kg m^2].
    """

    directions: np.ndarray
    torque: np.ndarray
    hessian: np.ndarray
    inertia: np.ndarray

    def modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Curvatures (eigenvalues of H) [N m / rad], their eigenvectors (columns, in
        the coordinates of Z), the inertia along each [kg m^2] and the growth rate of
        each, sqrt(max(0, -curvature) / inertia) [1/s]."""
        curv, basis = np.linalg.eigh(self.hessian)
        inertia = np.einsum("ji,jk,ki->i", basis, self.inertia, basis)
        rates = np.sqrt(np.maximum(-curv, 0.0) / np.maximum(inertia, 1e-300))
        return curv, basis, inertia, rates


def idle_stiffness(robot: ParallelRobot, q: np.ndarray) -> IdleStiffness:
    """Gradient, Hessian and inertia of the potential energy along the idle motions at q.

    The Hessian comes from the exact derivatives of the constrained dynamics
    with the least-squares holding action (module docstring); it includes the
    loop forces' geometric stiffness.  Tested against second differences of V
    along the fibre of the actuated coordinates.
    """
    q = robot._check_q(q)
    nv = robot.nv
    z = idle_directions(robot, q)
    dyn = dynamics_of(robot)
    data = robot.model.createData()
    u = dyn.equilibrium(q, check=False).u
    a_q = dyn.derivatives(np.concatenate([q, np.zeros(nv)]), u).g_x[nv:, :nv]
    mass = pin.crba(robot.model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    h = -z.T @ mass @ a_q @ z
    torque = z.T @ pin.computeGeneralizedGravity(robot.model, data, q)
    return IdleStiffness(z, torque, 0.5 * (h + h.T), z.T @ mass @ z)


def on_fibre(robot: ParallelRobot, q: np.ndarray) -> np.ndarray | None:
    """q closed onto the loops with its actuated coordinates held (Gauss-Newton on the
    passive columns), or None when that fails."""
    sol = robot._gauss_newton(robot._check_q(q), robot.passive_v, 1e-14, 100)
    return sol.q if sol.residual <= ASSEMBLY_TOL else None


def _settle(robot: ParallelRobot, q0: np.ndarray, tol: float, max_iter: int) -> IdleRest:
    """:func:`rest_along_idle` without its cache."""
    model, data = robot.model, robot.model.createData()
    scale = max(robot_size(robot, q0) * 9.81 * sum(i.mass for i in model.inertias), 1e-12)

    def potential(qc: np.ndarray) -> float:
        return float(pin.computePotentialEnergy(model, data, qc))

    def torque(qc: np.ndarray) -> float:
        z = idle_directions(robot, qc)
        return float(np.abs(z.T @ pin.computeGeneralizedGravity(model, data, qc)).max())

    q, steps = q0, 0
    state = idle_stiffness(robot, q)
    for _ in range(max_iter):
        curv, basis, inertia, rates = state.modes()
        along = basis.T @ state.torque
        small = np.abs(state.torque).max() < tol * scale
        if small and rates.max() < IDLE_NEUTRAL:
            break
        if small:  # at a saddle: out along its fastest unstable motion
            step_c = np.zeros_like(along)
            worst = int(np.argmax(rates))
            step_c[worst] = -ESCAPE_STEP * (np.sign(along[worst]) or 1.0)
        else:
            # saddle-free Newton: each mode's curvature in absolute value, and no
            # less than that of a mode at the neutral rate (flat directions)
            floor = np.maximum(np.abs(curv), IDLE_NEUTRAL**2 * np.maximum(inertia, 0.0))
            step_c = -along / np.maximum(floor, 1e-300)
        step = state.directions @ (basis @ step_c)
        step *= min(1.0, MAX_STEP / max(float(np.abs(step).max()), 1e-300))
        v0, g0, alpha = potential(q), float(np.abs(state.torque).max()), 1.0
        trial = None
        while alpha > 1e-8:
            trial = on_fibre(robot, pin.integrate(model, q, alpha * step))
            # descend V; near the minimum, where V is flat to round-off, the
            # gravity torque along the idle motions must fall instead
            if trial is not None and (
                potential(trial) < v0 - 1e-13 * scale
                or (torque(trial) < g0 and potential(trial) <= v0 + 1e-11 * scale)
            ):
                break
            alpha *= 0.5
            trial = None
        if trial is None:
            break
        q, steps = trial, steps + 1
        state = idle_stiffness(robot, q)
    moved = float(np.abs(pin.difference(model, q0, q)).max())
    rates = state.modes()[3]
    return IdleRest(q, moved, float(np.abs(state.torque).max()), steps, float(rates.max()))
