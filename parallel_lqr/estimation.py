"""Output feedback: sensors, observability and Kalman filters on the state manifold.

The LQRs of :mod:`parallel_lqr.lqr` and :mod:`parallel_lqr.trajectory_lqr` feed back
the full state x = (q, v).  A real parallel robot measures a few things,
typically its actuated joints:

    y = h(x) + w,   w ~ N(0, R)        (R = diag(noise^2))

(:class:`Sensors`).  The passive joints follow from forward kinematics, which
breaks down at a forward singularity; a model-based filter does not need it.

Every filter here keeps its estimate x^ on the manifold X and its covariance
and corrections in the tangent space: with U an orthonormal basis of ker F_x
(Eq. 15), the error is e = U^T (x (-) x^) in R^{d_X}, and the filter works on

    e_{k+1} = Phi e_k + noise,   Phi = expm(A~ T),   A~ = U_dot^T U + U^T g_x U
    y_k - h(x^_k) = C~ e_k + w,  C~ = H U,           H = dh/dx (tangent)

the same A~ as the LQR's (Eqs. 20, 29) with exact g_x from
:mod:`parallel_lqr.dynamics`.  One step of every filter:

* predict: x^- = RK4 of g(x^, u_applied) over each control period, projected
  onto X (the plant's integrator);
* correct, when a measurement arrives: x^+ = Pi_X(x^- (+) U L (y - h(x^-))),
  with L the Kalman gain in tangent coordinates.

:class:`SteadyStateKalman` holds L from the dual discrete Riccati equation
(DARE) at a fixed point; :class:`TrajectoryKalman` runs the dual Riccati
equation forwards along a reference (the LQR's backwards); and
:class:`ExtendedKalmanFilter` relinearises at each estimate (the general
case, dearer).  :class:`NaiveEstimator` is the forward-kinematics baseline.

Process noise is a white acceleration noise on every velocity coordinate,
W = diag(0, sigma_a^2 I) [rad^2/s^3], carried to the tangent space as U^T W U
and discretised exactly (Van Loan).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
import scipy.linalg

from parallel_lqr.description import DEFAULT_SENSOR_NOISE, SensorSpec, load_sensors
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, ControllerError, NotObservableError
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.integration import rk4_step
from parallel_lqr.robot import LWA
from parallel_lqr.stabilizability import PBH_TOL
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory_lqr import continuous_basis

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory

PROCESS_NOISE = 0.5
"""Default acceleration noise intensity sigma_a [rad/s^2 / sqrt(Hz)] on every joint."""

FORCE_NOISE = 0.0
"""Default white force noise intensity sigma_f [N / sqrt(Hz)] at the end effector (off:
the filters estimate the force itself, see :data:`FORCE_WALK`)."""

FORCE_WALK = 200.0
"""Default random-walk intensity [N / s / sqrt(Hz)] of the estimated end-effector force:
the filters carry the force at the end effector (where test cases A and B push) as a
state, so that a push is estimated and predicted instead of drifting the estimate
along the weakly observable singular motion; ``None`` leaves it out.  Tuned by hand
on case A (a white force or joint noise alone loses the pose under the 15 N pushes)."""

PROJECTION_TOL = 1e-12
"""Drift ||F(x)|| below which a predicted or corrected estimate is kept as it is."""


# ------------------------------------------------------------------ sensors
class Sensors:
    """The measurement model y = h(x) + w of a set of sensors on a robot.

    Parameters
    ----------
    robot:
        The robot.
    specs:
        The sensors (:class:`~parallel_lqr.description.SensorSpec`): angle or
        velocity of one-degree-of-freedom joints, world position of frames.
        They must share one rate.

    Attributes
    ----------
    labels:
        One label per measured component: ``angle:q1``, ``position:ee:x``.
    noise:
        Standard deviation of each component [rad, rad/s, m].
    rate:
        The common sampling rate [Hz].
    """

    def __init__(self, robot: ParallelRobot, specs: Sequence[SensorSpec]) -> None:
        specs = tuple(specs)
        if not specs:
            raise ControllerError("at least one sensor is needed")
        rates = {s.rate for s in specs}
        if len(rates) != 1:
            raise ControllerError(
                f"the sensors must share one rate, got {sorted(rates)} Hz (multi-rate "
                "measurements are not supported yet)"
            )
        self.robot, self.specs, self.rate = robot, specs, float(rates.pop())
        model, nq, nv = robot.model, robot.nq, robot.nv
        pick_x, pick_dx, labels, noise = [], [], [], []
        self._frames: list[tuple[int, int]] = []  # (frame id, first row)
        row = 0
        for s in specs:
            if s.type == "position":
                self._frames.append((robot.frame_id(s.target), row))
                labels += [f"position:{s.target}:{a}" for a in "xyz"]
                noise += [s.noise] * 3
                pick_x += [-1] * 3
                pick_dx += [-1] * 3
                row += 3
                continue
            if s.target not in robot.joint_names:
                raise ControllerError(
                    f"sensor {s.label}: unknown joint {s.target!r}; joints are: "
                    f"{', '.join(robot.joint_names)}"
                )
            joint = model.joints[model.getJointId(s.target)]
            if joint.nq != 1 or joint.nv != 1:
                raise ControllerError(
                    f"sensor {s.label}: {s.type} sensors need a one-coordinate joint "
                    f"(revolute or prismatic); {s.target} has nq = {joint.nq}, nv = {joint.nv}"
                )
            if s.type == "angle":
                pick_x.append(joint.idx_q)
                pick_dx.append(joint.idx_v)
            else:
                pick_x.append(nq + joint.idx_v)
                pick_dx.append(nv + joint.idx_v)
            labels.append(s.label)
            noise.append(s.noise)
            row += 1
        self.labels = tuple(labels)
        self.noise = np.array(noise)
        self.size = row
        self._pick_x = np.array(pick_x)
        self._rows = np.flatnonzero(self._pick_x >= 0)
        self._linear = np.zeros((row, robot.ndx))
        self._linear[self._rows, np.array(pick_dx)[self._rows]] = 1.0

    @property
    def R(self) -> np.ndarray:
        """Measurement noise covariance diag(noise^2)."""
        return np.diag(self.noise**2)

    @property
    def names(self) -> tuple[str, ...]:
        """One label per sensor (``angle:q1``)."""
        return tuple(s.label for s in self.specs)

    def h(self, x: np.ndarray) -> np.ndarray:
        """The noise-free reading of state ``x``."""
        y = np.empty(self.size)
        y[self._rows] = x[self._pick_x[self._rows]]
        if self._frames:
            q = x[: self.robot.nq]
            for fid, row in self._frames:
                y[row : row + 3] = self.robot.frame_position(fid, q)
        return y

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """H = dh/dx in tangent coordinates (size x 2 nv)."""
        if not self._frames:
            return self._linear
        out = self._linear.copy()
        robot = self.robot
        q = x[: robot.nq]
        for fid, row in self._frames:
            jac = pin.computeFrameJacobian(robot.model, robot.data, q, fid, LWA)
            out[row : row + 3, : robot.nv] = jac[:3]
        return out

    def read(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A noisy reading of the true state ``x``."""
        return self.h(x) + self.noise * rng.standard_normal(self.size)


