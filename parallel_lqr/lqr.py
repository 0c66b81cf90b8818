"""Tangent-space LQR: fixed-point (paper Section IV) and trajectory (Section V) stabilization.

With U an orthonormal basis of the tangent space of the state manifold
(F_x U = 0), the local coordinates y = U^T (x - x0) (Eq. 16) are minimal, and
the linearisation in them (Eqs. 20, 29)::

    A~ = U_dot^T U + U^T g_x U,     B~ = U^T g_u,     Q~ = U^T Q U

is a proper LQR problem.  The law is u = u0 - K~ U^T (x - x0) (Eqs. 25, 35);
both controllers store G = K~ U^T, so one evaluation costs one matrix-vector
product (and a linear blend of two knots along a trajectory).

Idle motions (:mod:`parallel_lqr.idle`: a rod spinning between two ball
joints, a body between two coaxial revolutes) are uncontrollable marginal
modes.  By default every controller here is designed on the remaining modes:
U is then the part U_c of the tangent basis orthogonal to the idle
displacements and velocities, the idle part U_i is kept in the result, and the
poles of the full mechanism under the reduced law are reported.  The plant
keeps its idle motions; the law does not act on them (U_c^T kills them to first
order).  ``exclude_idle=False`` designs on the whole tangent space as before.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
from scipy.linalg.lapack import dgesv as _gesv

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError, NotStabilizableError, RobotDescriptionError
from parallel_lqr.idle import IDLE_NEUTRAL, find_idle_motions, split_tangent
from parallel_lqr.joints import unit_label
from parallel_lqr.linalg import index_order, numerical_rank
from parallel_lqr.scale import robot_scale, scaled_weights
from parallel_lqr.tangent import tangent_basis

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory

Weight = float | Mapping[str, float]

PBH_TOL = 1e-7
"""Relative tolerance of the PBH rank test: a mode is uncontrollable when the
smallest singular value of [A - lambda I, B] is below PBH_TOL * ||[A, B]||."""

MARGINAL_TOL = 1e-9
"""Modes with real part above -MARGINAL_TOL count as unstable or marginal."""

IDLE_CONTROL_MARGIN = 2e-3
"""A stable, non-neutral idle mode (a hanging rod's pendulum) is controlled when
its relative PBH margin is at least this (a rod coupled to a crank by design:
6.9e-3), and left out when it is weakly controllable (Gepetto's talos_like and
wl16_like rods, 10 g on a 13 kg leg: 3.5e-4 to 6.5e-4)."""


# --------------------------------------------------------------------- weights
def weights(
    robot: ParallelRobot,
    k_q: Weight | None = None,
    k_v: Weight | None = None,
    k_u: Weight | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Q (2 nv x 2 nv) and R (nu x nu), Eqs. (36)-(37).

    Each weight is a number for every joint, or a mapping joint name -> weight
    (joints left out weigh 0 in Q, 1 in R).  Defaults: :func:`default_weights`.
    """
    defaults = default_weights(robot)
    k_q = defaults["k_q"] if k_q is None else k_q
    k_v = defaults["k_v"] if k_v is None else k_v
    k_u = defaults["k_u"] if k_u is None else k_u
    # weights live in the velocity space: a ball joint's weight applies to its 3 rates
    per_coordinate = np.array([robot.joint_names.index(j) for j in robot.velocity_joints], int)
    q_diag = np.concatenate(
        [
            _per_name(k_q, robot.joint_names, 0.0, "k_q")[per_coordinate],
            _per_name(k_v, robot.joint_names, 0.0, "k_v")[per_coordinate],
        ]
    )
    r_diag = _per_name(k_u, robot.actuated_names, 1.0, "k_u")
    return np.diag(q_diag), np.diag(r_diag)


def default_weights(robot: ParallelRobot) -> dict[str, float]:
    """The robot's default k_q, k_v, k_u: its YAML ``weights``, else the paper's
    weights rescaled to its size and weight (:func:`parallel_lqr.scale.scaled_weights`)."""
    out = scaled_weights(robot_scale(robot))
    out.update(robot.description.weights)
    return out


def _per_name(weight: Weight, names: tuple[str, ...], missing: float, what: str) -> np.ndarray:
    if isinstance(weight, Mapping):
        unknown = [k for k in weight if k not in names]
        if unknown:
            raise ControllerError(
                f"{what}: unknown joint(s) {', '.join(map(repr, unknown))}; "
                f"joints are: {', '.join(names)}"
            )
        return np.array([float(weight.get(n, missing)) for n in names])
    return np.full(len(names), float(weight))


def check_weights(q: np.ndarray, r: np.ndarray, nx: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Shapes and definiteness of Q (PSD) and R (PD), checked once with clear messages."""
    q = np.asarray(q, dtype=float)
    r = np.atleast_2d(np.asarray(r, dtype=float))
    for name, m, n in (("Q", q, nx), ("R", r, nu)):
        if m.shape != (n, n):
            raise ControllerError(f"{name} must be a {n}x{n} matrix, got shape {m.shape}")
        if not np.allclose(m, m.T, rtol=1e-10, atol=1e-12):
            raise ControllerError(f"{name} must be a symmetric matrix")
    if np.linalg.eigvalsh(q).min() < -1e-10 * max(1.0, np.abs(q).max()):
        raise ControllerError("Q must be positive semi-definite")
    if np.linalg.eigvalsh(r).min() <= 0:
        raise ControllerError("R must be positive definite")
    return q, r


# ------------------------------------------------------------ stabilizability
@dataclass(frozen=True)
class Stabilizability:
    """PBH test of (A, B) on the unstable and marginal modes.

    Attributes
    ----------
    stabilizable:
        True when every mode with Re >= -MARGINAL_TOL is controllable.
    margin:
        Smallest relative PBH singular value over those modes (0: uncontrollable).
    modes:
        Eigenvalues of those modes.
    uncontrollable:
        The subset that fails the test.
    """

    stabilizable: bool
    margin: float
    modes: np.ndarray
    uncontrollable: np.ndarray


def stabilizability(a: np.ndarray, b: np.ndarray, *, tol: float = PBH_TOL) -> Stabilizability:
    """PBH rank test: rank [A - lambda I, B] = n for every unstable or marginal lambda.

    B is first scaled to the norm of A (a change of the units of u, which does
    not change controllability), so that the relative tolerance means the same
    for a 1e6 kg model, whose B is tiny, as for a 1 kg one.
    """
    n = a.shape[0]
    norm_a, norm_b = float(np.linalg.norm(a, 2)), float(np.linalg.norm(b, 2))
    if norm_a > 0 and norm_b > 0:
        b = b * (norm_a / norm_b)
    scale = max(1.0, float(np.linalg.norm(np.hstack([a, b]), 2)))
    eig = np.linalg.eigvals(a)
    modes = eig[eig.real >= -MARGINAL_TOL]
    margins = []
    for lam in modes:
        pbh = np.hstack([a - lam * np.eye(n), b])
        margins.append(np.linalg.svd(pbh, compute_uv=False)[-1] / scale)
    margins_arr = np.array(margins)
    bad = modes[margins_arr < tol] if modes.size else modes
    margin = float(margins_arr.min()) if modes.size else float("inf")
    return Stabilizability(bad.size == 0, margin, modes, bad)


# ------------------------------------------------------------------ records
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
        :func:`split_linearization`).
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


def tangent_linearization(
    robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray, basis: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A~, B~, U) at a fixed point: U^T g_x U and U^T g_u (Eq. 20)."""
    lin = dynamics_of(robot).derivatives(x0, u0)
    u_basis = tangent_basis(robot.state_constraint_jacobian(x0)) if basis is None else basis
    return (*lin.in_basis(u_basis), u_basis)


@dataclass(frozen=True)
class SplitLinearization:
    """The tangent linearisation at a fixed point, split into controlled and idle modes.

    Attributes
    ----------
    A, B, U:
        Controlled part: U_c^T g_x U_c, U_c^T g_u and U_c (2 nv x d_c).
    A_full, B_full, U_full:
        The whole tangent space, in the basis [U_c, U_i].
    n_controlled:
        d_c, the number of controlled tangent coordinates.
    n_coupled:
        How many of them are idle coordinates kept because their mode is not
        neutral (:data:`IDLE_NEUTRAL`).
    """

    A: np.ndarray
    B: np.ndarray
    U: np.ndarray
    A_full: np.ndarray
    B_full: np.ndarray
    U_full: np.ndarray
    n_controlled: int
    n_coupled: int = 0

    @property
    def U_idle(self) -> np.ndarray:
        return self.U_full[:, self.n_controlled :]


def split_linearization(
    robot: ParallelRobot,
    x0: np.ndarray,
    u0: np.ndarray,
    *,
    exclude_idle: bool = True,
    keep: str = "unstable",
) -> SplitLinearization:
    """(A~, B~, U) on the modes left once the idle motions are set aside (Eq. 20).

    ``keep`` says which idle modes stay in the controlled set: ``"unstable"``
    (real part >= :data:`IDLE_NEUTRAL`: an inverted rod; and stable modes with
    magnitude >= IDLE_NEUTRAL that are well controllable, PBH margin >=
    :data:`IDLE_CONTROL_MARGIN`) or ``"coupled"`` (every mode of magnitude >=
    IDLE_NEUTRAL: a weakly controllable hanging rod's pendulum too).
    """
    if keep not in ("unstable", "coupled"):
        raise ControllerError(f"keep must be 'unstable' or 'coupled', got {keep!r}")
    lin = dynamics_of(robot).derivatives(x0, u0)
    full = tangent_basis(robot.state_constraint_jacobian(x0))
    if exclude_idle:
        u_c, u_i = split_tangent(robot, x0, full)
        full = np.hstack([u_c, u_i])
    else:
        u_c = full
    a_full, b_full = lin.in_basis(full)
    d = u_c.shape[1]
    coupled = 0
    if d < full.shape[1]:
        # idle modes that must be controlled go back to the controlled set:
        # the invariant subspace of the idle block for those eigenvalues
        idle_eigs = np.linalg.eigvals(a_full[d:, d:])
        controllable = _pbh_margins(a_full, b_full, idle_eigs) >= IDLE_CONTROL_MARGIN

        def chosen(re: float, im: float) -> bool:
            size = float(np.hypot(re, im))
            if keep == "coupled" or re >= IDLE_NEUTRAL:
                return size >= IDLE_NEUTRAL
            near = int(np.argmin(np.abs(idle_eigs - complex(re, im))))
            return size >= IDLE_NEUTRAL and bool(controllable[near])

        _, vec, coupled = scipy.linalg.schur(a_full[d:, d:], output="real", sort=chosen)
        rot = scipy.linalg.block_diag(np.eye(d), vec)
        full = full @ rot
        a_full, b_full = rot.T @ a_full @ rot, rot.T @ b_full
        d += coupled
        u_c = full[:, :d]
    return SplitLinearization(
        a_full[:d, :d], b_full[:d], u_c, a_full, b_full, full, d, int(coupled)
    )


def _pbh_margins(a: np.ndarray, b: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """Relative PBH margin of each of ``modes`` (B scaled to A, as in :func:`stabilizability`)."""
    norm_a, norm_b = float(np.linalg.norm(a, 2)), float(np.linalg.norm(b, 2))
    if norm_a > 0 and norm_b > 0:
        b = b * (norm_a / norm_b)
    scale = max(1.0, float(np.linalg.norm(np.hstack([a, b]), 2)))
    eye = np.eye(a.shape[0])
    return np.array(
        [
            np.linalg.svd(np.hstack([a - lam * eye, b]), compute_uv=False)[-1] / scale
            for lam in modes
        ]
    )


def _raise_not_stabilizable(report: Stabilizability, where: str, hint: str = "") -> None:
    modes = ", ".join(f"{m.real:+.4g}{m.imag:+.4g}j" for m in report.uncontrollable)
    raise NotStabilizableError(
        f"{where}: the linearisation is not stabilizable: mode(s) {modes} unstable or "
        f"marginal and the actuators cannot reach them (PBH, tolerance {PBH_TOL:g}){hint}",
        modes=report.uncontrollable,
    )


def _stabilizability_hint(robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray) -> str:
    """What would make the failing mode controllable, tested rather than guessed.

    Along the holding family u = u_min + N s the linearisation is affine in s
    (g is affine in u), so a mode that some preload makes controllable is
    controllable for almost every s; a few members (0, fractions of the effort
    scale along each direction, two generic combinations) are tested with the
    PBH test before any preload is suggested.
    """
    dyn = dynamics_of(robot)
    eq = dyn.equilibrium(x0[: robot.nq], check=False)
    names = robot.passive_names
    passive = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    elsewhere = "hold another pose or actuate another joint" + (f" ({passive})" if passive else "")
    if eq.unique:
        return ". The holding action is unique, so no preload helps: " + elsewhere
    unit = unit_label(robot.actuator_units)
    current = np.round(eq.family.T @ (u0 - eq.u_min), 3).tolist()
    try:
        scale = float(robot.effort_limits().max())
    except RobotDescriptionError:
        scale = max(1.0, 10.0 * float(np.abs(eq.u_min).max()))
    k = eq.family_dim
    members = [np.zeros(k)]
    for c in (0.05, 0.25, 0.5, 1.0):
        for i in range(k):
            for sign in (1.0, -1.0):
                s = np.zeros(k)
                s[i] = sign * c * scale
                members.append(s)
    rng = np.random.default_rng(0)
    members += [0.5 * scale * rng.standard_normal(k) for _ in range(2)]
    found = []
    for s in members:
        a, b, _ = tangent_linearization(robot, x0, eq.u_min + eq.family @ s)
        report = stabilizability(a, b)
        if report.stabilizable:
            found.append((report.margin, s))
    if not found:
        return (
            f". No preload helps ({len(members)} tried on the {k}-parameter holding family, up "
            f"to {scale:.3g} {unit}): " + elsewhere
        )
    margin, s_best = max(found, key=lambda item: item[0])
    return (
        f". Preload {current} {unit} leaves it so, {np.round(s_best, 3).tolist()} {unit} does "
        f"not (PBH {margin:.2g}): holding_equilibrium(robot, pose, preload=...) or the pose's "
        "preload"
    )


def check_fixed_point(robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray, where: str) -> None:
    """Refuse a fixed point that is not one: x0 must be at rest and u0 must hold it.

    Raises
    ------
    EquilibriumError
        When no action at all holds the robot at x0.
    ControllerError
        When x0 moves, or when u0 is not one of the actions that hold it.
    """
    dyn = dynamics_of(robot)
    v = x0[robot.nq :]
    if np.abs(v).max(initial=0.0) > 1e-9:
        raise ControllerError(
            f"{where}: x0 is not at rest (|v| = {np.linalg.norm(v):.3g}); a fixed point has v = 0"
        )
    residual = float(np.linalg.norm(dyn.g(x0, u0)))
    tolerance = dyn.holding_tolerance(x0)
    if residual <= tolerance:
        return
    best = dyn.equilibrium(x0[: robot.nq], check=False)
    if not best.holds:
        raise dyn.equilibrium_error(best)
    raise ControllerError(
        f"{where}: u0 does not hold x0 (acceleration residual {residual:.3g}, tolerance "
        f"{tolerance:.2g}); the actions that do are parallel_lqr.holding_equilibrium(robot, q)"
    )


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
        _raise_not_stabilizable(report, "full-state LQR")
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
        PD); default :func:`weights` with ``k_q, k_v, k_u``.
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
            _raise_not_stabilizable(
                report, f"fixed-point LQR of {robot.name}", _stabilizability_hint(robot, x0, u0)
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


@dataclass(frozen=True)
class TrajectoryLQRResult:
    """The gain schedule of a :class:`TrajectoryLQR`, at the reference knots.

    Attributes
    ----------
    times:
        Knot times (N,) [s].
    K:
        Tangent-space gains K~(t_k) (N, nu, d_X).
    G:
        Full-state gains K~ U^T (N, nu, 2 nv).
    S:
        Riccati solution S(t_k) (N, d_X, d_X).
    U, U_dot:
        Continuous tangent basis and its derivative (N, 2 nv, d_X).
    A, B:
        Tangent-space linearisation along the reference (N, d_X, d_X), (N, d_X, nu).
    S_final:
        Terminal condition used.
    min_eig_S:
        Smallest eigenvalue of S over the knots (PSD check).
    timings:
        Wall time [s] of the synthesis: ``total``, and its disjoint parts
        ``basis`` (:func:`continuous_basis`), ``linearisation`` (g_x, g_u at
        the knots and A~, B~) and ``riccati`` (:func:`riccati_backward`);
        what the benchmarks report as the share of each part.
    final_holds:
        Whether the reference's last action holds its last state at rest
        (:data:`~parallel_lqr.dynamics.EQUILIBRIUM_TOL`); ``None`` when the
        reference does not end at rest.  Past the end the law keeps the last
        knot, so False means the robot will not stay where the reference ends.
    """

    times: np.ndarray
    K: np.ndarray
    G: np.ndarray
    S: np.ndarray
    U: np.ndarray
    U_dot: np.ndarray
    A: np.ndarray
    B: np.ndarray
    S_final: np.ndarray
    min_eig_S: float
    timings: Mapping[str, float] = field(default_factory=dict)
    final_holds: bool | None = None


def continuous_basis(
    robot: ParallelRobot, reference: Trajectory, *, exclude_idle: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Tangent bases U(t_k) continuous in time, and U_dot(t_k) from Eq. (33).

    At each knot the null space of F_x (from its SVD) is rotated onto the
    previous basis (orthogonal Procrustes: the polar factor of N_k^T U_{k-1}),
    so U^T U = I and F_x U = 0 hold to machine precision and U has no jumps.
    U_dot = -F_x^+ F_x_dot U, with F_x^+ from the same SVD and F_x_dot by
    central differences of F_x between neighbouring knots (one-sided at the
    ends), which the dense knots of a planned reference make accurate.

    When the robot has idle motions and ``exclude_idle`` is set, U(t_k) is the
    controlled part U_c of each knot's basis (:func:`~parallel_lqr.idle.split_tangent`),
    aligned the same way; its derivative then also turns inside the tangent
    space (the idle directions move), so U_dot is the central difference of the
    aligned bases.
    """
    times = reference.times
    n_knots = times.size
    nx, d_full = robot.ndx, robot.state_dim
    from_idle = exclude_idle and robot_idle_dim(robot) > 0
    d = d_full - 2 * robot_idle_dim(robot) if from_idle else d_full
    f_all = np.array([robot.state_constraint_jacobian(x) for x in reference.states])
    f_dot = np.gradient(f_all, times, axis=0)
    # every knot's SVD in one batched call; the rank must be the same at all of them
    left, sv, vt = np.linalg.svd(f_all)
    ranks = numerical_rank(sv)  # one per knot
    bad = np.flatnonzero(nx - ranks != d_full)
    if bad.size:
        k = int(bad[0])
        raise ControllerError(
            f"F_x loses rank at t = {times[k]:.4g} s (tangent space of dimension "
            f"{nx - int(ranks[k])}, expected {d_full}): the reference leaves the regular part of "
            "the manifold"
        )
    rank = nx - d_full
    null = np.swapaxes(vt[:, rank:], 1, 2)  # N_k (nx x d)
    if from_idle:  # the controlled part of each knot's tangent space
        null = np.array(
            [split_tangent(robot, x, n)[0] for x, n in zip(reference.states, null, strict=True)]
        )
    # Procrustes: U_k = N_k W_k with W_k the polar factor of N_k^T U_{k-1} = (N_k^T N_{k-1})
    # W_{k-1}; the polar factor of C W (W orthogonal) is polar(C) W, so W_k = P_k W_{k-1}
    # with P_k = polar(N_k^T N_{k-1}), all P_k from one batched SVD
    w_left, _, w_right = np.linalg.svd(np.swapaxes(null[1:], 1, 2) @ null[:-1])
    polar = w_left @ w_right
    rotations = np.empty((n_knots, d, d))
    rotations[0] = w = np.eye(d)
    for k in range(1, n_knots):
        rotations[k] = w = polar[k - 1] @ w
    u_all = null @ rotations
    # U_dot = -F_x^+ F_x_dot U, F_x^+ from the same SVD
    pinv = (np.swapaxes(vt[:, :rank], 1, 2) / sv[:, None, :rank]) @ np.swapaxes(
        left[:, :, :rank], 1, 2
    )
    ud_all = -(pinv @ (f_dot @ u_all))
    if from_idle:
        # U_c also turns inside the tangent space (the idle directions move)
        ud_all = np.gradient(u_all, times, axis=0)
    return u_all, ud_all


def robot_idle_dim(robot: ParallelRobot) -> int:
    """Number of idle motions of the robot (:func:`~parallel_lqr.idle.find_idle_motions`)."""
    return find_idle_motions(robot).dim


class TrajectoryLQR:
    """Tangent-space LQR along a reference trajectory, Eq. (35).

    Parameters
    ----------
    robot:
        The robot.
    reference:
        x0(t), u0(t) satisfying the dynamics and the loop closures.
    Q, R, k_q, k_v, k_u:
        Weights, as for :class:`FixedPointLQR`.
    S_final:
        Terminal Riccati condition (d x d, d the number of controlled tangent
        coordinates) in the final tangent basis.  Default: the fixed-point
        solution at the final state when that state is a stabilizable
        equilibrium, else Q~(tf).
    exclude_idle:
        Design on the modes left once the idle motions are set aside
        (default), when the rule of :func:`split_linearization` leaves all of
        them out at the start of the reference; otherwise every mode is kept.

    Notes
    -----
    The differential Riccati equation (14) is integrated backwards exactly
    over each knot interval (coefficients frozen at its midpoint; see
    :func:`riccati_backward`), which is stable however stiff; S is checked to
    stay symmetric positive semi-definite.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        reference: Trajectory,
        Q: np.ndarray | None = None,
        R: np.ndarray | None = None,
        *,
        k_q: Weight | None = None,
        k_v: Weight | None = None,
        k_u: Weight | None = None,
        S_final: np.ndarray | None = None,
        exclude_idle: bool = True,
    ) -> None:
        start = time.perf_counter()
        if reference.nx != robot.nx or reference.nu != robot.nu:
            raise ControllerError(
                f"reference has {reference.nx} states and {reference.nu} actions, "
                f"{robot.name} needs {robot.nx} and {robot.nu}"
            )
        q_default, r_default = weights(robot, k_q, k_v, k_u)
        Q, R = check_weights(
            q_default if Q is None else Q, r_default if R is None else R, robot.ndx, robot.nu
        )
        self.robot, self.reference = robot, reference
        if exclude_idle and robot_idle_dim(robot) > 0:
            # one choice for the whole reference, taken at its start with the
            # rule of split_linearization: the idle motions are left out when
            # none would be controlled there; otherwise every mode is controlled
            first = split_linearization(robot, reference.states[0], reference.actions[0])
            exclude_idle = first.n_coupled == 0
        self.exclude_idle = exclude_idle
        for k in (0, -1):  # a held equilibrium at either end must be stabilizable
            x_k, u_k = reference.states[k], reference.actions[k]
            if np.linalg.norm(x_k[robot.nq :]) < 1e-9 and np.linalg.norm(
                dynamics_of(robot).g(x_k, u_k)
            ) <= dynamics_of(robot).holding_tolerance(x_k):
                split = split_linearization(robot, x_k, u_k, exclude_idle=exclude_idle)
                report = stabilizability(split.A, split.B)
                if not report.stabilizable:
                    where = f"trajectory LQR of {robot.name} (t = {reference.times[k]:g} s)"
                    _raise_not_stabilizable(report, where, _stabilizability_hint(robot, x_k, u_k))
        times = reference.times
        u_all, ud_all = continuous_basis(robot, reference, exclude_idle=exclude_idle)
        n_knots, d = times.size, u_all.shape[2]
        t_basis = time.perf_counter()
        ndx = robot.ndx
        g_x = np.empty((n_knots, ndx, ndx))
        g_u = np.empty((n_knots, ndx, robot.nu))
        derivatives = dynamics_of(robot).derivatives
        vector = robot.nq == robot.nv
        for k, (x_k, u_k) in enumerate(zip(reference.states, reference.actions, strict=True)):
            lin = derivatives(x_k, u_k)
            g_x[k], g_u[k] = lin.g_x, lin.g_u
            if not vector:  # error dynamics of x (-) x0(t): the transport term of ball joints
                g_x[k] += robot.state_transport(x_k)
        # Eq. (29) at every knot in batched products
        u_t = np.swapaxes(u_all, 1, 2)
        a_all = np.swapaxes(ud_all, 1, 2) @ u_all + u_t @ (g_x @ u_all)
        b_all = u_t @ g_u
        t_lin = time.perf_counter()
        q_all = u_t @ Q @ u_all
        if S_final is None:
            S_final = self._default_final(reference, u_all[-1], q_all[-1], R, Q)
        S_final = np.asarray(S_final, dtype=float)
        if S_final.shape != (d, d):
            raise ControllerError(f"S_final must be a {d}x{d} matrix, got shape {S_final.shape}")
        t_riccati = time.perf_counter()
        s_all = riccati_backward(times, a_all, b_all, q_all, R, S_final)
        t_riccati = time.perf_counter() - t_riccati
        min_eig = float(np.linalg.eigvalsh(s_all).min())
        if min_eig < -1e-8 * max(1.0, float(np.abs(s_all).max())):
            raise ControllerError(
                "the Riccati solution lost positive semi-definiteness "
                f"(smallest eigenvalue {min_eig:.3g})"
            )
        r_inv = np.linalg.inv(R)
        k_all = r_inv @ np.swapaxes(b_all, 1, 2) @ s_all
        g_all = k_all @ u_t
        timings = {
            "basis": t_basis - start,
            "linearisation": t_lin - t_basis,
            "riccati": t_riccati,
            "total": time.perf_counter() - start,
        }
        x_f, u_f = reference.states[-1], reference.actions[-1]
        final_holds = None
        if np.linalg.norm(x_f[robot.nq :]) < 1e-9:
            dyn = dynamics_of(robot)
            final_holds = bool(np.linalg.norm(dyn.g(x_f, u_f)) <= dyn.holding_tolerance(x_f))
        self.result = TrajectoryLQRResult(
            times, k_all, g_all, s_all, u_all, ud_all, a_all, b_all, S_final, min_eig, timings,
            final_holds,
        )  # fmt: skip
        self._init_law(reference, g_all)

    def _init_law(self, reference: Trajectory, g_all: np.ndarray) -> None:
        """Knot data of the law in one row per knot, and the buffers of one evaluation.

        Row k holds (x0, u0, G) at knot k, so that one blend of two rows
        interpolates all three (the same arithmetic as three separate blends).
        G sits in every other column of a zero-padded block, so that the blended
        gain is a strided view that numpy multiplies in index order, as the
        exported C law does (:func:`~parallel_lqr.linalg.index_order`).
        """
        robot = self.robot
        nx, ndx, nu, n_knots = robot.nx, robot.ndx, robot.nu, reference.times.size
        self._vector = robot.nq == robot.nv
        n_rows = max(2, nu)  # a one-row product would be a BLAS dot
        padded = np.zeros((n_knots, n_rows, 2 * ndx))
        padded[:, :nu, ::2] = g_all
        rows = np.hstack(
            [reference.states, reference.actions, padded.reshape(n_knots, 2 * n_rows * ndx)]
        )
        self._rows, self._drows = rows, np.diff(rows, axis=0)
        self._blend = np.empty(rows.shape[1])
        self._x0 = self._blend[:nx]
        self._u0 = self._blend[nx : nx + nu]
        self._gain = self._blend[nx + nu :].reshape(n_rows, 2 * ndx)[:, ::2]
        self._dx_buf = np.empty(ndx)
        self._gdx_buf = np.empty(n_rows)
        self._gdx = self._gdx_buf[:nu]
        times = reference.times
        self._times = times.tolist()  # Python floats: the same IEEE arithmetic, faster
        steps = np.diff(times)
        self._uniform = bool(np.allclose(steps, steps[0], rtol=1e-9, atol=1e-12))
        self._t0, self._tf = self._times[0], self._times[-1]
        self._step = self._times[1] - self._times[0]
        self._last = n_knots - 2

    def _default_final(self, reference, basis, q_final, r, q_full) -> np.ndarray:
        x_f, u_f = reference.states[-1], reference.actions[-1]
        robot = self.robot
        at_rest = np.linalg.norm(x_f[robot.nq :]) < 1e-9
        if at_rest and np.linalg.norm(dynamics_of(robot).g(x_f, u_f)) < 1e-7:
            try:
                fixed = FixedPointLQR(robot, x_f, u_f, q_full, r, exclude_idle=self.exclude_idle)
            except NotStabilizableError:
                return q_final
            # express the fixed-point solution in this reference's final basis
            rot = fixed.result.U.T @ basis
            return rot.T @ fixed.result.S @ rot
        return q_final

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        """u = u0(t) - K~(t) U(t)^T (x (-) x0(t)), gains and reference linear between knots.

        The knot search is that of :meth:`Trajectory.locate`; the blend and the
        product run in buffers of the controller, so the only array created is
        the returned action (one controller per thread).  The reference state
        is interpolated on the manifold (Pinocchio's ``interpolate``) when the
        configuration is not a vector space.
        """
        if t <= self._t0:
            k, w = 0, 0.0
        elif t >= self._tf:
            k, w = self._last, 1.0
        elif self._uniform:
            times = self._times
            k = min(int((t - self._t0) / self._step), self._last)
            w = (t - times[k]) / (times[k + 1] - times[k])
        else:
            k, w = self.reference.locate(t)
        blend = self._blend
        np.multiply(self._drows[k], w, out=blend)
        np.add(self._rows[k], blend, out=blend)
        if not self._vector:
            robot, states = self.robot, self.reference.states
            x0 = robot.state_interpolate(states[k], states[k + 1], w)
            np.matmul(self._gain, robot.state_difference(x0, x), out=self._gdx_buf)
            return self._u0 - self._gdx
        np.subtract(x, self._x0, out=self._dx_buf)
        np.matmul(self._gain, self._dx_buf, out=self._gdx_buf)
        return self._u0 - self._gdx


def riccati_backward(
    times: np.ndarray,
    a_all: np.ndarray,
    b_all: np.ndarray,
    q_all: np.ndarray,
    r: np.ndarray,
    s_final: np.ndarray,
) -> np.ndarray:
    """Integrate -S_dot = S A + A^T S - S B R^-1 B^T S + Q from tf back to t0 (Eq. 14).

    Over each knot interval the coefficients are frozen at the interval's
    midpoint and the equation is solved exactly through its Hamiltonian
    ``H = [[A, -B R^-1 B^T], [-Q, -A^T]]``: ``[X; Y](t_k) = expm(-H dt) [I; S_k+1]``,
    ``S_k = Y X^-1`` (Davison-Maki on one interval).  This is second-order accurate
    in the knot spacing and, being exact for each frozen interval, stable for
    any stiffness (fast modes do not force small steps, unlike an explicit
    integrator); S is re-symmetrised after every interval.
    """
    d = a_all.shape[1]
    r_inv = np.linalg.inv(r)
    n_knots = times.size
    s_all = np.empty((n_knots, d, d))
    s_all[-1] = s = 0.5 * (s_final + s_final.T)
    if n_knots < 2:
        return s_all
    # every interval's Hamiltonian (midpoint coefficients) and its exponential, batched
    a = 0.5 * (a_all[:-1] + a_all[1:])
    b = 0.5 * (b_all[:-1] + b_all[1:])
    ham = np.empty((n_knots - 1, 2 * d, 2 * d))
    ham[:, :d, :d] = a
    ham[:, :d, d:] = -(b @ r_inv @ np.swapaxes(b, 1, 2))
    ham[:, d:, :d] = -0.5 * (q_all[:-1] + q_all[1:])
    ham[:, d:, d:] = -np.swapaxes(a, 1, 2)
    phi = scipy.linalg.expm(-np.diff(times)[:, None, None] * ham)
    # [X; Y] = Phi [I; S] in one product per interval: (Phi_11 | Phi_21) + (Phi_12 | Phi_22) S
    left, right = phi[:, :, :d], phi[:, :, d:]
    for k in range(n_knots - 2, -1, -1):
        xy = left[k] + right[k] @ s
        # S = Y X^-1, i.e. X^T S^T = Y^T, by LAPACK's gesv without numpy's gufunc overhead
        _, _, s_t, info = _gesv(xy[:d].T, xy[d:].T)
        if info != 0:  # singular or not finite: numpy's solve, which says so as before
            s_t = np.linalg.solve(xy[:d].T, xy[d:].T)
        s_all[k] = s = 0.5 * (s_t + s_t.T)
    finite = np.isfinite(s_all).all(axis=(1, 2))
    if not finite.all():
        k = int(np.flatnonzero(~finite)[-1])  # the first one met going backwards
        raise ControllerError(f"the Riccati solution is not finite at t = {times[k]:.4g} s")
    return s_all
