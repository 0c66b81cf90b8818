"""The paper's test case B: tracking a reference across singularities under pushes.

:func:`track_run` runs it with one controller and returns a typed record
(:class:`TrackReport`, with ``to_dict()`` for JSON); given an output folder it
also writes the run's files.  :func:`track_comparison` runs each controller
and draws the Fig. 7-style comparison (:func:`write_track_figure`).  The
command line, the demo, the campaigns (:mod:`parallel_lqr.campaigns`) and a
user's script all go through them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.ct import ComputedTorque
from parallel_lqr.estimation import make_estimator
from parallel_lqr.files import check_out_dir, check_output, json_text, write_file
from parallel_lqr.pushes import default_push, default_track_push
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
from parallel_lqr.simulation import Disturbance, SimulationOptions, SimulationResult, simulate
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

TRACK_TOL = 1e-2
"""Final joint error [rad] below which a tracking run counts as tracked."""


@dataclass(frozen=True)
class TrackOptions(RunOptions):
    """Settings of test case B (paper Section VI-B); the defaults reproduce it.

    Those of :class:`~parallel_lqr.runs.RunOptions`, with:

    Attributes
    ----------
    max_force:
        Push magnitudes ~ U(-max_force, max_force) [N], horizontal at the end effector;
        ``None``: :func:`default_track_push`, the paper's 10 N on the five-bar and as
        much relative to the robot's case-A push on another robot.
    push_direction:
        Unit direction of the pushes (3,); ``None``: the robot's push direction
        (:func:`~parallel_lqr.pushes.default_push`: the YAML's, else the
        horizontal direction in which the end effector moves most, +x on the
        five-bar), as in case A.  A fixed +x would not move a mechanism whose
        plane is y-z, such as the double pendulum.
    effort_limit:
        Off by default, as in the paper, whose computed-torque controller
        "produces unbounded torques" at the singularity; the LQR never comes
        near the limits on this task.  When on, a reference whose actions
        exceed the limits is refused up front; MuJoCo clamps at the effort
        limits only then.
    sensors, estimator:
        As in :class:`~parallel_lqr.runs.RunOptions`; the Kalman filter is the
        time-varying one along the reference.
    """

    push_direction: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class TrackReport(RunReport):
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
            "disturbances": push_rows(self.result.disturbances),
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


def tracking_disturbances(
    duration: float, crossings: Sequence[float], options: TrackOptions = TrackOptions()
) -> list[Disturbance]:
    """Case B's pushes: at a quarter and at half of the run, and one ending 50 ms
    before the second singularity crossing (the paper's hardest moment).

    ``options.max_force`` is the robot's (:func:`track_run` puts
    :func:`default_track_push` there when it is None); None here is the paper's 10 N.
    The pushes point along ``options.push_direction`` (:func:`track_run` puts the
    robot's push direction there when it is None); None here is +x, the paper's.
    """
    max_force = 10.0 if options.max_force is None else options.max_force
    direction = np.array(
        (1.0, 0.0, 0.0) if options.push_direction is None else options.push_direction
    )
    rng = np.random.default_rng(options.seed)
    starts = [0.25 * duration, 0.5 * duration]
    if len(crossings) >= 2:
        starts.append(crossings[1] - 0.05 - options.width)
    starts = sorted(s for s in starts if 0 <= s and s + options.width < duration)
    out = []
    for start in starts:
        magnitude = rng.uniform(-max_force, max_force)
        force = tuple(float(c) for c in float(magnitude) * direction)
        out.append(Disturbance(float(start), options.width, force))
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

    check_controller(options.controller)
    if options.max_force is None:
        options = replace(options, max_force=default_track_push(robot))
    if options.push_direction is None:
        options = replace(options, push_direction=default_push(robot)[2])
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
        ctrl: Any = lqr if lqr is not None else TrajectoryLQR(robot, reference, rate=options.rate)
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
        **by_unit_fields(robot, res, refs),
        estimation=estimation_summary(robot, res, estimator),
    )
    files: list[Path] = []
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        files += save_run(res, folder / (stem or f"track_{options.controller}"))
    if html is not None:
        files.append(run_animation(robot, res, html))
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
