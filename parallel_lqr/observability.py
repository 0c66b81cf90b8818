"""Observability: the dual PBH test of the tangent-space error dynamics.

With U an orthonormal basis of ker F_x (Eq. 15), the estimation error is
e = U^T (x (-) x^) in R^{d_X}, and a filter sees it through

    e_dot = A~ e,   A~ = U_dot^T U + U^T g_x U      (Eqs. 20, 29)
    y - h(x^) = C~ e + w,   C~ = H U

(the same A~ as the LQR's, exact g_x from :mod:`parallel_lqr.dynamics`).  The
dual PBH test, rank [A~ - lambda I; C~] = d_X at every eigenvalue of A~, says
whether the sensors (:mod:`parallel_lqr.sensors`) see every mode; when they do
not, the report names the mode and a sensor that would see it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.description import SensorSpec
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import NotObservableError
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.sensors import Sensors, sensors_for
from parallel_lqr.stabilizability import PBH_TOL
from parallel_lqr.trajectory_lqr import continuous_basis

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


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


def observability_report(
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
    return observability_report(robot, x0, a, c, basis, sensors)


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
    a_all, u_all = linearization if linearization is not None else tangent_along(robot, reference)
    worst: Observability | None = None
    knots = sorted(set(range(0, reference.times.size, max(1, every))) | {reference.times.size - 1})
    for k in knots:
        x = reference.states[k]
        c = sensors.jacobian(x) @ u_all[k]
        margin = pbh_observability(a_all[k], c)[0]
        if worst is None or margin < worst.margin:
            worst = observability_report(
                robot, x, a_all[k], c, u_all[k], sensors, float(reference.times[k])
            )
    assert worst is not None
    return worst


def tangent_along(robot: ParallelRobot, reference: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(A~, U) at every knot: the Procrustes-continuous basis and Eq. (29)."""
    u_all, ud_all = continuous_basis(robot, reference)
    # every knot's derivative at once (one native call where the core serves the robot)
    g_all = dynamics_of(robot).derivatives_along(reference.states, reference.actions).g_x
    a_all = np.empty((reference.times.size, robot.state_dim, robot.state_dim))
    for k, x in enumerate(reference.states):
        g_x = g_all[k]
        if robot.nq != robot.nv:
            g_x = g_x + robot.state_transport(x)
        a_all[k] = ud_all[k].T @ u_all[k] + u_all[k].T @ g_x @ u_all[k]
    return a_all, u_all


def refuse_unobservable(report: Observability, where: str) -> None:
    if not report.observable:
        raise NotObservableError(
            report.message(where), modes=report.unobservable, suggestions=report.seen_by
        )
