"""Section 7 of the benchmarks: the control laws exported to C (issue 21).

The fixed-point law at the held pose and the trajectory law along the robot's
planned reference (the five-bar's 3401-knot ``throw.npz`` when it is there, else
the section-1 reference) are exported with :func:`parallel_lqr.export.export_c`
and timed by a compiled C loop (:func:`parallel_lqr.export.timing.time_c_law`);
calling them from Python is measured separately (bare cffi call and the
:class:`~parallel_lqr.export.CompiledLaw` wrapper).  The exported estimator
(``plqr_estimator_update``, the linear Kalman filter of the LQG loop on the
robot's default sensors) is timed the same way, at the fixed point and along the
reference, when the robot's filters can be built there.
"""

from __future__ import annotations

import tempfile
from typing import Any

import numpy as np

from parallel_lqr.bench.harness import Settings, stats, target
from parallel_lqr.bench.sections import Case
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.export import export_c, export_estimator_c, load_compiled
from parallel_lqr.export.timing import time_c_estimator, time_c_law, time_python_calls
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

__all__ = ["bench_c_export"]


def _reference(case: Case) -> tuple[Trajectory, str]:
    planned = case.robot.description.path.parent / "throw.npz"
    if planned.is_file():
        ref = Trajectory.load(planned)
        if ref.nx == case.robot.nx and ref.nu == case.robot.nu:
            return ref, planned.name
    if case.swing is not None:
        return case.swing, "swing"
    return case.hold, "hold"


def bench_c_export(case: Case, settings: Settings, seed: int = 0) -> dict[str, Any]:
    """Seconds per call of the exported laws in C, and from Python through cffi.

    ``c`` is the best pass of the C loop in each round (the code's own cost) and
    ``c_mean`` the mean over all passes (what a shared machine gave); the targets
    are judged on ``c``.
    """
    robot = case.robot
    rng = np.random.default_rng(seed)
    n = 256 if settings.quick else 4096
    passes = 20 if settings.quick else 400
    reference, name = _reference(case)
    fixed = FixedPointLQR(robot, case.equilibrium.x, case.equilibrium.u)
    tracking = TrajectoryLQR(robot, reference)
    samples = {
        "fixed_point": (
            np.zeros(n),
            fixed.result.x0 + 1e-2 * rng.standard_normal((n, robot.nx)),
        ),
    }
    ts = rng.uniform(reference.times[0], reference.times[-1], n)
    xs = np.array([reference.at(t)[0] for t in ts]) + 1e-2 * rng.standard_normal((n, robot.nx))
    samples["trajectory"] = (ts, xs)
    timings: dict[str, Any] = {}
    medians = {}
    for law_name, ctrl in (("fixed_point", fixed), ("trajectory", tracking)):
        ts, xs = samples[law_name]
        with tempfile.TemporaryDirectory(prefix="plqr-bench-") as tmp:
            export_c(ctrl, tmp)
            c_mean, c_best = time_c_law(tmp, ts, xs, repeats=passes, rounds=settings.repeats)
            law = load_compiled(tmp)
        calls = time_python_calls(law, ts, xs, rounds=settings.repeats)
        medians[law_name] = float(np.median(c_best))
        timings[law_name] = {
            "c": stats(c_best),
            "c_mean": stats(c_mean),
            "cffi_call": stats(calls["cffi"]),
            "compiled_law_call": stats(calls["wrapper"]),
        }
    estimators: dict[str, Any] = {}
    try:
        filters = {"estimator_fixed_point": (SteadyStateKalman(robot, case.equilibrium), None)}
    except ParallelLQRError:
        filters = {}
    try:
        filters["estimator_trajectory"] = (
            TrajectoryKalman(robot, reference, lqr=tracking),
            tracking,
        )
    except ParallelLQRError:
        pass
    for est_name, (filt, lqr) in filters.items():
        with tempfile.TemporaryDirectory(prefix="plqr-bench-") as tmp:
            tables = export_estimator_c(filt, tmp, lqr=lqr).estimator
            # the samples in order along the schedule (one knot each), readings and
            # actions near the reference's
            k = np.arange(n) % tables.n_knots
            ts = tables.times[k] if tables.n_knots > 1 else np.arange(n) / tables.rate
            ys = tables.readings[k] + 1e-4 * rng.standard_normal((n, tables.ny))
            us = tables.actions[k] + 1.0 * rng.standard_normal((n, tables.nu))
            c_mean, c_best = time_c_estimator(
                tmp, ts, ys, us, repeats=passes, rounds=settings.repeats
            )
        timings[est_name] = {"c": stats(c_best), "c_mean": stats(c_mean)}
        estimators[est_name] = {"knots": tables.n_knots, "filter_states": tables.n_filter}
    return {
        "reference": name,
        "knots": int(reference.times.size),
        "samples": n,
        "timings": timings,
        "estimators": estimators,
        "targets": [
            target("C fixed-point law per call [s]", medians["fixed_point"], "c_fixed_point_time"),
            target(
                f"C trajectory law per call ({reference.times.size} knots) [s]",
                medians["trajectory"],
                "c_trajectory_time",
            ),
        ],
    }
