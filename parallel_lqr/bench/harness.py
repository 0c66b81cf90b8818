"""The timing harness of the benchmarks: rounds, statistics, ratios and targets.

Timing protocol.  The machine this runs on is shared and noisy, so every
figure is a set of rounds: each round repeats the call enough times to last
``min_time`` (timeit's calibration), the garbage collector off, and the
result reports the median per-call time with the quartiles and the extremes
over rounds.  Figures compared with each other (LQR against computed torque,
exact against finite differences, g against Pinocchio's constraintDynamics)
are measured in interleaved rounds, and their ratio is taken round by round.
The BLAS libraries run on one thread during the run
(:func:`blas_threads_limited`): every matrix here is small, and a
multi-threaded OpenBLAS on a loaded two-core machine spends its time in
thread contention.
"""

from __future__ import annotations

import contextlib
import gc
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from parallel_lqr.errors import ParallelLQRError

__all__ = [
    "RATE",
    "TARGETS",
    "BenchmarkError",
    "Settings",
    "blas_threads_limited",
    "measure",
    "ratio",
    "stats",
    "target",
    "time_once",
]

RATE = 1000.0
"""Control rate and knot rate of every benchmark [Hz]."""

TARGETS: dict[str, tuple[str, float]] = {
    "law_ratio": (">=", 10.0),  # computed torque / trajectory LQR, per call
    "law_time": ("<=", 3e-6),  # trajectory LQR per call [s]
    "fd_ratio": (">=", 6.0),  # finite differences / exact derivatives
    "synthesis_time": ("<=", 0.4),  # TrajectoryLQR on 5 s at 1 kHz, five-bar [s]
    "real_time_factor": (">=", 40.0),  # closed-loop five-bar simulation
    "g_ratio": ("<=", 1.5),  # g / Pinocchio's constraintDynamics, per call
    "c_fixed_point_time": ("<=", 50e-9),  # exported C fixed-point law per call [s] (issue 21)
    "c_trajectory_time": ("<=", 200e-9),  # exported C trajectory law, 3401 knots [s] (issue 21)
}
"""The performance targets: (comparison, threshold), the goals of issue 20."""


class BenchmarkError(ParallelLQRError, ValueError):
    """The benchmarks were asked for something they cannot do (a bad option value)."""


@dataclass(frozen=True)
class Settings:
    """The sizes and lengths of one benchmark run (full or quick)."""

    quick: bool
    repeats: int
    min_time: float  # length of one timing round [s]
    reference_duration: float  # sections 1 and 3 [s]
    simulation_duration: float  # section 4 [s]
    law_samples: int
    derivative_states: int
    kinematics_samples: int
    scaling_sizes: tuple[int, ...]
    scaling_duration: float  # reference of the scaling Riccati [s]
    riccati_budget: float  # predicted time above which a scaling Riccati is skipped [s]

    @classmethod
    def make(cls, repeats: int, quick: bool) -> Settings:
        """The settings of a full or a quick run with ``repeats`` rounds per figure."""
        if repeats < 1:
            raise BenchmarkError(f"repeats must be at least 1, got {repeats}")
        if quick:
            return cls(True, min(repeats, 3), 0.01, 1.0, 0.5, 200, 2, 10, (1, 2, 3), 0.05, 5.0)
        return cls(
            False, repeats, 0.1, 5.0, 5.0, 1000, 5, 50, (1, 2, 3, 4, 6, 8, 11, 15), 1.0, 30.0
        )


def time_once(fn: Callable[[], object], loops: int = 1) -> float:
    """Wall time [s] of ``loops`` calls of ``fn``, the garbage collector off."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        start = time.perf_counter()
        for _ in range(loops):
            fn()
        return time.perf_counter() - start
    finally:
        if enabled:
            gc.enable()


def measure(
    cases: Mapping[str, Callable[[], object]],
    settings: Settings,
    calls: Mapping[str, int] | None = None,
) -> dict[str, np.ndarray]:
    """Per-call seconds of each case, one value per round, rounds interleaved.

    ``calls[name]`` is how many evaluations one call of the case performs (a
    batch over samples); the result is divided by it.
    """
    calls = calls or {}
    loops = {}
    for name, fn in cases.items():
        first = time_once(fn)  # warm-up and calibration
        loops[name] = max(1, math.ceil(settings.min_time / max(first, 1e-9)))
    out: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(settings.repeats):
        for name, fn in cases.items():
            out[name].append(time_once(fn, loops[name]) / (loops[name] * calls.get(name, 1)))
    return {name: np.array(values) for name, values in out.items()}


def stats(samples: Sequence[float] | np.ndarray, unit: str = "s") -> dict[str, Any]:
    """Median, quartiles and extremes of a set of rounds."""
    a = np.asarray(samples, dtype=float)
    q1, median, q3 = np.percentile(a, [25, 50, 75])
    return {
        f"median_{unit}": float(median),
        f"q1_{unit}": float(q1),
        f"q3_{unit}": float(q3),
        f"min_{unit}": float(a.min()),
        f"max_{unit}": float(a.max()),
        "rounds": int(a.size),
    }


def ratio(num: np.ndarray, den: np.ndarray) -> dict[str, Any]:
    """Statistics of the round-by-round ratio of two interleaved measurements."""
    return stats(np.asarray(num) / np.asarray(den), unit="x")


def target(
    name: str, value: float, key: str, note: str | None = None, limit: float | None = None
) -> dict[str, Any]:
    """A target of :data:`TARGETS` with its verdict.

    ``limit`` is the best the measure could be on this machine (for instance
    the real-time factor of four Pinocchio calls per step), for the report.
    """
    op, threshold = TARGETS[key]
    met = bool(value >= threshold) if op == ">=" else bool(value <= threshold)
    out: dict[str, Any] = {
        "name": name,
        "key": key,
        "value": float(value),
        "op": op,
        "threshold": threshold,
        "met": met,
    }
    if limit is not None:
        out["limit"] = float(limit)
    if note:
        out["note"] = note
    return out


@contextlib.contextmanager
def blas_threads_limited(threads: int | None) -> Iterator[str]:
    """Limit the BLAS libraries to ``threads`` threads inside the block (``threadpoolctl``).

    Yields what was applied: the number, ``"unchanged"`` for ``None``, or a
    note when ``threadpoolctl`` is not installed (nothing is changed then).
    """
    if threads is None:
        yield "unchanged"
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield f"{threads} asked, not applied (threadpoolctl missing)"
        return
    with threadpool_limits(limits=threads, user_api="blas"):
        yield str(threads)
