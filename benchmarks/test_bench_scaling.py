"""Section 6 of ``parallel_lqr.bench``: costs on stacks of k five-bar loops (nq = d_X = 4 k)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import blas_threads_limited, five_bar_chain, law_samples  # noqa: E402
from parallel_lqr.ct import ComputedTorque  # noqa: E402
from parallel_lqr.dynamics import dynamics_of  # noqa: E402
from parallel_lqr.lqr import FixedPointLQR  # noqa: E402
from parallel_lqr.trajectory import Trajectory  # noqa: E402
from parallel_lqr.trajectory_lqr import TrajectoryLQR, continuous_basis  # noqa: E402

SIZES = [1, 2, 4, 8, 15]


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module", params=SIZES, ids=[f"k{k}" for k in SIZES])
def chain(request, tmp_path_factory):
    robot = load_robot(five_bar_chain(request.param, tmp_path_factory.mktemp("chain")))
    assert robot.nv - robot.constraint_rank == robot.nu  # DoF = number of actuators
    eq = dynamics_of(robot).equilibrium(robot.pose("home"))
    short = Trajectory.constant(eq.x, eq.u, 0.002, 1e-3)
    return {
        "robot": robot,
        "eq": eq,
        "fixed": FixedPointLQR(robot, eq),
        "lqr": TrajectoryLQR(robot, short),
        "samples": law_samples(robot, short, 50),
        "basis_ref": Trajectory.constant(eq.x, eq.u, 0.01, 1e-3),
    }


@pytest.mark.benchmark(group="scaling: exact derivatives")
def test_derivatives(benchmark, chain):
    benchmark(dynamics_of(chain["robot"]).derivatives, chain["eq"].x, chain["eq"].u)


@pytest.mark.benchmark(group="scaling: continuous basis over 11 knots")
def test_basis(benchmark, chain):
    benchmark(continuous_basis, chain["robot"], chain["basis_ref"])


@pytest.mark.benchmark(group="scaling: CARE")
def test_care(benchmark, chain):
    r = chain["fixed"].result
    s = benchmark(scipy.linalg.solve_continuous_are, r.A, r.B, r.Q, r.R)
    assert np.allclose(s, r.S, rtol=1e-6, atol=1e-8)


@pytest.mark.benchmark(group="scaling: trajectory LQR law")
def test_trajectory_law(benchmark, chain):
    it = itertools.cycle(chain["samples"])
    benchmark(lambda: chain["lqr"](*next(it)))


@pytest.mark.benchmark(group="scaling: computed-torque law")
def test_computed_torque_law(benchmark, chain):
    ct = ComputedTorque(chain["robot"], chain["eq"].x)
    it = itertools.cycle(chain["samples"])
    benchmark(lambda: ct(*next(it)))
