"""Tangent-space LQR along a reference trajectory (paper Section V).

A tangent basis U(t) continuous in time and its derivative (Eq. 33,
:func:`continuous_basis`), the linearisation A~ = U_dot^T U + U^T g_x U,
B~ = U^T g_u along the reference (Eq. 29), the differential Riccati equation
integrated backwards (Eq. 14, :func:`riccati_backward`), and the law
u = u0(t) - K~(t) U(t)^T (x (-) x0(t)) (Eq. 35, :class:`TrajectoryLQR`).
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
from parallel_lqr.errors import ControllerError, NotStabilizableError
from parallel_lqr.fixed_point import split_linearization, stabilizability_hint
from parallel_lqr.idle import find_idle_motions, split_tangent
from parallel_lqr.linalg import numerical_rank
from parallel_lqr.lqr import FAST_POLE_FRACTION, FixedPointLQR, zero_order_hold
from parallel_lqr.stabilizability import raise_not_stabilizable, stabilizability
from parallel_lqr.weights import Weight, check_weights, weights

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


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
        Weights, as for :class:`~parallel_lqr.lqr.FixedPointLQR`.
    S_final:
        Terminal Riccati condition (d x d, d the number of controlled tangent
        coordinates) in the final tangent basis.  Default: the fixed-point
        solution at the final state when that state is a stabilizable
        equilibrium, else Q~(tf).
    exclude_idle:
        Design on the modes left once the idle motions are set aside
        (default), when the rule of
        :func:`~parallel_lqr.fixed_point.split_linearization` leaves all of them
        out at the start of the reference; otherwise every mode is kept.
    rate:
        Rate [Hz] of the sampled controller that will run the law, or ``None``.
        When given and the continuous design's fastest closed-loop pole along
        the reference exceeds :data:`~parallel_lqr.lqr.FAST_POLE_FRACTION`
        times it (Cassie's light foot puts one at about 5000 rad/s, which a 1 kHz
        loop turns unstable), the gains are replaced by the discrete-time
        design with the action held over each knot interval
        (:func:`riccati_discrete`), exact for a zero-order-hold controller
        whose period is the knot spacing, as :func:`~parallel_lqr.lqr.sampled_fixed_point_lqr`
        does at a fixed point.  Slower designs are kept as they are, bit for bit.

    Attributes
    ----------
    rate:
        The ``rate`` given [Hz], or ``None``.
    discrete:
        Whether the gains are the discrete-time design.
    fastest_pole:
        Modulus [rad/s] of the continuous design's fastest closed-loop pole over
        the knots, on which the choice was made; ``None`` without a rate.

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
        rate: float | None = None,
    ) -> None:
        start = time.perf_counter()
        if rate is not None and not (np.isfinite(rate) and rate > 0):
            raise ControllerError(f"rate must be positive and finite, got {rate}")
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
                    raise_not_stabilizable(report, where, stabilizability_hint(robot, x_k, u_k))
        times = reference.times
        u_all, ud_all = continuous_basis(robot, reference, exclude_idle=exclude_idle)
        d = u_all.shape[2]
        t_basis = time.perf_counter()
        # every knot's derivative, in one call of the native core where it serves the robot
        lin = dynamics_of(robot).derivatives_along(reference.states, reference.actions)
        g_x, g_u = lin.g_x, lin.g_u
        if robot.nq != robot.nv:  # error dynamics of x (-) x0(t): the transport term of ball joints
            for k, x_k in enumerate(reference.states):
                g_x[k] += robot.state_transport(x_k)
        # Eq. (29) at every knot in batched products
        u_t = np.swapaxes(u_all, 1, 2)
        a_all = np.swapaxes(ud_all, 1, 2) @ u_all + u_t @ (g_x @ u_all)
        b_all = u_t @ g_u
        t_lin = time.perf_counter()
        q_all = u_t @ Q @ u_all
        final_given = S_final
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
        self.rate, self.discrete, self.fastest_pole = rate, False, None
        if rate is not None:
            fastest = float(np.abs(np.linalg.eigvals(a_all - b_all @ k_all)).max())
            self.fastest_pole = fastest  # what the choice was made on, for the C export's header
            if fastest > FAST_POLE_FRACTION * rate:
                if final_given is None:  # the discrete fixed point at the end, if held
                    step = float(times[-1] - times[-2])
                    S_final = self._default_final(
                        reference, u_all[-1], q_all[-1], R, Q, rate=1.0 / step
                    )
                started = time.perf_counter()
                s_all, k_all = riccati_discrete(times, a_all, b_all, q_all, R, S_final)
                t_riccati += time.perf_counter() - started  # the discrete sweep counts too
                self.discrete = True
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

    def _default_final(self, reference, basis, q_final, r, q_full, rate=None) -> np.ndarray:
        x_f, u_f = reference.states[-1], reference.actions[-1]
        robot = self.robot
        at_rest = np.linalg.norm(x_f[robot.nq :]) < 1e-9
        if at_rest and np.linalg.norm(dynamics_of(robot).g(x_f, u_f)) < 1e-7:
            try:
                fixed = FixedPointLQR(
                    robot, x_f, u_f, q_full, r, rate=rate, exclude_idle=self.exclude_idle
                )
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


def riccati_discrete(
    times: np.ndarray,
    a_all: np.ndarray,
    b_all: np.ndarray,
    q_all: np.ndarray,
    r: np.ndarray,
    s_final: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The discrete-time Riccati recursion along the knots, with the action held over each
    knot interval: S (N, d, d) and gains K (N, nu, d).

    Over interval k (length h_k) the coefficients are frozen at its midpoint and
    discretised exactly (:func:`~parallel_lqr.lqr.zero_order_hold`: Phi_k, Gamma_k);
    stage costs h_k Q~ and h_k R, so S matches the continuous solution as h -> 0;
    K_k = (h_k R + Gamma^T S_(k+1) Gamma)^-1 Gamma^T S_(k+1) Phi and
    S_k = h_k Q~ + Phi^T S_(k+1) (Phi - Gamma K_k), from S_final at the end.  The
    last knot keeps the gain of the last interval.
    """
    n_knots, d = a_all.shape[0], a_all.shape[1]
    nu = b_all.shape[2]
    s_all = np.empty((n_knots, d, d))
    k_all = np.zeros((n_knots, nu, d))
    s_all[-1] = s = 0.5 * (s_final + s_final.T)
    steps = np.diff(times)
    for k in range(n_knots - 2, -1, -1):
        a = 0.5 * (a_all[k] + a_all[k + 1])
        b = 0.5 * (b_all[k] + b_all[k + 1])
        h = float(steps[k])
        phi, gamma = zero_order_hold(a, b, h)
        gs = gamma.T @ s
        k_all[k] = np.linalg.solve(h * r + gs @ gamma, gs @ phi)
        s = h * 0.5 * (q_all[k] + q_all[k + 1]) + phi.T @ s @ (phi - gamma @ k_all[k])
        s_all[k] = s = 0.5 * (s + s.T)
    if n_knots > 1:
        k_all[-1] = k_all[-2]
    if not np.isfinite(s_all).all():
        raise ControllerError("the discrete Riccati solution is not finite")
    return s_all, k_all
