"""Section 2 of ``parallel_lqr.bench``: exact derivatives of g against central differences."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import FIVE_BAR, blas_threads_limited  # noqa: E402
from parallel_lqr.dynamics import dynamics_of  # noqa: E402
from parallel_lqr.preload import holding_equilibrium  # noqa: E402

pytestmark = pytest.mark.benchmark(group="linearisation (five-bar)")


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module")
def point():
    robot = load_robot(FIVE_BAR)
    rng = np.random.default_rng(1)
    eq = holding_equilibrium(robot, "home")
    q = robot.project_configuration(eq.x[:4] + 0.1 * rng.standard_normal(4))
    x = robot.project_state(np.concatenate([q, 0.5 * rng.standard_normal(4)]))
    return robot, x, eq.u + rng.standard_normal(2)


def test_exact_derivatives(benchmark, point):
    robot, x, u = point
    lin = benchmark(dynamics_of(robot).derivatives, x, u)
    fd = dynamics_of(robot).finite_difference_derivatives(x, u)
    assert np.abs(lin.g_x - fd.g_x).max() < 1e-6 * np.abs(lin.g_x).max()


def test_finite_difference_derivatives(benchmark, point):
    robot, x, u = point
    benchmark(dynamics_of(robot).finite_difference_derivatives, x, u)


def test_forward_dynamics(benchmark, point):
    robot, x, u = point
    benchmark(dynamics_of(robot).g, x, u)
