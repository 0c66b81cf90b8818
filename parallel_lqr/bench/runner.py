"""The benchmark driver: :func:`run_benchmarks` runs the sections and gathers one result."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from parallel_lqr.bench.c_export import bench_c_export
from parallel_lqr.bench.engines import bench_mujoco
from parallel_lqr.bench.harness import RATE, TARGETS, BenchmarkError, Settings, blas_threads_limited
from parallel_lqr.bench.machine import machine_info
from parallel_lqr.bench.scaling import bench_scaling
from parallel_lqr.bench.sections import (
    bench_control_law,
    bench_kinematics,
    bench_linearisation,
    bench_simulation,
    bench_synthesis,
    case,
)
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.registry import robot_path
from parallel_lqr.robot import load_robot

__all__ = ["FIVE_BAR", "SECTIONS", "run_benchmarks"]

FIVE_BAR = robot_path("five_bar")
"""The paper's five-bar, benchmarked when no robot is given."""

SECTIONS = (
    "control_law",
    "linearisation",
    "synthesis",
    "simulation",
    "kinematics",
    "c_export",
    "mujoco",
    "scaling",
)
"""The sections, in the order they run."""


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
        "simulation", "kinematics", "c_export", "mujoco", "scaling")``; default all.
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
    settings = Settings.make(repeats, quick)
    with blas_threads_limited(blas_threads) as applied:
        return _run_all(robot_paths, settings, chosen, applied, log or (lambda _msg: None))


def _run_all(
    robot_paths: list[str] | None,
    settings: Settings,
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
            "knot_rate_hz": RATE,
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
            shared = case(robot, settings)
        except ParallelLQRError as exc:  # no holding equilibrium at the first pose
            entry["error"] = str(exc)
            out["robots"].append(entry)
            continue
        if shared.swing_error:
            entry["swing_error"] = shared.swing_error
        runners: dict[str, Callable[[], dict[str, Any]]] = {
            "control_law": lambda: bench_control_law(shared, settings),
            "linearisation": lambda: bench_linearisation(shared, settings),
            "synthesis": lambda: bench_synthesis(shared, settings),
            "simulation": lambda: bench_simulation(robot, settings),
            "kinematics": lambda: bench_kinematics(robot, settings),
            "c_export": lambda: bench_c_export(shared, settings),
            "mujoco": lambda: bench_mujoco(robot, settings),
        }
        for name in per_robot:
            say(f"{robot.name}: {name}")
            try:
                entry[name] = runners[name]()
            except ParallelLQRError as exc:
                entry[name] = {"error": str(exc), "targets": []}
        out["robots"].append(entry)
    if "scaling" in chosen:
        out["scaling"] = bench_scaling(settings, say)
    out["elapsed_s"] = time.perf_counter() - start
    return out
