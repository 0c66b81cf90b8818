"""The paper's test cases as functions: A, holding a load at a pose under pushes, and
B, tracking a reference across singularities under pushes.

:func:`hold_run` and :func:`track_run` run one case with one controller and
return a typed record (:class:`HoldReport`, :class:`TrackReport`, with
``to_dict()`` for JSON); given an output folder they also write the run's
files.  The command line, the demo, the campaigns (:mod:`parallel_lqr.campaigns`)
and a user's script all go through them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from parallel_lqr.ct import ComputedTorque
from parallel_lqr.dynamics import Equilibrium
from parallel_lqr.errors import (
    ControllerError,
    DynamicsError,
    EffortLimitError,
    ParallelLQRError,
    RobotDescriptionError,
)
from parallel_lqr.estimation import make_estimator
from parallel_lqr.files import check_out_dir, check_output, json_text, write_file
from parallel_lqr.idle import idle_joint_mask
from parallel_lqr.joints import format_quantity, unit_label
from parallel_lqr.lqr import sampled_fixed_point_lqr
from parallel_lqr.mujoco import MujocoOptions, MujocoPlant
from parallel_lqr.plant import PinocchioPlant, Plant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import ParallelRobot
from parallel_lqr.scale import robot_scale, scaled_push
from parallel_lqr.simulation import (
    Disturbance,
    SimulationOptions,
    SimulationResult,
    paper_disturbances,
    partial_result,
    simulate,
)
from parallel_lqr.tangent import null_space
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

CONTROLLERS = ("lqr", "ct")
"""The controllers of the test cases: the tangent-space LQR and computed torque."""

RECOVERY_TOL = 1e-2
"""Joint error [rad] that must be regained before each next push (and 1e-3 at the end)."""

FINAL_TOL = 1e-3

REST_TOL = 1e-6
"""Acceleration residual [rad/s^2] of the held state above which recovery is
judged against the closed loop's own rest state rather than the pose."""

TRACK_TOL = 1e-2
"""Final joint error [rad] below which a tracking run counts as tracked."""

PLANTS = ("pinocchio", "mujoco")
"""Plants a case can run on: the package's own, or MuJoCo (:mod:`parallel_lqr.mujoco`)."""


def make_plant(
    robot: ParallelRobot,
    plant: str,
    options: MujocoOptions,
    *,
    rate: float,
    limited: bool,
) -> Plant:
    """The plant a case asks for, built on ``robot`` (which may carry a model error).

    ``limited`` says whether the simulator saturates at the URDF effort
    limits; MuJoCo's ``ctrlrange`` follows it, so both plants get the same torques.
    """
    if plant == "pinocchio":
        return PinocchioPlant(robot)
    if plant == "mujoco":
        return MujocoPlant(robot, replace(options, ctrl_limited=limited), rate=rate)
    raise DynamicsError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")


# ------------------------------------------------------------------ case A
@dataclass(frozen=True)
class HoldOptions:
    """Settings of test case A (paper Section VI-A); the defaults reproduce it.

    Attributes
    ----------
    pose:
        Pose to hold (default ``upright`` if the robot has it, else its first).
    duration:
        Run length [s].
    seed:
        Seed of the push magnitudes.
    max_force:
        Pushes are drawn from U(-max_force, 0) [N]; ``None``: the robot's
        default (:func:`default_push`).
    push_frame:
        Frame the pushes act at; ``None``: the YAML's ``push.frame``, else the
        end effector.
    push_direction:
        Direction of the pushes (normalised); ``None``: the YAML's
        ``push.direction``, else :func:`horizontal_push_direction`.
    period, width:
        One push every ``period`` s lasting ``width`` s.
    rate:
        Controller rate [Hz].
    controller:
        ``"lqr"`` (tangent-space fixed-point LQR) or ``"ct"`` (computed torque).
    effort_limit:
        Saturate at the URDF effort limits.
    limit_factor:
        If set, saturate instead at this multiple of the holding torque |u0|.
    mass_scale:
        Plant masses and inertias scaled by this (model error).
    length_scale:
        Plant lengths scaled by this (model error; uniform, so the pose stays assembled).
    noise:
        Measurement noise on q [rad] (full-state feedback).
    delay:
        Control delay [periods].
    plant:
        ``"pinocchio"`` (the package's plant) or ``"mujoco"``.
    mujoco:
        MuJoCo settings (joint friction, armature, actuator delay, softness)
        when ``plant`` is ``"mujoco"``; they travel with campaign trials.
    joint_limits:
        URDF position limits in the run: ``"report"``, ``"stop"`` or
        ``"ignore"`` (:class:`~parallel_lqr.simulation.SimulationOptions`).
    sensors:
        Output feedback (LQG): ``"actuated"``, ``"all"`` or a sensors file
        (:func:`parallel_lqr.sensors.sensors_for`); None feeds back the
        full state.
    estimator:
        ``"kalman"`` (the tangent-space steady-state filter) or ``"naive"``
        (forward kinematics); used with ``sensors``.
    """

    pose: str | None = None
    duration: float = 30.0
    seed: int = 0
    max_force: float | None = None
    push_frame: str | None = None
    push_direction: tuple[float, float, float] | None = None
    period: float = 3.0
    width: float = 0.2
    rate: float = 1000.0
    controller: str = "lqr"
    effort_limit: bool = True
    limit_factor: float | None = None
    mass_scale: float = 1.0
    length_scale: float = 1.0
    noise: float = 0.0
    delay: int = 0
    plant: str = "pinocchio"
    mujoco: MujocoOptions = MujocoOptions()
    joint_limits: str = "report"
    sensors: str | None = None
    estimator: str = "kalman"


