"""Benchmarks: what the controllers, the linearisation, the synthesis and the simulator cost.

:func:`run_benchmarks` measures six things, each in one run, and returns one
JSON-ready dictionary; :func:`format_report` turns it into text and
:func:`plot_scaling` draws the scaling study.

1. **Control law**: one evaluation of the trajectory LQR law (Eq. 35), of the
   fixed-point law (Eq. 25) and of computed torque, on the same reference and
   states.
2. **Linearisation**: the exact derivatives of g against central finite
   differences: time and agreement.
3. **Gain synthesis**: a :class:`~parallel_lqr.lqr.TrajectoryLQR` on a 5 s
   reference at 1 kHz knots, with the share of each part (basis, derivatives,
   Riccati), measured inside the real constructor.
4. **Simulation**: the real-time factor of a closed loop (discrete
   fixed-point LQR at 1 kHz, RK4 + projection) and where each step's time
   goes.
5. **Kinematics**: configuration projection and closed-loop forward
   kinematics against ``scipy.optimize.least_squares`` on the same residual
   and against Pinocchio's proximal iteration (its closed-kinematic-chain
   example): time, iterations, agreement.
6. **Scaling**: a generated family of stacked five-bars
   (:func:`five_bar_chain`), nq = 4 k, with the growth exponent of each cost.

Timing protocol.  The machine this runs on is shared and noisy, so every
figure is a set of rounds: each round repeats the call enough times to last
``min_time`` (timeit's calibration), the garbage collector off, and the
result reports the median per-call time with the quartiles and the extremes
over rounds.  Figures compared with each other (LQR against computed torque,
exact against finite differences) are measured in interleaved rounds, and
their ratio is taken round by round.  The BLAS libraries run on one thread
during the run (``threadpoolctl``; see ``blas_threads``): every matrix here
is small, and a multi-threaded OpenBLAS on a loaded two-core machine spends
its time in thread contention.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import math
import os
import platform
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
import scipy
import scipy.linalg
import scipy.optimize
import yaml

from parallel_lqr import lqr as _lqr
from parallel_lqr.ct import ComputedTorque
from parallel_lqr.errors import AssemblyError, ParallelLQRError
from parallel_lqr.lqr import FixedPointLQR, TrajectoryLQR, weights
from parallel_lqr.robot import ASSEMBLY_TOL, ParallelRobot, _min_norm_solve, load_robot
from parallel_lqr.simulation import _rk4, simulate
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory

if TYPE_CHECKING:
    from parallel_lqr.dynamics import Equilibrium

__all__ = [
    "FIVE_BAR",
    "BenchmarkError",
    "TARGETS",
    "KinematicsSolution",
    "ProximalProjector",
    "blas_threads_limited",
    "five_bar_chain",
    "format_report",
    "forward_kinematics",
    "law_samples",
    "machine_info",
    "pinocchio_constraint_dynamics",
    "pinocchio_forward_kinematics",
    "plot_scaling",
    "run_benchmarks",
    "scipy_forward_kinematics",
    "scipy_projection",
    "swing_reference",
]

FIVE_BAR = Path(__file__).resolve().parents[1] / "robots" / "five_bar" / "five_bar.yaml"
"""The paper's five-bar, benchmarked when no robot is given."""

SECTIONS = ("control_law", "linearisation", "synthesis", "simulation", "kinematics", "scaling")

TARGETS: dict[str, tuple[str, float]] = {
    "law_ratio": (">=", 10.0),  # computed torque / trajectory LQR, per call
    "law_time": ("<", 10e-6),  # trajectory LQR per call [s]
    "fd_ratio": (">=", 3.0),  # finite differences / exact derivatives
    "synthesis_time": ("<", 1.0),  # TrajectoryLQR on 5 s at 1 kHz, five-bar [s]
    "real_time_factor": (">=", 20.0),  # closed-loop five-bar simulation
}
"""The performance targets: (comparison, threshold)."""

_RATE = 1000.0  # control rate and knot rate [Hz]


class BenchmarkError(ParallelLQRError, ValueError):
    """The benchmarks were asked for something they cannot do (a bad option value)."""


@dataclass(frozen=True)
class _Settings:
    quick: bool
    repeats: int
    min_time: float  # length of one timing round [s]
    reference_duration: float  # sections 1 and 3 [s]
    simulation_duration: float  # section 4 [s]
    law_samples: int
    derivative_states: int
    kinematics_samples: int
    scaling_sizes: tuple[int, ...]
    scaling_duration: float  # reference of the scaling Riccati [s]
    riccati_budget: float  # predicted time above which a scaling Riccati is skipped [s]

    @classmethod
    def make(cls, repeats: int, quick: bool) -> _Settings:
        if repeats < 1:
            raise BenchmarkError(f"repeats must be at least 1, got {repeats}")
        if quick:
            return cls(True, min(repeats, 3), 0.01, 1.0, 0.5, 200, 2, 10, (1, 2, 3), 0.05, 5.0)
        return cls(
            False, repeats, 0.1, 5.0, 5.0, 1000, 5, 50, (1, 2, 3, 4, 6, 8, 11, 15), 1.0, 30.0
        )


# ------------------------------------------------------------------ timing
def _run(fn: Callable[[], object], loops: int) -> float:
    enabled = gc.isenabled()
    gc.disable()
    try:
        start = time.perf_counter()
        for _ in range(loops):
            fn()
        return time.perf_counter() - start
    finally:
        if enabled:
            gc.enable()


def _measure(
    cases: Mapping[str, Callable[[], object]],
    settings: _Settings,
    calls: Mapping[str, int] | None = None,
) -> dict[str, np.ndarray]:
    """Per-call seconds of each case, one value per round, rounds interleaved.

    ``calls[name]`` is how many evaluations one call of the case performs (a
    batch over samples); the result is divided by it.
    """
    calls = calls or {}
    loops = {}
    for name, fn in cases.items():
        first = _run(fn, 1)  # warm-up and calibration
        loops[name] = max(1, math.ceil(settings.min_time / max(first, 1e-9)))
    out: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(settings.repeats):
        for name, fn in cases.items():
            out[name].append(_run(fn, loops[name]) / (loops[name] * calls.get(name, 1)))
    return {name: np.array(values) for name, values in out.items()}


def _stats(samples: Sequence[float] | np.ndarray, unit: str = "s") -> dict[str, Any]:
    a = np.asarray(samples, dtype=float)
    q1, median, q3 = np.percentile(a, [25, 50, 75])
    return {
        f"median_{unit}": float(median),
        f"q1_{unit}": float(q1),
        f"q3_{unit}": float(q3),
        f"min_{unit}": float(a.min()),
        f"max_{unit}": float(a.max()),
        "rounds": int(a.size),
    }


def _ratio(num: np.ndarray, den: np.ndarray) -> dict[str, Any]:
    return _stats(np.asarray(num) / np.asarray(den), unit="x")


def _target(name: str, value: float, key: str, note: str | None = None) -> dict[str, Any]:
    op, threshold = TARGETS[key]
    met = bool(value >= threshold) if op == ">=" else bool(value < threshold)
    out = {"name": name, "value": float(value), "op": op, "threshold": threshold, "met": met}
    if note:
        out["note"] = note
    return out


