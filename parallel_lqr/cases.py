"""The paper's test cases as functions: A, holding a load at a pose under pushes.

Each returns the simulation record and a JSON-ready report, so the command
line, the demo and a user's script share one implementation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.ct import ComputedTorque
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import ParallelRobot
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
        Pushes are drawn from U(-max_force, 0) [N], horizontal at the end effector.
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
        Measurement noise on q [rad].
    delay:
        Control delay [periods].
    """

    pose: str | None = None
    duration: float = 30.0
    seed: int = 0
    max_force: float = 15.0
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


def hold_pose(
    robot: ParallelRobot, options: HoldOptions = HoldOptions(), *, progress: bool = False
) -> tuple[SimulationResult, dict[str, Any]]:
    """Run test case A: hold the pose with the chosen controller under the pushes."""
    pose = options.pose or (
        "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    )
    eq = holding_equilibrium(robot, pose)
    if options.controller == "lqr":
        ctrl: Any = FixedPointLQR(robot, eq)
    elif options.controller == "ct":
        ctrl = ComputedTorque(robot, eq.x)
    else:
        raise ValueError(f"controller must be 'lqr' or 'ct', got {options.controller!r}")
    pushes = paper_disturbances(
        options.duration,
        seed=options.seed,
        period=options.period,
        width=options.width,
        max_force=options.max_force,
    )
    scaled = options.mass_scale != 1.0 or options.length_scale != 1.0
    plant = (
        PinocchioPlant(robot.scaled(options.mass_scale, options.length_scale)) if scaled else None
    )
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
    )
    res = simulate(robot, ctrl, eq.x, options.duration, sim, plant=plant)
    rest = eq.x
    if plant is not None:
        # with a model error the robot settles at an offset: recovery is judged
        # against that rest state, found by the same closed loop without pushes
        settle = simulate(robot, ctrl, eq.x, 5.0, SimulationOptions(rate=options.rate), plant=plant)
        rest = settle.states[-1]
    report = hold_report(robot, res, rest, pushes)
    report["offset"] = float(np.abs(rest[: robot.nq] - eq.x[: robot.nq]).max())
    report.update(
        controller=options.controller,
        pose=pose,
        rate=options.rate,
        seed=options.seed,
        u0=eq.u.tolist(),
        preload=eq.preload.tolist(),
    )
    return res, report


def hold_report(
    robot: ParallelRobot,
    res: SimulationResult,
    x_ref: np.ndarray,
    pushes: Sequence[Disturbance],
) -> dict[str, Any]:
    """Recovered / max error / final error / max action of a holding run."""
    err = np.abs(res.states[:, : robot.nq] - x_ref[: robot.nq]).max(axis=1)
    recovered = res.diverged_at is None and bool(err[-1] < FINAL_TOL)
    # before each next push (and at the end) the error must be back under RECOVERY_TOL
    for nxt in [*pushes[1:], None]:
        end = res.times[-1] if nxt is None else nxt.start
        before = np.searchsorted(res.times, end) - 1
        if before < 0 or before >= err.size or err[before] > RECOVERY_TOL:
            recovered = False
    return {
        "recovered": recovered,
        "max_error": float(err.max()),
        "final_error": float(err[-1]),
        "max_action": float(np.abs(res.actions).max()),
        "max_commanded_action": float(np.abs(res.commanded).max()),
        "saturated": res.saturated,
        "max_residual": float(res.residuals.max()),
        "disturbances": [[d.start, d.duration, d.force[0]] for d in pushes],
        "diverged_at": res.diverged_at,
    }


# ------------------------------------------------------------------ case B
TRACK_TOL = 1e-2
"""Final joint error [rad] below which a tracking run counts as tracked."""


@dataclass(frozen=True)
class TrackOptions:
    """Settings of test case B (paper Section VI-B); the defaults reproduce it.

    Attributes
    ----------
    seed:
        Seed of the push magnitudes.
    max_force:
        Push magnitudes ~ U(-max_force, max_force) [N], horizontal at the end effector.
    width:
        Push duration [s].
    rate:
        Controller rate [Hz].
    effort_limit:
        Saturate at the URDF effort limits.  Off by default, as in the paper,
        whose computed-torque controller "produces unbounded torques" at the
        singularity; the LQR never comes near the limits on this task.
    """

    seed: int = 0
    max_force: float = 10.0
    width: float = 0.1
    rate: float = 1000.0
    effort_limit: bool = False


