"""Closed-loop simulation of a parallel robot under a controller u = pi(x, t).

The controller runs at its own rate with a zero-order hold (default 1 kHz);
measurement noise, delay and actuator saturation sit between it and the
plant.  The plant (:class:`~parallel_lqr.plant.Plant`; by default
:class:`~parallel_lqr.plant.PinocchioPlant`, RK4 on the exact constrained
dynamics with a projection back onto the manifold) advances one control
period at a time; the residual ||F(x)|| before each correction is recorded
as the measured drift.  Settings come in one record,
:class:`SimulationOptions`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from parallel_lqr.errors import AssemblyError, DynamicsError, FileError, SimulationDiverged
from parallel_lqr.files import read_npz, short
from parallel_lqr.plant import Plant, as_plant
from parallel_lqr.records import json_loads, names_array, write_record

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

Controller = Callable[[np.ndarray, float], np.ndarray]


MAX_STEPS = 10**7
"""Most control steps of one run: the record is held in memory (for the five-bar, 16
doubles a step, 1.3 GB at the cap)."""


@runtime_checkable
class Estimator(Protocol):
    """What the loop needs from a state estimator (output feedback, LQG).

    :mod:`parallel_lqr.kalman` and :mod:`parallel_lqr.naive` provide the Kalman filters and
    the naive forward-kinematics baseline; the loop itself knows only this protocol.
    """

    name: str

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Start from the estimate ``x0`` at time ``t`` [s]; returns the estimate taken."""
        ...

    def measure(self, x: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray | None:
        """The sensors' noisy reading of the true state at ``t``, or None between samples."""
        ...

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        """Predict to ``t`` with the action applied since the last call (None at the
        start), correct with ``y`` if any; returns the estimate the controller sees."""
        ...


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
        Length of the run [s]; a push is scheduled only if the run goes on for
        ``period / 2`` after it starts (as long as the quiet time before the
        first), so that every push can be recovered from before the end.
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
    while start + max(width, period / 2) <= duration:
        magnitude = rng.uniform(-max_force, 0.0)
        out.append(Disturbance(float(start), width, tuple((magnitude * d).tolist()), frame))
        start += period
    return out


@dataclass(frozen=True)
class SimulationOptions:
    """Settings of one closed-loop run (:func:`simulate`); the defaults are the paper's.

    Attributes
    ----------
    rate:
        Controller rate [Hz]; the action is held between samples.
    disturbances:
        Force windows (:class:`Disturbance`).
    effort_limit:
        Actuator saturation [N m or N]: a number or one per actuator; ``True``
        takes the URDF ``effort`` limits (:meth:`ParallelRobot.effort_limits`);
        ``None``/``False`` means none.
    noise:
        Standard deviation of Gaussian measurement noise on q [rad] (and 10x
        that on v [rad/s]) seen by the controller.
    delay:
        Control delay in periods (the action computed at step k acts at k + delay).
    seed:
        Seed of the measurement noise.
    speed_limit:
        Joint speed [rad/s] beyond which the run counts as diverged.
    residual_limit:
        Drift ||F(x)|| of one period beyond which the run counts as diverged.
    raise_on_divergence:
        Raise :class:`SimulationDiverged` (carrying the partial result) on
        divergence; otherwise return the partial result with ``diverged_at``.
    progress:
        Show a progress bar.
    joint_limits:
        What the URDF position limits do (:meth:`ParallelRobot.position_limits`):
        ``"report"`` (default) records a ``position_limit`` event the first time
        each joint leaves its range; ``"stop"`` also ends the run there, as a
        failure (``diverged_at``, as a robot stopping at a hard stop or an
        interlock would); ``"ignore"`` does neither.
    """

    rate: float = 1000.0
    disturbances: Sequence[Disturbance] = ()
    effort_limit: np.ndarray | float | bool | None = None
    noise: float = 0.0
    delay: int = 0
    seed: int = 0
    speed_limit: float = 200.0
    residual_limit: float = 1e-3
    raise_on_divergence: bool = True
    progress: bool = False
    joint_limits: str = "report"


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
        Saturations, position limits, divergence: dicts with ``time``, ``kind``
        and details (``position_limit``: ``joint``, ``value``, ``lower``,
        ``upper``, the first time each joint leaves its URDF range).
    disturbances:
        The disturbance windows applied.
    joint_names, actuated_names:
        Names for files and plots.
    diverged_at:
        Time of divergence, or None.
    plant, plant_settings:
        The plant's :attr:`~parallel_lqr.plant.Plant.name` and
        :attr:`~parallel_lqr.plant.Plant.settings`.
    joint_units, actuator_units:
        Position unit of each joint (rad or m) and effort unit of each
        actuator (N m or N), for reports and figure axes.
    estimates:
        With an estimator: the estimates the controller saw (N, nx), else None.
    estimator:
        The estimator's name, or None (full-state feedback).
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
    plant: str = "pinocchio"
    plant_settings: dict[str, Any] = field(default_factory=dict)
    joint_units: tuple[str, ...] = ()
    actuator_units: tuple[str, ...] = ()
    estimates: np.ndarray | None = None
    estimator: str | None = None

    def estimation_error(self, nq: int) -> np.ndarray | None:
        """max_j |q^_j - q_j| at each time [rad or m] (None without an estimator)."""
        if self.estimates is None:
            return None
        return np.abs(self.estimates[:, :nq] - self.states[:, :nq]).max(axis=1)

    @property
    def saturated(self) -> bool:
        return any(e["kind"] == "saturation" for e in self.events)

    @property
    def limit_events(self) -> list[dict[str, Any]]:
        """The ``position_limit`` events: first time each joint left its URDF range."""
        return [e for e in self.events if e["kind"] == "position_limit"]

    def save(self, path: str | Path) -> Path:
        """Write the record as ``.npz`` (everything) or ``.csv`` (the time series)."""
        arrays = {
            "times": self.times,
            "states": self.states,
            "actions": self.actions,
            "commanded": self.commanded,
            "forces": self.forces,
            "residuals": self.residuals,
            "joint_names": names_array(self.joint_names),
            "actuated_names": names_array(self.actuated_names),
        }
        if self.estimates is not None:
            arrays["estimates"] = self.estimates
        meta = {
            "events": self.events,
            "disturbances": [d.__dict__ for d in self.disturbances],
            "diverged_at": self.diverged_at,
            "plant": self.plant,
            "plant_settings": self.plant_settings,
            "joint_units": list(self.joint_units),
            "actuator_units": list(self.actuator_units),
            "estimator": self.estimator,
        }

        def table() -> tuple[list[str], np.ndarray]:
            # joint_names label the configuration entries; with ball joints nv < nq
            n_v = self.states.shape[1] - len(self.joint_names)
            v_names = self.joint_names if n_v == len(self.joint_names) else range(n_v)
            header = (
                ["t"]
                + [f"q:{j}" for j in self.joint_names]
                + [f"v:{j}" for j in v_names]
                + [f"u:{a}" for a in self.actuated_names]
                + ["fx", "fy", "fz", "residual"]
            )
            columns = [self.times, self.states, self.actions, self.forces, self.residuals]
            return header, np.column_stack(columns)

        return write_record(path, arrays, meta, table)

    @classmethod
    def load(cls, path: str | Path, nx: int | None = None) -> SimulationResult:
        """Read a record written by :meth:`save` (``.npz``); ``nx`` states per sample if given.

        Raises
        ------
        FileError
            Naming the file: missing, special, too large, not an npz archive,
            or not a record (missing arrays, bad shapes, non-finite times).
        """
        path = Path(path)
        f = read_npz(path, "simulation record")
        try:
            meta = json_loads(str(f["meta"]))
            times = np.asarray(f["times"], dtype=float)
            states = np.asarray(f["states"], dtype=float)
            n = times.shape[0] if times.ndim == 1 else -1
            arrays = {k: np.asarray(f[k], dtype=float) for k in _RECORD_ARRAYS}
            if n < 1 or any(a.shape[:1] != (n,) for a in arrays.values()) or states.ndim != 2:
                raise ValueError("arrays of inconsistent lengths")
            if not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0)):
                raise ValueError("times not finite and increasing")
            if nx is not None and states.shape[1] != nx:
                raise ValueError(f"{states.shape[1]} states per sample, the robot has {nx}")
            return cls(
                **arrays,
                events=list(meta["events"]),
                disturbances=[
                    Disturbance(d["start"], d["duration"], tuple(d["force"]), d["frame"])
                    for d in meta["disturbances"]
                ],
                joint_names=tuple(str(n) for n in f["joint_names"].tolist()),
                actuated_names=tuple(str(n) for n in f["actuated_names"].tolist()),
                diverged_at=meta["diverged_at"],
                plant=meta.get("plant", "pinocchio"),
                plant_settings=meta.get("plant_settings", {}),
                joint_units=tuple(meta.get("joint_units", ())),
                actuator_units=tuple(meta.get("actuator_units", ())),
                estimates=(np.asarray(f["estimates"], dtype=float) if "estimates" in f else None),
                estimator=meta.get("estimator"),
            )
        except (KeyError, ValueError, TypeError, AttributeError) as exc:
            raise FileError(path, f"not a simulation record ({short(str(exc))[1:-1]})") from None