# ---------------------------------------------------------------- machine
def machine_info() -> dict[str, Any]:
    """The machine and the software versions the figures were measured with."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable: int | None
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    blas = None
    try:
        info = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas = f"{info.get('name')} {info.get('version')}"
    except Exception:  # numpy < 2 or a build without the record
        pass
    libraries = None
    try:
        import threadpoolctl

        libraries = [
            {
                key: lib.get(key)
                for key in ("internal_api", "version", "architecture", "num_threads")
            }
            for lib in threadpoolctl.threadpool_info()
        ]
    except ImportError:
        pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "blas": blas,
        "blas_libraries": libraries,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "openblas_l2_size": os.environ.get("OPENBLAS_L2_SIZE"),
        "load_average": load,
    }


# ------------------------------------------------------------- references
def swing_reference(
    robot: ParallelRobot,
    duration: float,
    *,
    pose: str | None = None,
    amplitude: float | None = None,
    frequency: float = 0.5,
) -> Trajectory:
    """A dynamically consistent reference: the held pose swung by a sinusoidal torque.

    The closed loop of a discrete (1 kHz) :class:`FixedPointLQR` at ``pose``
    is simulated at 1 kHz with ``amplitude * sin(2 pi f t)`` added to the action (alternating
    signs over the actuators), and the recorded states and actions are the
    reference.  Every knot satisfies the loop closures and the dynamics with
    the action held over the step.

    Parameters
    ----------
    robot:
        The robot.
    duration:
        Length [s].
    pose:
        Pose to swing about (default: the first pose).
    amplitude:
        Torque amplitude [N m]; default a quarter of the largest holding
        torque, at least 0.25 N m.
    frequency:
        Swing frequency [Hz].
    """
    eq = robot.equilibrium(pose)
    hold = FixedPointLQR(robot, eq.x, eq.u, rate=_RATE)
    if amplitude is None:
        amplitude = 0.25 * max(1.0, float(np.abs(eq.u).max()))
    signs = np.where(np.arange(robot.nu) % 2 == 0, 1.0, -1.0)
    offset = amplitude * signs
    omega = 2.0 * np.pi * frequency

    def controller(x: np.ndarray, t: float) -> np.ndarray:
        return hold(x, t) + offset * np.sin(omega * t)

    run = simulate(robot, controller, eq.x, duration, rate=_RATE)
    meta = {"kind": "swing", "amplitude": amplitude, "frequency": frequency}
    return Trajectory(
        run.times, run.states, run.actions, robot.joint_names, robot.actuated_names, meta
    )


def law_samples(
    robot: ParallelRobot,
    reference: Trajectory,
    n: int,
    *,
    seed: int = 0,
    spread: float = 0.02,
) -> list[tuple[np.ndarray, float]]:
    """``n`` random (x, t): t uniform over the reference, x near x0(t), on the manifold.

    The configuration is perturbed by ``spread`` [rad] and the velocity by
    ``5 spread`` [rad/s] (Gaussian), then projected onto the manifold.
    """
    rng = np.random.default_rng(seed)
    out = []
    for t in rng.uniform(reference.times[0], reference.times[-1], n):
        x0, _ = reference.at(float(t))
        dx = np.concatenate(
            [spread * rng.standard_normal(robot.nq), 5 * spread * rng.standard_normal(robot.nv)]
        )
        out.append((robot.project_state(x0 + dx), float(t)))
    return out


# ------------------------------------------------------------- kinematics
@dataclass(frozen=True)
class KinematicsSolution:
    """The result of one kinematics solve.

    Attributes
    ----------
    q:
        The configuration (full, nq) [rad or m].
    iterations:
        Newton (or proximal) iterations taken; for scipy, Jacobian evaluations.
    residual:
        Norm of the loop-closure residual at ``q`` [m or rad].
    """

    q: np.ndarray
    iterations: int
    residual: float


def forward_kinematics(
    robot: ParallelRobot,
    q_actuated: np.ndarray,
    q_guess: np.ndarray | None = None,
    *,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> KinematicsSolution:
    """Closed-loop forward kinematics: actuated joints in, assembled configuration out.

    The actuated coordinates are fixed at ``q_actuated`` and the passive ones
    solved from Phi(q) = 0 by Gauss-Newton on the passive columns Phi_r of the
    constraint Jacobian (minimum-norm steps, halved until the residual
    decreases), starting from ``q_guess`` (the assembly branch that Newton's
    method reaches from there).

    Raises
    ------
    AssemblyError
        When the residual stays above :data:`~parallel_lqr.robot.ASSEMBLY_TOL`
        (the actuated input is outside the workspace, or the guess too far).
    """
    q = np.array(robot.pose() if q_guess is None else q_guess, dtype=float)
    q[robot.actuated_v] = q_actuated
    passive = robot.passive_v
    res = robot.residual(q)
    norm = float(np.linalg.norm(res))
    it = 0
    while norm >= tol and it < max_iter:
        step = _min_norm_solve(robot.constraint_jacobian(q)[:, passive], res)
        alpha = 1.0
        while True:
            trial = q.copy()
            trial[passive] -= alpha * step
            trial_res = robot.residual(trial)
            trial_norm = float(np.linalg.norm(trial_res))
            if trial_norm < norm or alpha < 1e-4:
                break
            alpha *= 0.5
        q, res, norm = trial, trial_res, trial_norm
        it += 1
    if norm > ASSEMBLY_TOL:
        raise AssemblyError(
            robot.description.path,
            None,
            f"forward kinematics did not converge: residual {norm:.3g} after {it} iterations",
            residual=norm,
        )
    return KinematicsSolution(q, it, norm)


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
    """:func:`forward_kinematics` by ``scipy.optimize.least_squares`` on the passive joints."""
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
    """:func:`forward_kinematics` with Pinocchio's proximal projection on a reduced model.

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


def _count_projection_iterations(robot: ParallelRobot, q: np.ndarray) -> int:
    """Gauss-Newton iterations of ``robot.project_configuration`` (one Jacobian each)."""
    count = 0
    original = robot.constraint_jacobian

    def counting(q_: np.ndarray) -> np.ndarray:
        nonlocal count
        count += 1
        return original(q_)

    robot.constraint_jacobian = counting  # type: ignore[method-assign,assignment]
    try:
        robot.project_configuration(q)
    finally:
        del robot.constraint_jacobian
    return count


# ------------------------------------------------------------ generation
_L_PROXIMAL, _L_DISTAL, _BASE = 1.14, 0.9, 0.6472  # the paper's five-bar [m]
_HOME = {  # the five-bar's home pose, elbows out, E 1.5 m above the base centre [rad]
    "a": 1.9798834983170415,
    "b": -1.4510577000764302,
    "c": 1.1617091552727516,
    "d": 1.4510577000764302,
}


def _link(name: str, mass: float, length: float) -> str:
    izz = mass * length**2 / 12.0  # slender bar about its centre
    return (
        f'  <link name="{name}"><inertial><origin xyz="{length / 2} 0 0"/>'
        f'<mass value="{mass}"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="{izz:.6g}" iyz="0" '
        f'izz="{izz:.6g}"/></inertial></link>'
    )


