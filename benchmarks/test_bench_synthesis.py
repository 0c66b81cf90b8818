"""Section 3 of ``parallel_lqr.bench``: TrajectoryLQR on 5 s at 1 kHz knots, and its parts."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytest_benchmark")

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.bench import FIVE_BAR, blas_threads_limited, swing_reference  # noqa: E402
from parallel_lqr.dynamics import dynamics_of  # noqa: E402
from parallel_lqr.preload import holding_equilibrium  # noqa: E402
from parallel_lqr.trajectory import Trajectory  # noqa: E402
from parallel_lqr.trajectory_lqr import TrajectoryLQR, continuous_basis, riccati_backward  # noqa: E402
from parallel_lqr.weights import weights  # noqa: E402

pytestmark = pytest.mark.benchmark(group="gain synthesis (five-bar, 5 s at 1 kHz)")


@pytest.fixture(scope="module", autouse=True)
def _one_blas_thread():
    with blas_threads_limited(1):  # as run_benchmarks does: small matrices, shared cores
        yield


@pytest.fixture(scope="module")
def setup():
    robot = load_robot(FIVE_BAR)
    eq = holding_equilibrium(robot, "home")
    return {
        "robot": robot,
        "hold": Trajectory.constant(eq.x, eq.u, 5.0, 1e-3),
        "swing": swing_reference(robot, 5.0),
    }


@pytest.mark.parametrize("kind", ["hold", "swing"])
def test_trajectory_lqr_construction(benchmark, setup, kind):
    lqr = benchmark.pedantic(TrajectoryLQR, (setup["robot"], setup[kind]), rounds=3, iterations=1)
    assert lqr.result.K.shape == (5001, 2, 4)


def test_continuous_basis(benchmark, setup):
    benchmark.pedantic(continuous_basis, (setup["robot"], setup["swing"]), rounds=3, iterations=1)


def test_derivatives_at_the_knots(benchmark, setup):
    robot, ref = setup["robot"], setup["swing"]

    def run():
        for x, u in zip(ref.states, ref.actions, strict=True):
            dynamics_of(robot).derivatives(x, u)

    benchmark.pedantic(run, rounds=3, iterations=1)


def test_riccati_backward(benchmark, setup):
    robot, ref = setup["robot"], setup["swing"]
    res = TrajectoryLQR(robot, ref).result
    q, r = weights(robot)
    q_all = np.einsum("kia,ij,kjb->kab", res.U, q, res.U)
    args = (ref.times, res.A, res.B, q_all, r, res.S_final)
    s_all = benchmark.pedantic(riccati_backward, args, rounds=3, iterations=1)
    assert np.allclose(s_all, res.S)
