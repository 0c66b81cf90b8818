"""Fixed-point tangent-space LQR (paper Section IV), and the classical LQR it replaces.

With U an orthonormal basis of the tangent space of the state manifold
(F_x U = 0), the local coordinates y = U^T (x - x0) (Eq. 16) are minimal, and
the linearisation in them (Eq. 20, :mod:`parallel_lqr.fixed_point`)::

    A~ = U^T g_x U,     B~ = U^T g_u,     Q~ = U^T Q U

is a proper LQR problem.  The law is u = u0 - K~ U^T (x - x0) (Eq. 25);
:class:`FixedPointLQR` stores G = K~ U^T, so one evaluation costs one
matrix-vector product.  Along a trajectory the same design is
:class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR`.

Idle motions (:mod:`parallel_lqr.idle`: a rod spinning between two ball
joints, a body between two coaxial revolutes) are uncontrollable marginal
modes.  By default the controller is designed on the remaining modes:
U is then the part U_c of the tangent basis orthogonal to the idle
displacements and velocities, the idle part U_i is kept in the result, and the
poles of the full mechanism under the reduced law are reported.  The plant
keeps its idle motions; the law does not act on them (U_c^T kills them to first
order).  ``exclude_idle=False`` designs on the whole tangent space as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError, NotStabilizableError
from parallel_lqr.fixed_point import check_fixed_point, split_linearization, stabilizability_hint
from parallel_lqr.idle import IDLE_NEUTRAL
from parallel_lqr.linalg import index_order
from parallel_lqr.stabilizability import Stabilizability, raise_not_stabilizable, stabilizability
from parallel_lqr.weights import Weight, check_weights, weights

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


@dataclass(frozen=True)
class LQRResult:
    """A fixed-point tangent-space LQR, for inspection.

    Attributes
    ----------
    K:
        Tangent-space gain K~ (nu x d_X).
    G:
        Full-state gain K~ U^T (nu x 2 nv): u = u0 - G (x - x0).
    S:
        Riccati solution (d_X x d_X).
    A, B, Q, R:
        The tangent-space problem (A~, B~, Q~, R).
    U:
        Tangent basis (2 nv x d_X).
    poles:
        Closed-loop eigenvalues of A~ - B~ K~ (continuous; for a discrete
        controller, the eigenvalues of the discrete closed loop).
    open_loop_poles:
        Eigenvalues of A~.
    x0, u0:
        The fixed point.
    dt:
        Controller period for a discrete-time design, else None.
    stabilizability:
        The PBH report of (A~, B~).
    U_idle:
        Tangent directions of the idle motions left out of the design
        (2 nv x 2 n_idle; no columns when there are none).
    idle_poles:
        Eigenvalues of the idle block U_i^T g_x U_i (continuous), or of its
        zero-order-hold map (discrete): the law does not move them.
    full_poles:
        Eigenvalues of the whole tangent linearisation (controlled and idle
        modes) under the law: the closed loop of the full mechanism.
    n_coupled:
        Idle tangent coordinates kept in the design (not neutral, see
        :func:`~parallel_lqr.fixed_point.split_linearization`).
    """

    K: np.ndarray
    G: np.ndarray
    S: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    U: np.ndarray
    poles: np.ndarray
    open_loop_poles: np.ndarray
    x0: np.ndarray
    u0: np.ndarray
    dt: float | None
    stabilizability: Stabilizability
    U_idle: np.ndarray | None = None
    idle_poles: np.ndarray | None = None
    full_poles: np.ndarray | None = None
    n_coupled: int = 0


def lqr_full_state(
    robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray, q: np.ndarray, r: np.ndarray
) -> np.ndarray:
    """Classical LQR on the direct linearisation in the dependent state (Section III).

    Returns the gain when the problem is stabilizable, which for a robot with
    loop closures it is not: the constraint directions are marginal modes the
    actuators cannot move, and :class:`NotStabilizableError` says so.
    """
    q, r = check_weights(q, r, robot.ndx, robot.nu)
    lin = dynamics_of(robot).derivatives(x0, u0)
    report = stabilizability(lin.g_x, lin.g_u)
    if not report.stabilizable:
        raise_not_stabilizable(report, "full-state LQR")
    s = _riccati(lin.g_x, lin.g_u, q, r, "full-state LQR", discrete=False)
    return np.linalg.solve(r, lin.g_u.T @ s)


def _riccati(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, where: str, *, discrete: bool
) -> np.ndarray:
    """The stabilizing solution of the continuous (or discrete) algebraic Riccati equation.

    scipy's failures (no stabilizing solution, Hamiltonian eigenvalues on the
    imaginary axis) become :class:`NotStabilizableError` naming ``where``; the
    result is symmetrised.
    """
    solve = scipy.linalg.solve_discrete_are if discrete else scipy.linalg.solve_continuous_are
    try:
        s = solve(a, b, q, r)
    except (np.linalg.LinAlgError, ValueError) as exc:
        kind = "discrete " if discrete else ""
        raise NotStabilizableError(
            f"{where}: the {kind}Riccati equation has no stabilizing solution ({exc})"
        ) from None
    return 0.5 * (s + s.T)


def zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of x_dot = A x + B u with u held over dt."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a, b
    e = scipy.linalg.expm(block * dt)
    return e[:n, :n], e[:n, n:]


# --------------------------------------------------------------- controllers
class FixedPointLQR:
    """Tangent-space LQR holding a fixed point (x0, u0), Eq. (25).

    Parameters
    ----------
    robot:
        The robot.
    x0, u0:
        A fixed point, g(x0, u0) = 0 (an :class:`~parallel_lqr.dynamics.Equilibrium`
        can be passed as ``x0`` alone).
    Q, R:
        Weights on the full state (2 nv x 2 nv, PSD) and the action (nu x nu,
        PD); default :func:`~parallel_lqr.weights.weights` with ``k_q, k_v, k_u``.
    k_q, k_v, k_u:
        Per-joint weights used when Q or R is not given.
    rate:
        Controller rate [Hz] for a discrete-time (zero-order hold) design;
        ``None`` for the continuous-time one.
    exclude_idle:
        Design on the modes left once the idle motions
        (:mod:`parallel_lqr.idle`) are set aside (default); ``False`` keeps
        every tangent direction.

    Raises
    ------
    EquilibriumError
        When no action holds the robot at x0 (the pose cannot be a fixed point).
    ControllerError
        When x0 is not at rest or u0 does not hold it.
    NotStabilizableError
        When (A~, B~) fails the PBH test, naming the mode(s) and what would
        help: a preload, tested on the holding family first, or else another
        pose or actuator.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        x0: np.ndarray,
        u0: np.ndarray | None = None,
        Q: np.ndarray | None = None,
        R: np.ndarray | None = None,
        *,
        k_q: Weight | None = None,
        k_v: Weight | None = None,
        k_u: Weight | None = None,
        rate: float | None = None,
        exclude_idle: bool = True,
    ) -> None:
        if u0 is None and hasattr(x0, "u"):
            x0, u0 = x0.x, x0.u  # an Equilibrium
        x0 = np.asarray(x0, dtype=float)
        u0 = np.asarray(u0, dtype=float)
        robot.split(x0)
        dynamics_of(robot)._check_u(u0)
        q_default, r_default = weights(robot, k_q, k_v, k_u)
        Q, R = check_weights(
            q_default if Q is None else Q, r_default if R is None else R, robot.ndx, robot.nu
        )
        self.robot = robot
        check_fixed_point(robot, x0, u0, f"fixed-point LQR of {robot.name}")
        if rate is not None and rate <= 0:
            raise ControllerError(f"rate must be positive, got {rate}")
        # Idle modes left out: the neutral ones and the stable (hanging) ones.
        # If the full mechanism is then unstable (a nearly idle motion that
        # drags the rest), every non-neutral idle mode is controlled instead.
        for keep in ("unstable", "coupled"):
            self._design(robot, x0, u0, Q, R, rate, exclude_idle, keep)
            full = self.result.full_poles
            growth = full.real.max() if rate is None else (np.abs(full).max() - 1.0) * rate
            if growth < IDLE_NEUTRAL or self.result.U_idle.shape[1] == 0:
                break
        # G summed in index order, as the exported C law does (bit for bit)
        self._x0, self._u0, self._g = x0, u0, index_order(self.result.G)
        self._vector = robot.nq == robot.nv
        self._difference = robot.state_difference
        self._dx_buf = np.empty(robot.ndx)
        self._gdx_buf = np.empty(self._g.shape[0])
        self._gdx = self._gdx_buf[: robot.nu]

    def _design(self, robot, x0, u0, Q, R, rate, exclude_idle, keep) -> None:  # noqa: ANN001
        split = split_linearization(robot, x0, u0, exclude_idle=exclude_idle, keep=keep)
        a, b, u_basis = split.A, split.B, split.U
        d = split.n_controlled
        q_t = u_basis.T @ Q @ u_basis
        report = stabilizability(a, b)
        if not report.stabilizable:
            raise_not_stabilizable(
                report, f"fixed-point LQR of {robot.name}", stabilizability_hint(robot, x0, u0)
            )
        if rate is None:
            s = _riccati(a, b, q_t, R, f"fixed-point LQR of {robot.name}", discrete=False)
            k = np.linalg.solve(R, b.T @ s)
            poles = np.linalg.eigvals(a - b @ k)
            dt = None
            a_f, b_f = split.A_full, split.B_full
        else:
            dt = 1.0 / rate
            ad, bd = zero_order_hold(a, b, dt)
            s = _riccati(ad, bd, q_t * dt, R * dt, f"discrete LQR of {robot.name}", discrete=True)
            k = np.linalg.solve(R * dt + bd.T @ s @ bd, bd.T @ s @ ad)
            poles = np.linalg.eigvals(ad - bd @ k)
            a_f, b_f = zero_order_hold(split.A_full, split.B_full, dt)
        self.result = LQRResult(
            K=k,
            G=k @ u_basis.T,
            S=s,
            A=a,
            B=b,
            Q=q_t,
            R=R,
            U=u_basis,
            poles=poles,
            open_loop_poles=np.linalg.eigvals(a),
            x0=x0,
            u0=u0,
            dt=dt,
            stabilizability=report,
            U_idle=split.U_idle,
            idle_poles=np.linalg.eigvals(a_f[d:, d:]),
            full_poles=np.linalg.eigvals(a_f - b_f @ _pad(k, a_f.shape[0])),
            n_coupled=split.n_coupled,
        )

    def __call__(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """u = u0 - K~ U^T (x (-) x0)."""
        if self._vector:  # plain subtraction is x (-) x0 on a vector space
            np.subtract(x, self._x0, out=self._dx_buf)
            np.matmul(self._g, self._dx_buf, out=self._gdx_buf)
        else:
            np.matmul(self._g, self._difference(self._x0, x), out=self._gdx_buf)
        return self._u0 - self._gdx


def _pad(k: np.ndarray, n: int) -> np.ndarray:
    """The gain [K, 0] on the full tangent coordinates (controlled first)."""
    out = np.zeros((k.shape[0], n))
    out[:, : k.shape[1]] = k
    return out


FAST_POLE_FRACTION = 0.1
"""A continuous design whose fastest pole times the controller period exceeds
this is replaced by the discrete one (:func:`sampled_fixed_point_lqr`)."""


def sampled_fixed_point_lqr(
    robot: ParallelRobot, eq: object, rate: float | None, **kwargs: object
) -> FixedPointLQR:
    """The fixed-point LQR for a controller sampled at ``rate`` [Hz].

    The continuous design when its fastest closed-loop pole is slow against the
    sampling (|lambda| / rate <= :data:`FAST_POLE_FRACTION`: the five-bar's
    -25 rad/s at 1 kHz is 0.025), else the discrete (zero-order hold) design at
    that rate, which is exact for a sampled controller however fast the poles: a
    light foot or a stiff scale-aware weight puts continuous poles at thousands
    of rad/s, which a 1 kHz loop cannot follow.
    """
    lqr = FixedPointLQR(robot, eq, **kwargs)  # type: ignore[arg-type]
    if rate is None or np.abs(lqr.result.poles).max() <= FAST_POLE_FRACTION * rate:
        return lqr
    return FixedPointLQR(robot, eq, rate=rate, **kwargs)  # type: ignore[arg-type]
