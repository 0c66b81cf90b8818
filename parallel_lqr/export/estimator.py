"""The linear tangent-space Kalman filter a C export holds, and its Python reference.

The package's filters (:mod:`parallel_lqr.kalman`) predict with the constrained
dynamics g (RK4) and keep their estimate on the manifold by projection.  Hardware
code without a dynamics model can run their linear counterpart: the Kalman filter of
the tangent-space error dynamics around the reference,

    z = [e; f],  e = U_k^T (x ⊖ x_ref,k)  (d_X),  f the end-effector force (r)
    predict:  z <- Phi_j z + Gamma_j (u_applied - u_ref,j)     (j: the previous knot)
    correct:  z <- z + L_k (y - y_ref,k - C_k z)               (k: the knot of t)
    estimate: x_hat = x_ref,k ⊕ U_k e

with the gains L_k of the Python filter (the steady-state DARE gain at a fixed point,
the forward dual Riccati schedule of :class:`~parallel_lqr.kalman.TrajectoryKalman`
along a reference), Phi_j and Gamma_j the zero-order-hold discretisation of
[[A~, U^T G_f F], [0, 0]] and [B~; 0] over one sensor period, C_k = [H U_k, 0] and
y_ref,k = h(x_ref,k).  :class:`ExportedEstimator` holds these tables;
:class:`LinearKalman` runs them in Python (the reference the C code is tested
against) behind the simulator's :class:`~parallel_lqr.simulation.Estimator` protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError, ExportError
from parallel_lqr.export.law import VECTOR, JointSegment, joint_segments
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.linalg import index_order
from parallel_lqr.sensors import Sensors

OK, BEFORE_START, AFTER_END, NOT_FINITE = 0, 1, 2, 3
"""Return codes of ``plqr_estimator_update`` and ``plqr_estimator_reset``."""


@dataclass(frozen=True)
class ExportedEstimator:
    """The tables of a linear tangent-space Kalman filter, one entry per knot.

    A fixed-point filter has one knot.  Index k is the knot of the sample time,
    j = k - 1 the knot that starts the period the prediction covers.

    Attributes
    ----------
    kind:
        ``"fixed_point"`` or ``"trajectory"``.
    robot_name, segments, nq, nv, nu:
        The robot, its joints in the package's order and the sizes.
    sensor_labels, sensor_noise:
        One label (``angle:q1``) and one standard deviation [rad, rad/s, m] per
        entry of y.
    rate:
        Sensor rate [Hz]: the filter runs once per sample.
    n_error, n_force:
        d_X, the tangent error's length, and r, the estimated force's.
    force_directions:
        World directions (3 x r) of the estimated end-effector force [N along each].
    times:
        Knot times (N,) [s] (spaced at the sensor period).
    states, actions, readings:
        x_ref (N, nx), u_ref (N, nu) and y_ref = h(x_ref) (N, m).
    bases:
        U_k (N, 2 nv, d_X).
    phi, gamma:
        Phi_k (N, n, n) and Gamma_k (N, n, nu), n = d_X + r: one sensor period from
        knot k (the last one holds its own knot's dynamics).
    c, gains:
        C_k (N, m, n) and L_k (N, n, m).
    info:
        Free text lines for the header.
    """

    kind: str
    robot_name: str
    segments: tuple[JointSegment, ...]
    nq: int
    nv: int
    nu: int
    sensor_labels: tuple[str, ...]
    sensor_noise: np.ndarray
    rate: float
    n_error: int
    n_force: int
    force_directions: np.ndarray
    times: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    readings: np.ndarray
    bases: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    c: np.ndarray
    gains: np.ndarray
    info: tuple[str, ...] = field(default_factory=tuple)

    @property
    def nx(self) -> int:
        return self.nq + self.nv

    @property
    def ndx(self) -> int:
        return 2 * self.nv

    @property
    def ny(self) -> int:
        """Length of a reading y."""
        return len(self.sensor_labels)

    @property
    def n_filter(self) -> int:
        """Length of the filter's state z = [e; f]."""
        return self.n_error + self.n_force

    @property
    def n_state(self) -> int:
        """Doubles of caller memory the C filter works in: x_hat, then z."""
        return self.nx + self.n_filter

    @property
    def n_knots(self) -> int:
        return int(self.times.size)


def zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Gamma) of z_dot = A z + B u with u held over ``dt`` [s]: one matrix
    exponential of [[A, B], [0, 0]] dt; batched over leading axes."""
    n, m = a.shape[-1], b.shape[-1]
    block = np.zeros((*a.shape[:-2], n + m, n + m))
    block[..., :n, :n] = a
    block[..., :n, n:] = b
    e = scipy.linalg.expm(block * dt)
    return e[..., :n, :n], e[..., :n, n:]


def _augment_b(b: np.ndarray, n_force: int) -> np.ndarray:
    """[B~; 0]: the action does not move the force's random walk."""
    pad = np.zeros((*b.shape[:-2], n_force, b.shape[-1]))
    return np.concatenate([b, pad], axis=-2)