def encoders(
    robot: ParallelRobot,
    joints: Sequence[str] | None = None,
    *,
    noise: float = DEFAULT_SENSOR_NOISE["angle"],
    rate: float = 1000.0,
    velocity_noise: float | None = None,
) -> tuple[SensorSpec, ...]:
    """Angle sensors on ``joints`` (default the actuated ones), plus their velocities
    when ``velocity_noise`` is given."""
    names = robot.actuated_names if joints is None else tuple(joints)
    out = [SensorSpec("angle", j, noise, rate) for j in names]
    if velocity_noise is not None:
        out += [SensorSpec("velocity", j, velocity_noise, rate) for j in names]
    return tuple(out)


def sensors_for(robot: ParallelRobot, choice: str | Path | None = None) -> Sensors:
    """The sensors named on a command line.

    ``None``: the description's ``sensors`` key, else encoders on the actuated
    joints; ``"actuated"``: angles of the actuated joints; ``"all"``: angle and
    velocity of every one-coordinate joint; anything else: a sensors YAML file
    (``sensors:`` list, as in a description).  Noise and rate default to
    :data:`~parallel_lqr.description.DEFAULT_SENSOR_NOISE` and 1 kHz.
    """
    if choice is None:
        specs = robot.description.sensors or encoders(robot)
    elif choice == "actuated":
        specs = encoders(robot)
    elif choice == "all":
        model = robot.model
        joints = [j for j in robot.joint_names if model.joints[model.getJointId(j)].nq == 1]
        specs = encoders(robot, joints, velocity_noise=DEFAULT_SENSOR_NOISE["velocity"])
    else:
        specs = load_sensors(choice)
    return Sensors(robot, specs)


# ------------------------------------------------------------ observability
@dataclass(frozen=True)
class Observability:
    """The dual PBH test of (A~, C~) in the tangent space.

    Attributes
    ----------
    observable:
        True when every mode is seen by the sensors.
    margin:
        Smallest singular value of [A~ - lambda I; C~] over the modes (0: a mode
        is unobservable), in the units of A~ and C~ (see :func:`pbh_observability`).
    sensors:
        The sensors' labels.
    modes:
        Eigenvalues of A~.
    unobservable:
        The eigenvalues that fail the test.
    moves:
        For each of them, the joints its eigenvector moves most.
    seen_by:
        For each of them, a sensor label that would see it (None if none does).
    time:
        Along a trajectory: the time of the worst knot [s].
    """

    observable: bool
    margin: float
    sensors: tuple[str, ...]
    modes: np.ndarray
    unobservable: np.ndarray
    moves: tuple[tuple[str, ...], ...] = ()
    seen_by: tuple[str | None, ...] = ()
    time: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{sensors, margin, unobservable_modes}`` (as ``check --json``)."""
        out: dict[str, Any] = {
            "sensors": list(self.sensors),
            "margin": float(self.margin),
            "unobservable_modes": [
                {"eigenvalue": [float(m.real), float(m.imag)], "moves": list(mv), "seen_by": s}
                for m, mv, s in zip(self.unobservable, self.moves, self.seen_by, strict=True)
            ],
        }
        if self.time is not None:
            out["time"] = self.time
        return out

    def message(self, where: str) -> str:
        """What cannot be seen, and what would see it."""
        parts = []
        for m, mv, s in zip(self.unobservable, self.moves, self.seen_by, strict=True):
            article = "an" if s and s[0] in "aeiou" else "a"
            seen = (
                f"; {article} {s.replace(':', ' sensor on ', 1)} would see it"
                if s
                else "; no joint angle, joint velocity or end-effector position sees it (an idle "
                "motion, which moves nothing else)"
            )
            parts.append(f"the mode {m.real:+.4g}{m.imag:+.4g}j (moving {', '.join(mv)}){seen}")
        at = f" at t = {self.time:.4g} s" if self.time is not None else ""
        return (
            f"{where}: the sensors ({', '.join(self.sensors)}) cannot see {'; '.join(parts)}"
            f"{at} (dual PBH test, relative tolerance {PBH_TOL:g})"
        )


def pbh_observability(
    a: np.ndarray, c: np.ndarray, *, tol: float = PBH_TOL
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Dual PBH: rank [A - lambda I; C] = n at every eigenvalue lambda of A.

    Returns (margin, eigenvalues, unobservable mask, right eigenvectors).  The
    margin is the smallest singular value over the modes, in the units of A~
    and C~ [1/s, rad]; a mode is unobservable when its value is below
    ``tol`` * max(1, ||[A; C]||).
    """
    n = a.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.vstack([a, c]), 2)))
    eig, vecs = np.linalg.eig(a)
    margins = np.array(
        [np.linalg.svd(np.vstack([a - lam * np.eye(n), c]), compute_uv=False)[-1] for lam in eig]
    )
    return float(margins.min()), eig, margins < tol * scale, vecs