_RECORD_ARRAYS = ("times", "states", "actions", "commanded", "forces", "residuals")


def simulate(
    robot: ParallelRobot,
    controller: Controller,
    x0: np.ndarray,
    duration: float,
    options: SimulationOptions = SimulationOptions(),
    *,
    plant: Plant | None = None,
    estimator: Estimator | None = None,
    x_hat0: np.ndarray | None = None,
) -> SimulationResult:
    """Run the closed loop ``x_dot = g(x, sat(pi(x~, t)))`` from ``x0`` for ``duration`` s.

    Parameters
    ----------
    robot:
        The controller's model (the plant too, unless ``plant`` is given).
    controller:
        ``u = controller(x, t)``.
    x0:
        Initial state (the plant projects it onto its manifold first).
    duration:
        Length of the run [s].
    options:
        Rate, disturbances, saturation, noise, delay, divergence bounds
        (:class:`SimulationOptions`).
    plant:
        What to integrate (:class:`~parallel_lqr.plant.Plant`): default
        ``PinocchioPlant(robot)``; ``PinocchioPlant(other_robot)`` for a model
        error, ``PinocchioPlant(robot, substeps=4)`` for a finer integration.

    Returns
    -------
    SimulationResult
        Also carried by :class:`SimulationDiverged` when the run diverges
        and ``options.raise_on_divergence`` is set.
    """
    if not isinstance(options, SimulationOptions):
        raise DynamicsError(f"options must be a SimulationOptions, got {type(options).__name__}")
    plant = as_plant(plant, robot)
    model = plant.robot
    limit = _effort(robot, options.effort_limit)
    rate, noise, delay = options.rate, options.noise, options.delay
    if rate <= 0:
        raise DynamicsError(f"rate must be positive, got {rate}")
    if not (math.isfinite(duration) and duration >= 0 and math.isfinite(rate)):
        raise DynamicsError(f"duration and rate must be finite, got {duration} s at {rate} Hz")
    if options.joint_limits not in ("report", "stop", "ignore"):
        raise DynamicsError(
            f"joint_limits must be 'report', 'stop' or 'ignore', got {options.joint_limits!r}"
        )
    ranges = model.position_limits() if options.joint_limits != "ignore" else {}
    lim_names = list(ranges)
    lim_idx = np.array(
        [model.model.joints[model.model.getJointId(n)].idx_q for n in lim_names], dtype=int
    )
    # a view of x when the limited coordinates are evenly spaced (most robots: all of q)
    steps = np.diff(lim_idx)
    even = lim_idx.size > 1 and steps[0] > 0 and bool(np.all(steps == steps[0]))
    lim_at = slice(int(lim_idx[0]), int(lim_idx[-1]) + 1, int(steps[0])) if even else lim_idx
    lim_lo = np.array([ranges[n][0] for n in lim_names])
    lim_hi = np.array([ranges[n][1] for n in lim_names])
    lim_seen = np.zeros(len(lim_names), dtype=bool)
    # "report" finds each joint's first crossing in the recorded states after the loop
    # (limit_events), the same events at no cost per step; "stop" must look at each step
    check_limits = bool(lim_idx.size) and options.joint_limits == "stop"
    deferred_limits = bool(lim_idx.size) and options.joint_limits == "report"
    dt = 1.0 / rate
    n_steps = int(round(duration * rate))
    if n_steps > MAX_STEPS:
        raise DynamicsError(
            f"{duration:g} s at {rate:g} Hz is {n_steps} control steps, more than {MAX_STEPS}; "
            "shorten the run or lower the rate"
        )
    rng = np.random.default_rng(options.seed)
    residual_limit, speed_limit = options.residual_limit, options.speed_limit
    speed_limit_sq = speed_limit * speed_limit
    # x.x >= v.v up to rounding: the speed is looked at only when x.x is near its limit
    speed_gate = 0.5 * speed_limit_sq
    ee = model.end_effector
    nq, nv, nu = model.nq, model.nv, model.nu
    # noise moves along the manifold: Pinocchio's integrate for ball joints
    add = model.state_integrate if nq != nv else None

    times = np.arange(n_steps + 1) * dt  # k * dt, as the loop's t
    states = np.empty((n_steps + 1, model.nx))
    actions = np.zeros((n_steps + 1, nu))
    commanded = np.zeros((n_steps + 1, nu))
    forces = np.zeros((n_steps + 1, 3))
    residuals = np.zeros(n_steps + 1)
    events: list[dict[str, Any]] = []
    queue = [np.zeros(nu)] * delay
    if estimator is not None:
        if not isinstance(estimator, Estimator):
            raise DynamicsError(
                "estimator must implement parallel_lqr.simulation.Estimator (reset, measure, "
                f"update, name), got {type(estimator).__name__}"
            )
        if noise:
            raise DynamicsError(
                "options.noise perturbs the state the controller sees; with an estimator, "
                "the sensors' own noise applies: set noise to 0"
            )
    estimates = np.full((n_steps + 1, model.nx), np.nan) if estimator is not None else None

    x = plant.reset(np.asarray(x0, dtype=float))
    if estimator is not None:
        estimator.reset(x if x_hat0 is None else np.asarray(x_hat0, dtype=float), 0.0)
    windows = list(options.disturbances)
    frame_of = {id(d): (d.frame if d.frame is not None else ee) for d in windows}
    # the windows active at each step, found once for all steps with Disturbance.active's
    # own comparisons on the loop's times (a subclass may decide otherwise: asked per step)
    plain_windows = all(type(d) is Disturbance for d in windows)
    active_at: dict[int, list[Disturbance]] = {}
    if plain_windows:
        probe = times + 1e-12
        for d in windows:
            for step in np.flatnonzero((d.start <= probe) & (probe < d.start + d.duration)):
                active_at.setdefault(int(step), []).append(d)
    event_steps: list[int] = []  # the step of each event the loop records

    def limit_events(n: int) -> None:
        """Merge the first crossing of each joint's limits in rows [0, n) into the
        events, before the loop's events of the same step (as the loop checked them
        first); ascending joints within a step."""
        if not deferred_limits or n <= 0:
            return
        q = states[:n, lim_at] if isinstance(lim_at, slice) else states[:n][:, lim_at]
        bad = (q < lim_lo) | (q > lim_hi)
        found = sorted((int(np.argmax(bad[:, i])), int(i)) for i in np.flatnonzero(bad.any(axis=0)))
        merged: list[dict[str, Any]] = []
        j = 0
        for step, i in found:
            while j < len(events) and event_steps[j] < step:
                merged.append(events[j])
                j += 1
            merged.append(
                {
                    "time": float(times[step]),
                    "kind": "position_limit",
                    "joint": lim_names[i],
                    "value": float(q[step, i]),
                    "lower": float(lim_lo[i]),
                    "upper": float(lim_hi[i]),
                }
            )
        events[:] = merged + events[j:]

    saturating = False
    bar = _progress(n_steps, options.progress)
    diverged_at = None
    message = ""
    k = acted = filled = 0  # step, last step with its action, rows with their state

    def record(n: int) -> SimulationResult:
        return SimulationResult(
            times=times[:n],
            states=states[:n],
            actions=actions[:n],
            commanded=commanded[:n],
            forces=forces[:n],
            residuals=residuals[:n],
            events=events,
            disturbances=windows,
            joint_names=model.configuration_names,
            actuated_names=model.actuated_names,
            diverged_at=diverged_at,
            plant=plant.name,
            plant_settings=dict(plant.settings),
            joint_units=tuple(
                model.joint_units[c.split(":")[0]]["position"] for c in model.configuration_names
            ),
            actuator_units=model.actuator_units,
            estimates=None if estimates is None else estimates[:n],
            estimator=None if estimator is None else str(estimator.name),
        )

    try:
        for k in range(n_steps + 1):
            t = k * dt
            states[k] = x
            filled = k + 1
            if check_limits:
                q_lim = x[lim_at]
                # two comparisons on the common path, where every joint is within its limits
                out = None
                if (q_lim < lim_lo).any() or (q_lim > lim_hi).any():
                    out = ((q_lim < lim_lo) | (q_lim > lim_hi)) & ~lim_seen
                if out is not None and out.any():
                    for i in np.flatnonzero(out):
                        event_steps.append(k)
                        events.append(
                            {
                                "time": t,
                                "kind": "position_limit",
                                "joint": lim_names[i],
                                "value": float(q_lim[i]),
                                "lower": float(lim_lo[i]),
                                "upper": float(lim_hi[i]),
                            }
                        )
                    lim_seen |= out
                    if options.joint_limits == "stop":
                        first = lim_names[int(np.flatnonzero(out)[0])]
                        diverged_at = t
                        message = f"joint {first} left its URDF position limits"
                        event_steps.append(k)
                        events.append({"time": t, "kind": "divergence", "reason": message})
                        if k:
                            actions[k], commanded[k] = actions[k - 1], commanded[k - 1]
                        break
            external: dict[Any, np.ndarray] = {}
            acting = (
                active_at.get(k) if plain_windows else [d for d in windows if d.active(t + 1e-12)]
            )
            if acting:
                for d in acting:
                    frame = frame_of[id(d)]
                    external[frame] = external.get(frame, 0) + _wrench(d.force)
                    forces[k] += np.asarray(d.force[:3])
            seen = x
            if estimator is not None:
                try:
                    reading = estimator.measure(x, t, rng)
                    seen = estimator.update(t, reading, actions[k - 1] if k else None)
                    if not math.isfinite(seen @ seen):
                        raise FloatingPointError("non-finite estimate")
                except (FloatingPointError, AssemblyError, np.linalg.LinAlgError) as exc:
                    diverged_at = t
                    message = f"the estimator failed: {exc}"
                    event_steps.append(k)
                    events.append({"time": t, "kind": "divergence", "reason": message})
                    break
                estimates[k] = seen  # type: ignore[index]
            if k == n_steps:
                if k:
                    actions[k], commanded[k] = actions[k - 1], commanded[k - 1]
                break
            if noise:
                if add is None:
                    seen = x.copy()
                    seen[:nq] += noise * rng.standard_normal(nq)
                    seen[nq:] += 10 * noise * rng.standard_normal(nv)
                else:
                    scale = np.repeat([noise, 10 * noise], nv)
                    seen = add(x, scale * rng.standard_normal(2 * nv))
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
                    event_steps.append(k)
                    events.append({"time": t, "kind": "saturation", "action": u_cmd.tolist()})
                saturating = now
            actions[k] = u
            acted = k
            try:
                x = plant.step(u, external, dt)
                drift = residuals[k + 1] = plant.residual(x)
                size = x @ x
                if not math.isfinite(size):
                    raise FloatingPointError("non-finite state")
                if drift > residual_limit:
                    raise FloatingPointError(f"constraint drift {drift:.3g} in one step")
                # max |v| <= |v| <= |x|: the norms first, the max only near the limit
                if size >= speed_gate:
                    v_new = x[nq:]
                    if v_new @ v_new >= speed_limit_sq and np.abs(v_new).max() > speed_limit:
                        raise FloatingPointError(f"joint speed above {speed_limit:g} rad/s")
                x = plant.project(x)
            except (FloatingPointError, AssemblyError, np.linalg.LinAlgError) as exc:
                diverged_at = t + dt
                message = str(exc)
                event_steps.append(k)
                events.append({"time": diverged_at, "kind": "divergence", "reason": message})
                break
            if bar is not None:
                bar.update(1)
    except BaseException as exc:  # Ctrl-C, SIGTERM, or a controller or plant that raised
        if bar is not None:
            bar.close()
        last = filled - 1
        if 0 < last and acted < last:  # the last row has its state, not its action yet
            actions[last], commanded[last] = actions[last - 1], commanded[last - 1]
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
        stopped = float(times[last]) if filled else 0.0
        limit_events(filled)
        events.append({"time": stopped, "kind": "interrupted", "reason": reason})
        attach_partial(exc, record(filled))
        raise
    if bar is not None:
        bar.close()
    rows = k + 1 if diverged_at is not None else n_steps + 1
    limit_events(rows)
    result = record(rows)
    if diverged_at is not None and options.raise_on_divergence:
        raise SimulationDiverged(
            f"the simulation diverged at t = {diverged_at:.4g} s: {message}", result
        )
    return result


