"""The paper's test cases as functions: A, holding a load at a pose under pushes.

Each returns the simulation record and a JSON-ready report, so the command
line, the demo and a user's script share one implementation.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.ct import ComputedTorque
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.robot import ParallelRobot, load_robot
from parallel_lqr.simulation import Disturbance, SimulationResult, paper_disturbances, simulate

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
    mass_scale:
        Plant masses and inertias scaled by this (model error).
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
    mass_scale: float = 1.0
    noise: float = 0.0
    delay: int = 0


def hold_pose(
    robot: ParallelRobot, options: HoldOptions = HoldOptions(), *, progress: bool = False
) -> tuple[SimulationResult, dict[str, Any]]:
    """Run test case A: hold the pose with the chosen controller under the pushes."""
    pose = options.pose or (
        "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    )
    eq = robot.equilibrium(pose)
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
    plant = robot.scaled(options.mass_scale) if options.mass_scale != 1.0 else None
    res = simulate(
        robot,
        ctrl,
        eq.x,
        options.duration,
        rate=options.rate,
        disturbances=pushes,
        effort_limit=options.effort_limit,
        noise=options.noise,
        delay=options.delay,
        plant=plant,
        seed=options.seed,
        progress=progress,
        raise_on_divergence=False,
    )
    report = hold_report(robot, res, eq.x, pushes)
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


def _trial(args: tuple[str, HoldOptions]) -> dict[str, Any]:
    path, options = args
    _, report = hold_pose(load_robot(path), options)
    return {k: report[k] for k in ("recovered", "max_error", "final_error", "max_action", "seed")}


def hold_campaign(
    robot_path: str | Path,
    options: HoldOptions,
    trials: int,
    *,
    workers: int | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Test case A over ``trials`` seeds (options.seed, +1, ...), in parallel processes."""
    jobs = [(str(robot_path), _with_seed(options, options.seed + i)) for i in range(trials)]
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        rows = [_trial(j) for j in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            it = pool.map(_trial, jobs)
            if progress:
                from tqdm import tqdm

                it = tqdm(it, total=trials, unit="trial")
            rows = list(it)
    peaks = np.array([r["max_error"] for r in rows])
    return {
        "trials": trials,
        "recovery_rate": float(np.mean([r["recovered"] for r in rows])),
        "max_error": {
            "median": float(np.median(peaks)),
            "p95": float(np.percentile(peaks, 95)),
            "max": float(peaks.max()),
        },
        "max_action": float(max(r["max_action"] for r in rows)),
        "failed_seeds": [r["seed"] for r in rows if not r["recovered"]],
    }


def _with_seed(options: HoldOptions, seed: int) -> HoldOptions:
    from dataclasses import replace

    return replace(options, seed=seed)