def exported_estimator(
    estimator: SteadyStateKalman | TrajectoryKalman,
    *,
    lqr: Any = None,
    info: tuple[str, ...] = (),
) -> ExportedEstimator:
    """The linear counterpart of a Python Kalman filter, as tables.

    Parameters
    ----------
    estimator:
        A :class:`~parallel_lqr.kalman.SteadyStateKalman` (fixed point) or a
        :class:`~parallel_lqr.kalman.TrajectoryKalman` (along its reference).
    lqr:
        The :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` the trajectory filter reused, if
        any: its B~ along the reference is taken instead of being computed again.
    info:
        Extra lines for the header.

    Raises
    ------
    ExportError
        For another estimator, or a joint type without C code (as for the law).
    """
    if not isinstance(estimator, (SteadyStateKalman, TrajectoryKalman)):
        raise ExportError(
            f"cannot export a {type(estimator).__name__}: expected a SteadyStateKalman or a "
            "TrajectoryKalman (the naive estimator has no linear form)"
        )
    robot = estimator.robot
    segments = joint_segments(robot.model)
    sensors = estimator.sensors
    dt = 1.0 / sensors.rate
    res = estimator.result
    if isinstance(estimator, SteadyStateKalman):
        if res.A is None or res.x0 is None:  # pragma: no cover - built by this package
            raise ExportError("the steady-state filter carries no design to export")
        d = res.U.shape[1]
        r = res.A.shape[0] - d
        b = dynamics_of(robot).derivatives(res.x0, res.u0).g_u
        b_aug = _augment_b(res.U.T @ b, r)
        _, gamma = zero_order_hold(res.A, b_aug, dt)
        kind = "fixed_point"
        times = np.zeros(1)
        states, actions = res.x0[None, :], res.u0[None, :]
        bases, phi, gamma = res.U[None], res.Phi[None], gamma[None]
        c, gains = res.C[None], res.L[None]
    else:
        ref = estimator.reference
        d = res.U.shape[2]
        r = res.A.shape[1] - d
        if lqr is not None and np.array_equal(lqr.result.U, res.U):
            b_t = lqr.result.B
        else:
            g_u = dynamics_of(robot).derivatives_along(ref.states, ref.actions).g_u
            b_t = np.array([u_k.T @ g_u_k for g_u_k, u_k in zip(g_u, res.U, strict=True)])
        a_all, b_all = res.A, _augment_b(b_t, r)
        # over each period the midpoint dynamics (as the filter's Riccati recursion);
        # the last knot holds its own
        a_mid = np.concatenate([0.5 * (a_all[:-1] + a_all[1:]), a_all[-1:]])
        b_mid = np.concatenate([0.5 * (b_all[:-1] + b_all[1:]), b_all[-1:]])
        phi, gamma = zero_order_hold(a_mid, b_mid, dt)
        kind = "trajectory"
        times, states, actions = ref.times, ref.states, ref.actions
        bases, c, gains = res.U, res.C, res.L
    readings = np.array([sensors.h(x) for x in states])
    return ExportedEstimator(
        kind=kind,
        robot_name=robot.name,
        segments=segments,
        nq=robot.nq,
        nv=robot.nv,
        nu=robot.nu,
        sensor_labels=tuple(sensors.labels),
        sensor_noise=np.array(sensors.noise, dtype=float),
        rate=float(sensors.rate),
        n_error=int(d),
        n_force=int(r),
        force_directions=np.array(res.directions, dtype=float).reshape(3, r),
        times=np.array(times, dtype=float),
        states=np.array(states, dtype=float),
        actions=np.array(actions, dtype=float),
        readings=readings,
        bases=np.ascontiguousarray(bases, dtype=float),
        phi=np.ascontiguousarray(phi, dtype=float),
        gamma=np.ascontiguousarray(gamma, dtype=float),
        c=np.ascontiguousarray(c, dtype=float),
        gains=np.ascontiguousarray(gains, dtype=float),
        info=tuple(info),
    )