def _candidates(robot: ParallelRobot) -> list[SensorSpec]:
    model = robot.model
    out = []
    for j in robot.joint_names:
        if model.joints[model.getJointId(j)].nq == 1:
            out += [SensorSpec("angle", j, 1.0), SensorSpec("velocity", j, 1.0)]
    if robot.end_effector is not None:
        out.append(SensorSpec("position", robot.model.frames[robot.end_effector].name, 1.0))
    return out


def _report(
    robot: ParallelRobot,
    x: np.ndarray,
    a: np.ndarray,
    c: np.ndarray,
    basis: np.ndarray,
    sensors: Sensors,
    time: float | None = None,
) -> Observability:
    margin, eig, bad, vecs = pbh_observability(a, c)
    moves, seen_by = [], []
    names = robot.velocity_names
    candidates = _candidates(robot)
    n = a.shape[0]
    for i in np.flatnonzero(bad):
        # the direction the test fails on: the null vector of [A - lambda I; C] (an
        # eigenvector of A that C does not see, also for repeated eigenvalues)
        pbh = np.vstack([a - eig[i] * np.eye(n), c])
        direction = basis @ np.linalg.svd(pbh)[2][-1].conj()  # in R^{2 nv}
        dq = np.abs(direction[: robot.nv]) + np.abs(direction[robot.nv :])
        order = np.argsort(-dq)
        moves.append(tuple(names[k] for k in order[:2] if dq[k] > 0.1 * dq.max()))
        # the simplest sensor that sees the mode: an encoder before a tachometer before a
        # position sensor, and of each kind the one that sees it best
        best = None
        for kind in ("angle", "velocity", "position"):
            seen = {
                spec.label: float(np.linalg.norm(Sensors(robot, [spec]).jacobian(x) @ direction))
                for spec in candidates
                if spec.type == kind and spec.label not in sensors.names
            }
            if seen and max(seen.values()) > 1e-6:
                best = max(seen, key=seen.__getitem__)
                break
        seen_by.append(best)
    return Observability(
        bool(not bad.any()),
        margin,
        sensors.names,
        eig,
        eig[bad],
        tuple(moves),
        tuple(seen_by),
        time,
    )


def observability(
    robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray | None = None, sensors: Any = None
) -> Observability:
    """The dual PBH test at a state ``x0`` with action ``u0`` (an Equilibrium can be
    passed as ``x0`` alone); ``sensors`` as :func:`sensors_for` (or a :class:`Sensors`)."""
    if u0 is None and hasattr(x0, "u"):
        x0, u0 = x0.x, x0.u
    sensors = sensors if isinstance(sensors, Sensors) else sensors_for(robot, sensors)
    a, _, basis = tangent_linearization(robot, np.asarray(x0, float), np.asarray(u0, float))
    c = sensors.jacobian(x0) @ basis
    return _report(robot, x0, a, c, basis, sensors)


def observability_along(
    robot: ParallelRobot,
    reference: Trajectory,
    sensors: Any = None,
    *,
    every: int = 10,
    linearization: tuple[np.ndarray, np.ndarray] | None = None,
) -> Observability:
    """The frozen-time dual PBH test at every ``every``-th knot of a reference;
    the report of the worst knot (its ``time`` set).  ``linearization``: the
    (A~, U) of the knots, e.g. from a :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR`."""
    sensors = sensors if isinstance(sensors, Sensors) else sensors_for(robot, sensors)
    a_all, u_all = linearization if linearization is not None else _tangent_along(robot, reference)
    worst: Observability | None = None
    knots = sorted(set(range(0, reference.times.size, max(1, every))) | {reference.times.size - 1})
    for k in knots:
        x = reference.states[k]
        c = sensors.jacobian(x) @ u_all[k]
        margin = pbh_observability(a_all[k], c)[0]
        if worst is None or margin < worst.margin:
            worst = _report(robot, x, a_all[k], c, u_all[k], sensors, float(reference.times[k]))
    assert worst is not None
    return worst


