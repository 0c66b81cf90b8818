"""Section 1 of ``parallel_lqr.bench``: one evaluation of each control law on the five-bar.

Run on demand: ``pytest benchmarks/`` (needs pytest-benchmark).  The laws are
called at random (x, t) along a 5 s swing reference, cycling through 1000
samples, as ``run_benchmarks`` does.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import FIVE_BAR, blas_threads_limited, law_samples, swing_reference  # noqa: E402
from parallel_lqr.ct import ComputedTorque  # noqa: E402
from parallel_lqr.lqr import FixedPointLQR  # noqa: E402
from parallel_lqr.preload import holding_equilibrium  # noqa: E402
from parallel_lqr.trajectory_lqr import TrajectoryLQR  # noqa: E402

pytestmark = pytest.mark.benchmark(group="control law (five-bar)")


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module")
def laws():
    robot = load_robot(Path(FIVE_BAR))
    eq = holding_equilibrium(robot, "home")
    reference = swing_reference(robot, 5.0)
    samples = law_samples(robot, reference, 1000)
    return {
        "trajectory_lqr": (TrajectoryLQR(robot, reference), samples),
        "computed_torque": (ComputedTorque(robot, reference), samples),
        "fixed_point_lqr": (FixedPointLQR(robot, eq), [(eq.x, 0.0)]),
    }


def _cycling(law, samples):
    it = itertools.cycle(samples)
    return lambda: law(*next(it))


@pytest.mark.parametrize("name", ["trajectory_lqr", "fixed_point_lqr", "computed_torque"])
def test_law(benchmark, laws, name):
    law, samples = laws[name]
    u = benchmark(_cycling(law, samples))
    assert u.shape == (2,)