def attach_partial(exc: BaseException, result: SimulationResult) -> None:
    """Attach the record so far to an exception that stopped a simulation.

    The exception keeps its type (a ``KeyboardInterrupt`` stays one, a
    controller's own error too); the record is its ``partial_result``
    attribute, and a note says so.
    """
    try:
        exc.partial_result = result  # type: ignore[attr-defined]
        exc.add_note(
            f"simulate: the record up to t = {result.times[-1]:.6g} s is on .partial_result"
        )
    except (AttributeError, TypeError):  # an exception type that takes no attributes
        pass


def partial_result(exc: BaseException) -> SimulationResult | None:
    """The record a simulation attached to ``exc`` when it stopped, or None."""
    result = getattr(exc, "partial_result", None)
    return result if isinstance(result, SimulationResult) else None


def _wrench(force: Sequence[float]) -> np.ndarray:
    f = np.asarray(force, dtype=float)
    return np.concatenate([f, np.zeros(3)]) if f.size == 3 else f


def _effort(robot: ParallelRobot, limit: np.ndarray | float | bool | None) -> np.ndarray | None:
    if limit is None or limit is False:
        return None
    if limit is True:
        return robot.effort_limits()
    return np.broadcast_to(np.asarray(limit, dtype=float), (robot.nu,)).copy()


def _progress(total: int, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", leave=False, mininterval=0.5)
