"""Closed-loop simulation of a parallel robot under a controller u = pi(x, t).

The controller runs at its own rate with a zero-order hold (default 1 kHz).
The plant is integrated with fixed-step RK4 (``substeps`` steps per control
period) on the exact constrained dynamics, and after every step the state is
projected back onto the manifold (Gauss-Newton on Phi, then v onto null(J)),
so the drift stays at the projection tolerance; the residual ||F(x)|| before
each projection is recorded as the measured drift.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.errors import AssemblyError, DynamicsError, SimulationDiverged
from parallel_lqr.integration import rk4_step

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

Controller = Callable[[np.ndarray, float], np.ndarray]

PROJECTION_TOL = 1e-12
"""Drift ||F(x)|| below which a step's state is kept as it is (already on X)."""


@dataclass(frozen=True)
class Disturbance:
    """A constant world-axis force (or wrench) at a frame over a time window.

    Attributes
    ----------
    start, duration:
        The window [start, start + duration) [s].
    force:
        World-axis force (3) [N] or wrench (6) [N, N m] at the frame origin.
    frame:
        Frame name; None means the robot's end effector.
    """

    start: float
    duration: float
    force: tuple[float, ...]
    frame: str | None = None

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration


def paper_disturbances(
    duration: float,
    *,
    seed: int = 0,
    period: float = 3.0,
    width: float = 0.2,
    max_force: float = 15.0,
    first: float | None = None,
    direction: Sequence[float] = (1.0, 0.0, 0.0),
    frame: str | None = None,
) -> list[Disturbance]:
    """Test case A's pushes: every ``period`` s for ``width`` s, magnitude ~ U(-max_force, 0) N.

    Parameters
    ----------
    duration:
        Length of the run [s]; windows that would not end before it are left out.
    seed:
        Seed of the random magnitudes.
    first:
        Start of the first window [s] (default: ``period / 2``).
    direction:
        Unit direction of the force (default horizontal, +x).
    """
    rng = np.random.default_rng(seed)
    start = period / 2 if first is None else first
    out = []
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    while start + width <= duration:
        magnitude = rng.uniform(-max_force, 0.0)
        out.append(Disturbance(float(start), width, tuple((magnitude * d).tolist()), frame))
        start += period
    return out


