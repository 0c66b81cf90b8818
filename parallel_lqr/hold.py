"""The paper's test case A: holding a load at a pose under pushes.

:func:`hold_run` runs it with one controller and returns a typed record
(:class:`HoldReport`, with ``to_dict()`` for JSON); given an output folder it
also writes the run's files.  :func:`score_hold` holds the recovery criteria
(:data:`RECOVERY_TOL`, :data:`FINAL_TOL`).  The command line, the demo, the
campaigns (:mod:`parallel_lqr.campaigns`) and a user's script all go through it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from parallel_lqr.ct import ComputedTorque
from parallel_lqr.dynamics import Equilibrium
from parallel_lqr.errors import ControllerError
from parallel_lqr.estimation import make_estimator
from parallel_lqr.idle import idle_joint_mask
from parallel_lqr.joints import unit_label
from parallel_lqr.lqr import sampled_fixed_point_lqr
from parallel_lqr.plant import Plant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.pushes import default_push
from parallel_lqr.robot import ParallelRobot
from parallel_lqr.runs import (
    RunOptions,
    RunReport,
    by_unit_fields,
    check_controller,
    check_effort,
    estimation_summary,
    joint_errors,
    keep_partial,
    make_plant,
    push_rows,
    run_animation,
    save_run,
)
from parallel_lqr.simulation import (
    Disturbance,
    SimulationOptions,
    SimulationResult,
    paper_disturbances,
    simulate,
)

RECOVERY_TOL = 1e-2
"""Joint error [rad] that must be regained before each next push (and 1e-3 at the end)."""


FINAL_TOL = 1e-3


REST_TOL = 1e-6
"""Acceleration residual [rad/s^2] of the held state above which recovery is
judged against the closed loop's own rest state rather than the pose."""


@dataclass(frozen=True)
class HoldOptions(RunOptions):
    """Settings of test case A (paper Section VI-A); the defaults reproduce it.

    Besides those of :class:`~parallel_lqr.runs.RunOptions` (seed, push
    width, rate, controller, plant, MuJoCo settings, joint limits, sensors,
    estimator), with pushes of 0.2 s saturated at the URDF effort limits:

    Attributes
    ----------
    pose:
        Pose to hold (default ``upright`` if the robot has it, else its first).
    duration:
        Run length [s].
    max_force:
        Pushes are drawn from U(-max_force, 0) [N]; ``None``: the robot's
        default (:func:`default_push`).
    push_frame:
        Frame the pushes act at; ``None``: the YAML's ``push.frame``, else the
        end effector.
    push_direction:
        Direction of the pushes (normalised); ``None``: the YAML's
        ``push.direction``, else :func:`horizontal_push_direction`.
    period:
        One push every ``period`` s.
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
    """

    width: float = 0.2
    effort_limit: bool = True
    pose: str | None = None
    duration: float = 30.0
    push_frame: str | None = None
    push_direction: tuple[float, float, float] | None = None
    period: float = 3.0
    limit_factor: float | None = None
    mass_scale: float = 1.0
    length_scale: float = 1.0
    noise: float = 0.0
    delay: int = 0


@dataclass(frozen=True)
class HoldReport(RunReport):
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
            "disturbances": push_rows(self.result.disturbances),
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
    check_controller(options.controller)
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
        **by_unit_fields(robot, res, rest, ~idle_joint_mask(robot)),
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
        files += save_run(res, folder / name)
    if html is not None:
        files.append(run_animation(robot, res, html))
    return replace(report, files=tuple(files)) if files else report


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
        "disturbances": push_rows(pushes),
        "diverged_at": res.diverged_at,
    }