def _tangent_along(robot: ParallelRobot, reference: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(A~, U) at every knot: the Procrustes-continuous basis and Eq. (29)."""
    u_all, ud_all = continuous_basis(robot, reference)
    derivatives = dynamics_of(robot).derivatives
    a_all = np.empty((reference.times.size, robot.state_dim, robot.state_dim))
    for k, (x, u) in enumerate(zip(reference.states, reference.actions, strict=True)):
        g_x = derivatives(x, u).g_x
        if robot.nq != robot.nv:
            g_x = g_x + robot.state_transport(x)
        a_all[k] = ud_all[k].T @ u_all[k] + u_all[k].T @ g_x @ u_all[k]
    return a_all, u_all


def _refuse(report: Observability, where: str) -> None:
    if not report.observable:
        raise NotObservableError(
            report.message(where), modes=report.unobservable, suggestions=report.seen_by
        )


# ------------------------------------------------------------ discretisation
def process_noise_matrix(robot: ParallelRobot, sigma: float) -> np.ndarray:
    """W = diag(0, sigma^2 I) (2 nv x 2 nv): white acceleration noise [rad^2/s^3]."""
    w = np.zeros((robot.ndx, robot.ndx))
    w[robot.nv :, robot.nv :] = sigma**2 * np.eye(robot.nv)
    return w


def force_noise_matrix(
    robot: ParallelRobot, x: np.ndarray, u: np.ndarray, sigma: float, frame: str | None = None
) -> np.ndarray:
    """G_f sigma^2 G_f^T: white world-axis force noise [N^2/Hz] at the end effector.

    G_f = dg/df, exact: g is affine in the external force, so each column is
    g(x, u, {frame: e_i}) - g(x, u).
    """
    dyn = dynamics_of(robot)
    frame = frame if frame is not None else robot.end_effector
    base = dyn.g(x, u)
    cols = [dyn.g(x, u, {frame: np.eye(3)[i]}) - base for i in range(3)]
    g_f = np.column_stack(cols)
    return sigma**2 * g_f @ g_f.T


def discretize(a: np.ndarray, w: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q_d) of e_dot = A e + white noise of intensity W over dt (Van Loan);
    batched over leading axes."""
    n = a.shape[-1]
    block = np.zeros((*a.shape[:-2], 2 * n, 2 * n))
    block[..., :n, :n] = -a
    block[..., :n, n:] = w
    block[..., n:, n:] = np.swapaxes(a, -1, -2)
    e = scipy.linalg.expm(block * dt)
    phi = np.swapaxes(e[..., n:, n:], -1, -2)
    qd = phi @ e[..., :n, n:]
    return phi, 0.5 * (qd + np.swapaxes(qd, -1, -2))


def filter_dare(phi: np.ndarray, c: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The stabilizing a-priori covariance P of the dual DARE
    P = Phi P Phi^T - Phi P C^T (C P C^T + R)^-1 C P Phi^T + Q.

    scipy's ``solve_discrete_are(Phi^T, C^T, Q, R)`` first; when it refuses (its
    pencil has eigenvalues too close to the unit circle, as happens at a 1 ms period
    with slow modes), the structure-preserving doubling algorithm, which converges
    quadratically to the same solution.  Raises ``ValueError`` if neither does.
    """
    try:
        p = scipy.linalg.solve_discrete_are(phi.T, c.T, q, r)
    except (np.linalg.LinAlgError, ValueError):
        a, g, h = phi.T.copy(), c.T @ np.linalg.solve(r, c), q.copy()
        eye = np.eye(a.shape[0])
        for _ in range(200):
            w = eye + g @ h
            w_a = np.linalg.solve(w, a)
            h_new = h + a.T @ h @ w_a
            g = g + a @ np.linalg.solve(w, g) @ a.T
            a = a @ w_a
            done = np.abs(h_new - h).max() <= 1e-14 * max(1.0, np.abs(h_new).max())
            h = 0.5 * (h_new + h_new.T)
            if done:
                break
        p = h
    p = 0.5 * (p + p.T)
    s = c @ p @ c.T + r
    residual = phi @ p @ phi.T - phi @ p @ c.T @ np.linalg.solve(s, c @ p @ phi.T) + q - p
    if not np.isfinite(p).all() or np.abs(residual).max() > 1e-6 * max(1.0, np.abs(p).max()):
        raise ValueError("no stabilizing solution found")
    return p


def kalman_gain(p: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """L = P C^T (C P C^T + R)^-1 (the gain on the innovation, a-priori P)."""
    s = c @ p @ c.T + r
    return np.linalg.solve(s, c @ p).T


@dataclass(frozen=True)
class KalmanResult:
    """A steady-state tangent-space Kalman filter, for inspection.

    Attributes
    ----------
    L:
        Gain in tangent coordinates (d_X x m): e^+ = e^- + L (y - h(x^-)).
    P:
        A-priori error covariance, the stabilizing solution of the dual DARE (d_X x d_X).
    Phi, C, Q, R:
        The discrete tangent-space problem at the sensor period.
    U:
        Tangent basis (2 nv x d_X).
    poles:
        Eigenvalues of the error dynamics (I - L C) Phi (inside the unit circle).
    dt:
        Sensor period [s].
    observability:
        The dual PBH report.
    A:
        The continuous-time error dynamics the filter was designed on: A~, with the
        force's random walk appended ([[A~, U^T G_f F], [0, 0]], d_X + r square).
    directions:
        World directions F (3 x r) of the estimated end-effector force (r = 0: none).
    x0, u0:
        The fixed point (nx) and its action (nu).
    """

    L: np.ndarray
    P: np.ndarray
    Phi: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    U: np.ndarray
    poles: np.ndarray
    dt: float
    observability: Observability
    A: np.ndarray | None = None
    directions: np.ndarray | None = None
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None


# ------------------------------------------------------------------ filters
class _ManifoldFilter:
    """What every filter shares: the sensors, the prediction with g, the estimate on X.

    :meth:`update` is the protocol :func:`parallel_lqr.simulation.simulate`
    calls each control period (:class:`parallel_lqr.simulation.Estimator`).
    """

    name = "kalman"

    def __init__(self, robot: ParallelRobot, sensors: Any) -> None:
        self.robot = robot
        self.sensors = sensors if isinstance(sensors, Sensors) else sensors_for(robot, sensors)
        self._dyn = dynamics_of(robot)
        self._add = robot.state_integrate if robot.nq != robot.nv else None
        self._x = np.zeros(robot.nx)
        self._t: float | None = None
        self._frame = robot.end_effector
        self._directions = np.zeros((3, 0))  # world directions of the estimated force
        self._phi = np.zeros(0)  # estimated force along them [N]

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate x^ (on X)."""
        return self._x

    @property
    def force(self) -> np.ndarray:
        """The estimated world force at the end effector [N] (zero when not estimated)."""
        return self._directions @ self._phi

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Start from the estimate ``x0`` (projected onto X) at time ``t`` [s]."""
        self._x = self.robot.project_state(np.asarray(x0, dtype=float))
        self._t = float(t)
        self._phi = np.zeros(self._directions.shape[1])
        return self._x

    def due(self, t: float) -> bool:
        """Whether the sensors sample at time ``t`` [s]."""
        n = t * self.sensors.rate
        return abs(n - round(n)) < 1e-6

    def measure(self, x: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray | None:
        """The sensors' noisy reading of the true state at ``t``, or None between samples."""
        return self.sensors.read(x, rng) if self.due(t) else None

    def predict(self, u: np.ndarray, dt: float) -> np.ndarray:
        """x^- : one RK4 step of g(x^, u) over ``dt`` [s], projected onto X."""
        external = {self._frame: self.force} if self._phi.size else None
        field_ = partial(_field, self._dyn.g, np.asarray(u, dtype=float), external)
        x = rk4_step(field_, 0.0, self._x, dt, self._add)
        drift = self.robot.state_constraint(x)
        if float(drift @ drift) > PROJECTION_TOL**2:
            x = self.robot.project_state(x)
        self._x = x
        return x

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        """Predict from the last time to ``t`` with the applied action ``u`` (None: no
        prediction), then correct with the reading ``y`` (None: none); returns x^(t)."""
        if self._t is None:
            raise ControllerError("reset the filter with an initial estimate first")
        if u is not None and t > self._t + 1e-12:
            self.predict(u, t - self._t)
        self._t = t
        if y is not None:
            self.correct(np.asarray(y, dtype=float), t)
        return self._x

    def _retract(self, dx: np.ndarray) -> np.ndarray:
        x = self.robot.state_integrate(self._x, dx) if self._add else self._x + dx
        try:
            return self.robot.project_state(x)
        except AssemblyError:  # a wild correction: keep the prediction
            return self._x


def _field(g: Any, u: np.ndarray, external: Any, t: float, x: np.ndarray) -> np.ndarray:
    return g(x, u, external)


def force_directions(
    robot: ParallelRobot,
    states: Sequence[np.ndarray],
    actions: Sequence[np.ndarray],
    bases: Sequence[np.ndarray],
    frame: str | int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """World directions F (3 x r) of an end-effector force that moves the robot, and the
    tangent input matrices U^T G_f F at each state ((N, d_X, r)).

    G_f = dg/df is exact (g is affine in the force: g(x, u, {frame: e_i}) - g(x, u)).
    Directions that move nothing at any of the states (the normal of a planar robot's
    plane) are left out, so that the force estimate stays observable.
    """
    dyn = dynamics_of(robot)
    frame = frame if frame is not None else robot.end_effector
    g_t = []
    for x, u, basis in zip(states, actions, bases, strict=True):
        base = dyn.g(x, u)
        cols = [dyn.g(x, u, {frame: np.eye(3)[i]}) - base for i in range(3)]
        g_t.append(basis.T @ np.column_stack(cols))
    g_t = np.array(g_t)
    _, sv, vt = np.linalg.svd(g_t.reshape(-1, 3), full_matrices=False)
    keep = sv > 1e-9 * max(sv[0], 1e-300)
    directions = vt[keep].T
    return directions, g_t @ directions


def _seen_forces(a: np.ndarray, g_f: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The force combinations (r x r') the sensors can tell apart at steady state.

    A constant force f is unobservable when some error e gives A~ e + G_f f = 0 and
    C~ e = 0 (the dual PBH test at lambda = 0 of the augmented system), e.g. a force
    the singular pose takes without any motion of the encoders' joints; those
    combinations are left out of the estimate, so the filter stays detectable.
    """
    d, r = g_f.shape
    block = np.block([[a, g_f], [c, np.zeros((c.shape[0], r))]])
    _, sv, vt = np.linalg.svd(block)
    scale = max(1.0, float(sv[0]))
    null = vt[np.concatenate([sv, np.zeros(d + r - sv.size)]) <= 1e-7 * scale]
    if not null.size:
        return np.eye(r)
    hidden = np.linalg.svd(null[:, d:], full_matrices=True)
    rank = int(np.sum(hidden[1] > 1e-9))
    return hidden[2][rank:].T


def _augment(a: np.ndarray, w: np.ndarray, g_f: np.ndarray, walk: float) -> tuple:
    """The error dynamics with the force as a random-walk state: [[A, G_f], [0, 0]]."""
    *lead, d, _ = a.shape
    r = g_f.shape[-1]
    a_aug = np.zeros((*lead, d + r, d + r))
    a_aug[..., :d, :d] = a
    a_aug[..., :d, d:] = g_f
    w_aug = np.zeros((*lead, d + r, d + r))
    w_aug[..., :d, :d] = w
    w_aug[..., d:, d:] = walk**2 * np.eye(r)
    return a_aug, w_aug


class SteadyStateKalman(_ManifoldFilter):
    """Tangent-space Kalman filter with the steady-state gain at a fixed point.

    The filter's state is the tangent error e (d_X) and, unless ``force_walk`` is
    None, the end-effector force along the directions that move the robot
    (:func:`force_directions`, r of them) as a random walk:
    ``[e; f]_dot = [[A~, U^T G_f], [0, 0]] [e; f] + noise``.

    Parameters
    ----------
    robot:
        The robot (the filter's model).
    x0, u0:
        The fixed point (an :class:`~parallel_lqr.dynamics.Equilibrium` as ``x0`` alone).
    sensors:
        A :class:`Sensors`, or a choice for :func:`sensors_for`.
    process_noise:
        Acceleration noise sigma_a [rad/s^2 / sqrt(Hz)] on every joint.
    force_noise:
        White force noise sigma_f [N / sqrt(Hz)] at the end effector.
    force_walk:
        Random-walk intensity [N / s / sqrt(Hz)] of the estimated end-effector
        force; None: no force estimate.

    Raises
    ------
    NotObservableError
        When the dual PBH test fails, naming the mode and a sensor that would see it.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        x0: Any,
        u0: np.ndarray | None = None,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        force_noise: float = FORCE_NOISE,
        force_walk: float | None = FORCE_WALK,
    ) -> None:
        super().__init__(robot, sensors)
        if u0 is None and hasattr(x0, "u"):
            x0, u0 = x0.x, x0.u
        x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
        a, _, basis = tangent_linearization(robot, x0, u0)
        c = self.sensors.jacobian(x0) @ basis
        report = _report(robot, x0, a, c, basis, self.sensors)
        _refuse(report, f"Kalman filter of {robot.name}")
        dt = 1.0 / self.sensors.rate
        w_full = process_noise_matrix(robot, process_noise)
        if force_noise:
            w_full = w_full + force_noise_matrix(robot, x0, u0, force_noise)
        w = basis.T @ w_full @ basis
        d = a.shape[0]
        if force_walk is not None and self._frame is not None:
            self._directions, g_f = force_directions(robot, [x0], [u0], [basis], self._frame)
            seen = _seen_forces(a, g_f[0], c)
            self._directions, g_f = self._directions @ seen, g_f @ seen
            a, w = _augment(a, w, g_f[0], force_walk)
            c = np.hstack([c, np.zeros((c.shape[0], self._directions.shape[1]))])
        phi, qd = discretize(a, w, dt)
        r = self.sensors.R
        try:
            p = filter_dare(phi, c, qd, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise NotObservableError(
                f"Kalman filter of {robot.name}: the dual Riccati equation has no "
                f"stabilizing solution ({exc})"
            ) from None
        gain = kalman_gain(p, c, r)
        poles = np.linalg.eigvals((np.eye(a.shape[0]) - gain @ c) @ phi)
        self.result = KalmanResult(
            gain, p, phi, c, qd, r, basis, poles, dt, report, a, self._directions, x0, u0
        )
        self._correction = basis @ gain[:d]  # 2 nv x m
        self._force_gain = gain[d:]
        self.reset(x0)

    @property
    def covariance(self) -> np.ndarray:
        """U P U^T, the a-priori covariance of the state in R^{2 nv} (tangent space at x0)."""
        u = self.result.U
        d = u.shape[1]
        return u @ self.result.P[:d, :d] @ u.T

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        innovation = y - self.sensors.h(self._x)
        if self._phi.size:
            self._phi = self._phi + self._force_gain @ innovation
        self._x = self._retract(self._correction @ innovation)
        return self._x


@dataclass(frozen=True)
class TrajectoryKalmanResult:
    """The gain schedule of a :class:`TrajectoryKalman` at the reference knots.

    Attributes
    ----------
    times:
        Knot times (N,) [s] (spaced at the sensor period).
    L:
        Gains (N, d_X + r, m): tangent error first, then the force along its r directions.
    P:
        A-priori covariances (N, d_X + r, d_X + r) of the forward dual Riccati recursion.
    U:
        The continuous tangent basis (N, 2 nv, d_X).
    observability:
        The frozen-time dual PBH report of the worst knot.
    timings:
        Wall time [s] of the synthesis: ``linearisation`` (skipped when an LQR's is
        reused), ``riccati`` and ``total``.
    A:
        The continuous-time error dynamics at the knots (N, d_X + r, d_X + r), the
        force's random walk appended as in :class:`KalmanResult`.
    C:
        Measurement matrices [H(x_ref) U, 0] at the knots (N, m, d_X + r).
    directions:
        World directions F (3 x r) of the estimated end-effector force.
    """

    times: np.ndarray
    L: np.ndarray
    P: np.ndarray
    U: np.ndarray
    observability: Observability
    timings: dict[str, float] = field(default_factory=dict)
    A: np.ndarray | None = None
    C: np.ndarray | None = None
    directions: np.ndarray | None = None


class TrajectoryKalman(_ManifoldFilter):
    """Tangent-space Kalman filter along a reference: the dual Riccati recursion forwards.

    The error e = U(t)^T (x (-) x_ref(t)) follows the LQR's A~(t) (Eq. 29),
    with the end-effector force as a random-walk state as in
    :class:`SteadyStateKalman`; the recursion P_{k+1} = Phi_k (I - L_k C_k)
    P_k Phi_k^T + Q_k (Phi_k, Q_k exact over each knot interval with A~ at its
    midpoint, C_k = H(x_ref) U_k) starts from the steady-state P at the first
    knot when it is a held equilibrium, else from Q_0.  Beyond the reference
    the last gain is held.

    Parameters
    ----------
    robot, reference:
        The robot and the reference (knots at the sensor period).
    sensors, process_noise, force_noise, force_walk:
        As for :class:`SteadyStateKalman`.
    lqr:
        A :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` along the same reference,
        whose basis and A~ are reused (else they are computed here).
    """

    def __init__(
        self,
        robot: ParallelRobot,
        reference: Trajectory,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        force_noise: float = FORCE_NOISE,
        force_walk: float | None = FORCE_WALK,
        lqr: Any = None,
    ) -> None:
        import time

        start = time.perf_counter()
        super().__init__(robot, sensors)
        times = reference.times
        dt = 1.0 / self.sensors.rate
        steps = np.diff(times)
        if not np.allclose(steps, dt, rtol=1e-6, atol=1e-12):
            raise ControllerError(
                f"the reference's knots must be spaced at the sensor period {dt:g} s "
                f"(got {steps.min():g} to {steps.max():g} s); resample it or change the rate"
            )
        if lqr is not None:
            a_all, u_all = lqr.result.A, lqr.result.U
        else:
            a_all, u_all = _tangent_along(robot, reference)
        t_lin = time.perf_counter()
        report = observability_along(robot, reference, self.sensors, linearization=(a_all, u_all))
        _refuse(report, f"trajectory Kalman filter of {robot.name}")
        c_all = np.array([self.sensors.jacobian(x) for x in reference.states]) @ u_all
        w = process_noise_matrix(robot, process_noise)
        w_knots = np.array(
            [
                w + force_noise_matrix(robot, x, u, force_noise) if force_noise else w
                for x, u in zip(reference.states, reference.actions, strict=True)
            ]
        )
        w_all = np.swapaxes(u_all, 1, 2) @ w_knots @ u_all
        n, d = times.size, robot.state_dim
        if force_walk is not None and self._frame is not None:
            self._directions, g_f = force_directions(
                robot, reference.states, reference.actions, u_all, self._frame
            )
            seen = _seen_forces(a_all[0], g_f[0], c_all[0])
            self._directions, g_f = self._directions @ seen, g_f @ seen
            a_all, w_all = _augment(a_all, w_all, g_f, force_walk)
            zeros = np.zeros((n, c_all.shape[1], self._directions.shape[1]))
            c_all = np.concatenate([c_all, zeros], axis=2)
        t_riccati = time.perf_counter()
        phi, qd = discretize(0.5 * (a_all[:-1] + a_all[1:]), 0.5 * (w_all[:-1] + w_all[1:]), dt)
        r = self.sensors.R
        n_aug = a_all.shape[1]
        p = qd[0]
        x0, u0 = reference.states[0], reference.actions[0]
        if np.linalg.norm(x0[robot.nq :]) < 1e-9 and np.linalg.norm(self._dyn.g(x0, u0)) < 1e-7:
            phi0, q0 = discretize(a_all[0], w_all[0], dt)
            try:
                p = filter_dare(phi0, c_all[0], q0, r)
            except (np.linalg.LinAlgError, ValueError):
                p = qd[0]
        p_all = np.empty((n, n_aug, n_aug))
        l_all = np.empty((n, n_aug, self.sensors.size))
        eye = np.eye(n_aug)
        for k in range(n):
            p_all[k] = p = 0.5 * (p + p.T)
            l_all[k] = gain = kalman_gain(p, c_all[k], r)
            if k < n - 1:
                post = (eye - gain @ c_all[k]) @ p
                p = phi[k] @ post @ phi[k].T + qd[k]
        if not np.isfinite(p_all).all():
            raise ControllerError("the filter's Riccati recursion is not finite")
        end = time.perf_counter()
        timings = {"linearisation": t_lin - start, "riccati": end - t_riccati, "total": end - start}
        self.result = TrajectoryKalmanResult(
            times, l_all, p_all, u_all, report, timings, a_all, c_all, self._directions
        )
        self.reference = reference
        self._corrections = u_all @ l_all[:, :d]  # (N, 2 nv, m)
        self._force_gains = l_all[:, d:]
        self._t0, self._n = float(times[0]), n
        self.reset(reference.states[0], float(times[0]))

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        k = min(max(int(round((t - self._t0) * self.sensors.rate)), 0), self._n - 1)
        innovation = y - self.sensors.h(self._x)
        if self._phi.size:
            self._phi = self._phi + self._force_gains[k] @ innovation
        self._x = self._retract(self._corrections[k] @ innovation)
        return self._x


class ExtendedKalmanFilter(_ManifoldFilter):
    """Extended Kalman filter on X, relinearised at every estimate.

    The covariance is held as Sigma in a tangent basis U(x^) (P = U Sigma U^T,
    so F_x P = 0), carried from U_k to U_{k+1} by U_{k+1}^T expm(g_x dt) U_k;
    corrections U L (y - h) lie in the tangent space at the prediction.

    Parameters
    ----------
    robot, sensors, process_noise:
        As for :class:`SteadyStateKalman`.
    x0:
        Initial estimate.
    sigma0:
        Initial standard deviation of the error along every tangent direction.
    """

    def __init__(
        self,
        robot: ParallelRobot,
        x0: np.ndarray,
        sensors: Any = None,
        *,
        process_noise: float = PROCESS_NOISE,
        sigma0: float = 1e-2,
    ) -> None:
        super().__init__(robot, sensors)
        self._w = process_noise_matrix(robot, process_noise)
        self._sigma0 = sigma0
        self._u = np.zeros((robot.nx, robot.state_dim))
        self._s = np.zeros((robot.state_dim, robot.state_dim))
        self._action = np.zeros(robot.nu)
        self.reset(x0)

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        x = super().reset(x0, t)
        self._u = tangent_basis(self.robot.state_constraint_jacobian(x))
        self._s = self._sigma0**2 * np.eye(self._u.shape[1])
        return x

    @property
    def covariance(self) -> np.ndarray:
        """U Sigma U^T (2 nv x 2 nv), in the tangent space at the estimate."""
        return self._u @ self._s @ self._u.T

    @property
    def basis(self) -> np.ndarray:
        return self._u

    def predict(self, u: np.ndarray, dt: float) -> np.ndarray:
        x_old, u_old = self._x, self._u
        g_x = self._dyn.derivatives(x_old, u).g_x
        if self.robot.nq != self.robot.nv:
            g_x = g_x + self.robot.state_transport(x_old)
        phi_full, q_full = discretize(g_x, self._w, dt)
        x = super().predict(u, dt)
        u_new = tangent_basis(self.robot.state_constraint_jacobian(x))
        phi = u_new.T @ phi_full @ u_old
        self._s = phi @ self._s @ phi.T + u_new.T @ q_full @ u_new
        self._u = u_new
        return x

    def correct(self, y: np.ndarray, t: float) -> np.ndarray:
        u_basis, s = self._u, self._s
        c = self.sensors.jacobian(self._x) @ u_basis
        r = self.sensors.R
        gain = kalman_gain(s, c, r)
        self.last_correction = u_basis @ gain @ (y - self.sensors.h(self._x))
        joseph = np.eye(s.shape[0]) - gain @ c
        s = joseph @ s @ joseph.T + gain @ r @ gain.T
        x = self._retract(self.last_correction)
        # carry Sigma to the basis at the corrected (projected) estimate
        u_new = tangent_basis(self.robot.state_constraint_jacobian(x))
        rot = u_new.T @ u_basis
        self._s = rot @ s @ rot.T
        self._s = 0.5 * (self._s + self._s.T)
        self._u, self._x = u_new, x
        return x


class NaiveEstimator(_ManifoldFilter):
    """The baseline: forward kinematics from the actuated angles, velocities by differences.

    The passive joints come from :meth:`ParallelRobot.forward_kinematics`
    started at the last estimate; v is the difference of two estimates over
    the period, projected onto null(J).  At a forward singularity the passive
    configuration is not determined by the actuated one, and this estimator
    loses the pose (it keeps the last one when forward kinematics fails).
    """

    name = "naive"

    def __init__(self, robot: ParallelRobot, sensors: Any = None) -> None:
        super().__init__(robot, sensors)
        labels = self.sensors.labels
        missing = [j for j in robot.actuated_names if f"angle:{j}" not in labels]
        if missing:
            raise ControllerError(
                f"the naive estimator needs angle sensors on every actuated joint; "
                f"missing: {', '.join(missing)}"
            )
        self._rows = np.array([labels.index(f"angle:{j}") for j in robot.actuated_names])
        self._last_t = 0.0
        self.failures = 0

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        self._last_t = t
        return super().reset(x0, t)

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        if y is None:
            return self._x
        robot = self.robot
        q_old = self._x[: robot.nq]
        try:
            q = robot.forward_kinematics(np.asarray(y)[self._rows], q_old).q
        except AssemblyError:
            self.failures += 1
            return self._x
        dt = t - self._last_t
        v = robot.difference(q_old, q) / dt if dt > 0 else self._x[robot.nq :]
        self._last_t = t
        j = robot.velocity_jacobian(q)
        v = v - np.linalg.lstsq(j, j @ v, rcond=None)[0]
        self._x = np.concatenate([q, v])
        return self._x


ESTIMATORS = ("kalman", "naive")
"""Names accepted by :func:`make_estimator`."""


def make_estimator(
    robot: ParallelRobot,
    kind: str,
    sensors: Any,
    *,
    equilibrium: Any = None,
    reference: Trajectory | None = None,
    lqr: Any = None,
    process_noise: float = PROCESS_NOISE,
) -> _ManifoldFilter:
    """The estimator ``kind`` (``kalman`` or ``naive``) for a fixed point or a reference."""
    if kind == "naive":
        return NaiveEstimator(robot, sensors)
    if kind != "kalman":
        raise ControllerError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    if reference is not None:
        return TrajectoryKalman(robot, reference, sensors, process_noise=process_noise, lqr=lqr)
    if equilibrium is None:
        raise ControllerError("a Kalman filter needs an equilibrium or a reference")
    return SteadyStateKalman(robot, equilibrium, sensors=sensors, process_noise=process_noise)
