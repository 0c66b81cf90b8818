"""Case A and case B with the exported linear Kalman filter, compiled, in the simulator's loop.

For each seed, the same run twice on the five-bar with encoders on q1 and q5 only
(1e-4 rad, 1 kHz): once with the package's Python filter (``--estimator kalman``:
RK4 prediction with g, projection onto the manifold) and once with the linear
filter written by ``parallel-lqr export --c DIR --sensors actuated``, compiled with
the system C compiler and loaded through cffi.  Both runs see the same pushes and
the same sensor noise.  Prints one JSON object (the per-seed rows and a summary);
``docs/export.md`` quotes it.

    python benchmarks/exported_estimator.py --seeds 20 --workers 2 --json out.json
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from typing import Any

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.export import export_estimator_c, load_compiled_estimator
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.track import TrackOptions, track_run
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

ROBOT = "five_bar"


@cache
def _robot() -> Any:
    return load_robot(ROBOT)


@cache
def _fixed_point_filter() -> Any:
    robot = _robot()
    kalman = SteadyStateKalman(robot, holding_equilibrium(robot, "upright"), sensors="actuated")
    with tempfile.TemporaryDirectory() as tmp:
        export_estimator_c(kalman, tmp)
        return load_compiled_estimator(tmp, sensors=kalman.sensors)


@cache
def _throw() -> tuple[Any, Any, Any]:
    robot = _robot()
    reference = Trajectory.load(robot.description.path.parent / "throw.npz")
    lqr = TrajectoryLQR(robot, reference)
    kalman = TrajectoryKalman(robot, reference, "actuated", lqr=lqr)
    with tempfile.TemporaryDirectory() as tmp:
        export_estimator_c(kalman, tmp, lqr=lqr)
        return reference, lqr, load_compiled_estimator(tmp, sensors=kalman.sensors)


def _row(case: str, seed: int, reports: dict[str, Any], seconds: dict[str, float]) -> dict:
    py, c = reports["python"], reports["c"]
    ok = "recovered" if case == "A" else "tracked"
    out: dict[str, Any] = {"case": case, "seed": seed}
    for name, rep in reports.items():
        est = rep.estimation or {}
        out[name] = {
            ok: bool(getattr(rep, ok)),
            "max_error": rep.max_error,
            "final_error": rep.final_error,
            "max_action": rep.max_action,
            "saturated": bool(rep.saturated),
            "max_estimation_error": est.get("max_estimation_error"),
            "seconds": seconds[name],
        }
    n = min(py.result.states.shape[0], c.result.states.shape[0])
    out["state_difference"] = float(np.abs(py.result.states[:n] - c.result.states[:n]).max())
    return out


def case_a(seed: int, duration: float, max_force: float | None = None) -> dict:
    robot = _robot()
    options = HoldOptions(duration=duration, seed=seed, sensors="actuated", max_force=max_force)
    reports, seconds = {}, {}
    for name, estimator in (("python", None), ("c", _fixed_point_filter())):
        start = time.perf_counter()
        reports[name] = hold_run(robot, options, estimator=estimator)
        seconds[name] = time.perf_counter() - start
    return _row("A", seed, reports, seconds)


def case_b(seed: int) -> dict:
    robot = _robot()
    reference, lqr, compiled = _throw()
    options = TrackOptions(seed=seed, sensors="actuated")
    reports, seconds = {}, {}
    for name, estimator in (("python", None), ("c", compiled)):
        start = time.perf_counter()
        reports[name] = track_run(robot, reference, options, lqr=lqr, estimator=estimator)
        seconds[name] = time.perf_counter() - start
    return _row("B", seed, reports, seconds)


def _summary(rows: list[dict], case: str) -> dict:
    mine = [r for r in rows if r["case"] == case]
    ok = "recovered" if case == "A" else "tracked"
    out: dict[str, Any] = {"trials": len(mine)}
    for name in ("python", "c"):
        peak = np.array([r[name]["max_error"] for r in mine])
        est = np.array([r[name]["max_estimation_error"] for r in mine], dtype=float)
        out[name] = {
            ok: int(sum(r[name][ok] for r in mine)),
            "peak_error_median_p95_max": [
                float(np.median(peak)),
                float(np.quantile(peak, 0.95)),
                float(peak.max()),
            ],
            "peak_estimation_error_median_max": [float(np.nanmedian(est)), float(np.nanmax(est))],
            "saturated": int(sum(r[name]["saturated"] for r in mine)),
            "seconds_median": float(np.median([r[name]["seconds"] for r in mine])),
        }
    ratio = np.array([r["c"]["max_error"] / r["python"]["max_error"] for r in mine])
    out["peak_error_ratio_c_over_python_median_max"] = [float(np.median(ratio)), float(ratio.max())]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 of each case (20)")
    parser.add_argument("--duration", type=float, default=30.0, help="case A duration [s] (30)")
    parser.add_argument("--workers", type=int, default=1, help="processes (1)")
    parser.add_argument("--max-force", type=float, help="case A's largest push [N] (the robot's)")
    parser.add_argument("--cases", default="AB", help="which cases: A, B or AB (AB)")
    parser.add_argument("--json", metavar="FILE", help="also write the JSON object here")
    args = parser.parse_args()
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        jobs = []
        if "A" in args.cases:
            jobs += [
                pool.submit(case_a, s, args.duration, args.max_force) for s in range(args.seeds)
            ]
        if "B" in args.cases:
            jobs += [pool.submit(case_b, s) for s in range(args.seeds)]
        rows = [j.result() for j in jobs]
    result = {
        "robot": ROBOT,
        "sensors": "actuated (angle:q1, angle:q5, 1e-4 rad, 1 kHz)",
        "case_a_duration_s": args.duration,
        "case_a_max_force_N": args.max_force,
        "summary": {c: _summary(rows, c) for c in "AB" if c in args.cases},
        "rows": rows,
        "wall_time_s": time.perf_counter() - start,
    }
    text = json.dumps(result, indent=1)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
