"""Constrained dynamics x_dot = g(x, u) of a parallel robot and its exact derivatives.

The equations of motion with multipliers (paper Eqs. 5-6) are solved as the
KKT system::

    M a - J^T lam = S u + tau_ext - h        (h: Coriolis + gravity)
    J a           = -gamma                   (gamma = J_dot v, + Baumgarte terms)

where J is the velocity Jacobian of the independent closure rows
(:meth:`ParallelRobot.velocity_jacobian`) and lam are the constraint forces,
world-axis wrenches at the closure points (+lam on point a, -lam on point b).

Derivatives.  Pinocchio 4.1's ``computeConstraintDynamicsDerivatives`` is wrong
in d(a)/dq for loops between two moving bodies (see docs/theory.md), so this
module differentiates the KKT system itself, from Pinocchio primitives::

    [M, -J^T; J, 0] [da/dp; dlam/dp] = -[d r1/dp; d r2/dp]

with r1 = RNEA(q, v, a) - J^T lam - tau_ext - S u (a, lam held): Pinocchio's
RNEA derivatives with the constraint and external wrenches as external forces,
plus the term that turns Pinocchio's body-fixed forces into world-fixed ones;
and r2 = relative classical acceleration of the closure points (a held):
Pinocchio's point acceleration derivatives.  Tests compare everything with
finite differences along the tangent space of the state manifold.  The fused
evaluation runs in the native core where it is built (parallel_lqr/native,
derivatives.cpp), equal to the Python one to 1e-12 relative; the Python code is
the reference and the fallback.

Drift.  g itself has no stabilisation (``baumgarte=(0, 0)``), so that it is the
exact vector field the LQR linearises.  Simulations project the state back onto
the manifold after each step (:mod:`parallel_lqr.simulation`); Baumgarte gains
``(alpha, beta)`` add ``2 alpha J v + beta^2 Phi`` to the constraint rows for
users who integrate g themselves.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _gesv
from scipy.linalg.lapack import dsysv as _sysv

from parallel_lqr.errors import DynamicsError, EquilibriumError, ParallelLQRError
from parallel_lqr.linalg import numerical_rank
from parallel_lqr.native import native_core
from parallel_lqr.robot import LOCAL, LWA

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

# bound once: g and the fused derivative call them in their inner loops
constraintDynamics = pin.constraintDynamics
getFrameJacobian = pin.getFrameJacobian
computeRNEADerivatives = pin.computeRNEADerivatives
computeForwardKinematicsDerivatives = pin.computeForwardKinematicsDerivatives
pointAccelerationDerivatives = pin.getPointClassicAccelerationDerivatives
skew = pin.skew

EQUILIBRIUM_TOL = 1e-6
"""Relative tolerance of the equilibrium check: a pose counts as held when the best
holding action leaves an acceleration ||g(x, u)|| of at most EQUILIBRIUM_TOL times
max(1, ||g(x, 0)||), the free-fall acceleration of the unactuated robot at rest
(norm over the joint accelerations, rad/s^2 and m/s^2).  Where some action holds,
the least-squares residual is at rounding level (at most 1.1e-12 on the shipped
poses); where none does it is of the order of the free fall itself."""

External = Mapping[str | int, np.ndarray] | None
"""External wrenches: frame name or id -> world-axis force (3) or wrench (6) at
the frame origin [N, N m]."""


@dataclass(frozen=True)
class ForwardDynamics:
    """One evaluation of the constrained forward dynamics.

    Attributes
    ----------
    xdot:
        State derivative g(x, u) = (v, a).
    a:
        Joint accelerations [rad/s^2, m/s^2].
    lam:
        Constraint forces on the independent rows [N, N m].
    """

    xdot: np.ndarray
    a: np.ndarray
    lam: np.ndarray


@dataclass(frozen=True)
class Linearization:
    """g and its Jacobians at (x, u).

    Attributes
    ----------
    xdot:
        g(x, u).
    g_x:
        dg/dx (2 nv x 2 nv).
    g_u:
        dg/du (2 nv x nu).
    """

    xdot: np.ndarray
    g_x: np.ndarray
    g_u: np.ndarray

    def in_basis(self, basis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(U^T g_x U, U^T g_u): the linearisation in the coordinates y = U^T x of a
        tangent basis U (Eq. 20 at a fixed point)."""
        return basis.T @ self.g_x @ basis, basis.T @ self.g_u


@dataclass(frozen=True)
class InverseDynamics:
    """Actuator forces for a desired acceleration of the actuated joints.

    Attributes
    ----------
    u:
        Actuator forces [N m or N].
    a:
        Full joint acceleration consistent with the loop closures.
    lam:
        Constraint forces.
    residual:
        Norm of the equations of motion not satisfied by the least-squares solution.
    condition:
        Condition number of [J; E_actuated], the matrix whose inversion blows
        up at forward singularities.
    """

    u: np.ndarray
    a: np.ndarray
    lam: np.ndarray
    residual: float
    condition: float


@dataclass(frozen=True)
class Equilibrium:
    """A holding equilibrium: a state at rest and an action that keeps it there.

    At a forward singularity the holding actions form an affine family
    ``u = u_min + family @ s``; ``preload`` is the chosen ``s``.

    Attributes
    ----------
    x:
        The state (q, 0).
    u:
        The chosen holding action.
    u_min:
        The minimum-norm holding action.
    family:
        Orthonormal basis (nu x k) of the directions along which the holding
        action can change; k = 0 when it is unique.
    preload:
        Coordinates of ``u - u_min`` along ``family`` [N m or N].
    residual:
        Norm of g(x, u) [rad/s^2, m/s^2].
    tolerance:
        Residual up to which the pose counts as held (:data:`EQUILIBRIUM_TOL`).
    """

    x: np.ndarray
    u: np.ndarray
    u_min: np.ndarray
    family: np.ndarray
    preload: np.ndarray
    residual: float
    tolerance: float = float("inf")

    @property
    def holds(self) -> bool:
        """True when the action holds the robot at rest (residual within tolerance)."""
        return self.residual <= self.tolerance

    @property
    def unique(self) -> bool:
        return self.family.shape[1] == 0

    @property
    def family_dim(self) -> int:
        return int(self.family.shape[1])


_CACHE_ATTRIBUTE = "_constrained_dynamics"


def dynamics_of(robot: ParallelRobot) -> ConstrainedDynamics:
    """The constrained dynamics of ``robot`` (exact vector field), made once per robot.

    Controllers, simulators and planners all evaluate g through this one
    object, so its Pinocchio data and work arrays are allocated once.  The
    object is kept in the robot's instance dictionary (as
    ``functools.cached_property`` would), so it lives and dies with the robot
    while :mod:`parallel_lqr.robot` knows nothing of it.  Build a
    :class:`ConstrainedDynamics` directly for other settings (Baumgarte gains).
    """
    dyn = vars(robot).get(_CACHE_ATTRIBUTE)
    if dyn is None:
        dyn = ConstrainedDynamics(robot)
        setattr(robot, _CACHE_ATTRIBUTE, dyn)
    return dyn