@dataclass
class SimulationResult:
    """The record of one closed-loop run.

    Attributes
    ----------
    times:
        Sample times (N,) [s], one per control period, plus the final time.
    states:
        States at those times (N, nx).
    actions:
        Applied actions (after saturation) held from each time (N, nu).
    commanded:
        Actions the controller asked for (N, nu).
    forces:
        Disturbance force at the end effector at each time (N, 3) [N].
    residuals:
        ||F(x)|| before projection at each time (the drift of one period).
    events:
        Saturations, divergence: dicts with ``time``, ``kind`` and details.
    disturbances:
        The disturbance windows applied.
    joint_names, actuated_names:
        Names for files and plots.
    diverged_at:
        Time of divergence, or None.
    """

    times: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    commanded: np.ndarray
    forces: np.ndarray
    residuals: np.ndarray
    events: list[dict[str, Any]] = field(default_factory=list)
    disturbances: list[Disturbance] = field(default_factory=list)
    joint_names: tuple[str, ...] = ()
    actuated_names: tuple[str, ...] = ()
    diverged_at: float | None = None

    @property
    def saturated(self) -> bool:
        return any(e["kind"] == "saturation" for e in self.events)

    def save(self, path: str | Path) -> Path:
        """Write the record as ``.npz`` (everything) or ``.csv`` (the time series)."""
        path = Path(path)
        if path.suffix == ".npz":
            np.savez_compressed(
                path,
                times=self.times,
                states=self.states,
                actions=self.actions,
                commanded=self.commanded,
                forces=self.forces,
                residuals=self.residuals,
                joint_names=np.array(self.joint_names, dtype=str),
                actuated_names=np.array(self.actuated_names, dtype=str),
                meta=np.array(
                    json.dumps(
                        {
                            "events": self.events,
                            "disturbances": [d.__dict__ for d in self.disturbances],
                            "diverged_at": self.diverged_at,
                        },
                        default=float,
                    )
                ),
            )
        elif path.suffix == ".csv":
            header = (
                ["t"]
                + [f"q:{j}" for j in self.joint_names]
                + [f"v:{j}" for j in self.joint_names]
                + [f"u:{a}" for a in self.actuated_names]
                + ["fx", "fy", "fz", "residual"]
            )
            table = np.column_stack(
                [self.times, self.states, self.actions, self.forces, self.residuals]
            )
            np.savetxt(path, table, delimiter=",", header=",".join(header), comments="")
        else:
            raise ValueError(f"{path}: expected a .npz or .csv file name")
        return path

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a record written by :meth:`save` (``.npz``)."""
        with np.load(Path(path), allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            return cls(
                times=f["times"],
                states=f["states"],
                actions=f["actions"],
                commanded=f["commanded"],
                forces=f["forces"],
                residuals=f["residuals"],
                events=meta["events"],
                disturbances=[
                    Disturbance(d["start"], d["duration"], tuple(d["force"]), d["frame"])
                    for d in meta["disturbances"]
                ],
                joint_names=tuple(f["joint_names"].tolist()),
                actuated_names=tuple(f["actuated_names"].tolist()),
                diverged_at=meta["diverged_at"],
            )


def simulate(
    robot: ParallelRobot,
    controller: Controller,
    x0: np.ndarray,
    duration: float,
    *,
    rate: float = 1000.0,
    substeps: int = 1,
    disturbances: Sequence[Disturbance] = (),
    effort_limit: np.ndarray | float | bool | None = None,
    noise: float = 0.0,
    delay: int = 0,
    plant: ParallelRobot | None = None,
    seed: int = 0,
    speed_limit: float = 200.0,
    residual_limit: float = 1e-3,
    progress: bool = False,
    raise_on_divergence: bool = True,
) -> SimulationResult:
    """Run the closed loop ``x_dot = g(x, sat(pi(x~, t)))`` from ``x0`` for ``duration`` s.

    Parameters
    ----------
    robot:
        The robot (the plant too, unless ``plant`` is given).
    controller:
        ``u = controller(x, t)``.
    x0:
        Initial state (projected onto the manifold first).
    duration:
        Length of the run [s].
    rate:
        Controller rate [Hz]; the action is held between samples.
    substeps:
        RK4 steps of the plant per control period.
    disturbances:
        Force windows (:class:`Disturbance`).
    effort_limit:
        Actuator saturation [N m]: a number or one per actuator; ``True``
        takes the URDF ``effort`` limits; ``None``/``False`` means none.
    noise:
        Standard deviation of Gaussian measurement noise on q [rad] (and
        on v, scaled by ``rate``-independent 10x) seen by the controller.
    delay:
        Control delay in periods (the action computed at step k acts at k + delay).
    plant:
        A robot with other parameters (model error) to integrate instead.
    seed:
        Seed of the measurement noise.
    speed_limit:
        Joint speed [rad/s] beyond which the run counts as diverged.
    residual_limit:
        Pre-projection drift beyond which the run counts as diverged.
    progress:
        Show a progress bar.
    raise_on_divergence:
        Raise :class:`SimulationDiverged` (carrying the partial result) on
        divergence; otherwise return the partial result with ``diverged_at``.
    """
    plant = plant or robot
    if plant.nx != robot.nx or plant.nu != robot.nu:
        raise DynamicsError("the plant must have the controller model's state and action sizes")
    dyn = plant.dynamics
    limit = _effort(robot, effort_limit)
    dt = 1.0 / rate
    h = dt / substeps
    n_steps = int(round(duration * rate))
    rng = np.random.default_rng(seed)
    ee = plant.end_effector
    nq = plant.nq
    # the RK4 stages move along the manifold: Pinocchio's integrate for ball joints
    add = plant.state_integrate if plant.nq != plant.nv else None

    times = np.empty(n_steps + 1)
    states = np.empty((n_steps + 1, plant.nx))
    actions = np.zeros((n_steps + 1, plant.nu))
    commanded = np.zeros((n_steps + 1, plant.nu))
    forces = np.zeros((n_steps + 1, 3))
    residuals = np.zeros(n_steps + 1)
    events: list[dict[str, Any]] = []
    queue = [np.zeros(plant.nu)] * delay

    x = plant.project_state(np.asarray(x0, dtype=float))
    windows = list(disturbances)
    frame_of = {id(d): (d.frame if d.frame is not None else ee) for d in windows}
    saturating = False
    bar = _progress(n_steps, progress)
    diverged_at = None
    message = ""
    k = 0
    for k in range(n_steps + 1):
        t = k * dt
        times[k] = t
        states[k] = x
        external: dict[Any, np.ndarray] = {}
        for d in windows:
            if d.active(t + 1e-12):
                frame = frame_of[id(d)]
                external[frame] = external.get(frame, 0) + _wrench(d.force)
                forces[k] += np.asarray(d.force[:3])
        if k == n_steps:
            if k:
                actions[k], commanded[k] = actions[k - 1], commanded[k - 1]
            break
        seen = x
        if noise:
            if add is None:
                seen = x.copy()
                seen[:nq] += noise * rng.standard_normal(nq)
                seen[nq:] += 10 * noise * rng.standard_normal(plant.nv)
            else:
                scale = np.repeat([noise, 10 * noise], plant.nv)
                seen = add(x, scale * rng.standard_normal(2 * plant.nv))
        u_cmd = np.asarray(controller(seen, t), dtype=float)
        if delay:
            queue.append(u_cmd)
            u_cmd = queue.pop(0)
        commanded[k] = u_cmd
        u = u_cmd
        if limit is not None:
            u = np.clip(u_cmd, -limit, limit)
            now = bool(np.any(u != u_cmd))
            if now and not saturating:
                events.append({"time": t, "kind": "saturation", "action": u_cmd.tolist()})
            saturating = now
        actions[k] = u
        try:
            for _ in range(substeps):
                x = _rk4(dyn, x, u, h, external, add)
            residuals[k + 1] = float(np.linalg.norm(plant.state_constraint(x)))
            if not math.isfinite(x @ x):
                raise FloatingPointError("non-finite state")
            if residuals[k + 1] > residual_limit:
                raise FloatingPointError(f"constraint drift {residuals[k + 1]:.3g} in one step")
            if np.abs(x[nq:]).max() > speed_limit:
                raise FloatingPointError(f"joint speed above {speed_limit:g} rad/s")
            if residuals[k + 1] > PROJECTION_TOL:
                x = plant.project_state(x)
        except (FloatingPointError, AssemblyError, np.linalg.LinAlgError) as exc:
            diverged_at = t + dt
            message = str(exc)
            events.append({"time": diverged_at, "kind": "divergence", "reason": message})
            break
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    n = k + 1 if diverged_at is not None else n_steps + 1
    result = SimulationResult(
        times=times[:n],
        states=states[:n],
        actions=actions[:n],
        commanded=commanded[:n],
        forces=forces[:n],
        residuals=residuals[:n],
        events=events,
        disturbances=windows,
        joint_names=plant.joint_names,
        actuated_names=plant.actuated_names,
        diverged_at=diverged_at,
    )
    if diverged_at is not None and raise_on_divergence:
        raise SimulationDiverged(
            f"the simulation diverged at t = {diverged_at:.4g} s: {message}", result
        )
    return result


def _rk4(
    dyn: Any, x: np.ndarray, u: np.ndarray, h: float, external: dict, add: Any = None
) -> np.ndarray:
    """One RK4 step of the plant with u held, through the retraction ``add`` (ball joints)."""
    return rk4_step(partial(_field, dyn, u, external), 0.0, x, h, add)


def _field(dyn: Any, u: np.ndarray, external: dict, t: float, x: np.ndarray) -> np.ndarray:
    """The closed-loop vector field over one control period (u held)."""
    return dyn.g(x, u, external)


def _wrench(force: Sequence[float]) -> np.ndarray:
    f = np.asarray(force, dtype=float)
    return np.concatenate([f, np.zeros(3)]) if f.size == 3 else f


def _effort(robot: ParallelRobot, limit: np.ndarray | float | bool | None) -> np.ndarray | None:
    if limit is None or limit is False:
        return None
    if limit is True:
        values = robot.model.effortLimit[robot.actuated_v]
        if not np.all(np.isfinite(values)) or np.any(values <= 0):
            raise DynamicsError(
                f"{robot.description.urdf}: actuated joints need positive URDF effort limits "
                f"to saturate at them, got {values.tolist()}"
            )
        return np.asarray(values, dtype=float)
    return np.broadcast_to(np.asarray(limit, dtype=float), (robot.nu,)).copy()


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", leave=False, mininterval=0.5)