def tracking_disturbances(
    duration: float, crossings: Sequence[float], options: TrackOptions = TrackOptions()
) -> list[Disturbance]:
    """Case B's pushes: at a quarter and at half of the run, and one ending 50 ms
    before the second singularity crossing (the paper's hardest moment)."""
    rng = np.random.default_rng(options.seed)
    starts = [0.25 * duration, 0.5 * duration]
    if len(crossings) >= 2:
        starts.append(crossings[1] - 0.05 - options.width)
    starts = sorted(s for s in starts if 0 <= s and s + options.width < duration)
    out = []
    for start in starts:
        magnitude = rng.uniform(-options.max_force, options.max_force)
        out.append(Disturbance(float(start), options.width, (float(magnitude), 0.0, 0.0)))
    return out


def track_reference(
    robot: ParallelRobot,
    reference: Any,
    controller: str = "lqr",
    options: TrackOptions = TrackOptions(),
    *,
    lqr: Any = None,
    progress: bool = False,
) -> tuple[SimulationResult, dict[str, Any]]:
    """Run test case B: track ``reference`` with the trajectory LQR or computed torque."""
    from parallel_lqr.lqr import TrajectoryLQR
    from parallel_lqr.planning import singularity_crossings

    crossings = singularity_crossings(robot, reference)
    pushes = tracking_disturbances(reference.duration, crossings, options)
    if controller == "lqr":
        ctrl: Any = lqr if lqr is not None else TrajectoryLQR(robot, reference)
    elif controller == "ct":
        ctrl = ComputedTorque(robot, reference)
    else:
        raise ValueError(f"controller must be 'lqr' or 'ct', got {controller!r}")
    sim = SimulationOptions(
        rate=options.rate,
        disturbances=pushes,
        effort_limit=options.effort_limit,
        progress=progress,
        raise_on_divergence=False,
    )
    res = simulate(robot, ctrl, reference.states[0], reference.duration, sim)
    ref_q = np.array([reference.at(t)[0][: robot.nq] for t in res.times])
    err = np.abs(res.states[:, : robot.nq] - ref_q).max(axis=1)
    report = {
        "tracked": bool(
            res.diverged_at is None
            and err[-1] < TRACK_TOL
            and res.times[-1] >= reference.duration - 1e-9
        ),
        "max_error": float(err.max()),
        "final_error": float(err[-1]),
        "max_action": float(np.abs(res.actions).max()),
        "max_commanded_action": float(np.abs(res.commanded).max()),
        "saturated": res.saturated,
        "singularity_crossings": [float(t) for t in crossings],
        "diverged_at": res.diverged_at,
        "disturbances": [[d.start, d.duration, d.force[0]] for d in pushes],
        "controller": controller,
        "rate": options.rate,
    }
    return res, report


def track_run(
    robot: ParallelRobot,
    reference: Any,
    controllers: Sequence[str],
    options: TrackOptions,
    out: Path,
    *,
    html: str | Path | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Case B with each controller: Fig. 7-style plot, records, optional HTML; the JSON summary."""
    import json

    from parallel_lqr.plotting import plot_tracking, save_figure

    out.mkdir(parents=True, exist_ok=True)
    results, summary = {}, {}
    for name in controllers:
        res, report = track_reference(robot, reference, name, options, progress=progress)
        files = [res.save(out / f"track_{name}.npz"), res.save(out / f"track_{name}.csv")]
        if html is not None:
            from parallel_lqr.viewer import write_animation

            path = Path(html)
            if name != controllers[0]:  # the first controller gets the name asked for
                path = path.with_name(f"{path.stem}_{name}{path.suffix}")
            files.append(write_animation(robot, res.times, res.states, path, forces=res.forces))
        report["files"] = [str(f) for f in files]
        results[f"{name.upper()} ({'tracked' if report['tracked'] else 'lost'})"] = res
        summary[name] = report
    crossings = summary[controllers[0]]["singularity_crossings"]
    fig = plot_tracking(results, reference.times, reference.states, crossings)
    figures = save_figure(fig, out / "track")
    summary["figures"] = [str(f) for f in figures]
    (out / "track.json").write_text(json.dumps(summary, indent=2))
    return summary