def _revolute(name: str, parent: str, child: str, xyz: tuple[float, float], yaw: float) -> str:
    return (
        f'  <joint name="{name}" type="revolute"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{xyz[0]!r} {xyz[1]!r} 0" rpy="0 0 {yaw!r}"/>'
        '<axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="1000" velocity="30"/>'
        "</joint>"
    )


def five_bar_chain(k: int, directory: str | Path) -> Path:
    """Write a planar stack of ``k`` five-bar loops (URDF + YAML); returns the YAML path.

    Loop 0 is the paper's five-bar on the base (without its end-effector
    load).  Loop i > 0 is the same five-bar whose two base pivots sit on the
    left distal link of loop i - 1, around its tip, in a base frame that is
    horizontal at the ``home`` pose.  Each loop brings 4 joints (2 actuated),
    one point closure (2 independent equations in the plane) and so 2 degrees
    of freedom: nq = 4 k, nu = 2 k, d_X = 4 k, DoF = nu.  At ``home`` every
    loop is in the five-bar's home pose relative to its base, away from any
    singularity.

    Parameters
    ----------
    k:
        Number of loops (at least 1).
    directory:
        Where to write ``chain_<k>.urdf`` and ``chain_<k>.yaml``.
    """
    if k < 1:
        raise BenchmarkError(f"a chain needs at least one loop, got k = {k}")
    directory = Path(directory)
    theta = _HOME["a"] + _HOME["b"]  # angle of a left distal link in its base frame at home
    cos, sin = math.cos(theta), math.sin(theta)
    lines = ['<robot name="five_bar_chain">', '  <link name="base_link"/>']
    actuated: list[str] = []
    closures: list[dict[str, Any]] = []
    home: dict[str, float] = {}
    for i in range(k):
        if i == 0:
            parent, yaw = "base_link", 0.0
            pivots = ((-_BASE / 2, 0.0), (_BASE / 2, 0.0))
        else:
            # base frame at the tip of the previous left distal link, rotated back to horizontal
            parent, yaw = f"left_distal_{i - 1}", -theta
            half = (cos * _BASE / 2, -sin * _BASE / 2)
            pivots = ((_L_DISTAL - half[0], -half[1]), (_L_DISTAL + half[0], half[1]))
        for side, (prox, dist), pivot in zip(
            ("left", "right"), ((f"a{i}", f"b{i}"), (f"c{i}", f"d{i}")), pivots, strict=True
        ):
            lines.append(_link(f"{side}_proximal_{i}", 0.5, _L_PROXIMAL))
            lines.append(_link(f"{side}_distal_{i}", 0.5, _L_DISTAL))
            lines.append(_revolute(prox, parent, f"{side}_proximal_{i}", pivot, yaw))
            lines.append(
                _revolute(dist, f"{side}_proximal_{i}", f"{side}_distal_{i}", (_L_PROXIMAL, 0), 0)
            )
        actuated += [f"a{i}", f"c{i}"]
        closures.append(
            {
                "name": f"tip{i}",
                "type": "point",
                "frame_a": f"left_distal_{i}",
                "offset_a": [_L_DISTAL, 0.0, 0.0],
                "frame_b": f"right_distal_{i}",
                "offset_b": [_L_DISTAL, 0.0, 0.0],
            }
        )
        home.update({f"{j}{i}": value for j, value in _HOME.items()})
    lines.append("</robot>")
    (directory / f"chain_{k}.urdf").write_text("\n".join(lines) + "\n", encoding="utf-8")
    description = {
        "name": f"five_bar_chain_{k}",
        "urdf": f"chain_{k}.urdf",
        "gravity": [0.0, -9.81, 0.0],
        "actuated": actuated,
        "end_effector": f"left_distal_{k - 1}",
        "loop_closures": closures,
        "poses": {"home": home},
    }
    path = directory / f"chain_{k}.yaml"
    path.write_text(yaml.safe_dump(description, sort_keys=False), encoding="utf-8")
    return path


# --------------------------------------------------------------- sections
@dataclass(frozen=True)
class _Case:
    """What the sections of one robot share."""

    robot: ParallelRobot
    equilibrium: Equilibrium
    hold: Trajectory
    swing: Trajectory | None
    swing_error: str | None


def _case(robot: ParallelRobot, settings: _Settings) -> _Case:
    eq = robot.equilibrium(robot.default_pose_name())
    hold = Trajectory.constant(eq.x, eq.u, settings.reference_duration, 1.0 / _RATE)
    try:
        swing, error = swing_reference(robot, settings.reference_duration), None
    except ParallelLQRError as exc:
        swing, error = None, str(exc)
    return _Case(robot, eq, hold, swing, error)


def _bench_control_law(case: _Case, settings: _Settings) -> dict[str, Any]:
    robot = case.robot
    reference = case.swing if case.swing is not None else case.hold
    lqr = TrajectoryLQR(robot, reference)
    ct = ComputedTorque(robot, reference)
    fixed = FixedPointLQR(robot, case.equilibrium.x, case.equilibrium.u)
    samples = law_samples(robot, reference, settings.law_samples)
    eq_x = case.equilibrium.x
    fixed_samples = [(robot.project_state(eq_x + (x - reference.at(t)[0])), t) for x, t in samples]

    def batch(law: Callable[[np.ndarray, float], np.ndarray], points: list) -> Callable[[], None]:
        def run() -> None:
            for x, t in points:
                law(x, t)

        return run

    n = len(samples)
    times = _measure(
        {
            "trajectory_lqr": batch(lqr, samples),
            "computed_torque": batch(ct, samples),
            "fixed_point_lqr": batch(fixed, fixed_samples),
        },
        settings,
        dict.fromkeys(("trajectory_lqr", "computed_torque", "fixed_point_lqr"), n),
    )
    ratio = _ratio(times["computed_torque"], times["trajectory_lqr"])
    lqr_time = float(np.median(times["trajectory_lqr"]))
    return {
        "reference": reference.meta.get("kind", "hold"),
        "reference_duration_s": reference.duration,
        "knots": int(reference.times.size),
        "samples": n,
        "timings": {name: _stats(values) for name, values in times.items()},
        "ratios": {"computed_torque/trajectory_lqr": ratio},
        "targets": [
            _target("computed torque / trajectory LQR", ratio["median_x"], "law_ratio"),
            _target("trajectory LQR per call [s]", lqr_time, "law_time"),
        ],
    }


def _random_states(
    robot: ParallelRobot, eq: Equilibrium, n: int, seed: int = 1
) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = robot.project_configuration(eq.x[: robot.nq] + 0.1 * rng.standard_normal(robot.nq))
        x = robot.project_state(np.concatenate([q, 0.5 * rng.standard_normal(robot.nv)]))
        out.append((x, eq.u + rng.standard_normal(robot.nu)))
    return out