class ConstrainedDynamics:
    """Forward dynamics, exact derivatives, inverse dynamics and statics of a robot.

    Parameters
    ----------
    robot:
        The robot.
    baumgarte:
        Gains (alpha [1/s], beta [1/s]) of Baumgarte stabilisation; (0, 0),
        the default, gives the exact vector field.
    native:
        Evaluate g (exact vector field) in the native core
        (:mod:`parallel_lqr.native`, the same doubles as the Python path): True
        requires it, False never uses it, None (default) uses it when it can be
        built (``PARALLEL_LQR_NATIVE=0`` turns it off).

    Attributes
    ----------
    native:
        The robot's :class:`~parallel_lqr.native.NativeCore`, or None on the Python path.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        baumgarte: tuple[float, float] = (0.0, 0.0),
        *,
        native: bool | None = None,
    ) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.data_d = robot.model.createData()
        self.baumgarte = baumgarte
        n, r = robot.nv, robot.constraint_rank
        self._zero_v = np.zeros(n)
        self._nq, self._x_shape = robot.nq, (robot.nx,)
        rows = robot.rows
        contiguous = rows.size and np.array_equal(rows, np.arange(rows[0], rows[0] + rows.size))
        # a slice when the independent rows are contiguous: cheaper than fancy indexing
        self._rows = slice(int(rows[0]), int(rows[0] + rows.size)) if contiguous else rows
        self._eye = np.eye(self.model.nv)
        self._fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        self._loaded: set[int] = set()  # joints whose entry of _fext is not zero
        self._frame_dual = {
            fid: (frame.parentJoint, frame.placement.toDualActionMatrix())
            for fid, frame in enumerate(self.model.frames)
        }
        self._frame_parent = {
            fid: (frame.parentJoint, frame.placement) for fid, frame in enumerate(self.model.frames)
        }
        self._jac = np.zeros((robot.n_constraints, n))
        self._gamma = np.zeros(robot.n_constraints)
        self._kkt = np.zeros((n + r, n + r))
        # Pinocchio's proximal constraint dynamics for g itself: the same
        # accelerations as the KKT solve here (tested to 1e-13) in a quarter
        # of the time; mu > 0 copes with the zero rows of planar closures.
        self._pin_models = []
        for c in robot.closures:
            fa, fb = self.model.frames[c.frame_a], self.model.frames[c.frame_b]
            kind = pin.ContactType.CONTACT_3D if c.size == 3 else pin.ContactType.CONTACT_6D
            self._pin_models.append(
                pin.RigidConstraintModel(
                    kind,
                    self.model,
                    fa.parentJoint,
                    fa.placement,
                    fb.parentJoint,
                    fb.placement,
                    LOCAL,
                )
            )
        self._pin_datas = [cm.createData() for cm in self._pin_models]
        # Pinocchio's own vectors: a Python list is converted at every call (1.5 us measured)
        self._pin_models_vec = pin.StdVec_RigidConstraintModel()
        self._pin_datas_vec = pin.StdVec_RigidConstraintData()
        for cm, cd in zip(self._pin_models, self._pin_datas, strict=True):
            self._pin_models_vec.append(cm)
            self._pin_datas_vec.append(cd)
        self.data_pin = self.model.createData()
        pin.initConstraintDynamics(
            self.model, self.data_pin, self._pin_models_vec, self._pin_datas_vec
        )
        self._proximal = pin.ProximalSettings(1e-12, 1e-10, 20)
        self._max_iter = self._proximal.max_iter
        self._actuated = robot.actuated_v
        self._cd_args = (
            self.model,
            self.data_pin,
            self._pin_models_vec,
            self._pin_datas_vec,
            self._proximal,
        )
        self._actuated_fast = _as_slice(robot.actuated_v)  # writes S u into tau
        self._tau = np.zeros(n)  # S u is a selection: written in place, the rest stays 0
        self._u_shape = (robot.nu,)
        self._exact = baumgarte == (0.0, 0.0)
        self._n = n
        self._fused_setup()
        self.native = native_core(robot, self._proximal, required=native) if self._exact else None
        # the fused derivative in the native core (derivatives.cpp), where it is fused here
        self._native_derivatives = (
            self._bound_native_derivatives() if self.native is not None and self._fused else None
        )
        if self._exact:
            # g is the inner loop of every integrator: bound once to a closure whose
            # common case (checked arrays, no wrenches) is a dozen Python operations
            self.g = self._bound_g()  # type: ignore[method-assign]

    # --------------------------------------------------------------- forward
    def g(self, x: np.ndarray, u: np.ndarray, external: External = None) -> np.ndarray:
        """State derivative g(x, u), Eq. (6).

        Evaluated with Pinocchio's ``constraintDynamics`` (proximal, mu = 1e-10),
        which the tests hold equal to :meth:`forward` to 1e-10; :meth:`forward`
        (the KKT solve that :meth:`derivatives` differentiates) is used instead
        with Baumgarte terms or if the proximal iterations do not converge.
        """
        if type(x) is not np.ndarray or x.shape != self._x_shape:
            self.robot.split(x)  # raises the shape error
            x = np.asarray(x, dtype=float)
        if type(u) is not np.ndarray or u.shape != self._u_shape or u.dtype != np.float64:
            u = self._check_u(u)
        if external or not self._exact:
            return self._g_general(x, u, external)
        # the common case in as few Python operations as possible: g is the inner loop
        nq = self._nq
        v = x[nq:]
        tau = self._tau
        tau.put(self._actuated, u)
        model, data, models, datas, settings = self._cd_args
        a = constraintDynamics(model, data, x[:nq], v, tau, models, datas, settings)
        # a NaN never meets the proximal tolerance, so this also catches non-finite results
        if settings.iter >= self._max_iter:
            return self.forward(x, u).xdot
        return np.concatenate((v, a))

    def _bound_g(self) -> Callable[..., np.ndarray]:
        """:meth:`g` with its constants in closure cells (same arithmetic, same results)."""
        general = ConstrainedDynamics.g.__get__(self)
        nq, x_shape, u_shape = self._nq, self._x_shape, self._u_shape
        tau, actuated, max_iter = self._tau, self._actuated_fast, self._max_iter
        model, data, models, datas, settings = self._cd_args
        ndarray, concatenate = np.ndarray, np.concatenate

        def g(x: np.ndarray, u: np.ndarray, external: External = None) -> np.ndarray:
            # any numeric u of the right shape is written into the float tau as it is
            if (
                external
                or type(x) is not ndarray
                or type(u) is not ndarray
                or x.shape != x_shape
                or u.shape != u_shape
            ):
                return general(x, u, external)
            v = x[nq:]
            tau[actuated] = u
            a = constraintDynamics(model, data, x[:nq], v, tau, models, datas, settings)
            if settings.iter >= max_iter:
                return general(x, u, external)
            return concatenate((v, a))

        g.__doc__ = ConstrainedDynamics.g.__doc__
        if self.native is None:
            return g
        python_g = g
        core = self.native
        native_g, handle, buffer, doubles = core.lib.plq_g, core.handle, core.buffer, core.doubles
        f8, ndx = np.dtype(np.float64), 2 * self._n
        # g writes into one C array, copied out; the buffer of the last action is kept
        # (it reads the array's memory, so an action changed in place is seen)
        out_c, out = core.array(ndx)
        last_u: Any = None
        last_u_c: Any = None

        def g_native(x: np.ndarray, u: np.ndarray, external: External = None) -> np.ndarray:
            nonlocal last_u, last_u_c
            # the native core reads float64 buffers of the right sizes: anything else
            # (lists, other dtypes, strided views) takes the Python path
            try:
                if (
                    x.dtype is not f8
                    or u.dtype is not f8
                    or x.shape != x_shape
                    or u.shape != u_shape
                    or external
                ):
                    return python_g(x, u, external)
                if u is not last_u:
                    last_u_c = buffer(doubles, u)
                    last_u = u
                code = native_g(handle, buffer(doubles, x), last_u_c, out_c)
            except (AttributeError, ValueError):  # not an array, or not C-contiguous
                return python_g(x, u, external)
            if code:  # not converged: the Python path's fallbacks
                return general(x, u, external)
            return out.copy()

        g_native.__doc__ = ConstrainedDynamics.g.__doc__
        return g_native

    def _g_general(self, x: np.ndarray, u: np.ndarray, external: External) -> np.ndarray:
        """g with external wrenches or Baumgarte terms (checked x and u)."""
        if not self._exact:
            return self.forward(x, u, external).xdot
        nq = self._nq
        q, v = x[:nq], x[nq:]
        tau = self._tau
        tau[self._actuated] = u
        model, data, models, datas, settings = self._cd_args
        for fid, w in self._wrenches(external):
            # J^T w summed over the rows of J in order (not BLAS's order): the native
            # core repeats these roundings
            jac = pin.computeFrameJacobian(model, data, q, fid, LWA)
            tau = tau + (jac * w[:, None]).sum(axis=0)
        a = constraintDynamics(model, data, q, v, tau, models, datas, settings)
        if settings.iter >= self._max_iter:
            return self.forward(x, u, external).xdot
        return np.concatenate((v, a))

    def field(
        self, u: np.ndarray, external: External = None
    ) -> Callable[[float, np.ndarray], np.ndarray]:
        """The vector field ``f(t, x) = g(x, u)`` with ``u`` (and the wrenches) held.

        What an integrator calls several times per control period: the checks of
        ``u`` and S u are done once here, so each call is one Pinocchio
        ``constraintDynamics`` and the same arithmetic as :meth:`g` (its results
        are bit-identical).  With external wrenches or Baumgarte terms it is
        :meth:`g` itself.
        """
        u = self._check_u(u)
        if external or not self._exact:
            return lambda _t, x: self.g(x, u, external)
        f, hold = self.held_field()
        hold(u)
        return f

    def held_field(
        self,
    ) -> tuple[Callable[[float, np.ndarray], np.ndarray], Callable[[np.ndarray], None]]:
        """A field ``f(t, x) = g(x, u)`` whose held action is set in place.

        Returns ``(f, hold)``: ``hold(u)`` sets the action of the following calls
        of ``f``.  What a plant keeps for a whole run instead of making one
        :meth:`field` per control period; the same calls and results as
        :meth:`field` (exact vector field, no wrenches: use :meth:`field` for those).
        """
        if not self._exact:
            raise DynamicsError(
                "held_field is the exact vector field: use field with Baumgarte terms"
            )
        tau = np.zeros(self.model.nv)
        held = [np.zeros(self.robot.nu)]
        nq, shape, g = self._nq, self._x_shape, self.g
        if self.native is not None:  # g itself is the native core's: one call per stage
            check = self._check_u

            def hold_native(u: np.ndarray) -> None:
                held[0] = check(u)

            def f_native(_t: float, x: np.ndarray) -> np.ndarray:
                return g(x, held[0])

            return f_native, hold_native
        actuated, check = self._actuated_fast, self._check_u
        model, data, models, datas, settings = self._cd_args
        max_iter, solve, concatenate = self._max_iter, constraintDynamics, np.concatenate

        def hold(u: np.ndarray) -> None:
            u = check(u)
            tau[actuated] = u
            held[0] = u

        def f(_t: float, x: np.ndarray) -> np.ndarray:
            if type(x) is not np.ndarray or x.shape != shape:
                return g(x, held[0])
            v = x[nq:]
            a = solve(model, data, x[:nq], v, tau, models, datas, settings)
            if settings.iter >= max_iter:
                return g(x, held[0])
            return concatenate((v, a))

        return f, hold

    def forward(self, x: np.ndarray, u: np.ndarray, external: External = None) -> ForwardDynamics:
        """Solve the KKT system at (x, u); also returns the constraint forces."""
        q, v = self.robot.split(x)
        u = self._check_u(u)
        kkt, _, gamma, h = self._terms(q, v)
        n = self.model.nv
        rhs = np.empty(kkt.shape[0])
        rhs[:n] = self.robot.S @ u - h + self._tau_external(external)
        rhs[n:] = -gamma
        sol = _solve_symmetric(kkt, rhs)
        return ForwardDynamics(np.concatenate([v, sol[:n]]), sol[:n], -sol[n:])

    def _terms(
        self, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Kinematics and dynamics terms at (q, v).

        Returns the symmetric KKT matrix [[M, J^T], [J, 0]] (upper triangle
        valid: Pinocchio's CRBA fills only M's upper triangle), J, gamma and h.
        The unknowns of that matrix are (a, -lam).
        """
        model, data, robot = self.model, self.data, self.robot
        n = model.nv
        pin.computeJointJacobians(model, data, q)
        pin.forwardKinematics(model, data, q, v, self._zero_v)
        pin.updateFramePlacements(model, data)
        pin.crba(model, data, q)
        h = pin.nonLinearEffects(model, data, q, v)
        jac, gamma = self._jac, self._gamma
        for c in robot.closures:
            r, size = c.rows[0], c.size
            jac[r : r + size] = (
                pin.getFrameJacobian(model, data, c.frame_a, LWA)[:size]
                - pin.getFrameJacobian(model, data, c.frame_b, LWA)[:size]
            )
            gamma[r : r + size] = self._frame_acceleration(
                data, c.frame_a, size
            ) - self._frame_acceleration(data, c.frame_b, size)
        rows = self._rows
        j, g = jac[rows], gamma[rows]
        alpha, beta = self.baumgarte
        if alpha or beta:
            g = g + 2.0 * alpha * (j @ v) + beta**2 * self._position_error(data)
        kkt = self._kkt
        kkt[:n, :n] = data.M
        kkt[:n, n:] = j.T
        return kkt, j, g, h

    def _frame_acceleration(self, data: pin.Data, fid: int, size: int) -> np.ndarray:
        """World classical acceleration of the frame origin (and world angular acceleration)."""
        lin = pin.getFrameClassicalAcceleration(self.model, data, fid, LWA).linear
        if size == 3:
            return lin
        ang = pin.getFrameAcceleration(self.model, data, fid, LWA).angular
        return np.concatenate([lin, ang])

    def _position_error(self, data: pin.Data) -> np.ndarray:
        """Closure errors whose time derivative is J v (to first order)."""
        out = np.empty(self.robot.n_constraints)
        for c in self.robot.closures:
            ma, mb = data.oMf[c.frame_a], data.oMf[c.frame_b]
            out[c.rows[0] : c.rows[0] + 3] = ma.translation - mb.translation
            if c.size == 6:
                out[c.rows[0] + 3 : c.rows[0] + 6] = -ma.rotation @ pin.log3(
                    ma.rotation.T @ mb.rotation
                )
        return out[self.robot.rows]

    def _tau_external(self, external: External) -> np.ndarray:
        tau = np.zeros(self.model.nv)
        for fid, wrench in self._wrenches(external):
            jf = pin.getFrameJacobian(self.model, self.data, fid, LWA)
            tau += jf.T @ wrench
        return tau

    def _wrenches(self, external: External) -> list[tuple[int, np.ndarray]]:
        out = []
        for frame, value in (external or {}).items():
            fid = frame if isinstance(frame, int | np.integer) else self.robot.frame_id(frame)
            w = np.asarray(value, dtype=float).ravel()
            if w.shape == (3,):
                w = np.concatenate([w, np.zeros(3)])
            if w.shape != (6,):
                raise DynamicsError(
                    f"external force at {frame!r}: expected 3 (force) or 6 (wrench) numbers, "
                    f"got shape {np.shape(value)}"
                )
            out.append((int(fid), w))
        return out

    # ----------------------------------------------------------- derivatives
    def derivatives(self, x: np.ndarray, u: np.ndarray, external: External = None) -> Linearization:
        """Exact g, g_x and g_u at (x, u) (see the module docstring).

        Without Baumgarte terms this is the fused evaluation of
        :meth:`_derivatives_fused` (about ten Pinocchio calls), run in the
        native core when it is there (:meth:`_bound_native_derivatives`); the KKT
        assembly of :meth:`_derivatives_kkt` is used with Baumgarte terms, for
        robots where Pinocchio's accelerations are not those of the KKT solve
        to 1e-13 (see :meth:`_pinocchio_is_exact`) and when its proximal
        iterations do not converge.
        """
        if type(x) is not np.ndarray or x.shape != self._x_shape:
            self.robot.split(x)  # raises the shape error
            x = np.asarray(x, dtype=float)
        q, v = x[: self._nq], x[self._nq :]
        if type(u) is not np.ndarray or u.shape != self._u_shape or u.dtype != np.float64:
            u = self._check_u(u)
        if self._fused:
            if self._native_derivatives is not None:
                lin = self._native_derivatives(x, u, external)
                if lin is not None:
                    return lin
            lin = self._derivatives_fused(q, v, u, external)
            if lin is not None:
                return lin
        return self._derivatives_kkt(q, v, u, external)

    def derivatives_along(self, states: np.ndarray, actions: np.ndarray) -> Linearization:
        """g, g_x and g_u at every knot of a trajectory (no external wrenches).

        The same numbers as :meth:`derivatives` knot by knot, with a leading knot
        axis: ``xdot`` (N, 2 nv), ``g_x`` (N, 2 nv, 2 nv), ``g_u`` (N, 2 nv, nu),
        g_x and g_u views into one array.  Where the native core serves this
        robot, the knots are done in one call of it; a knot it declines
        (proximal iterations not converged, a singular KKT matrix) is done by
        :meth:`derivatives` and the call resumes after it.

        Parameters
        ----------
        states:
            (N, nq + nv) states.
        actions:
            (N, nu) actions [N m or N].

        Raises
        ------
        DynamicsError
            When the arrays do not have those shapes.
        """
        robot = self.robot
        states = np.ascontiguousarray(states, dtype=float)
        actions = np.ascontiguousarray(actions, dtype=float)
        if states.ndim != 2 or states.shape[1] != robot.nx:
            raise DynamicsError(
                f"expected states of shape (N, {robot.nx}), got shape {states.shape}"
            )
        if actions.shape != (states.shape[0], robot.nu):
            raise DynamicsError(
                f"expected actions of shape ({states.shape[0]}, {robot.nu}) for "
                f"{states.shape[0]} states, got shape {actions.shape}"
            )
        n_knots, ndx = states.shape[0], 2 * self._n
        xdot = np.empty((n_knots, ndx))
        jacobians = np.empty((n_knots, ndx, ndx + robot.nu))
        k = 0
        if self._native_derivatives is not None:
            core = self.native
            assert core is not None
            ffi, along, handle = core.ffi, core.lib.plq_derivatives_along, core.handle
            buffer, doubles, code = ffi.from_buffer, core.doubles, ffi.new("int *")
            while k < n_knots:
                k += along(
                    handle,
                    n_knots - k,
                    buffer(doubles, states[k:]),
                    buffer(doubles, actions[k:]),
                    buffer(doubles, xdot[k:]),
                    buffer(doubles, jacobians[k:]),
                    code,
                )
                if k < n_knots:  # declined: this knot on the Python path
                    k = self._derivatives_at(k, states, actions, xdot, jacobians)
        while k < n_knots:
            k = self._derivatives_at(k, states, actions, xdot, jacobians)
        return Linearization(xdot, jacobians[:, :, :ndx], jacobians[:, :, ndx:])

    def _derivatives_at(
        self,
        k: int,
        states: np.ndarray,
        actions: np.ndarray,
        xdot: np.ndarray,
        jacobians: np.ndarray,
    ) -> int:
        """:meth:`derivatives` at knot k written into the arrays of
        :meth:`derivatives_along`; returns k + 1."""
        ndx = xdot.shape[1]
        lin = self.derivatives(states[k], actions[k])
        xdot[k] = lin.xdot
        jacobians[k, :, :ndx] = lin.g_x
        jacobians[k, :, ndx:] = lin.g_u
        return k + 1

    def _bound_native_derivatives(
        self,
    ) -> Callable[[np.ndarray, np.ndarray, External], Linearization | None]:
        """:meth:`_derivatives_fused` in the native core (``plq_derivatives``,
        parallel_lqr/native/derivatives.cpp): the same computation in the same order,
        equal to it to 1e-12 relative (Eigen's products and LU against numpy's and
        LAPACK's).  The bound function returns None, for the Python path to redo the
        evaluation with its fallbacks, when the proximal iterations do not converge,
        the KKT matrix is singular or the arrays cannot be read as they are."""
        core = self.native
        assert core is not None
        ffi, function, handle = core.ffi, core.lib.plq_derivatives, core.handle
        buffer, doubles, null = ffi.from_buffer, core.doubles, ffi.NULL
        ndx, width = 2 * self._n, 2 * self._n + self.robot.nu
        size, shape = ndx * (1 + width), (ndx, width)
        f8, empty, wrenches_of = np.dtype(np.float64), np.empty, self._wrenches

        def native(x: np.ndarray, u: np.ndarray, external: External) -> Linearization | None:
            # x and u are checked arrays of the right shapes; the core reads float64
            if x.dtype is not f8:
                x = x.astype(f8)
            count, frames, values = 0, null, null
            if external:
                wrenches = wrenches_of(external)
                count = len(wrenches)
                frames = ffi.new("int[]", [fid for fid, _ in wrenches])
                values = ffi.new("double[]", np.concatenate([w for _, w in wrenches]).tolist())
            out = empty(size)  # xdot, then [g_x, g_u] row by row
            try:
                pointer = buffer(doubles, out)
                code = function(
                    handle,
                    buffer(doubles, x),
                    buffer(doubles, u),
                    count,
                    frames,
                    values,
                    pointer,
                    pointer + ndx,
                )
            except ValueError:  # not C-contiguous
                return None
            if code:  # not converged, singular, or refused: the Python path decides
                return None
            jacobians = out[ndx:].reshape(shape)
            return Linearization(out[:ndx], jacobians[:, :ndx], jacobians[:, ndx:])

        return native

    def _fused_setup(self) -> None:
        """Constants and work arrays of :meth:`_derivatives_fused`.

        Per closure: its frames, the rows of its force in Pinocchio's
        multipliers, the views of the two joints' external forces, the dual
        placements that move a closure-frame force to those joints, and where
        its independent rows go in the KKT system.
        """
        robot, model, n = self.robot, self.model, self.model.nv
        r, nu = robot.constraint_rank, robot.nu
        selected = {int(row): k for k, row in enumerate(robot.rows)}
        # Pinocchio's external forces, written in place through numpy views of their storage
        self._fext_vec = pin.StdVec_Force()
        for _ in range(model.njoints):
            self._fext_vec.append(pin.Force.Zero())
        self._fext_items = [self._fext_vec[j] for j in range(model.njoints)]
        self._fext_views = [item.vector for item in self._fext_items]
        plan, touched = [], set()
        for c in robot.closures:
            ja, dual_a = self._frame_dual[c.frame_a]
            jb, dual_b = self._frame_dual[c.frame_b]
            local = [i for i in range(c.size) if c.rows[0] + i in selected]
            dest = [n + selected[c.rows[0] + i] for i in local]
            if local and np.all(np.diff(local) == 1) and np.all(np.diff(dest) == 1):
                src: slice | np.ndarray = slice(local[0], local[-1] + 1)
                dst: slice | np.ndarray = slice(dest[0], dest[-1] + 1)
            else:
                src, dst = np.array(local, dtype=int), np.array(dest, dtype=int)
            # a joint's force is written by its first closure side and added to by the others
            first_a, first_b = ja not in touched, jb not in touched and jb != ja
            touched |= {ja, jb}
            plan.append(
                (
                    c.frame_a,
                    c.frame_b,
                    c.size,
                    slice(c.rows[0], c.rows[0] + c.size),
                    self._fext_views[ja],
                    self._fext_views[jb],
                    first_a,
                    first_b,
                    np.ascontiguousarray(dual_a[:, : c.size]),
                    np.ascontiguousarray(-dual_b[:, : c.size]),
                    src,
                    dst,
                    self._frame_parent[c.frame_a],
                    self._frame_parent[c.frame_b],
                )
            )
        self._closure_plan = plan
        self._fused = self._exact and self._pinocchio_is_exact()
        self._closure_joints = touched
        self._external_joints: set[int] = set()  # joints loaded by external wrenches last call
        self._kkt_full = np.zeros((n + r, n + r))
        # the constant parts of the derivative solve's right-hand side: S for u, 0 below
        self._rhs = np.zeros((n + r, 2 * n + nu))
        self._rhs[:n, 2 * n :] = robot.S
        self._out_top = np.hstack([np.zeros((n, n)), np.eye(n), np.zeros((n, nu))])

    def _pinocchio_is_exact(self) -> bool:
        """True when ``constraintDynamics`` gives the KKT solve's accelerations to
        1e-13 relative at the robot's pose, falling from rest without action.

        That holds on the shipped robots (1e-14 on the five-bar).  Where the
        closure problem is ill-conditioned (a body spinning between coaxial
        hinges), the accelerations of the proximal solve on every row differ by
        1e-11 relative, which the derivatives would inherit (and a double zero
        eigenvalue would split by its square root): those robots keep the KKT
        assembly, whose accelerations use the independent rows only.
        """
        robot = self.robot
        try:
            q = robot.project_configuration(robot.pose())
        except ParallelLQRError:
            return False
        x, u = np.concatenate([q, np.zeros(robot.nv)]), np.zeros(robot.nu)
        tau = np.zeros(self.model.nv)
        model, data, models, datas, settings = self._cd_args
        a_pin = pin.constraintDynamics(model, data, q, x[robot.nq :], tau, models, datas, settings)
        if settings.iter >= self._max_iter:
            return False
        a_kkt = self.forward(x, u).a
        scale = max(1.0, float(np.abs(a_kkt).max()))
        return bool(np.abs(a_pin - a_kkt).max() <= 1e-13 * scale)

    def _derivatives_fused(
        self, q: np.ndarray, v: np.ndarray, u: np.ndarray, external: External
    ) -> Linearization | None:
        """g, g_x, g_u from one ``constraintDynamics``, one ``computeRNEADerivatives``
        with the constraint forces as external forces, one kinematics-derivatives
        pass and one solve; ``None`` when the proximal iterations do not converge.

        The KKT derivative system is the one of :meth:`_derivatives_kkt`, with
        the multipliers held in other axes: Pinocchio's own for the closures
        (each closure's force in the axes of its frame a, so turning with body
        a), world axes for external wrenches.  Holding a multiplier in other
        axes changes d(J^T lam)/dq by J^T (dR lam), a term in the range of J^T
        that only changes d(lam)/dq: d(a)/dq is the same.  Pinocchio's RNEA
        derivatives hold an external force fixed on its body; the force on body
        b turns with body a instead, whence the term J_b^T [f_b]x (J_w,b -
        J_w,a) (and J_w,b^T [m_b]x (J_w,b - J_w,a) for a moment), with J_b the
        point Jacobian of frame b and J_w the bodies' angular Jacobians, all in
        world axes.
        """
        model, n = self.model, self._n
        dp = self.data_pin
        tau = self._tau
        tau[self._actuated_fast] = u
        wrenches = self._wrenches(external) if external else None
        if wrenches:
            for fid, w in wrenches:
                tau = tau + pin.computeFrameJacobian(model, dp, q, fid, LWA).T @ w
        settings = self._proximal
        a = pin.constraintDynamics(
            model, dp, q, v, tau, self._pin_models_vec, self._pin_datas_vec, settings
        )
        if settings.iter >= self._max_iter:
            return None
        lam_all = dp.lambda_c  # each closure's force in its frame-a axes, all rows
        kkt, rhs, omf = self._kkt_full, self._rhs, dp.oMf
        top = None  # J_b^T [f_b]x (J_w,a - J_w,b), summed over the closures
        for closure in self._closure_plan:
            fa, fb, size, rows, view_a, view_b, first_a, first_b, dual_a, ndual_b, src, dst = (
                closure[:12]
            )
            jac_a = getFrameJacobian(model, dp, fa, LWA)
            jac_b = getFrameJacobian(model, dp, fb, LWA)
            if type(dst) is slice:
                jac = np.subtract(jac_a[src], jac_b[src], out=kkt[dst, :n])
            else:
                jac = kkt[dst, :n] = jac_a[src] - jac_b[src]
            kkt[:n, dst] = jac.T  # the full matrix: LU (gesv) is cheaper here than sysv
            lam = lam_all[rows]
            if first_a:
                np.matmul(dual_a, lam, out=view_a)
            else:
                view_a += dual_a @ lam
            rot_a, rot_b_t = omf[fa].rotation, omf[fb].rotation.T
            relative = jac_a[3:] - jac_b[3:]
            if size == 3:
                f_b = rot_a @ lam  # minus the world force on b
                local_b = rot_b_t @ f_b
                term = jac_b[:3].T @ (skew(f_b) @ relative)
            else:
                f_b, m_b = rot_a @ lam[:3], rot_a @ lam[3:]
                local_b = np.concatenate((rot_b_t @ f_b, rot_b_t @ m_b))
                term = jac_b[:3].T @ (skew(f_b) @ relative) + jac_b[3:].T @ (skew(m_b) @ relative)
            if first_b:
                np.matmul(ndual_b, local_b, out=view_b)
            else:
                view_b += ndual_b @ local_b
            top = term if top is None else top + term
        views = self._fext_views
        for jid in self._external_joints:  # forces that went away, or are added to below
            if jid not in self._closure_joints:
                views[jid][:] = 0.0
        self._external_joints = set()
        if wrenches:  # world-fixed wrenches: the correction of _derivatives_kkt
            for fid, w in wrenches:
                joint, dual = self._frame_dual[fid]
                if joint not in self._closure_joints and joint not in self._external_joints:
                    views[joint][:] = 0.0
                self._external_joints.add(joint)
                jac = getFrameJacobian(model, dp, fid, LWA)
                rot_t = omf[fid].rotation.T
                jw = jac[3:]
                term = jac[:3].T @ (skew(w[:3]) @ jw) + jw.T @ (skew(w[3:]) @ jw)
                top = term if top is None else top + term
                views[joint] += dual @ np.concatenate((rot_t @ w[:3], rot_t @ w[3:]))
        data = self.data_d
        dtau_dq, dtau_dv, mass = computeRNEADerivatives(model, data, q, v, a, self._fext_vec)
        if top is None:
            np.negative(dtau_dq, out=rhs[:n, :n])
        else:
            np.subtract(top, dtau_dq, out=rhs[:n, :n])  # -dr1/dq
        np.negative(dtau_dv, out=rhs[:n, n : 2 * n])  # -dr1/dv
        kkt[:n, :n] = mass
        computeForwardKinematicsDerivatives(model, data, q, v, a)
        for fa, fb, size, _, _, _, _, _, _, _, src, dst, parent_a, parent_b in self._closure_plan:
            if size == 3:
                _, dq_a, dv_a, _ = pointAccelerationDerivatives(model, data, *parent_a, LWA)
                _, dq_b, dv_b, _ = pointAccelerationDerivatives(model, data, *parent_b, LWA)
            else:
                dq_a, dv_a = self._acceleration_derivatives(data, fa, size, dp)
                dq_b, dv_b = self._acceleration_derivatives(data, fb, size, dp)
            if type(dst) is slice:
                np.subtract(dq_b[src], dq_a[src], out=rhs[dst, :n])  # -dr2/dq
                np.subtract(dv_b[src], dv_a[src], out=rhs[dst, n : 2 * n])  # -dr2/dv
            else:
                rhs[dst, :n] = dq_b[src] - dq_a[src]
                rhs[dst, n : 2 * n] = dv_b[src] - dv_a[src]
        _, _, sol, info = _gesv(kkt, rhs)
        if info != 0:  # singular (F_x rank loss): least squares, as the KKT path does
            sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
        # g_x and g_u side by side in one fresh array: [0, I, 0] above, the solve below
        out = np.concatenate((self._out_top, sol[:n]))
        return Linearization(np.concatenate((v, a)), out[:, : 2 * n], out[:, 2 * n :])

    def _derivatives_kkt(
        self, q: np.ndarray, v: np.ndarray, u: np.ndarray, external: External
    ) -> Linearization:
        """Exact g, g_x and g_u by assembling the KKT system and its derivative
        from Pinocchio primitives, with the multipliers held in world axes."""
        model, robot, n = self.model, self.robot, self.model.nv
        kkt, j, gamma, h = self._terms(q, v)
        wrenches = self._wrenches(external) if external else []
        r = j.shape[0]
        rhs0 = np.empty(n + r)
        np.subtract(robot.S @ u, h, out=rhs0[:n])
        for fid, w in wrenches:
            rhs0[:n] += pin.getFrameJacobian(model, self.data, fid, LWA).T @ w
        np.negative(gamma, out=rhs0[n:])
        sol0 = _solve_symmetric(kkt, rhs0)
        a, lam = sol0[:n], -sol0[n:]

        # world-fixed wrenches acting on the tree: constraint forces and external ones,
        # as (frame, force, moment or None); point closures and forces have no moment
        acting = [(fid, w[:3], w[3:] if w[3:].any() else None) for fid, w in wrenches]
        full = np.zeros(robot.n_constraints)
        full[self._rows] = lam
        for c in robot.closures:
            row = c.rows[0]
            f = full[row : row + 3]
            m = full[row + 3 : row + 6] if c.size == 6 else None
            acting.append((c.frame_a, f, m))
            acting.append((c.frame_b, -f, None if m is None else -m))

        # the kinematics of _terms (self.data, at q) give the frames' placements and Jacobians;
        # the right-hand side of the derivative solve is assembled in place
        kin = self.data
        rhs = np.empty((n + r, 2 * n + robot.nu))
        correction = rhs[:n, :n]
        correction[:] = 0.0
        joint_forces = np.zeros((model.njoints, 6))
        for fid, force, moment in acting:
            joint, dual = self._frame_dual[fid]
            rot_t = kin.oMf[fid].rotation.T
            jl = pin.getFrameJacobian(model, kin, fid, LOCAL)
            jw = jl[3:]
            # d(R^T w)/dq = [R^T w]x J_w: the wrench is fixed in the world, not in the body
            f_lin = rot_t @ force
            correction += jl[:3].T @ (pin.skew(f_lin) @ jw)
            if moment is not None:
                f_ang = rot_t @ moment
                correction += jw.T @ (pin.skew(f_ang) @ jw)
                joint_forces[joint] += dual @ np.concatenate([f_lin, f_ang])
            else:
                joint_forces[joint] += dual[:, :3] @ f_lin
        # only the joints that carry a wrench now, or carried one at the last call
        fext = self._fext
        loaded = {self._frame_dual[fid][0] for fid, _, _ in acting}
        for jid in loaded | self._loaded:
            fext[jid].linear = joint_forces[jid, :3]
            fext[jid].angular = joint_forces[jid, 3:]
        self._loaded = loaded
        data = self.data_d
        dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, q, v, a, fext)
        correction -= dtau_dq  # -dr1/dq
        np.negative(dtau_dv, out=rhs[:n, n : 2 * n])  # -dr1/dv
        rhs[:n, 2 * n :] = robot.S

        pin.computeForwardKinematicsDerivatives(model, data, q, v, a)
        dr2_dq = np.zeros((robot.n_constraints, n))
        dr2_dv = np.zeros((robot.n_constraints, n))
        for c in robot.closures:
            r, size = c.rows[0], c.size
            for fid, sign in ((c.frame_a, 1.0), (c.frame_b, -1.0)):
                dq_, dv_ = self._acceleration_derivatives(data, fid, size)
                dr2_dq[r : r + size] += sign * dq_
                dr2_dv[r : r + size] += sign * dv_
        dr2_dq, dr2_dv = dr2_dq[self._rows], dr2_dv[self._rows]
        alpha, beta = self.baumgarte
        if alpha or beta:
            jv_dq = robot.state_constraint_jacobian(np.concatenate([q, v]))[
                robot.constraint_rank :, :n
            ]
            dr2_dq = dr2_dq + 2 * alpha * jv_dq + beta**2 * j
            dr2_dv = dr2_dv + 2 * alpha * j

        np.negative(dr2_dq, out=rhs[n:, :n])
        np.negative(dr2_dv, out=rhs[n:, n : 2 * n])
        rhs[n:, 2 * n :] = 0.0
        sol = _solve_symmetric(kkt, rhs)
        g_x = np.zeros((2 * n, 2 * n))
        g_x[:n, n:] = self._eye
        g_x[n:, :] = sol[:n, : 2 * n]
        g_u = np.zeros((2 * n, robot.nu))
        g_u[n:] = sol[:n, 2 * n :]
        return Linearization(np.concatenate([v, a]), g_x, g_u)

    def _acceleration_derivatives(
        self, data: pin.Data, fid: int, size: int, kin: pin.Data | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """d/dq and d/dv (a held) of the closure-point acceleration used in gamma;
        ``kin`` holds the frame Jacobians and placements at q (default ``self.data``)."""
        model = self.model
        kin = self.data if kin is None else kin
        joint, placement = self._frame_parent[fid]
        _, lin_dq, lin_dv, _ = pin.getPointClassicAccelerationDerivatives(
            model, data, joint, placement, LWA
        )
        if size == 3:
            return lin_dq, lin_dv
        _, a_dq, a_dv, _ = pin.getFrameAccelerationDerivatives(model, data, fid, LOCAL)
        alpha_local = pin.getFrameAcceleration(model, data, fid, LOCAL).angular
        jl = pin.getFrameJacobian(model, kin, fid, LOCAL)  # frame kinematics at q
        rot = kin.oMf[fid].rotation
        # world angular acceleration = R alpha_local; d(R w)/dq = R (dw/dq - [w]x J_w)
        ang_dq = rot @ (a_dq[3:] - pin.skew(alpha_local) @ jl[3:])
        ang_dv = rot @ a_dv[3:]
        return np.vstack([lin_dq, ang_dq]), np.vstack([lin_dv, ang_dv])

    def finite_difference_derivatives(
        self,
        x: np.ndarray,
        u: np.ndarray,
        external: External = None,
        *,
        eps: float = 1e-6,
    ) -> Linearization:
        """g_x and g_u by central finite differences (the baseline of the benchmarks).

        Perturbations follow the tangent coordinates, x (+) eps e_i (Pinocchio's
        ``integrate``), so g_x is (2 nv x 2 nv) like :meth:`derivatives`.
        """
        x = np.asarray(x, dtype=float)
        u = self._check_u(u)
        robot = self.robot
        ndx = 2 * robot.nv
        g_x = np.empty((ndx, ndx))
        if robot.nq == robot.nv:  # vector space: plain addition is the retraction
            for i in range(ndx):
                dx = np.zeros(ndx)
                dx[i] = eps
                g_x[:, i] = (self.g(x + dx, u, external) - self.g(x - dx, u, external)) / (2 * eps)
        else:
            for i in range(ndx):
                dx = np.zeros(ndx)
                dx[i] = eps
                plus = self.g(robot.state_integrate(x, dx), u, external)
                minus = self.g(robot.state_integrate(x, -dx), u, external)
                g_x[:, i] = (plus - minus) / (2 * eps)
        g_u = np.empty((ndx, u.size))
        for i in range(u.size):
            du = np.zeros(u.size)
            du[i] = eps
            g_u[:, i] = (self.g(x, u + du, external) - self.g(x, u - du, external)) / (2 * eps)
        return Linearization(self.g(x, u, external), g_x, g_u)

    # ------------------------------------------------------- inverse dynamics
    def inverse_dynamics(
        self,
        x: np.ndarray,
        a_actuated: np.ndarray,
        external: External = None,
    ) -> InverseDynamics:
        """Actuator forces giving the actuated joints the acceleration ``a_actuated``.

        Solves [J; E_a] a = [-gamma; a_actuated] for the full acceleration,
        then [S, J^T] (u, lam) = M a + h - tau_ext, both in least squares.
        At a forward singularity [J; E_a] is singular: the condition number
        and the forces grow without bound, and both are reported, not hidden.
        """
        q, v = self.robot.split(x)
        robot = self.robot
        a_actuated = np.asarray(a_actuated, dtype=float).ravel()
        if a_actuated.shape != (robot.nu,):
            raise DynamicsError(
                f"expected {robot.nu} actuated accelerations, got shape {a_actuated.shape}"
            )
        _, j, gamma, _ = self._terms(q, v)
        tau_ext = self._tau_external(external)
        kin = np.vstack([j, robot.S.T])
        a = np.linalg.lstsq(kin, np.concatenate([-gamma, a_actuated]), rcond=None)[0]
        forces = np.hstack([robot.S, j.T])
        rhs = pin.rnea(self.model, self.data_d, q, v, a) - tau_ext
        sol = np.linalg.lstsq(forces, rhs, rcond=None)[0]
        residual = float(np.linalg.norm(forces @ sol - rhs))
        return InverseDynamics(
            u=sol[: robot.nu],
            a=a,
            lam=sol[robot.nu :],
            residual=residual,
            condition=float(np.linalg.cond(kin)),
        )

    # ----------------------------------------------------------------- statics
    def equilibrium(
        self,
        q: np.ndarray,
        preload: np.ndarray | float | tuple[float, ...] | None = None,
        *,
        check: bool = True,
        where: str | None = None,
    ) -> Equilibrium:
        """Holding actions at rest at q: S u + J^T lam = h(q, 0) (gravity).

        Solved in least squares; the pose counts as held when the residual
        acceleration is within :data:`EQUILIBRIUM_TOL` of the free fall.

        Parameters
        ----------
        q:
            An assembled configuration.
        preload:
            Coordinates along the family directions [N m or N]; ``None`` takes the
            minimum-norm action (see :func:`parallel_lqr.preload.holding_equilibrium`
            for the pose's preload and the robust default at singular poses).
        check:
            Raise :class:`EquilibriumError` when no action holds the pose
            (``False``: return the best action, with ``holds`` False).
        where:
            How to name the pose in the error (default: its configuration).

        Raises
        ------
        EquilibriumError
            Naming the pose, the residual and the motion gravity drives.
        """
        robot = self.robot
        q = robot._check_q(q)
        v = np.zeros(robot.nv)
        _, j, _, h = self._terms(q, v)
        forces = np.hstack([robot.S, j.T])
        sol, *_ = np.linalg.lstsq(forces, h, rcond=None)
        _, sv, vt = np.linalg.svd(forces)
        null = vt[numerical_rank(sv) :].T  # (nu + r) x k
        dirs = null[: robot.nu]
        if dirs.size:
            uu, su, _ = np.linalg.svd(dirs, full_matrices=False)
            family = uu[:, su > 1e-6]
        else:
            family = np.zeros((robot.nu, 0))
        u_part = sol[: robot.nu]
        u_min = u_part - family @ (family.T @ u_part)
        # orient each direction so that a positive preload raises the first actuator
        for k in range(family.shape[1]):
            idx = int(np.argmax(np.abs(family[:, k])))
            if family[idx, k] < 0:
                family[:, k] *= -1
        s = np.zeros(family.shape[1])
        if preload is not None and family.shape[1]:
            s = np.broadcast_to(np.asarray(preload, dtype=float), (family.shape[1],)).copy()
        u = u_min + family @ s
        x = np.concatenate([q, v])
        residual = float(np.linalg.norm(self.g(x, u)))
        tolerance = self.holding_tolerance(x)
        eq = Equilibrium(
            x=x, u=u, u_min=u_min, family=family, preload=s, residual=residual, tolerance=tolerance
        )
        if check and not eq.holds:
            raise self.equilibrium_error(eq, where)
        return eq

    def holding_tolerance(self, x: np.ndarray) -> float:
        """Acceleration residual up to which the state x at rest counts as held
        (:data:`EQUILIBRIUM_TOL` of the free fall, at least EQUILIBRIUM_TOL)."""
        fall = float(np.linalg.norm(self.g(x, np.zeros(self.robot.nu))[self.robot.nv :]))
        return EQUILIBRIUM_TOL * max(1.0, fall)

    def equilibrium_error(self, eq: Equilibrium, where: str | None = None) -> EquilibriumError:
        """The error saying that no action holds ``eq.x``: residual, tolerance and
        the motion gravity drives (joint accelerations, and the end effector's)."""
        robot = self.robot
        q = eq.x[: robot.nq]
        acc = self.g(eq.x, eq.u)[robot.nv :]
        norm = float(np.linalg.norm(acc))
        motion = acc / norm if norm > 0 else acc
        units = dict.fromkeys(robot.velocity_units("acceleration"))
        largest = np.argsort(-np.abs(motion))[:4]
        joints = ", ".join(
            f"{robot.velocity_names[i]} {motion[i]:+.2f}"
            for i in sorted(largest)
            if abs(motion[i]) >= 0.005
        )
        end = ""
        if robot.end_effector is not None:
            pin.computeJointJacobians(self.model, self.data_d, q)
            pin.updateFramePlacements(self.model, self.data_d)
            jee = pin.getFrameJacobian(self.model, self.data_d, robot.end_effector, LWA)[:3]
            p_acc = jee @ acc
            if np.linalg.norm(p_acc) > 1e-9:
                d = np.round(p_acc / np.linalg.norm(p_acc), 2) + 0.0
                end = f"; end effector along ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f})"
        at = where or "q = [" + ", ".join(f"{v:.4g}" for v in q) + "]"
        message = (
            f"{robot.name} at {at}: no action holds it at rest: the best action leaves "
            f"{eq.residual:.3g} {' | '.join(units)} (tolerance {eq.tolerance:.2g}) as gravity "
            f"drives {joints}{end}, unresisted by actuators and closures. "
            "Try another pose or actuator"
        )
        return EquilibriumError(message, eq, eq.residual, eq.tolerance, motion)

    # ----------------------------------------------------------------- energy
    def energy(self, x: np.ndarray) -> float:
        """Total mechanical energy, kinetic + gravitational potential [J]."""
        q, v = self.robot.split(x)
        kinetic = pin.computeKineticEnergy(self.model, self.data_d, q, v)
        return float(kinetic + pin.computePotentialEnergy(self.model, self.data_d, q))

    def _check_u(self, u: np.ndarray) -> np.ndarray:
        if type(u) is np.ndarray and u.shape == (self.robot.nu,) and u.dtype == float:
            return u
        u = np.asarray(u, dtype=float).ravel()
        if u.shape != (self.robot.nu,):
            raise DynamicsError(
                f"expected an action of {self.robot.nu} values "
                f"({', '.join(self.robot.actuated_names)}), got shape {u.shape}"
            )
        return u


def _as_slice(indices: np.ndarray) -> slice | np.ndarray:
    """``indices`` as an equivalent slice when they are evenly spaced (cheaper to
    index with than an index array), else as they are."""
    if indices.size == 0:
        return indices
    if indices.size == 1:
        return slice(int(indices[0]), int(indices[0]) + 1)
    steps = np.diff(indices)
    if steps[0] > 0 and np.all(steps == steps[0]):
        return slice(int(indices[0]), int(indices[-1]) + 1, int(steps[0]))
    return indices


def _solve_symmetric(kkt: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the symmetric (indefinite) KKT system from its upper triangle (LAPACK sysv).

    Falls back to least squares when the matrix is singular (F_x rank loss).
    """
    _, _, sol, info = _sysv(kkt, rhs, lower=0)
    if info != 0:
        full = np.triu(kkt) + np.triu(kkt, 1).T
        return np.linalg.lstsq(full, rhs, rcond=None)[0]
    return sol
