"""Section 6 of the benchmarks: costs on a generated family of stacked five-bars
(:func:`~parallel_lqr.bench.chain.five_bar_chain`), nq = 4 k, with the growth
exponent of each cost."""

from __future__ import annotations

import dataclasses
import math
import tempfile
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.linalg

from parallel_lqr.bench.chain import five_bar_chain
from parallel_lqr.bench.harness import RATE, Settings, measure, stats, time_once
from parallel_lqr.bench.references import law_samples
from parallel_lqr.ct import ComputedTorque
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.robot import ParallelRobot, load_robot
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR, continuous_basis, riccati_backward
from parallel_lqr.weights import weights

__all__ = ["SCALING_SERIES", "bench_scaling"]


def _fit_exponent(n: Sequence[float], t: Sequence[float | None]) -> float | None:
    """Slope of log t against log n (least squares), over the sizes that have a figure."""
    pts = [(a, b) for a, b in zip(n, t, strict=True) if b is not None and b > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


SCALING_SERIES = {
    "derivatives": "exact g_x, g_u (derivatives), per call",
    "basis_per_knot": "tangent basis (continuous_basis), per knot",
    "linearisation_per_knot": "derivatives + basis, per knot",
    "riccati_per_knot": "Riccati backward pass, per knot",
    "care": "CARE (solve_continuous_are), per solve",
    "g": "forward dynamics g(x, u), per call",
    "trajectory_lqr_law": "trajectory LQR law, per call",
    "fixed_point_lqr_law": "fixed-point LQR law, per call",
    "computed_torque_law": "computed-torque law, per call",
}
"""The figures of the scaling study, per size."""


def _predict(history: Sequence[tuple[int, float]], d: int) -> float:
    """Riccati time at size d, extrapolated with the last measured exponent (in [3, 6])."""
    if not history:
        return 0.0
    exponent = 4.0
    if len(history) >= 2:
        (d0, t0), (d1, t1) = history[-2], history[-1]
        exponent = math.log(t1 / t0) / math.log(d1 / d0)
    exponent = min(6.0, max(3.0, exponent))
    return history[-1][1] * (d / history[-1][0]) ** exponent


def _scaling_cases(
    robot: ParallelRobot, settings: Settings, seed: int
) -> tuple[dict[str, Callable[[], object]], dict[str, int], Callable[[], object]]:
    """The timed calls at one size: per-call cases, their batch sizes, and the Riccati pass."""
    eq = dynamics_of(robot).equilibrium(robot.pose("home"))
    x, u = eq.x, eq.u
    fixed = FixedPointLQR(robot, eq.x, eq.u)
    res = fixed.result
    short = Trajectory.constant(x, u, 2.0 / RATE, 1.0 / RATE)
    lqr = TrajectoryLQR(robot, short)  # the law's cost does not depend on the knots
    ct = ComputedTorque(robot, x)
    basis_ref = Trajectory.constant(x, u, min(settings.scaling_duration, 0.05), 1.0 / RATE)
    samples = law_samples(robot, short, 50, seed=seed)

    def laws(law: Callable[[np.ndarray, float], np.ndarray]) -> Callable[[], None]:
        def run() -> None:
            for xs, t in samples:
                law(xs, t)

        return run

    cases: dict[str, Callable[[], object]] = {
        "derivatives": lambda: dynamics_of(robot).derivatives(x, u),
        "basis_per_knot": lambda: continuous_basis(robot, basis_ref),
        "care": lambda: scipy.linalg.solve_continuous_are(res.A, res.B, res.Q, res.R),
        "g": lambda: dynamics_of(robot).g(x, u),
        "trajectory_lqr_law": laws(lqr),
        "fixed_point_lqr_law": laws(fixed),
        "computed_torque_law": laws(ct),
    }
    calls = {
        "basis_per_knot": int(basis_ref.times.size),
        "trajectory_lqr_law": len(samples),
        "fixed_point_lqr_law": len(samples),
        "computed_torque_law": len(samples),
    }
    # Riccati over the scaling reference from Q~(tf), so that S has a transient
    d = robot.state_dim
    n_knots = int(round(settings.scaling_duration * RATE)) + 1
    times = np.arange(n_knots) / RATE
    q_w, r_w = weights(robot)
    q_t = res.U.T @ q_w @ res.U
    a_all = np.broadcast_to(res.A, (n_knots, d, d))
    b_all = np.broadcast_to(res.B, (n_knots, d, robot.nu))
    q_all = np.broadcast_to(q_t, (n_knots, d, d))

    def riccati() -> object:
        return riccati_backward(times, a_all, b_all, q_all, r_w, q_t)

    return cases, calls, riccati


def bench_scaling(settings: Settings, log: Callable[[str], None]) -> dict[str, Any]:
    """Costs on the stacked five-bars; rounds interleave all sizes, so load bursts spread out."""
    rows: list[dict[str, Any]] = []
    cases: dict[str, Callable[[], object]] = {}
    calls: dict[str, int] = {}
    riccati: dict[str, Callable[[], object]] = {}
    riccati_calls: dict[str, int] = {}
    history: list[tuple[int, float]] = []  # (d_X, one Riccati pass [s])
    n_knots = int(round(settings.scaling_duration * RATE)) + 1
    with tempfile.TemporaryDirectory(prefix="parallel-lqr-bench-") as tmp:
        for k in settings.scaling_sizes:
            robot = load_robot(five_bar_chain(k, tmp))
            log(f"scaling: {robot.name} (nq {robot.nq})")
            q = robot.pose("home")
            size_cases, size_calls, size_riccati = _scaling_cases(robot, settings, seed=k)
            cases.update({f"{k}:{name}": fn for name, fn in size_cases.items()})
            calls.update({f"{k}:{name}": n for name, n in size_calls.items()})
            row: dict[str, Any] = {
                "k": k,
                "nq": robot.nq,
                "nu": robot.nu,
                "d_X": robot.state_dim,
                "dof": robot.nv - robot.constraint_rank,
                "mobility_ok": robot.nv - robot.constraint_rank == robot.nu,
                "assembly_residual": float(np.linalg.norm(robot.residual(q))),
                "singularity_measure": robot.singularity_measure(q),
                "riccati_knots": n_knots,
            }
            predicted = _predict(history, robot.state_dim)
            if predicted > settings.riccati_budget:
                row["riccati_skipped"] = (
                    f"predicted {predicted:.0f} s > budget {settings.riccati_budget:g} s, "
                    "extrapolated from the smaller sizes"
                )
            else:
                history.append((robot.state_dim, time_once(size_riccati)))
                riccati[f"{k}"] = size_riccati
                riccati_calls[f"{k}"] = n_knots
            rows.append(row)
        log("scaling: timing rounds")
        times = measure(cases, settings, calls)
        long = dataclasses.replace(settings, min_time=0.0)  # one pass per round
        riccati_times = measure(riccati, long, riccati_calls)
    for row in rows:
        k = row["k"]
        row["timings"] = {
            name: stats(times[f"{k}:{name}"]) for name in SCALING_SERIES if f"{k}:{name}" in times
        }
        row["timings"]["linearisation_per_knot"] = {
            "median_s": row["timings"]["derivatives"]["median_s"]
            + row["timings"]["basis_per_knot"]["median_s"]
        }
        row["timings"]["riccati_per_knot"] = (
            stats(riccati_times[f"{k}"]) if f"{k}" in riccati_times else None
        )
    nq = [r["nq"] for r in rows]
    fits: dict[str, Any] = {}
    for series in SCALING_SERIES:
        values = []
        for r in rows:
            figure = r["timings"].get(series)
            values.append(figure["median_s"] if figure else None)
        tail = [v if i >= len(rows) - 4 else None for i, v in enumerate(values)]
        fits[series] = {
            "exponent_all": _fit_exponent(nq, values),
            "exponent_tail": _fit_exponent(nq, tail) if len(rows) > 4 else None,
        }
    return {
        "family": "planar stack of k five-bar loops (five_bar_chain): nq = d_X = 4 k, nu = 2 k",
        "sizes": list(settings.scaling_sizes),
        "riccati_reference_s": settings.scaling_duration,
        "series": SCALING_SERIES,
        "rows": rows,
        "fits": fits,
    }