def _bench_linearisation(case: _Case, settings: _Settings) -> dict[str, Any]:
    robot = case.robot
    dyn = robot.dynamics
    states = _random_states(robot, case.equilibrium, settings.derivative_states)
    worst = {"g_x": 0.0, "g_u": 0.0, "g_x_tangent": 0.0}
    for x, u in states:
        exact, fd = dyn.derivatives(x, u), dyn.finite_difference_derivatives(x, u)
        basis = tangent_basis(robot.state_constraint_jacobian(x))
        for key, a, b in (
            ("g_x", exact.g_x, fd.g_x),
            ("g_u", exact.g_u, fd.g_u),
            ("g_x_tangent", exact.g_x @ basis, fd.g_x @ basis),
        ):
            worst[key] = max(worst[key], float(np.abs(a - b).max() / np.abs(a).max()))

    def batch(fn: Callable[[np.ndarray, np.ndarray], object]) -> Callable[[], None]:
        def run() -> None:
            for x, u in states:
                fn(x, u)

        return run

    n = len(states)
    times = _measure(
        {
            "exact": batch(dyn.derivatives),
            "finite_differences": batch(dyn.finite_difference_derivatives),
            "g": batch(dyn.g),
        },
        settings,
        dict.fromkeys(("exact", "finite_differences", "g"), n),
    )
    ratio = _ratio(times["finite_differences"], times["exact"])
    return {
        "states": n,
        "g_evaluations_per_fd": 2 * (robot.nx + robot.nu) + 1,
        "timings": {name: _stats(values) for name, values in times.items()},
        "ratios": {"finite_differences/exact": ratio},
        "max_relative_difference": worst,
        "targets": [_target("finite differences / exact", ratio["median_x"], "fd_ratio")],
    }


def _instrumented_synthesis(
    robot: ParallelRobot, reference: Trajectory, **kwargs: Any
) -> tuple[TrajectoryLQR, dict[str, float]]:
    """Build a TrajectoryLQR, timing its parts inside the real constructor.

    The module-level ``continuous_basis`` and ``_riccati_backward`` of
    :mod:`parallel_lqr.lqr`, and the robot's ``dynamics.derivatives``, are
    wrapped with timers for the duration of the call.
    """
    parts = {"basis": 0.0, "linearisation": 0.0, "riccati": 0.0}

    def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kw: Any) -> Any:
            start = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                parts[name] += time.perf_counter() - start

        return wrapper

    dyn = robot.dynamics
    saved = (_lqr.continuous_basis, _lqr._riccati_backward)
    _lqr.continuous_basis = timed("basis", saved[0])
    _lqr._riccati_backward = timed("riccati", saved[1])
    dyn.derivatives = timed("linearisation", dyn.derivatives)  # type: ignore[method-assign,assignment]
    try:
        start = time.perf_counter()
        controller = TrajectoryLQR(robot, reference, **kwargs)
        parts["total"] = time.perf_counter() - start
    finally:
        _lqr.continuous_basis, _lqr._riccati_backward = saved
        del dyn.derivatives
    parts["other"] = parts["total"] - parts["basis"] - parts["linearisation"] - parts["riccati"]
    return controller, parts


