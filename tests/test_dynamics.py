"""Constrained dynamics and its exact derivatives, against finite differences on the manifold."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import DynamicsError
from parallel_lqr.dynamics import ConstrainedDynamics, dynamics_of
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.tangent import tangent_basis

from .helpers import fd4, random_state, relative_error


def robots(five_bar, spatial_robot):
    return [(five_bar, "end_effector", 3, 0.4), (spatial_robot, "tip", 6, 0.05)]


@pytest.mark.parametrize("seed", range(8))
def test_g_x_along_the_tangent_space_matches_finite_differences(five_bar, spatial_robot, seed):
    rng = np.random.default_rng(seed)
    for robot, frame, size, spread in robots(five_bar, spatial_robot):
        x = random_state(robot, rng, spread)
        u = 5 * rng.standard_normal(robot.nu)
        ext = {frame: 5 * rng.standard_normal(size)}
        lin = dynamics_of(robot).derivatives(x, u, ext)
        basis = tangent_basis(robot.state_constraint_jacobian(x))
        fd = fd4(lambda y: dynamics_of(robot).g(y, u, ext), x, basis)
        assert relative_error(lin.g_x @ basis, fd) < 1e-6


@pytest.mark.parametrize("seed", range(8))
def test_g_u_matches_finite_differences(five_bar, spatial_robot, seed):
    rng = np.random.default_rng(100 + seed)
    for robot, _, _, spread in robots(five_bar, spatial_robot):
        x = random_state(robot, rng, spread)
        u = 5 * rng.standard_normal(robot.nu)
        lin = dynamics_of(robot).derivatives(x, u)
        fd = fd4(lambda w: dynamics_of(robot).g(x, w), u, np.eye(robot.nu))
        assert relative_error(lin.g_u, fd) < 1e-6
        np.testing.assert_allclose(lin.xdot, dynamics_of(robot).g(x, u), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_g_keeps_the_state_on_the_manifold(five_bar, spatial_robot, seed):
    rng = np.random.default_rng(200 + seed)
    for robot, frame, size, spread in robots(five_bar, spatial_robot):
        x = random_state(robot, rng, spread)
        xdot = dynamics_of(robot).g(
            x, rng.standard_normal(robot.nu), {frame: rng.standard_normal(size)}
        )
        # d/dt F(x) = F_x xdot: position rows give J v = 0, velocity rows J a + Jdot v = 0
        assert np.abs(robot.state_constraint_jacobian(x) @ xdot).max() < 1e-9


def test_finite_difference_baseline_agrees_with_exact_derivatives(five_bar):
    x = random_state(five_bar, np.random.default_rng(7), 0.4)
    u = np.array([3.0, -2.0])
    exact = dynamics_of(five_bar).derivatives(x, u)
    fd = dynamics_of(five_bar).finite_difference_derivatives(x, u)
    assert relative_error(exact.g_x, fd.g_x) < 1e-6
    assert relative_error(exact.g_u, fd.g_u) < 1e-6


def test_baumgarte_derivatives_match_finite_differences(five_bar):
    dyn = ConstrainedDynamics(five_bar, baumgarte=(5.0, 10.0))
    rng = np.random.default_rng(8)
    x = random_state(five_bar, rng, 0.4)
    x[:4] += 1e-3 * rng.standard_normal(4)  # off the manifold, where Baumgarte acts
    u = np.array([1.0, 2.0])
    lin = dyn.derivatives(x, u)
    fd = fd4(lambda y: dyn.g(y, u), x, np.eye(8))
    assert relative_error(lin.g_x, fd) < 1e-6


def test_unconstrained_energy_is_conserved_over_5s(five_bar):
    """u = 0, no damping: g integrated tightly (DOP853) keeps the energy to 1e-6 relative."""
    from scipy.integrate import solve_ivp

    dyn = dynamics_of(five_bar)
    x0 = five_bar.state(five_bar.pose("home"))
    zero = np.zeros(2)
    sol = solve_ivp(
        lambda t, x: dyn.g(x, zero), (0, 5), x0, method="DOP853", rtol=1e-11, atol=1e-11
    )
    e0 = dyn.energy(x0)
    drift = max(abs(dyn.energy(x) - e0) for x in sol.y.T)
    assert drift < 1e-6 * max(1.0, abs(e0))
    assert np.abs(sol.y[:4, -1] - x0[:4]).max() > 0.1  # it did move


def test_home_has_a_unique_holding_action(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    assert eq.unique and eq.family_dim == 0
    assert eq.residual < 1e-9
    np.testing.assert_allclose(eq.u, eq.u_min)


def test_upright_holding_actions_form_a_family(five_bar):
    eq = dynamics_of(five_bar).equilibrium(five_bar.pose("upright"))
    assert not eq.unique and eq.family_dim == 1
    for s in (-50.0, 0.0, 10.0, 100.0):
        member = dynamics_of(five_bar).equilibrium(five_bar.pose("upright"), preload=s)
        assert member.residual < 1e-9
        np.testing.assert_allclose(member.u, eq.u_min + s * eq.family[:, 0])
    # the preload is antagonistic: equal and opposite torques on the two actuators
    np.testing.assert_allclose(abs(eq.family[0, 0]), abs(eq.family[1, 0]), rtol=1e-6)


def test_inverse_dynamics_reproduces_forward_dynamics_away_from_singularities(five_bar):
    x = random_state(five_bar, np.random.default_rng(9), 0.2)
    u = np.array([4.0, -3.0])
    fwd = dynamics_of(five_bar).forward(x, u)
    inv = dynamics_of(five_bar).inverse_dynamics(x, fwd.a[five_bar.actuated_v])
    np.testing.assert_allclose(inv.u, u, atol=1e-8)
    assert inv.residual < 1e-9 and inv.condition < 1e3


def test_inverse_dynamics_blows_up_near_the_forward_singularity(five_bar):
    x = five_bar.state(five_bar.pose("upright"))
    inv = dynamics_of(five_bar).inverse_dynamics(x, np.array([1.0, -1.0]))
    assert inv.condition > 1e12


def test_bad_action_shape_is_reported(five_bar):
    with pytest.raises(DynamicsError, match=r"expected an action of 2 values \(q1, q5\)"):
        dynamics_of(five_bar).g(five_bar.state(five_bar.pose()), np.zeros(3))


def test_bad_external_force_is_reported(five_bar):
    x = five_bar.state(five_bar.pose())
    with pytest.raises(DynamicsError, match="unknown frame 'hand'"):
        dynamics_of(five_bar).g(x, np.zeros(2), {"hand": np.zeros(3)})
    with pytest.raises(DynamicsError, match="expected 3 .* or 6"):
        dynamics_of(five_bar).g(x, np.zeros(2), {"end_effector": np.zeros(2)})


@pytest.mark.parametrize("seed", range(3))
def test_forward_dynamics_equals_pinocchio_constraint_dynamics(five_bar, spatial_robot, seed):
    """Pinocchio's own proximal solver (mu > 0: the planar point closure has a zero row)
    gives the same accelerations as the rank-aware KKT solve here."""
    import pinocchio as pin

    rng = np.random.default_rng(300 + seed)
    for robot, _, _, spread in robots(five_bar, spatial_robot):
        model = robot.model
        data = model.createData()
        models = []
        for c in robot.closures:
            fa, fb = model.frames[c.frame_a], model.frames[c.frame_b]
            kind = pin.ContactType.CONTACT_3D if c.size == 3 else pin.ContactType.CONTACT_6D
            models.append(
                pin.RigidConstraintModel(
                    kind,
                    model,
                    fa.parentJoint,
                    fa.placement,
                    fb.parentJoint,
                    fb.placement,
                    pin.ReferenceFrame.LOCAL,
                )
            )
        datas = [cm.createData() for cm in models]
        pin.initConstraintDynamics(model, data, models, datas)
        x = random_state(robot, rng, spread)
        u = 5 * rng.standard_normal(robot.nu)
        q, v = x[: robot.nq], x[robot.nq :]
        for mu in (1e-8, 1e-10):
            settings = pin.ProximalSettings(1e-14, mu, 200)
            a_pin = pin.constraintDynamics(model, data, q, v, robot.S @ u, models, datas, settings)
            np.testing.assert_allclose(a_pin, dynamics_of(robot).forward(x, u).a, atol=1e-8)


@pytest.mark.parametrize("seed", range(3))
def test_g_through_pinocchio_equals_the_kkt_solve(five_bar, spatial_robot, seed):
    """g uses Pinocchio's proximal solver; forward (differentiated by derivatives) the KKT."""
    rng = np.random.default_rng(400 + seed)
    for robot, frame, size, spread in robots(five_bar, spatial_robot):
        x = random_state(robot, rng, spread)
        u = 5 * rng.standard_normal(robot.nu)
        ext = {frame: 5 * rng.standard_normal(size)}
        np.testing.assert_allclose(
            dynamics_of(robot).g(x, u, ext), dynamics_of(robot).forward(x, u, ext).xdot, atol=1e-10
        )


