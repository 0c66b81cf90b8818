"""Section 5 of ``parallel_lqr.bench``: projection and forward kinematics, three ways each."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import (  # noqa: E402
    FIVE_BAR,
    ProximalProjector,
    blas_threads_limited,
    pinocchio_forward_kinematics,
    scipy_forward_kinematics,
    scipy_projection,
)


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module")
def robot():
    return load_robot(FIVE_BAR)


@pytest.fixture(scope="module")
def start(robot):
    return robot.pose("home") + 0.05 * np.random.default_rng(3).standard_normal(4)


@pytest.fixture(scope="module")
def actuated(robot):
    return robot.pose("home")[robot.actuated_v] + np.array([0.04, -0.03])


@pytest.mark.benchmark(group="projection (five-bar)")
def test_project_configuration(benchmark, robot, start):
    benchmark(robot.project_configuration, start)


@pytest.mark.benchmark(group="projection (five-bar)")
def test_scipy_least_squares_projection(benchmark, robot, start):
    benchmark(scipy_projection, robot, start)


@pytest.mark.benchmark(group="projection (five-bar)")
def test_pinocchio_proximal_projection(benchmark, robot, start):
    projector = ProximalProjector.for_robot(robot)
    sol = benchmark(projector.solve, start)
    assert np.allclose(sol.q, robot.project_configuration(start), atol=1e-8)


@pytest.mark.benchmark(group="forward kinematics (five-bar)")
def test_gauss_newton_forward_kinematics(benchmark, robot, actuated):
    benchmark(robot.forward_kinematics, actuated, robot.pose("home"))


@pytest.mark.benchmark(group="forward kinematics (five-bar)")
def test_scipy_forward_kinematics(benchmark, robot, actuated):
    benchmark(scipy_forward_kinematics, robot, actuated, robot.pose("home"))


@pytest.mark.benchmark(group="forward kinematics (five-bar)")
def test_pinocchio_reduced_model_forward_kinematics(benchmark, robot, actuated):
    sol = benchmark(pinocchio_forward_kinematics, robot, actuated, robot.pose("home"))
    ref = robot.forward_kinematics(actuated, robot.pose("home"))
    assert np.allclose(sol.q, ref.q, atol=1e-10)