def _bench_synthesis(case: _Case, settings: _Settings) -> dict[str, Any]:
    robot = case.robot
    out: dict[str, Any] = {"references": {}, "targets": []}
    references = [("hold", case.hold)]
    if case.swing is not None:
        references.append(("swing", case.swing))
    for name, reference in references:
        rounds = []
        for _ in range(settings.repeats):
            gc.collect()
            rounds.append(_instrumented_synthesis(robot, reference)[1])
        totals = np.array([r["total"] for r in rounds])
        entry: dict[str, Any] = {
            "duration_s": reference.duration,
            "knots": int(reference.times.size),
            "total": _stats(totals),
            "parts": {},
        }
        for part in ("basis", "linearisation", "riccati", "other"):
            values = np.array([r[part] for r in rounds])
            entry["parts"][part] = {
                **_stats(values),
                "share": float(np.median(values / totals)),
                "per_knot_s": float(np.median(values)) / reference.times.size,
            }
        out["references"][name] = entry
        if robot.name == "five_bar":
            # every part is a loop over the knots: scale to the 5 s of the target
            knots_5s = int(round(5.0 * _RATE)) + 1
            scale = knots_5s / reference.times.size
            note = (
                None
                if abs(scale - 1.0) < 1e-9
                else f"extrapolated linearly in knots from the {reference.duration:g} s reference"
            )
            out["targets"].append(
                _target(
                    f"TrajectoryLQR synthesis on 5 s, {name} reference [s]",
                    entry["total"]["median_s"] * scale,
                    "synthesis_time",
                    note,
                )
            )
    return out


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
    cmodels = ProximalProjector.for_robot(robot).cmodels
    cdatas = [c.createData() for c in cmodels]
    pin.initConstraintDynamics(model, data, cmodels, cdatas)
    settings = pin.ProximalSettings(1e-12, 1e-8, 10)  # mu = 0 gives NaN on planar loops
    nq = robot.nq

    def accel(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.constraintDynamics(model, data, x[:nq], x[nq:], tau, cmodels, cdatas, settings)

    return accel


def _bench_simulation(robot: ParallelRobot, settings: _Settings) -> dict[str, Any]:
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    eq = robot.equilibrium(pose)
    controller = FixedPointLQR(robot, eq.x, eq.u, rate=_RATE)  # designed for the 1 kHz hold
    rng = np.random.default_rng(2)
    x0 = robot.project_state(
        eq.x + np.concatenate([0.01 * rng.standard_normal(robot.nq), np.zeros(robot.nv)])
    )
    duration = settings.simulation_duration
    steps = int(round(duration * _RATE))
    elapsed, drift = [], 0.0
    simulate(robot, controller, x0, min(duration, 0.05))  # warm-up
    for _ in range(settings.repeats):
        gc.collect()
        start = time.perf_counter()
        run = simulate(robot, controller, x0, duration, rate=_RATE)
        elapsed.append(time.perf_counter() - start)
        drift = max(drift, float(run.residuals.max()))
    elapsed_arr = np.array(elapsed)
    rtf = duration / elapsed_arr

    # where one step's time goes: the same calls, timed alone at the start state
    dyn = robot.dynamics
    u = controller(x0, 0.0)
    h = 1.0 / _RATE
    x1 = _rk4(dyn, x0, u, h, {})
    parts = _measure(
        {
            "rk4_step (4 g)": lambda: _rk4(dyn, x0, u, h, {}),
            "g": lambda: dyn.g(x0, u),
            "project_state": lambda: robot.project_state(x1),
            "drift_check": lambda: np.linalg.norm(robot.state_constraint(x1)),
            "controller": lambda: controller(x0, 0.0),
        },
        settings,
    )
    floor: dict[str, Any] = {}
    try:
        accel = pinocchio_constraint_dynamics(robot)
        tau = robot.S @ u
        ours = dyn.g(x0, u)[robot.nq :]
        floor["pin_constraint_dynamics"] = _stats(
            _measure({"cd": lambda: accel(x0, tau)}, settings)["cd"]
        )
        floor["max_abs_difference_to_g"] = float(np.abs(accel(x0, tau) - ours).max())
    except (RuntimeError, ValueError) as exc:  # a closure Pinocchio cannot express
        floor["error"] = str(exc)
    per_step = float(np.median(elapsed_arr)) / steps
    g_time = float(np.median(parts["g"]))
    floor_time = (
        floor["pin_constraint_dynamics"]["median_s"] if "pin_constraint_dynamics" in floor else None
    )
    breakdown = {name: _stats(values) for name, values in parts.items()}
    accounted = sum(
        float(np.median(parts[name]))
        for name in ("rk4_step (4 g)", "project_state", "drift_check", "controller")
    )
    out: dict[str, Any] = {
        "pose": pose,
        "duration_s": duration,
        "steps": steps,
        "rate_hz": _RATE,
        "integrator": "RK4, 1 substep, projection after each step",
        "wall_time": _stats(elapsed_arr),
        "real_time_factor": _stats(rtf, unit="x"),
        "per_step_s": per_step,
        "max_drift": drift,
        "step_breakdown": breakdown,
        "unaccounted_per_step_s": per_step - accounted,
        "floor": floor,
        # what the real-time factor would be with only the 4 evaluations of g per step,
        # and with g replaced by one pin.constraintDynamics call (the rest unchanged)
        "rtf_bound_g_only": 1.0 / (_RATE * 4 * g_time),
        "rtf_estimate_pinocchio_g": (
            1.0 / (_RATE * (per_step - 4 * (g_time - floor_time)))
            if floor_time is not None
            else None
        ),
        "targets": [],
    }
    if robot.name == "five_bar":
        out["targets"].append(
            _target(
                "closed-loop real-time factor",
                out["real_time_factor"]["median_x"],
                "real_time_factor",
            )
        )
    return out


def _bench_kinematics(robot: ParallelRobot, settings: _Settings) -> dict[str, Any]:
    rng = np.random.default_rng(3)
    q0 = robot.pose()
    n = settings.kinematics_samples
    starts = [q0 + 0.05 * rng.standard_normal(robot.nq) for _ in range(n)]
    projector = ProximalProjector.for_robot(robot)

    def package(q: np.ndarray) -> KinematicsSolution:
        p = robot.project_configuration(q)
        return KinematicsSolution(p, 0, float(np.linalg.norm(robot.residual(p))))

    projection_methods: dict[str, Callable[[np.ndarray], KinematicsSolution]] = {
        "package": package,
        "scipy_least_squares": lambda q: scipy_projection(robot, q),
        "pinocchio_proximal": lambda q: projector.solve(q),
    }
    projection = _compare_solvers(projection_methods, starts, settings)
    projection["package"]["iterations_mean"] = float(
        np.mean([_count_projection_iterations(robot, q) for q in starts])
    )
    _distances(projection, "package")

    actuated = [q0[robot.actuated_v] + 0.05 * rng.standard_normal(robot.nu) for _ in range(n)]
    fk_methods: dict[str, Callable[[np.ndarray], KinematicsSolution]] = {
        "package_gauss_newton": lambda a: forward_kinematics(robot, a, q0),
        "scipy_least_squares": lambda a: scipy_forward_kinematics(robot, a, q0),
        "pinocchio_proximal_reduced": lambda a: pinocchio_forward_kinematics(robot, a, q0),
    }
    fk = _compare_solvers(fk_methods, actuated, settings)
    _distances(fk, "package_gauss_newton")
    # the reduction alone, to split the Pinocchio figure
    locked = [robot.model.getJointId(name) for name in robot.actuated_names]
    reduce_times = _measure(
        {
            "reduce": lambda: ProximalProjector.for_robot(
                robot, pin.buildReducedModel(robot.model, locked, q0)
            )
        },
        settings,
    )["reduce"]
    fk["pinocchio_proximal_reduced"]["model_reduction"] = _stats(reduce_times)
    return {
        "samples": n,
        "perturbation_rad": 0.05,
        "tolerance": 1e-12,
        "projection": projection,
        "forward_kinematics": fk,
        "targets": [],
    }


def _compare_solvers(
    methods: Mapping[str, Callable[[np.ndarray], KinematicsSolution]],
    inputs: list[np.ndarray],
    settings: _Settings,
) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, fn in methods.items():
        try:
            sols = [fn(p) for p in inputs]
        except (ParallelLQRError, RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            out[name] = {"error": str(exc)}
            continue
        out[name] = {
            "solutions": sols,
            "iterations_mean": float(np.mean([s.iterations for s in sols])),
            "max_residual": float(max(s.residual for s in sols)),
        }

    def batch(fn: Callable[[np.ndarray], KinematicsSolution]) -> Callable[[], None]:
        def run() -> None:
            for p in inputs:
                fn(p)

        return run

    ok = [name for name in methods if "error" not in out[name]]
    times = _measure(
        {name: batch(methods[name]) for name in ok},
        settings,
        dict.fromkeys(ok, len(inputs)),
    )
    for name in ok:
        out[name]["time"] = _stats(times[name])
    return out


def _distances(results: dict[str, dict[str, Any]], reference: str) -> None:
    """Max |q - q_reference| over samples, then drop the solutions (not JSON)."""
    ref = results[reference].get("solutions")
    for entry in results.values():
        sols = entry.pop("solutions", None)
        if sols is not None and ref is not None:
            entry[f"max_distance_to_{reference}"] = float(
                max(np.abs(s.q - r.q).max() for s, r in zip(sols, ref, strict=True))
            )


def _fit_exponent(n: Sequence[float], t: Sequence[float | None]) -> float | None:
    """Slope of log t against log n (least squares), over the sizes that have a figure."""
    pts = [(a, b) for a, b in zip(n, t, strict=True) if b is not None and b > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


SCALING_SERIES = {
    "derivatives": "exact g_x, g_u (derivatives), per call",
    "basis_per_knot": "tangent basis (continuous_basis), per knot",
    "linearisation_per_knot": "derivatives + basis, per knot",
    "riccati_per_knot": "Riccati backward pass, per knot",
    "care": "CARE (solve_continuous_are), per solve",
    "g": "forward dynamics g(x, u), per call",
    "trajectory_lqr_law": "trajectory LQR law, per call",
    "fixed_point_lqr_law": "fixed-point LQR law, per call",
    "computed_torque_law": "computed-torque law, per call",
}
"""The figures of the scaling study, per size."""


def _predict(history: Sequence[tuple[int, float]], d: int) -> float:
    """Riccati time at size d, extrapolated with the last measured exponent (in [3, 6])."""
    if not history:
        return 0.0
    exponent = 4.0
    if len(history) >= 2:
        (d0, t0), (d1, t1) = history[-2], history[-1]
        exponent = math.log(t1 / t0) / math.log(d1 / d0)
    exponent = min(6.0, max(3.0, exponent))
    return history[-1][1] * (d / history[-1][0]) ** exponent


def _scaling_cases(
    robot: ParallelRobot, settings: _Settings, seed: int
) -> tuple[dict[str, Callable[[], object]], dict[str, int], Callable[[], object]]:
    """The timed calls at one size: per-call cases, their batch sizes, and the Riccati pass."""
    eq = robot.dynamics.equilibrium(robot.pose("home"))
    x, u = eq.x, eq.u
    fixed = FixedPointLQR(robot, eq.x, eq.u)
    res = fixed.result
    short = Trajectory.constant(x, u, 2.0 / _RATE, 1.0 / _RATE)
    lqr = TrajectoryLQR(robot, short)  # the law's cost does not depend on the knots
    ct = ComputedTorque(robot, x)
    basis_ref = Trajectory.constant(x, u, min(settings.scaling_duration, 0.05), 1.0 / _RATE)
    samples = law_samples(robot, short, 50, seed=seed)

    def laws(law: Callable[[np.ndarray, float], np.ndarray]) -> Callable[[], None]:
        def run() -> None:
            for xs, t in samples:
                law(xs, t)

        return run

    cases: dict[str, Callable[[], object]] = {
        "derivatives": lambda: robot.dynamics.derivatives(x, u),
        "basis_per_knot": lambda: _lqr.continuous_basis(robot, basis_ref),
        "care": lambda: scipy.linalg.solve_continuous_are(res.A, res.B, res.Q, res.R),
        "g": lambda: robot.dynamics.g(x, u),
        "trajectory_lqr_law": laws(lqr),
        "fixed_point_lqr_law": laws(fixed),
        "computed_torque_law": laws(ct),
    }
    calls = {
        "basis_per_knot": int(basis_ref.times.size),
        "trajectory_lqr_law": len(samples),
        "fixed_point_lqr_law": len(samples),
        "computed_torque_law": len(samples),
    }
    # Riccati over the scaling reference from Q~(tf), so that S has a transient
    d = robot.state_dim
    n_knots = int(round(settings.scaling_duration * _RATE)) + 1
    times = np.arange(n_knots) / _RATE
    q_w, r_w = weights(robot)
    q_t = res.U.T @ q_w @ res.U
    a_all = np.broadcast_to(res.A, (n_knots, d, d))
    b_all = np.broadcast_to(res.B, (n_knots, d, robot.nu))
    q_all = np.broadcast_to(q_t, (n_knots, d, d))

    def riccati() -> object:
        return _lqr._riccati_backward(times, a_all, b_all, q_all, r_w, q_t)

    return cases, calls, riccati


def _bench_scaling(settings: _Settings, log: Callable[[str], None]) -> dict[str, Any]:
    """Costs on the stacked five-bars; rounds interleave all sizes, so load bursts spread out."""
    rows: list[dict[str, Any]] = []
    cases: dict[str, Callable[[], object]] = {}
    calls: dict[str, int] = {}
    riccati: dict[str, Callable[[], object]] = {}
    riccati_calls: dict[str, int] = {}
    history: list[tuple[int, float]] = []  # (d_X, one Riccati pass [s])
    n_knots = int(round(settings.scaling_duration * _RATE)) + 1
    with tempfile.TemporaryDirectory(prefix="parallel-lqr-bench-") as tmp:
        for k in settings.scaling_sizes:
            robot = load_robot(five_bar_chain(k, tmp))
            log(f"scaling: {robot.name} (nq {robot.nq})")
            q = robot.pose("home")
            size_cases, size_calls, size_riccati = _scaling_cases(robot, settings, seed=k)
            cases.update({f"{k}:{name}": fn for name, fn in size_cases.items()})
            calls.update({f"{k}:{name}": n for name, n in size_calls.items()})
            row: dict[str, Any] = {
                "k": k,
                "nq": robot.nq,
                "nu": robot.nu,
                "d_X": robot.state_dim,
                "dof": robot.nv - robot.constraint_rank,
                "mobility_ok": robot.nv - robot.constraint_rank == robot.nu,
                "assembly_residual": float(np.linalg.norm(robot.residual(q))),
                "singularity_measure": robot.singularity_measure(q),
                "riccati_knots": n_knots,
            }
            predicted = _predict(history, robot.state_dim)
            if predicted > settings.riccati_budget:
                row["riccati_skipped"] = (
                    f"predicted {predicted:.0f} s > budget {settings.riccati_budget:g} s, "
                    "extrapolated from the smaller sizes"
                )
            else:
                history.append((robot.state_dim, _run(size_riccati, 1)))
                riccati[f"{k}"] = size_riccati
                riccati_calls[f"{k}"] = n_knots
            rows.append(row)
        log("scaling: timing rounds")
        times = _measure(cases, settings, calls)
        long = dataclasses.replace(settings, min_time=0.0)  # one pass per round
        riccati_times = _measure(riccati, long, riccati_calls)
    for row in rows:
        k = row["k"]
        row["timings"] = {
            name: _stats(times[f"{k}:{name}"]) for name in SCALING_SERIES if f"{k}:{name}" in times
        }
        row["timings"]["linearisation_per_knot"] = {
            "median_s": row["timings"]["derivatives"]["median_s"]
            + row["timings"]["basis_per_knot"]["median_s"]
        }
        row["timings"]["riccati_per_knot"] = (
            _stats(riccati_times[f"{k}"]) if f"{k}" in riccati_times else None
        )
    nq = [r["nq"] for r in rows]
    fits: dict[str, Any] = {}
    for series in SCALING_SERIES:
        values = []
        for r in rows:
            figure = r["timings"].get(series)
            values.append(figure["median_s"] if figure else None)
        tail = [v if i >= len(rows) - 4 else None for i, v in enumerate(values)]
        fits[series] = {
            "exponent_all": _fit_exponent(nq, values),
            "exponent_tail": _fit_exponent(nq, tail) if len(rows) > 4 else None,
        }
    return {
        "family": "planar stack of k five-bar loops (five_bar_chain): nq = d_X = 4 k, nu = 2 k",
        "sizes": list(settings.scaling_sizes),
        "riccati_reference_s": settings.scaling_duration,
        "series": SCALING_SERIES,
        "rows": rows,
        "fits": fits,
    }


# --------------------------------------------------------------- driver
def run_benchmarks(
    robot_paths: list[str] | None = None,
    *,
    repeats: int = 5,
    quick: bool = False,
    sections: Sequence[str] | None = None,
    blas_threads: int | None = 1,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the benchmarks and return the figures as one JSON-ready dictionary.

    Parameters
    ----------
    robot_paths:
        Robot descriptions (YAML) for sections 1-5; default the five-bar.
        Section 4 holds the pose ``upright`` where the robot has one, else
        its first pose; the other sections use the first pose.
    repeats:
        Timing rounds per figure (at least 1).
    quick:
        Shorter references (1 s), a 0.5 s simulation, at most 3 rounds, and
        the scaling family up to k = 3: well under a minute, for CI.
    sections:
        Subset of ``("control_law", "linearisation", "synthesis",
        "simulation", "kinematics", "scaling")``; default all.
    blas_threads:
        Threads of the BLAS libraries during the run (with ``threadpoolctl``):
        1 by default, since every matrix here is small and a multi-threaded
        OpenBLAS on a loaded machine spends its time in thread contention;
        ``None`` leaves them as they are.  Recorded under ``machine``.
    log:
        Called with a line of progress before each part.

    Returns
    -------
    dict
        ``machine``, ``settings``, ``robots`` (one entry per robot, one key
        per section), ``scaling`` and ``elapsed_s``.  Times are in seconds,
        as medians with quartiles and extremes over rounds; each section
        lists its ``targets`` with ``met`` true or false.
    """
    chosen = tuple(SECTIONS if sections is None else sections)
    unknown = [s for s in chosen if s not in SECTIONS]
    if unknown:
        raise BenchmarkError(
            f"unknown section(s) {', '.join(map(repr, unknown))}; sections are: "
            f"{', '.join(SECTIONS)}"
        )
    settings = _Settings.make(repeats, quick)
    with blas_threads_limited(blas_threads) as applied:
        return _run_all(robot_paths, settings, chosen, applied, log or (lambda _msg: None))


@contextlib.contextmanager
def blas_threads_limited(threads: int | None) -> Iterator[str]:
    """Limit the BLAS libraries to ``threads`` threads inside the block (``threadpoolctl``).

    Yields what was applied: the number, ``"unchanged"`` for ``None``, or a
    note when ``threadpoolctl`` is not installed (nothing is changed then).
    """
    if threads is None:
        yield "unchanged"
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield f"{threads} asked, not applied (threadpoolctl missing)"
        return
    with threadpool_limits(limits=threads, user_api="blas"):
        yield str(threads)


def _run_all(
    robot_paths: list[str] | None,
    settings: _Settings,
    chosen: tuple[str, ...],
    blas_threads: str,
    say: Callable[[str], None],
) -> dict[str, Any]:
    start = time.perf_counter()
    out: dict[str, Any] = {
        "machine": {**machine_info(), "blas_threads": blas_threads},
        "settings": {
            "quick": settings.quick,
            "repeats": settings.repeats,
            "round_s": settings.min_time,
            "reference_duration_s": settings.reference_duration,
            "knot_rate_hz": _RATE,
            "simulation_duration_s": settings.simulation_duration,
            "law_samples": settings.law_samples,
            "derivative_states": settings.derivative_states,
            "kinematics_samples": settings.kinematics_samples,
            "scaling_sizes": list(settings.scaling_sizes),
            "sections": list(chosen),
        },
        "targets": {key: {"op": op, "threshold": thr} for key, (op, thr) in TARGETS.items()},
        "robots": [],
    }
    per_robot = [s for s in chosen if s != "scaling"]
    for path in robot_paths or ([str(FIVE_BAR)] if per_robot else []):
        if not per_robot:
            break
        robot = load_robot(path)
        entry: dict[str, Any] = {
            "robot": robot.name,
            "path": str(path),
            "nq": robot.nq,
            "nu": robot.nu,
            "d_X": robot.state_dim,
        }
        say(f"{robot.name}: references")
        try:
            case = _case(robot, settings)
        except ParallelLQRError as exc:  # no holding equilibrium at the first pose
            entry["error"] = str(exc)
            out["robots"].append(entry)
            continue
        if case.swing_error:
            entry["swing_error"] = case.swing_error
        runners: dict[str, Callable[[], dict[str, Any]]] = {
            "control_law": lambda: _bench_control_law(case, settings),
            "linearisation": lambda: _bench_linearisation(case, settings),
            "synthesis": lambda: _bench_synthesis(case, settings),
            "simulation": lambda: _bench_simulation(robot, settings),
            "kinematics": lambda: _bench_kinematics(robot, settings),
        }
        for name in per_robot:
            say(f"{robot.name}: {name}")
            try:
                entry[name] = runners[name]()
            except ParallelLQRError as exc:
                entry[name] = {"error": str(exc), "targets": []}
        out["robots"].append(entry)
    if "scaling" in chosen:
        out["scaling"] = _bench_scaling(settings, say)
    out["elapsed_s"] = time.perf_counter() - start
    return out


# --------------------------------------------------------------- report
def _fmt(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if abs(seconds) >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds * 1e9:.3g} ns"


def _fmt_t(stats: Mapping[str, Any] | None) -> str:
    if not stats:
        return "-"
    return (
        f"{_fmt(stats['median_s'])} [{_fmt(stats['min_s'])} .. {_fmt(stats['max_s'])}]"
        if "min_s" in stats
        else _fmt(stats["median_s"])
    )


def _fmt_x(stats: Mapping[str, Any]) -> str:
    return f"{stats['median_x']:.3g}x [{stats['min_x']:.3g} .. {stats['max_x']:.3g}]"


def _fmt_targets(targets: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = []
    for t in targets:
        verdict = "met" if t["met"] else "NOT MET"
        value = _fmt(t["value"]) if "[s]" in t["name"] else f"{t['value']:.3g}"
        threshold = _fmt(t["threshold"]) if "[s]" in t["name"] else f"{t['threshold']:g}"
        note = f" ({t['note']})" if t.get("note") else ""
        lines.append(f"  target {t['name']} {t['op']} {threshold}: {value} -> {verdict}{note}")
    return lines


def format_report(results: Mapping[str, Any]) -> str:
    """A readable text report of :func:`run_benchmarks` output."""
    m, s = results["machine"], results["settings"]
    lines = [
        f"parallel_lqr benchmarks ({'quick' if s['quick'] else 'full'} run, "
        f"{s['repeats']} rounds per figure; median [min .. max] over rounds)",
        f"machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, pin {m['pinocchio']}, BLAS {m['blas']}; "
        f"BLAS threads {m.get('blas_threads', 'unchanged')}; "
        f"OPENBLAS_CORETYPE {m['openblas_coretype'] or 'unset'}; load average {m['load_average']}",
    ]
    for r in results["robots"]:
        lines.append("")
        lines.append(f"== {r['robot']} (nq {r['nq']}, nu {r['nu']}, d_X {r['d_X']}) ==")
        if "error" in r:
            lines.append(f"  error: {r['error']}")
        if "swing_error" in r:
            lines.append(f"  swing reference failed ({r['swing_error']}); the hold one is used")
        for section, title in (
            ("control_law", "1. Control law, per call"),
            ("linearisation", "2. Linearisation, per call"),
            ("synthesis", "3. Gain synthesis (TrajectoryLQR)"),
            ("simulation", "4. Closed-loop simulation"),
            ("kinematics", "5. Kinematics, per call"),
        ):
            if section not in r:
                continue
            sec = r[section]
            lines.append(title)
            if "error" in sec:
                lines.append(f"  error: {sec['error']}")
                continue
            lines += _SECTION_FORMATTERS[section](sec)
            lines += _fmt_targets(sec.get("targets", []))
    if "scaling" in results:
        lines.append("")
        lines += _format_scaling(results["scaling"])
    lines.append("")
    lines.append(f"elapsed {results['elapsed_s']:.1f} s")
    return "\n".join(lines)


def _format_law(sec: Mapping[str, Any]) -> list[str]:
    t = sec["timings"]
    return [
        f"  reference: {sec['reference']}, {sec['reference_duration_s']:g} s, {sec['knots']} "
        f"knots; {sec['samples']} random (x, t)",
        f"  trajectory LQR   {_fmt_t(t['trajectory_lqr'])}",
        f"  fixed-point LQR  {_fmt_t(t['fixed_point_lqr'])}",
        f"  computed torque  {_fmt_t(t['computed_torque'])}",
        f"  CT / LQR         {_fmt_x(sec['ratios']['computed_torque/trajectory_lqr'])}",
    ]


def _format_lin(sec: Mapping[str, Any]) -> list[str]:
    t, d = sec["timings"], sec["max_relative_difference"]
    return [
        f"  exact            {_fmt_t(t['exact'])}",
        f"  central FD       {_fmt_t(t['finite_differences'])} "
        f"({sec['g_evaluations_per_fd']} evaluations of g)",
        f"  g alone          {_fmt_t(t['g'])}",
        f"  FD / exact       {_fmt_x(sec['ratios']['finite_differences/exact'])}",
        f"  agreement over {sec['states']} states: max relative difference g_x {d['g_x']:.2g}, "
        f"g_u {d['g_u']:.2g}, g_x U {d['g_x_tangent']:.2g}",
    ]


def _format_synthesis(sec: Mapping[str, Any]) -> list[str]:
    lines = []
    for name, e in sec["references"].items():
        p = e["parts"]
        shares = ", ".join(
            f"{part} {p[part]['share'] * 100:.0f}% ({_fmt(p[part]['median_s'])}, "
            f"{_fmt(p[part]['per_knot_s'])}/knot)"
            for part in ("basis", "linearisation", "riccati", "other")
        )
        lines.append(
            f"  {name}: {e['duration_s']:g} s, {e['knots']} knots: total {_fmt_t(e['total'])}"
        )
        lines.append(f"    {shares}")
    return lines


def _format_simulation(sec: Mapping[str, Any]) -> list[str]:
    b = sec["step_breakdown"]
    lines = [
        f"  {sec['duration_s']:g} s at {sec['pose']}, {sec['rate_hz']:g} Hz, {sec['integrator']}",
        f"  wall time {_fmt_t(sec['wall_time'])}; real-time factor "
        f"{_fmt_x(sec['real_time_factor'])}; {_fmt(sec['per_step_s'])} per step; "
        f"max drift {sec['max_drift']:.2g}",
        "  one step, parts timed alone: "
        + ", ".join(f"{name} {_fmt(v['median_s'])}" for name, v in b.items())
        + f"; rest of the loop {_fmt(sec['unaccounted_per_step_s'])}",
    ]
    floor = sec["floor"]
    if "pin_constraint_dynamics" in floor:
        lines.append(
            f"  floor: pin.constraintDynamics {_fmt(floor['pin_constraint_dynamics']['median_s'])}"
            f" per call (|a - g| {floor['max_abs_difference_to_g']:.2g})"
        )
    lines.append(
        f"  real-time factor bound with 4 g per step and nothing else: "
        f"{sec['rtf_bound_g_only']:.3g}x; estimate with g = pin.constraintDynamics: "
        + (
            "-"
            if sec["rtf_estimate_pinocchio_g"] is None
            else f"{sec['rtf_estimate_pinocchio_g']:.3g}x"
        )
    )
    return lines


def _format_kinematics(sec: Mapping[str, Any]) -> list[str]:
    lines = [f"  {sec['samples']} samples, perturbation {sec['perturbation_rad']:g} rad"]
    for group, title in (("projection", "projection"), ("forward_kinematics", "forward kin.")):
        lines.append(f"  {title}:")
        for name, e in sec[group].items():
            if "error" in e:
                lines.append(f"    {name:28s} error: {e['error']}")
                continue
            dist = next((v for k, v in e.items() if k.startswith("max_distance_to_")), None)
            extra = ""
            if "model_reduction" in e:
                extra = f"; of which model reduction {_fmt(e['model_reduction']['median_s'])}"
            lines.append(
                f"    {name:28s} {_fmt_t(e['time'])}, {e['iterations_mean']:.2f} it, "
                f"residual <= {e['max_residual']:.1g}, max |dq| "
                f"{'-' if dist is None else f'{dist:.1g}'}{extra}"
            )
    return lines


_SECTION_FORMATTERS: dict[str, Callable[[Mapping[str, Any]], list[str]]] = {
    "control_law": _format_law,
    "linearisation": _format_lin,
    "synthesis": _format_synthesis,
    "simulation": _format_simulation,
    "kinematics": _format_kinematics,
}


def _format_scaling(sec: Mapping[str, Any]) -> list[str]:
    keys = (
        "derivatives",
        "basis_per_knot",
        "riccati_per_knot",
        "care",
        "trajectory_lqr_law",
        "fixed_point_lqr_law",
        "computed_torque_law",
    )
    heads = ("deriv", "basis/knot", "Riccati/knot", "CARE", "traj law", "fixed law", "CT law")
    lines = [f"6. Scaling: {sec['family']}"]
    lines.append(f"  {'k':>3} {'nq':>4} {'d_X':>4} " + " ".join(f"{h:>12}" for h in heads))
    for r in sec["rows"]:
        cells = [_fmt((r["timings"].get(key) or {}).get("median_s")) for key in keys]
        flag = "" if r["mobility_ok"] else "  (mobility != nu!)"
        lines.append(
            f"  {r['k']:>3} {r['nq']:>4} {r['d_X']:>4} "
            + " ".join(f"{c:>12}" for c in cells)
            + flag
        )
    fits = sec["fits"]

    def exp(key: str, which: str) -> str:
        v = fits[key][which]
        return "-" if v is None else f"{v:.2f}"

    lines.append(
        "  growth exponent (all sizes)  " + " ".join(f"{exp(k, 'exponent_all'):>12}" for k in keys)
    )
    lines.append(
        "  growth exponent (last 4)     " + " ".join(f"{exp(k, 'exponent_tail'):>12}" for k in keys)
    )
    skipped = [r for r in sec["rows"] if r.get("riccati_skipped")]
    if skipped:
        lines.append(
            "  Riccati skipped for k = "
            + ", ".join(str(r["k"]) for r in skipped)
            + f": {skipped[0]['riccati_skipped']}"
        )
    return lines


def plot_scaling(results: Mapping[str, Any], path: str | Path) -> Path:
    """Draw the scaling study (log-log time against nq = d_X) into an image file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sec = results["scaling"]
    rows = sec["rows"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for key, label in SCALING_SERIES.items():
        if key == "linearisation_per_knot":
            continue
        pts = [(r["nq"], r["timings"][key]["median_s"]) for r in rows if r["timings"].get(key)]
        if not pts:
            continue
        slope = sec["fits"][key]["exponent_tail"] or sec["fits"][key]["exponent_all"]
        suffix = "" if slope is None else f" (slope {slope:.1f})"
        ax.loglog(*zip(*pts, strict=True), "o-", label=label + suffix)
    ax.set_xticks([r["nq"] for r in rows], [str(r["nq"]) for r in rows])
    ax.minorticks_off()
    ax.set_xlabel("nq = d_X (stack of k five-bar loops)")
    ax.set_ylabel("time [s]")
    ax.set_title("parallel_lqr: cost against mechanism size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