def test_the_held_field_equals_g_bit_for_bit(five_bar):
    dyn = dynamics_of(five_bar)
    rng = np.random.default_rng(8)
    u = rng.standard_normal(five_bar.nu)
    field = dyn.field(u)
    for _ in range(5):
        q = five_bar.pose("home") + 0.1 * rng.standard_normal(4)
        x = np.concatenate([q, rng.standard_normal(4)])
        assert np.array_equal(field(0.0, x), dyn.g(x, u))
    push = {five_bar.end_effector: np.array([1.0, 2.0, 0.0])}
    assert np.array_equal(dyn.field(u, push)(0.0, x), dyn.g(x, u, push))


def test_a_held_field_takes_each_new_action_bit_for_bit(five_bar, ball_five_bar):
    for robot in (five_bar, ball_five_bar):
        dyn = dynamics_of(robot)
        rng = np.random.default_rng(9)
        f, hold = dyn.held_field()
        for _ in range(3):
            u = rng.standard_normal(robot.nu)
            hold(u)
            x = random_state(robot, rng, 0.1)
            assert np.array_equal(f(0.0, x), dyn.g(x, u))


def test_a_held_field_refuses_a_badly_shaped_action(five_bar):
    _, hold = dynamics_of(five_bar).held_field()
    with pytest.raises(DynamicsError, match="expected an action of 2 values"):
        hold(np.zeros(3))
