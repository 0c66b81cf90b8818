"""The trajectory LQR: the continuous basis, the backward Riccati sweep, the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import ControllerError, load_robot
from parallel_lqr.lqr import FixedPointLQR, zero_order_hold
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR, continuous_basis, riccati_discrete
from parallel_lqr.weights import weights


def test_trajectory_gain_converges_to_the_fixed_point_gain(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    ref = Trajectory.constant(eq.x, eq.u, 3.0, 1e-2)
    fixed = FixedPointLQR(five_bar, eq).result
    traj = TrajectoryLQR(five_bar, ref, S_final=np.zeros((4, 4))).result
    # from S(tf) = 0 the backward Riccati solution approaches the CARE one far from tf
    np.testing.assert_allclose(traj.G[0], fixed.G, rtol=1e-4, atol=1e-4 * np.abs(fixed.G).max())
    assert np.abs(traj.G[-1]).max() < 1e-12
    assert traj.min_eig_S >= -1e-9


def test_discrete_trajectory_gain_converges_to_the_discrete_fixed_point_gain(five_bar):
    """riccati_discrete along a constant reference from S(tf) = 0 approaches the DARE gain
    of the zero-order-hold design at the knot spacing, far from tf."""
    eq = holding_equilibrium(five_bar, "home")
    ref = Trajectory.constant(eq.x, eq.u, 3.0, 1e-3)
    fixed = FixedPointLQR(five_bar, eq, rate=1000.0).result
    lqr = TrajectoryLQR(five_bar, ref, S_final=np.zeros((4, 4)))
    basis = lqr.result.U[0]
    q_full, r = weights(five_bar)
    q_all = np.swapaxes(lqr.result.U, 1, 2) @ q_full @ lqr.result.U
    s_all, k_all = riccati_discrete(
        ref.times, lqr.result.A, lqr.result.B, q_all, r, np.zeros((4, 4))
    )
    g0 = k_all[0] @ basis.T
    np.testing.assert_allclose(g0, fixed.G, rtol=1e-6, atol=1e-6 * np.abs(fixed.G).max())
    assert np.abs(k_all[-1]).max() < 1e-12  # from S(tf) = 0: no gain at the end
    assert min(np.linalg.eigvalsh(s).min() for s in s_all) >= -1e-9


def test_a_fast_continuous_design_is_replaced_by_the_discrete_one_at_the_rate():
    """Cassie's light foot puts a continuous closed-loop pole near 5000 rad/s: at 1 kHz the
    design switches to the discrete one, whose sampled closed loop is stable; the five-bar's
    slow design is kept as it is, bit for bit."""
    cassie = load_robot("cassie_leg")
    eq = holding_equilibrium(cassie, "standing")
    ref = Trajectory.constant(eq.x, eq.u, 0.5, 1e-3)
    continuous = TrajectoryLQR(cassie, ref)
    sampled = TrajectoryLQR(cassie, ref, rate=1000.0)
    assert not continuous.discrete and sampled.discrete
    res = continuous.result
    k = res.K[0]
    assert np.abs(np.linalg.eigvals(res.A[0] - res.B[0] @ k)).max() > 1000.0
    phi, gamma = zero_order_hold(res.A[0], res.B[0], 1e-3)
    radius = {
        name: np.abs(np.linalg.eigvals(phi - gamma @ law.result.K[0])).max()
        for name, law in (("continuous", continuous), ("discrete", sampled))
    }
    assert radius["continuous"] > 1.0 > radius["discrete"]


def test_a_slow_design_keeps_its_continuous_gains_at_the_rate(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    ref = Trajectory.constant(eq.x, eq.u, 0.5, 1e-3)
    plain, sampled = TrajectoryLQR(five_bar, ref), TrajectoryLQR(five_bar, ref, rate=1000.0)
    assert not sampled.discrete
    np.testing.assert_array_equal(plain.result.G, sampled.result.G)


@pytest.mark.parametrize("rate", [0.0, -1.0, float("inf")])
def test_a_rate_that_is_not_positive_and_finite_is_refused(five_bar, rate):
    eq = holding_equilibrium(five_bar, "home")
    ref = Trajectory.constant(eq.x, eq.u, 0.1, 1e-2)
    with pytest.raises(ControllerError, match="rate must be positive and finite"):
        TrajectoryLQR(five_bar, ref, rate=rate)


def swing(five_bar, duration=1.0, dt=2e-3):
    """Open-loop swing from home under a smooth torque, integrated finely: a feasible reference."""
    eq = holding_equilibrium(five_bar, "home")
    ctrl = lambda x, t: eq.u + np.array([15.0, -10.0]) * np.sin(2 * np.pi * t)  # noqa: E731
    res = simulate(
        five_bar,
        ctrl,
        eq.x,
        duration,
        SimulationOptions(rate=1 / dt),
        plant=PinocchioPlant(five_bar, substeps=4),
    )
    return Trajectory(res.times, res.states, res.actions)


def test_continuous_basis_is_orthonormal_tangent_and_smooth(five_bar):
    ref = swing(five_bar)
    u_all, ud_all = continuous_basis(five_bar, ref)
    for k in range(0, ref.times.size, 25):
        np.testing.assert_allclose(u_all[k].T @ u_all[k], np.eye(4), atol=1e-9)
        assert np.abs(five_bar.state_constraint_jacobian(ref.states[k]) @ u_all[k]).max() < 1e-9
    # no sign flips or rotations between knots: each step is what U_dot predicts
    dt = ref.times[1] - ref.times[0]
    jumps = np.abs(np.diff(u_all, axis=0)).max(axis=(1, 2))
    rates = np.abs(ud_all).max(axis=(1, 2))
    assert np.all(jumps <= 1.5 * np.maximum(rates[:-1], rates[1:]) * dt + 1e-9)
    # U_dot from Eq. (33) agrees with differences of the aligned bases
    fd = (u_all[2:] - u_all[:-2]) / (2 * dt)
    assert np.abs(fd - ud_all[1:-1]).max() < 5e-2 * max(1.0, np.abs(ud_all).max())


def test_closed_loop_along_a_trajectory_converges_from_a_perturbation(five_bar):
    ref = swing(five_bar)
    ctrl = TrajectoryLQR(five_bar, ref)
    x0 = ref.states[0].copy()
    x0[:4] += np.array([0.02, 0.0, -0.02, 0.0])
    res = simulate(five_bar, ctrl, x0, ref.duration, SimulationOptions(rate=1000))
    err = np.abs(res.states[:, :4] - np.array([ref.at(t)[0][:4] for t in res.times])).max(axis=1)
    assert err[0] > 3e-3 and err[-1] < 1e-3


def test_linearised_closed_loop_along_a_trajectory_decays(five_bar):
    ref = swing(five_bar)
    r = TrajectoryLQR(five_bar, ref).result
    y = np.ones(4) * 0.01
    dt = ref.times[1] - ref.times[0]
    for k in range(ref.times.size - 1):
        y = y + dt * (r.A[k] - r.B[k] @ r.K[k]) @ y
    assert np.linalg.norm(y) < 0.2 * 0.02


def test_reference_shape_mismatch_is_reported(five_bar):
    bad = Trajectory(np.array([0.0, 1.0]), np.zeros((2, 6)), np.zeros((2, 2)))
    with pytest.raises(ControllerError, match="reference has 6 states"):
        TrajectoryLQR(five_bar, bad)


def test_synthesis_records_disjoint_part_timings_inside_its_total(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    timings = TrajectoryLQR(five_bar, Trajectory.constant(eq.x, eq.u, 0.05, 1e-3)).result.timings
    assert set(timings) == {"basis", "linearisation", "riccati", "total"}
    parts = [timings[p] for p in ("basis", "linearisation", "riccati")]
    assert all(p > 0 for p in parts)
    # measured as consecutive intervals of one clock inside the constructor
    assert sum(parts) <= timings["total"]
