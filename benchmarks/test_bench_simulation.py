"""Section 4 of ``parallel_lqr.bench``: the closed-loop five-bar at upright, and a step's parts."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import FIVE_BAR, blas_threads_limited, pinocchio_constraint_dynamics  # noqa: E402
from parallel_lqr.dynamics import dynamics_of  # noqa: E402
from parallel_lqr.lqr import FixedPointLQR  # noqa: E402
from parallel_lqr.plant import PinocchioPlant  # noqa: E402
from parallel_lqr.preload import holding_equilibrium  # noqa: E402
from parallel_lqr.simulation import simulate  # noqa: E402

pytestmark = pytest.mark.benchmark(group="simulation (five-bar at upright, 1 kHz)")


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module")
def loop():
    robot = load_robot(FIVE_BAR)
    eq = holding_equilibrium(robot, "upright")
    controller = FixedPointLQR(robot, eq)
    x0 = robot.project_state(eq.x + np.r_[0.01, -0.01, 0.01, 0.0, 0, 0, 0, 0])
    return robot, controller, x0


def test_one_second_of_closed_loop(benchmark, loop):
    robot, controller, x0 = loop
    run = benchmark.pedantic(simulate, (robot, controller, x0, 1.0), rounds=3, iterations=1)
    assert run.residuals.max() < 1e-6


def test_rk4_step(benchmark, loop):
    robot, controller, x0 = loop
    benchmark(PinocchioPlant(robot).integrate, x0, controller(x0, 0.0), {}, 1e-3)


def test_projection_after_a_step(benchmark, loop):
    robot, controller, x0 = loop
    x1 = PinocchioPlant(robot).integrate(x0, controller(x0, 0.0), {}, 1e-3)
    benchmark(robot.project_state, x1)


def test_pinocchio_constraint_dynamics_floor(benchmark, loop):
    robot, controller, x0 = loop
    accel = pinocchio_constraint_dynamics(robot)
    tau = robot.S @ controller(x0, 0.0)
    a = benchmark(accel, x0, tau)
    assert np.allclose(a, dynamics_of(robot).g(x0, controller(x0, 0.0))[4:], atol=1e-8)