class _RunReport:
    """What the reports of both cases share: the controller, divergence, extra keys."""

    options: Any
    result: SimulationResult
    estimation: dict[str, Any] | None
    files: tuple[Path, ...]

    @property
    def controller(self) -> str:
        return self.options.controller

    @property
    def diverged_at(self) -> float | None:
        """Time the run diverged [s], or None."""
        return self.result.diverged_at

    def _with_extras(self, out: dict[str, Any]) -> dict[str, Any]:
        """``out`` with the estimation figures and the files written, when there are any."""
        if self.estimation is not None:
            out.update(self.estimation)
        if self.files:
            out["files"] = [str(f) for f in self.files]
        return out


@dataclass(frozen=True)
class HoldReport(_RunReport):
    """The outcome of one run of test case A (:func:`hold_run`).

    Attributes
    ----------
    result:
        The simulation record.
    equilibrium:
        The held equilibrium (state and holding action, preload included).
    options:
        The settings of the run.
    pose:
        Name of the held pose.
    rest:
        The state recovery is judged against: the equilibrium's, or with a
        model error the state the closed loop settles at without pushes.
    recovered:
        Back under :data:`RECOVERY_TOL` before each next push and under
        :data:`FINAL_TOL` at the end, without divergence.
    max_error, final_error:
        Largest and final joint error from ``rest`` [rad].
    max_action, max_commanded_action:
        Largest applied and asked-for actuator effort [N m].
    saturated:
        Whether the actuators saturated.
    max_residual:
        Largest loop-closure drift of one control period.
    offset:
        Largest joint offset of ``rest`` from the equilibrium [rad].
    estimation:
        With sensors: the estimator, the sensors and the largest and final
        estimation errors [rad] (:func:`estimation_summary`); else None.
    files:
        The files written, if any.
    max_error_by_unit, final_error_by_unit, max_action_by_unit:
        The same figures per unit ({"rad": ..., "m": ...}, {"N m": ..., "N": ...}).
    units:
        Units of each joint and actuator (:func:`units_of`).
    shortfall:
        Why the run is not recovered, in one sentence (None when it is): the
        divergence, the error above :data:`RECOVERY_TOL` before a push, or the
        final error above the final tolerance, with the slowest closed-loop
        mode's decay rate for the LQR.
    """

    result: SimulationResult
    equilibrium: Equilibrium
    options: HoldOptions
    pose: str
    rest: np.ndarray
    recovered: bool
    max_error: float
    final_error: float
    max_action: float
    max_commanded_action: float
    saturated: bool
    max_residual: float
    offset: float
    estimation: dict[str, Any] | None = None
    files: tuple[Path, ...] = ()
    max_error_by_unit: dict[str, float] = field(default_factory=dict)
    final_error_by_unit: dict[str, float] = field(default_factory=dict)
    max_action_by_unit: dict[str, float] = field(default_factory=dict)
    units: dict[str, Any] = field(default_factory=dict)
    shortfall: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (what ``parallel-lqr stabilize --json`` prints)."""
        out: dict[str, Any] = {
            "recovered": self.recovered,
            "max_error": self.max_error,
            "final_error": self.final_error,
            "max_action": self.max_action,
            "max_commanded_action": self.max_commanded_action,
            "saturated": self.saturated,
            "max_residual": self.max_residual,
            "disturbances": _pushes(self.result.disturbances),
            "push_forces": [list(d.force) for d in self.result.disturbances],
            "push_frame": next((d.frame for d in self.result.disturbances if d.frame), None),
            "diverged_at": self.result.diverged_at,
            "shortfall": self.shortfall,
            "offset": self.offset,
            "controller": self.controller,
            "pose": self.pose,
            "rate": self.options.rate,
            "seed": self.options.seed,
            "u0": self.equilibrium.u.tolist(),
            "preload": self.equilibrium.preload.tolist(),
            "plant": self.result.plant,
            "plant_settings": self.result.plant_settings,
            "max_error_by_unit": self.max_error_by_unit,
            "final_error_by_unit": self.final_error_by_unit,
            "max_action_by_unit": self.max_action_by_unit,
            "joint_limits": self.result.limit_events,
            "units": self.units,
        }
        return self._with_extras(out)


def hold_run(
    robot: ParallelRobot,
    options: HoldOptions = HoldOptions(),
    out: str | Path | None = None,
    *,
    stem: str | None = None,
    html: str | Path | None = None,
    progress: bool = False,
    estimator: Any = None,
) -> HoldReport:
    """Run test case A: hold the pose with the chosen controller under the pushes.

    Parameters
    ----------
    robot:
        The controller's model (and the plant, unless the options scale it).
    options:
        The settings; the defaults are the paper's.
    out:
        Folder for the files: the error plot (``.png``, ``.svg``) and the run
        (``.npz``, ``.csv``), named ``stem`` (default ``hold_<controller>``);
        nothing is written when ``None``.
    html:
        Also write a standalone HTML animation of the run to this file.
    progress:
        Show a progress bar.
    estimator:
        An estimator (:class:`~parallel_lqr.simulation.Estimator`) to run instead of
        the one ``options.sensors`` and ``options.estimator`` name, e.g. an exported
        filter compiled back (:func:`parallel_lqr.export.load_compiled_estimator`).
    """
    _check_controller(options.controller)
    pose = options.pose or (
        "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    )
    eq = holding_equilibrium(robot, pose)
    if options.effort_limit and options.limit_factor is None:
        preload = (
            f" with preload {eq.preload.tolist()} {unit_label(robot.actuator_units)}"
            if eq.family_dim
            else ""
        )
        check_effort(
            robot,
            eq.u,
            f"holding {pose!r}{preload}",
            "use --no-effort-limit (effort_limit=False)",
        )
    if options.controller == "lqr":
        # the discrete design when the poles are too fast for the rate
        ctrl: Any = sampled_fixed_point_lqr(robot, eq, options.rate)
    else:
        ctrl = ComputedTorque(robot, eq.x)
    max_force, frame, direction = default_push(robot)
    if options.push_direction is not None and not np.any(options.push_direction):
        raise ControllerError("the push direction must be a non-zero vector")
    if options.push_frame is not None:
        robot.frame_id(options.push_frame)  # unknown names fail here, listing the frames
    pushes = paper_disturbances(
        options.duration,
        seed=options.seed,
        period=options.period,
        width=options.width,
        max_force=max_force if options.max_force is None else options.max_force,
        direction=direction if options.push_direction is None else options.push_direction,
        frame=frame if options.push_frame is None else options.push_frame,
    )
    scaled = options.mass_scale != 1.0 or options.length_scale != 1.0
    limited = bool(options.effort_limit or options.limit_factor is not None)

    def plant_of() -> Plant:  # a fresh plant (a MuJoCo one keeps its state) per run
        model = robot.scaled(options.mass_scale, options.length_scale) if scaled else robot
        return make_plant(model, options.plant, options.mujoco, rate=options.rate, limited=limited)

    plant = plant_of()
    sim = SimulationOptions(
        rate=options.rate,
        disturbances=pushes,
        effort_limit=(
            options.limit_factor * np.abs(eq.u)
            if options.limit_factor is not None
            else options.effort_limit
        ),
        noise=options.noise,
        delay=options.delay,
        seed=options.seed,
        progress=progress,
        raise_on_divergence=False,
        joint_limits=options.joint_limits,
    )
    if estimator is None and options.sensors is not None:
        estimator = make_estimator(robot, options.estimator, options.sensors, equilibrium=eq)
    try:
        res = simulate(robot, ctrl, eq.x, options.duration, sim, plant=plant, estimator=estimator)
    except BaseException as exc:  # Ctrl-C, SIGTERM: keep the run so far next to the others
        if out is not None:
            keep_partial(exc, Path(out) / (stem or f"hold_{options.controller}"))
        raise
    rest = eq.x
    if scaled or eq.residual > REST_TOL:
        # with a model error, or at a pose that is not quite an equilibrium (a
        # nearly idle motion that could not be settled exactly), the robot rests
        # at an offset: recovery is judged against that rest state, found by the
        # same closed loop without pushes
        settle = simulate(
            robot, ctrl, eq.x, 5.0, SimulationOptions(rate=options.rate), plant=plant_of()
        )
        rest = settle.states[-1]
    # with sensors, the error's floor is the estimator's noise (about 1e-3 rad measured on
    # the five-bar with 1e-4 rad encoders), so the end is judged as every recovery is
    final_tol = FINAL_TOL if estimator is None else RECOVERY_TOL
    score = score_hold(robot, res, rest, pushes, final_tol=final_tol)
    shortfall = score["shortfall"]
    if shortfall is not None and res.diverged_at is None and options.controller == "lqr":
        shortfall += (
            f"; the slowest closed-loop mode decays at {slowest_decay(ctrl.result):.3g} 1/s "
            "(the LQR weights k_v and k_u set it)"
        )
    report = HoldReport(
        result=res,
        equilibrium=eq,
        options=options,
        pose=str(pose),
        rest=rest,
        recovered=score["recovered"],
        shortfall=shortfall,
        max_error=score["max_error"],
        final_error=score["final_error"],
        max_action=score["max_action"],
        max_commanded_action=score["max_commanded_action"],
        saturated=score["saturated"],
        max_residual=score["max_residual"],
        offset=float(joint_errors(robot, rest[None, :], eq.x).max()),
        # the same joints as max_error / final_error: those of no idle motion
        **_by_unit_fields(robot, res, rest, ~idle_joint_mask(robot)),
        estimation=estimation_summary(robot, res, estimator),
    )
    files: list[Path] = []
    if out is not None:
        from parallel_lqr.plotting import plot_errors, save_figure

        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        name = stem or f"hold_{options.controller}"
        title = f"{robot.name}: {options.controller.upper()} holding '{pose}' (grey: pushes)"
        if options.plant != "pinocchio":
            title += f", on {options.plant}"
        if options.limit_factor is not None:
            limit = options.limit_factor * np.abs(eq.u)
        else:
            limit = robot.effort_limits() if options.effort_limit else None
        fig = plot_errors(res, eq.x, title=title, effort_limit=limit)
        files += save_figure(fig, folder / name)
        files += _save_run(res, folder / name)
    if html is not None:
        files.append(_animation(robot, res, html))
    return replace(report, files=tuple(files)) if files else report


def default_push(robot: ParallelRobot) -> tuple[float, str | None, tuple[float, float, float]]:
    """The robot's default pushes: largest magnitude [N], frame (None: end effector), direction.

    The YAML's ``push`` key wins; otherwise the magnitude is a tenth of the
    robot's weight (:func:`parallel_lqr.scale.scaled_push`) and the direction
    is :func:`horizontal_push_direction`.
    """
    given = robot.description.push
    max_force = given.get("max_force", scaled_push(robot_scale(robot)))
    frame = given.get("frame")
    if "direction" in given:
        return float(max_force), frame, tuple(given["direction"])
    return float(max_force), frame, horizontal_push_direction(robot, frame)


def horizontal_push_direction(
    robot: ParallelRobot, frame: str | None = None
) -> tuple[float, float, float]:
    """The horizontal unit vector along which ``frame`` (default: the end effector) moves most.

    Horizontal is perpendicular to gravity; the direction is the largest
    singular direction of the frame's velocity over the tangent space at the
    first pose, projected on the horizontal plane, so that a planar mechanism
    is pushed in its plane, whatever its orientation.
    """
    q = robot.pose()
    gravity = np.asarray(robot.description.gravity, dtype=float)
    if np.linalg.norm(gravity) > 0:
        plane = null_space(gravity[None, :] / np.linalg.norm(gravity))  # 3 x 2
    else:
        plane = np.eye(3)[:, :2]
    fid = robot.end_effector if frame is None else robot.frame_id(frame)
    pin.computeJointJacobians(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    jac = pin.getFrameJacobian(robot.model, robot.data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    motion = plane.T @ jac @ null_space(robot.velocity_jacobian(q))
    if motion.size == 0 or not np.any(motion):
        return tuple(plane[:, 0].tolist())  # type: ignore[return-value]
    left = np.linalg.svd(motion)[0][:, 0]
    direction = plane @ left
    direction = direction * np.sign(direction[np.argmax(np.abs(direction))])
    return tuple(float(c) for c in direction)  # type: ignore[return-value]


def check_effort(robot: ParallelRobot, needed: np.ndarray, what: str, way_out: str) -> np.ndarray:
    """The URDF effort limits, after checking that ``needed`` (per actuator) fits in them.

    Parameters
    ----------
    needed:
        The force each actuator needs [N m or N].
    what:
        What needs it, for the message ("holding 'upright'").
    way_out:
        How to run without the limits, for the message.

    Raises
    ------
    EffortLimitError
        Naming each actuated joint over its limit, the needed and allowed
        values, and ``way_out``; also when a limit is missing or zero.
    """
    units = robot.actuator_units
    try:
        limits = robot.effort_limits()
    except RobotDescriptionError as exc:
        raw = np.asarray(robot.model.effortLimit, dtype=float)[robot.actuated_v]
        raise EffortLimitError(
            f"{exc}; {what} needs {format_quantity(needed, units)}; {way_out}",
            needed,
            raw,
            list(robot.actuated_names),
        ) from None
    over = [i for i in range(robot.nu) if abs(needed[i]) > limits[i] * (1 + 1e-9)]
    if over:
        items = ", ".join(
            f"{robot.actuated_names[i]} {abs(needed[i]):.4g} {units[i]} "
            f"> {limits[i]:.4g} {units[i]}"
            for i in over
        )
        raise EffortLimitError(
            f"{robot.name}: {what} needs more than the URDF effort limits ({items}); fix "
            f"<limit effort> in {robot.description.urdf.name} or {way_out}",
            np.abs(needed),
            limits,
            [robot.actuated_names[i] for i in over],
        )
    return limits


def units_of(robot: ParallelRobot) -> dict[str, Any]:
    """Units of each joint (position, velocity, acceleration, effort) and each actuator."""
    return {
        "joints": {j: dict(u) for j, u in robot.joint_units.items()},
        "actuators": dict(zip(robot.actuated_names, robot.actuator_units, strict=True)),
    }


def by_unit(values: np.ndarray, units: Sequence[str]) -> dict[str, float]:
    """Largest |value| among the columns of each unit: {"rad": ..., "m": ...}."""
    out: dict[str, float] = {}
    for unit in dict.fromkeys(units):
        mask = np.array([u == unit for u in units])
        out[unit] = float(np.abs(values[..., mask]).max()) if values.size else 0.0
    return out


def _by_unit_fields(
    robot: ParallelRobot, res: SimulationResult, refs: np.ndarray, keep: np.ndarray | None = None
) -> dict[str, Any]:
    """Errors (in the velocity coordinates: q (-) q_ref) and actions by unit, and the units.

    ``keep`` (a mask over the nv coordinates) restricts the errors to the joints
    a score counts (:func:`score_hold` leaves out the joints of idle motions).
    """
    nq = robot.nq
    refs = np.broadcast_to(refs, res.states.shape)
    if nq == robot.nv:
        err = res.states[:, :nq] - refs[:, :nq]
    else:
        err = np.array(
            [robot.difference(r[:nq], x[:nq]) for x, r in zip(res.states, refs, strict=True)]
        )
    q_units = robot.velocity_units("position")
    if keep is not None and not keep.all():
        err = err[:, keep]
        q_units = tuple(u for u, k in zip(q_units, keep, strict=True) if k)
    return {
        "max_error_by_unit": by_unit(err, q_units),
        "final_error_by_unit": by_unit(err[-1:], q_units),
        "max_action_by_unit": by_unit(res.actions, robot.actuator_units),
        "units": units_of(robot),
    }


def joint_errors(robot: ParallelRobot, states: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """Largest joint error of each state against a reference state (one, or one per state)
    [rad or m]: |q - q_ref|, or |q (-) q_ref| (Pinocchio's ``difference``) with ball joints."""
    nq = robot.nq
    refs = np.broadcast_to(x_ref, states.shape)
    if nq == robot.nv:
        return np.abs(states[:, :nq] - refs[:, :nq]).max(axis=1)
    return np.array(
        [np.abs(robot.difference(r[:nq], x[:nq])).max() for x, r in zip(states, refs, strict=True)]
    )


def estimation_summary(robot: ParallelRobot, res: SimulationResult, est: Any) -> dict | None:
    """The estimator, its sensors and the largest and final estimation errors [rad]
    (max over joints of |q^ (-) q|), next to the tracking error; None without one."""
    if est is None or res.estimates is None:
        return None
    ok = np.isfinite(res.estimates).all(axis=1)
    err = joint_errors(robot, res.estimates[ok], res.states[ok]) if ok.any() else np.array([])
    return {
        "estimator": est.name,
        "sensors": list(est.sensors.names),
        "max_estimation_error": float(err.max()) if err.size else float("nan"),
        "final_estimation_error": float(err[-1]) if err.size else float("nan"),
    }


def slowest_decay(result: Any) -> float:
    """Decay rate of the slowest closed-loop mode of an LQR design [1/s]: -max Re(p),
    or -max ln|z| / dt for a discrete design."""
    poles = np.asarray(result.poles)
    if result.dt:
        return float(np.min(-np.log(np.abs(poles)) / result.dt))
    return float(np.min(-poles.real))


def score_hold(
    robot: ParallelRobot,
    res: SimulationResult,
    x_ref: np.ndarray,
    pushes: Sequence[Disturbance],
    *,
    final_tol: float = FINAL_TOL,
) -> dict[str, Any]:
    """Recovered / max error / final error / max action of a holding run, against ``x_ref``
    (the final error must be under ``final_tol``).

    The error is the largest joint error over the joints that take no part in
    idle motions (:func:`~parallel_lqr.idle.idle_joint_mask`): the controller
    leaves idle motions alone, and the other joints fix the mechanism up to them.
    """
    keep = ~idle_joint_mask(robot)
    if keep.all():
        err = joint_errors(robot, res.states, x_ref)
    else:
        nq = robot.nq
        err = np.array(
            [
                np.abs(pin.difference(robot.model, x_ref[:nq], x[:nq])[keep]).max()
                for x in res.states
            ]
        )
    unit = unit_label(robot.velocity_units("position"))
    shortfall = None
    if res.diverged_at is not None:
        shortfall = f"diverged at {res.diverged_at:.3f} s"
    # before each next push the error must be back under RECOVERY_TOL, and at the end
    # under final_tol as well
    end_tol = min(final_tol, RECOVERY_TOL)
    for nxt in pushes[1:]:
        before = np.searchsorted(res.times, nxt.start) - 1
        if before < 0 or before >= err.size or err[before] > RECOVERY_TOL:
            shortfall = shortfall or (
                f"error {err[before]:.2g} {unit} > {RECOVERY_TOL:g} {unit} at "
                f"{res.times[before]:.3g} s, before the next push"
                if 0 <= before < err.size
                else "the run ended before its pushes"
            )
    if shortfall is None and not err.size:
        shortfall = "no state was recorded"
    elif shortfall is None and not err[-1] < end_tol:
        quiet = res.times[-1] - max((p.start + p.duration for p in pushes), default=res.times[0])
        shortfall = (
            f"final error {err[-1]:.2g} {unit} > {end_tol:g} {unit}, {quiet:.3g} s after the "
            "last push"
        )
    recovered = shortfall is None
    return {
        "recovered": recovered,
        "shortfall": shortfall,
        "max_error": float(err.max()),
        "final_error": float(err[-1]),
        "max_action": float(np.abs(res.actions).max()),
        "max_commanded_action": float(np.abs(res.commanded).max()),
        "saturated": res.saturated,
        "max_residual": float(res.residuals.max()),
        "disturbances": _pushes(pushes),
        "diverged_at": res.diverged_at,
    }


# ------------------------------------------------------------------ case B
@dataclass(frozen=True)
class TrackOptions:
    """Settings of test case B (paper Section VI-B); the defaults reproduce it.

    Attributes
    ----------
    seed:
        Seed of the push magnitudes.
    max_force:
        Push magnitudes ~ U(-max_force, max_force) [N], horizontal at the end effector;
        ``None``: :func:`default_track_push`, the paper's 10 N on the five-bar and as
        much relative to the robot's case-A push on another robot.
    width:
        Push duration [s].
    rate:
        Controller rate [Hz].
    effort_limit:
        Saturate at the URDF effort limits.  Off by default, as in the paper,
        whose computed-torque controller "produces unbounded torques" at the
        singularity; the LQR never comes near the limits on this task.  When
        on, a reference whose actions exceed the limits is refused up front.
    controller:
        ``"lqr"`` (tangent-space trajectory LQR) or ``"ct"`` (computed torque).
    plant:
        ``"pinocchio"`` (the package's plant) or ``"mujoco"``.
    mujoco:
        MuJoCo settings when ``plant`` is ``"mujoco"``; MuJoCo clamps at the
        effort limits only with ``effort_limit``.
    joint_limits:
        URDF position limits in the run: ``"report"``, ``"stop"`` or ``"ignore"``.
    sensors, estimator:
        Output feedback, as in :class:`HoldOptions` (the Kalman filter is the
        time-varying one along the reference).
    """

    seed: int = 0
    max_force: float | None = None
    width: float = 0.1
    rate: float = 1000.0
    effort_limit: bool = False
    controller: str = "lqr"
    plant: str = "pinocchio"
    mujoco: MujocoOptions = MujocoOptions()
    joint_limits: str = "report"
    sensors: str | None = None
    estimator: str = "kalman"


@dataclass(frozen=True)
class TrackReport(_RunReport):
    """The outcome of one run of test case B (:func:`track_run`).

    Attributes
    ----------
    result:
        The simulation record.
    reference:
        The tracked reference.
    options:
        The settings of the run (the controller among them).
    tracked:
        Final joint error under :data:`TRACK_TOL`, over the whole reference,
        without divergence.
    max_error, final_error:
        Largest and final joint error from the reference [rad].
    max_action, max_commanded_action:
        Largest applied and asked-for actuator effort [N m].
    saturated:
        Whether the actuators saturated.
    singularity_crossings:
        Times the reference crosses a forward singularity [s].
    estimation:
        With sensors, as in :class:`HoldReport`; else None.
    files:
        The files written, if any.
    max_error_by_unit, final_error_by_unit, max_action_by_unit, units:
        As for :class:`HoldReport`.
    final_holds:
        Whether the reference's last action holds its last state, when it ends
        at rest (:attr:`TrajectoryLQRResult.final_holds`); None otherwise or
        for computed torque.
    """

    result: SimulationResult
    reference: Trajectory
    options: TrackOptions
    tracked: bool
    max_error: float
    final_error: float
    max_action: float
    max_commanded_action: float
    saturated: bool
    singularity_crossings: tuple[float, ...]
    estimation: dict[str, Any] | None = None
    files: tuple[Path, ...] = ()
    max_error_by_unit: dict[str, float] = field(default_factory=dict)
    final_error_by_unit: dict[str, float] = field(default_factory=dict)
    max_action_by_unit: dict[str, float] = field(default_factory=dict)
    units: dict[str, Any] = field(default_factory=dict)
    final_holds: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (what ``parallel-lqr track --json`` prints per controller)."""
        out: dict[str, Any] = {
            "tracked": self.tracked,
            "max_error": self.max_error,
            "final_error": self.final_error,
            "max_action": self.max_action,
            "max_commanded_action": self.max_commanded_action,
            "saturated": self.saturated,
            "singularity_crossings": list(self.singularity_crossings),
            "diverged_at": self.result.diverged_at,
            "disturbances": _pushes(self.result.disturbances),
            "controller": self.controller,
            "rate": self.options.rate,
            "plant": self.result.plant,
            "plant_settings": self.result.plant_settings,
            "max_error_by_unit": self.max_error_by_unit,
            "final_error_by_unit": self.final_error_by_unit,
            "max_action_by_unit": self.max_action_by_unit,
            "joint_limits": self.result.limit_events,
            "units": self.units,
            "final_holds": self.final_holds,
        }
        return self._with_extras(out)


TRACK_PUSH_RATIO = 2.0 / 3.0
"""Case B's largest push over case A's in the paper: 10 N over 15 N on the five-bar."""


def default_track_push(robot: ParallelRobot) -> float:
    """Case B's default largest push [N]: :data:`TRACK_PUSH_RATIO` of case A's
    (:func:`default_push`), so the paper's 10 N on the five-bar, and pushes scaled to
    the robot elsewhere (a fifteenth of its weight when its YAML gives no push)."""
    return default_push(robot)[0] * 2.0 / 3.0  # exactly 10.0 from 15.0


def tracking_disturbances(
    duration: float, crossings: Sequence[float], options: TrackOptions = TrackOptions()
) -> list[Disturbance]:
    """Case B's pushes: at a quarter and at half of the run, and one ending 50 ms
    before the second singularity crossing (the paper's hardest moment).

    ``options.max_force`` is the robot's (:func:`track_run` puts
    :func:`default_track_push` there when it is None); None here is the paper's 10 N.
    """
    max_force = 10.0 if options.max_force is None else options.max_force
    rng = np.random.default_rng(options.seed)
    starts = [0.25 * duration, 0.5 * duration]
    if len(crossings) >= 2:
        starts.append(crossings[1] - 0.05 - options.width)
    starts = sorted(s for s in starts if 0 <= s and s + options.width < duration)
    out = []
    for start in starts:
        magnitude = rng.uniform(-max_force, max_force)
        out.append(Disturbance(float(start), options.width, (float(magnitude), 0.0, 0.0)))
    return out


def track_run(
    robot: ParallelRobot,
    reference: Trajectory,
    options: TrackOptions = TrackOptions(),
    out: str | Path | None = None,
    *,
    stem: str | None = None,
    html: str | Path | None = None,
    lqr: TrajectoryLQR | None = None,
    progress: bool = False,
    estimator: Any = None,
) -> TrackReport:
    """Run test case B: track ``reference`` with the trajectory LQR or computed torque.

    Parameters
    ----------
    robot:
        The robot (and the plant).
    reference:
        The reference trajectory.
    options:
        The settings (the controller among them); the defaults are the paper's.
    out:
        Folder for the run (``.npz``, ``.csv``), named ``stem`` (default
        ``track_<controller>``); nothing is written when ``None``.  The figure
        comparing controllers is :func:`write_track_figure`.
    html:
        Also write a standalone HTML animation of the run to this file.
    lqr:
        A trajectory LQR already built for ``reference`` (campaigns reuse one).
    progress:
        Show a progress bar.
    estimator:
        An estimator to run instead of the one the options name, as for
        :func:`hold_run`.
    """
    from parallel_lqr.planning import singularity_crossings

    _check_controller(options.controller)
    if options.max_force is None:
        options = replace(options, max_force=default_track_push(robot))
    if options.effort_limit:
        check_effort(
            robot,
            np.abs(reference.actions).max(axis=0),
            "the reference's feedforward action",
            "leave out --effort-limit (effort_limit=False)",
        )
    crossings = singularity_crossings(robot, reference)
    pushes = tracking_disturbances(reference.duration, crossings, options)
    if options.controller == "lqr":
        ctrl: Any = lqr if lqr is not None else TrajectoryLQR(robot, reference)
    else:
        ctrl = ComputedTorque(robot, reference)
    sim = SimulationOptions(
        rate=options.rate,
        disturbances=pushes,
        effort_limit=options.effort_limit,
        progress=progress,
        raise_on_divergence=False,
        joint_limits=options.joint_limits,
    )
    plant = make_plant(
        robot, options.plant, options.mujoco, rate=options.rate, limited=options.effort_limit
    )
    if estimator is None and options.sensors is not None:
        estimator = make_estimator(
            robot,
            options.estimator,
            options.sensors,
            reference=reference,
            lqr=ctrl if isinstance(ctrl, TrajectoryLQR) else None,
        )
    try:
        res = simulate(
            robot,
            ctrl,
            reference.states[0],
            reference.duration,
            sim,
            plant=plant,
            estimator=estimator,
        )
    except BaseException as exc:  # Ctrl-C, SIGTERM: keep the run so far next to the others
        if out is not None:
            keep_partial(exc, Path(out) / (stem or f"track_{options.controller}"))
        raise
    on_manifold = reference.for_robot(robot)  # a hand-made reference may blend linearly
    refs = np.array([on_manifold.at(t)[0] for t in res.times])
    err = joint_errors(robot, res.states, refs)
    report = TrackReport(
        result=res,
        reference=reference,
        options=options,
        tracked=bool(
            res.diverged_at is None
            and err[-1] < TRACK_TOL
            and res.times[-1] >= reference.duration - 1e-9
        ),
        max_error=float(err.max()),
        final_error=float(err[-1]),
        max_action=float(np.abs(res.actions).max()),
        max_commanded_action=float(np.abs(res.commanded).max()),
        saturated=res.saturated,
        singularity_crossings=tuple(float(t) for t in crossings),
        final_holds=getattr(getattr(ctrl, "result", None), "final_holds", None),
        **_by_unit_fields(robot, res, refs),
        estimation=estimation_summary(robot, res, estimator),
    )
    files: list[Path] = []
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        files += _save_run(res, folder / (stem or f"track_{options.controller}"))
    if html is not None:
        files.append(_animation(robot, res, html))
    return replace(report, files=tuple(files)) if files else report


def write_track_figure(
    reports: Sequence[TrackReport],
    out: str | Path,
    stem: str = "track",
    robot: ParallelRobot | None = None,
) -> list[Path]:
    """The Fig. 7-style comparison of the controllers' runs of one reference (.png, .svg)."""
    from parallel_lqr.plotting import plot_case_b, save_figure

    reference = reports[0].reference
    results, errors = {}, {}
    for r in reports:
        if r.tracked:
            label = f"{r.controller.upper()} (tracked)"
        elif r.result.diverged_at is not None:
            label = f"{r.controller.upper()} (lost, diverged at {r.result.diverged_at:.3f} s)"
        else:
            label = f"{r.controller.upper()} (lost)"
        results[label] = r.result
        errors[label] = _run_errors(r, robot)
    crossings = list(reports[0].singularity_crossings)
    limit = None if robot is None else robot.effort_limits()
    fig = plot_case_b(results, reference.times, reference.states, errors, crossings, limit)
    return save_figure(fig, Path(out) / stem)


def _run_errors(report: TrackReport, robot: ParallelRobot | None) -> np.ndarray:
    """The largest joint error at each recorded time of a case-B run [rad or m]."""
    res, reference = report.result, report.reference
    if robot is not None:
        reference = reference.for_robot(robot)
    refs = np.array([reference.at(t)[0] for t in res.times])
    if robot is not None:
        return joint_errors(robot, res.states, refs)
    nq = len(reference.joint_names)
    return np.abs(res.states[:, :nq] - refs[:, :nq]).max(axis=1)


def track_comparison(
    robot: ParallelRobot,
    reference: Trajectory,
    controllers: Sequence[str],
    options: TrackOptions,
    out: str | Path,
    *,
    html: str | Path | Mapping[str, str | Path] | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Case B with each controller: records, optional HTML, the comparison figure and
    ``track.json``; returns that JSON summary (controller -> report, ``figures``).

    ``html`` is a file for the first controller's animation (the others then go
    to ``out/track_<controller>.html``, so the name given is the only one written
    beside it), or a mapping of controller to file.
    """
    folder = check_out_dir(out)
    if html is None:
        pages: dict[str, Path] = {}
    elif isinstance(html, Mapping):
        pages = {name: Path(p) for name, p in html.items()}
    else:
        pages = {name: folder / f"track_{name}.html" for name in controllers}
        pages[controllers[0]] = Path(html)
    for path in pages.values():
        check_output(path, "animation")
    reports = []
    for name in controllers:
        page = pages.get(name)
        run = replace(options, controller=name)
        reports.append(track_run(robot, reference, run, folder, html=page, progress=progress))
    summary: dict[str, Any] = {r.controller: r.to_dict() for r in reports}
    summary["figures"] = [str(f) for f in write_track_figure(reports, folder, robot=robot)]
    write_file(folder / "track.json", json_text(summary, indent=2), "summary")
    return summary


# ----------------------------------------------------------------- files
def _check_controller(name: str) -> None:
    if name not in CONTROLLERS:
        raise ControllerError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")


def keep_partial(exc: BaseException, stem: Path) -> None:
    """Save the record a stopped simulation attached to ``exc`` as ``stem``.npz/.csv.

    The files are named on ``exc.kept`` (the record and the paths) for the
    command line to report; a failed save never replaces the interrupt.
    """
    res = partial_result(exc)
    if res is None or len(res.times) == 0:
        return
    try:
        files = _save_run(res, stem)
    except (ParallelLQRError, OSError):
        return
    with contextlib.suppress(AttributeError, TypeError):
        exc.kept = (res, files)  # type: ignore[attr-defined]


def _save_run(res: SimulationResult, stem: Path) -> list[Path]:
    return [res.save(stem.with_suffix(".npz")), res.save(stem.with_suffix(".csv"))]


def _animation(robot: ParallelRobot, res: SimulationResult, path: str | Path) -> Path:
    from parallel_lqr.viewer import write_animation

    return write_animation(robot, res.times, res.states, path, forces=res.forces)


def _pushes(pushes: Sequence[Disturbance]) -> list[list[float]]:
    return [[d.start, d.duration, d.force[0]] for d in pushes]
