"""Tangent-space LQR against closed-form cases and invariants."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from parallel_lqr import ControllerError, NotStabilizableError
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.lqr import FixedPointLQR, lqr_full_state, zero_order_hold
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.stabilizability import stabilizability
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR, continuous_basis
from parallel_lqr.weights import weights


def test_full_state_lqr_is_not_stabilizable_as_section_iii_says(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    q, r = weights(five_bar)
    with pytest.raises(
        NotStabilizableError, match="full-state LQR: the linearisation is not stabilizable"
    ):
        lqr_full_state(five_bar, eq.x, eq.u, q, r)


@pytest.mark.parametrize("pose", ["home", "upright"])
def test_tangent_lqr_stabilizes_home_and_the_singular_upright_pose(five_bar, pose):
    ctrl = FixedPointLQR(five_bar, holding_equilibrium(five_bar, pose))
    res = ctrl.result
    assert np.all(res.poles.real < 0)
    assert res.K.shape == (2, 4) and res.U.shape == (8, 4)
    np.testing.assert_allclose(res.U.T @ res.U, np.eye(4), atol=1e-12)
    # the Riccati solution solves the CARE
    care = (
        res.S @ res.A
        + res.A.T @ res.S
        - res.S @ res.B @ np.linalg.solve(res.R, res.B.T @ res.S)
        + res.Q
    )
    assert np.abs(care).max() < 1e-6 * np.abs(res.S).max()
    np.testing.assert_allclose(ctrl(res.x0), res.u0)


def test_minimum_norm_action_at_upright_is_refused_with_the_package_error(five_bar):
    eq = holding_equilibrium(five_bar, "upright", preload=0.0)
    a, b, _ = tangent_linearization(five_bar, eq.x, eq.u)
    report = stabilizability(a, b)
    assert not report.stabilizable and report.uncontrollable.real.max() > 1.0
    with pytest.raises(NotStabilizableError, match="preload") as info:
        FixedPointLQR(five_bar, eq)
    assert info.value.modes.size == 1


def test_linearisation_in_a_tangent_basis(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    lin = dynamics_of(five_bar).derivatives(eq.x, eq.u)
    a, b, basis = tangent_linearization(five_bar, eq.x, eq.u)
    np.testing.assert_allclose(lin.in_basis(basis)[0], a)
    np.testing.assert_allclose(lin.in_basis(basis)[1], b)
    # U spans the tangent space: g_x maps it into itself at a fixed point
    np.testing.assert_allclose(basis @ a, lin.g_x @ basis, atol=1e-9)


def test_open_loop_poles_do_not_depend_on_the_basis(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    a, _, basis = tangent_linearization(five_bar, eq.x, eq.u)
    rot = scipy.linalg.qr(np.random.default_rng(0).standard_normal((4, 4)))[0]
    a2, _, _ = tangent_linearization(five_bar, eq.x, eq.u, basis @ rot)
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(a)), np.sort_complex(np.linalg.eigvals(a2)), atol=1e-9
    )


def test_discrete_gain_converges_to_the_continuous_one_as_the_rate_grows(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    k_c = FixedPointLQR(five_bar, eq).result.K
    errors = [
        np.abs(FixedPointLQR(five_bar, eq, rate=rate).result.K - k_c).max()
        for rate in (50, 500, 5000)
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-2 * np.abs(k_c).max()
    assert np.all(np.abs(FixedPointLQR(five_bar, eq, rate=1000).result.poles) < 1)


def test_zero_order_hold_of_a_double_integrator():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    ad, bd = zero_order_hold(a, b, 0.1)
    np.testing.assert_allclose(ad, [[1, 0.1], [0, 1]])
    np.testing.assert_allclose(bd, [[0.005], [0.1]])


def test_per_joint_weights_and_bad_weights(five_bar):
    q, r = weights(five_bar, k_q={"q1": 5.0}, k_v=1.0, k_u={"q5": 3.0})
    assert q[0, 0] == 5.0 and q[1, 1] == 0.0 and q[4, 4] == 1.0
    assert r[0, 0] == 1.0 and r[1, 1] == 3.0
    with pytest.raises(ControllerError, match="unknown joint.*'q9'"):
        weights(five_bar, k_q={"q9": 1.0})
    eq = holding_equilibrium(five_bar, "home")
    with pytest.raises(ControllerError, match="Q must be a 8x8 matrix"):
        FixedPointLQR(five_bar, eq, Q=np.eye(3))
    with pytest.raises(ControllerError, match="R must be positive definite"):
        FixedPointLQR(five_bar, eq, R=np.zeros((2, 2)))
    with pytest.raises(ControllerError, match="Q must be a symmetric matrix"):
        FixedPointLQR(five_bar, eq, Q=np.triu(np.ones((8, 8))))


def test_trajectory_gain_converges_to_the_fixed_point_gain(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    ref = Trajectory.constant(eq.x, eq.u, 3.0, 1e-2)
    fixed = FixedPointLQR(five_bar, eq).result
    traj = TrajectoryLQR(five_bar, ref, S_final=np.zeros((4, 4))).result
    # from S(tf) = 0 the backward Riccati solution approaches the CARE one far from tf
    np.testing.assert_allclose(traj.G[0], fixed.G, rtol=1e-4, atol=1e-4 * np.abs(fixed.G).max())
    assert np.abs(traj.G[-1]).max() < 1e-12
    assert traj.min_eig_S >= -1e-9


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