def knot_index(tables: ExportedEstimator, t: float) -> tuple[int, int, int]:
    """(k, j, code): the knot of the sample time ``t`` [s], the knot that starts the
    period before it, and the return code (:data:`BEFORE_START` / :data:`AFTER_END`
    off the schedule; always :data:`OK` at a fixed point).  The C code's arithmetic:
    s = floor((t - t0) rate + 1/2), clamped."""
    n = tables.n_knots
    if n == 1:
        return 0, 0, OK
    s = math.floor((t - float(tables.times[0])) * tables.rate + 0.5)
    code = BEFORE_START if s < 0 else AFTER_END if s > n - 1 else OK
    return min(max(s, 0), n - 1), min(max(s - 1, 0), n - 1), code


class LinearKalman:
    """The exported linear filter run in Python: the reference the C code equals.

    Every product is summed in index order (:func:`~parallel_lqr.linalg.index_order`),
    as the C code sums it, so the two give the same bits.  Implements the
    simulator's :class:`~parallel_lqr.simulation.Estimator` protocol.  The filter
    runs once per sensor sample: :meth:`update` needs a reading at every call (the
    simulator's rate equal to the sensors').

    Parameters
    ----------
    tables:
        The filter (:func:`exported_estimator`).
    sensors:
        The sensors, to simulate readings (:meth:`measure`); not needed to filter.
    """

    name = "linear-kalman"

    def __init__(self, tables: ExportedEstimator, sensors: Sensors | None = None) -> None:
        self.tables = tables
        self.sensors = sensors
        self.z = np.zeros(tables.n_filter)
        self._x = np.zeros(tables.nx)
        self._started = False
        # [Phi Gamma] acting on [z; u - u_ref], C, L, U and U^T, each in index order
        self._predict = index_order(np.concatenate([tables.phi, tables.gamma], axis=-1))
        self._c = index_order(tables.c)
        self._gains = index_order(tables.gains)
        self._bases = index_order(tables.bases)
        self._bases_t = index_order(np.swapaxes(tables.bases, 1, 2))

    @property
    def estimate(self) -> np.ndarray:
        return self._x

    @property
    def force(self) -> np.ndarray:
        """The estimated world force at the end effector [N]."""
        return self.tables.force_directions @ self.z[self.tables.n_error :]

    def _output(self, k: int) -> np.ndarray:
        tab = self.tables
        dx = (self._bases[k] @ self.z[: tab.n_error])[: tab.ndx]
        self._x = _integrate(tab, tab.states[k], dx)
        return self._x

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        """z = [U_k^T (x0 ⊖ x_ref,k); 0]; the estimate x_ref,k ⊕ U_k e."""
        tab = self.tables
        k = knot_index(tab, t)[0]
        dx = _difference(tab, np.asarray(x0, dtype=float), tab.states[k])
        e = (self._bases_t[k] @ dx)[: tab.n_error]
        self.z = np.concatenate([e, np.zeros(tab.n_force)])
        self._started = True
        return self._output(k)

    def due(self, t: float) -> bool:
        n = t * self.tables.rate
        return abs(n - round(n)) < 1e-6

    def measure(self, x: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray | None:
        if self.sensors is None:
            raise ControllerError("give the filter its sensors to simulate readings")
        return self.sensors.read(x, rng) if self.due(t) else None

    def step(self, t: float, y: np.ndarray, u: np.ndarray | None) -> tuple[int, np.ndarray]:
        """One filter step at the sample time ``t`` [s]; (code, x_hat)."""
        tab = self.tables
        y = np.asarray(y, dtype=float)
        if not (math.isfinite(t) and np.isfinite(y).all()) or (
            u is not None and not np.isfinite(u).all()
        ):
            return NOT_FINITE, self._x
        k, j, code = knot_index(tab, t)
        n = tab.n_filter
        z = self.z
        if u is not None:
            du = np.asarray(u, dtype=float) - tab.actions[j]
            z = (self._predict[j] @ np.concatenate([z, du]))[:n]
        innovation = (y - tab.readings[k]) - (self._c[k] @ z)[: tab.ny]
        self.z = z + (self._gains[k] @ innovation)[:n]
        return code, self._output(k)

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        if not self._started:
            raise ControllerError("reset the filter with an initial estimate first")
        if y is None:
            raise ControllerError(
                f"the linear filter runs once per sensor sample ({self.tables.rate:g} Hz): "
                "run the loop at the sensors' rate"
            )
        code, x = self.step(t, y, u)
        if code == NOT_FINITE:
            raise FloatingPointError("a reading or the applied action is not finite")
        return x


def _difference(tab: ExportedEstimator, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """x ⊖ x_ref, joint by joint, in the C code's arithmetic (codegen.difference_code)."""
    if all(seg.kind == VECTOR for seg in tab.segments):
        return x - x_ref
    nq, nv = tab.nq, tab.nv
    dx = np.empty(2 * nv)
    for seg in tab.segments:
        q, v = seg.idx_q, seg.idx_v
        if seg.kind == VECTOR:
            dx[v] = x[q] - x_ref[q]
        else:
            dx[v : v + 3] = _quaternion_difference(x_ref[q : q + 4], x[q : q + 4])
    dx[nv:] = x[nq:] - x_ref[nq:]
    return dx


def _integrate(tab: ExportedEstimator, x_ref: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """x_ref ⊕ dx, joint by joint, in the C code's arithmetic (codegen.integrate_code)."""
    if all(seg.kind == VECTOR for seg in tab.segments):
        return x_ref + dx
    nq, nv = tab.nq, tab.nv
    x = np.empty(nq + nv)
    for seg in tab.segments:
        q, v = seg.idx_q, seg.idx_v
        if seg.kind == VECTOR:
            x[q] = x_ref[q] + dx[v]
        else:
            x[q : q + 4] = _quaternion_integrate(x_ref[q : q + 4], dx[v : v + 3])
    x[nq:] = x_ref[nq:] + dx[nv:]
    return x


def _quaternion_difference(a: np.ndarray, b: np.ndarray) -> list[float]:
    """log3(conj(a) b) of unit quaternions (x, y, z, w): the C code's operations, in order."""
    a0, a1, a2, a3 = (float(v) for v in a)
    b0, b1, b2, b3 = (float(v) for v in b)
    px = a3 * b0 - b3 * a0 - (a1 * b2 - a2 * b1)
    py = a3 * b1 - b3 * a1 - (a2 * b0 - a0 * b2)
    pz = a3 * b2 - b3 * a2 - (a0 * b1 - a1 * b0)
    pw = a3 * b3 + a0 * b0 + a1 * b1 + a2 * b2
    if pw < 0.0:
        px, py, pz, pw = -px, -py, -pz, -pw
    n = math.sqrt(px * px + py * py + pz * pz)
    s = 2.0 * math.atan2(n, pw) / n if n > 0.0 else 2.0 / pw
    return [s * px, s * py, s * pz]


def _quaternion_integrate(a: np.ndarray, d: np.ndarray) -> list[float]:
    """a exp3(d), renormalised to first order: the C code's operations, in order."""
    a0, a1, a2, a3 = (float(v) for v in a)
    d0, d1, d2 = (float(v) for v in d)
    n = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    s = math.sin(0.5 * n) / n if n > 0.0 else 0.5
    ex, ey, ez, ew = s * d0, s * d1, s * d2, math.cos(0.5 * n)
    o0 = a3 * ex + ew * a0 + (a1 * ez - a2 * ey)
    o1 = a3 * ey + ew * a1 + (a2 * ex - a0 * ez)
    o2 = a3 * ez + ew * a2 + (a0 * ey - a1 * ex)
    o3 = a3 * ew - (a0 * ex + a1 * ey + a2 * ez)
    k = 0.5 * (3.0 - (o0 * o0 + o1 * o1 + o2 * o2 + o3 * o3))
    return [o0 * k, o1 * k, o2 * k, o3 * k]


__all__ = [
    "AFTER_END",
    "BEFORE_START",
    "NOT_FINITE",
    "OK",
    "ExportedEstimator",
    "LinearKalman",
    "exported_estimator",
    "knot_index",
    "zero_order_hold",
]
