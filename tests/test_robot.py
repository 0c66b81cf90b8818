"""Kinematics of the loaded robots, checked against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import load_robot

from .conftest import FIVE_BAR, ROOT
from .helpers import random_state


def central(f, x, h=1e-6):
    return np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])


def test_five_bar_sizes_and_rank(five_bar):
    assert (five_bar.nq, five_bar.nv, five_bar.nu) == (4, 4, 2)
    assert five_bar.n_constraints == 3
    assert five_bar.constraint_rank == 2  # the out-of-plane row of the point closure is zero
    assert five_bar.state_dim == 4


def test_home_pose_puts_the_load_at_0_1p5_with_elbows_out(five_bar):
    q = five_bar.pose("home")
    assert np.linalg.norm(five_bar.residual(q)) < 1e-10
    np.testing.assert_allclose(five_bar.frame_position("end_effector", q), [0, 1.5, 0], atol=1e-9)
    left_elbow = five_bar.frame_position("left_distal", q)
    right_elbow = five_bar.frame_position("right_distal", q)
    assert left_elbow[0] < -0.3236 and right_elbow[0] > 0.3236
    assert five_bar.singularity_measure(q) > 0.1


def test_upright_pose_is_a_forward_singularity(five_bar):
    q = five_bar.pose("upright")
    assert np.linalg.norm(five_bar.residual(q)) < 1e-10
    assert five_bar.singularity_measure(q) < 1e-6
    left_elbow = five_bar.frame_position("left_distal", q)
    right_elbow = five_bar.frame_position("right_distal", q)
    np.testing.assert_allclose(left_elbow, right_elbow, atol=1e-9)  # distal links coincide


def test_gepetto_description_gives_the_same_model_and_constraints(five_bar):
    other = load_robot(FIVE_BAR.parent / "gepetto" / "robot.yaml")
    assert other.name == five_bar.name
    assert other.joint_names == five_bar.joint_names
    assert other.constraint_rank == five_bar.constraint_rank
    for pose in ("home", "upright"):
        np.testing.assert_allclose(other.pose(pose), five_bar.pose(pose), atol=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-3, 3, 4)
        np.testing.assert_allclose(other.residual(q), five_bar.residual(q), atol=1e-12)
        np.testing.assert_allclose(
            other.constraint_jacobian(q), five_bar.constraint_jacobian(q), atol=1e-12
        )
    np.testing.assert_allclose(other.model.gravity.linear, five_bar.model.gravity.linear)
    np.testing.assert_array_equal(other.S, five_bar.S)


@pytest.mark.parametrize("seed", range(5))
def test_constraint_jacobian_matches_finite_differences(five_bar, spatial_robot, seed):
    rng = np.random.default_rng(seed)
    for robot in (five_bar, spatial_robot):
        q = rng.uniform(-2, 2, robot.nq)  # anywhere, not only on the manifold
        np.testing.assert_allclose(
            robot.constraint_jacobian(q), central(robot.residual, q), rtol=1e-6, atol=1e-6
        )


@pytest.mark.parametrize("seed", range(5))
def test_state_constraint_jacobian_matches_finite_differences(five_bar, spatial_robot, seed):
    rng = np.random.default_rng(seed)
    for robot in (five_bar, spatial_robot):
        x = np.concatenate([rng.uniform(-2, 2, robot.nq), rng.standard_normal(robot.nv)])
        np.testing.assert_allclose(
            robot.state_constraint_jacobian(x),
            central(robot.state_constraint, x),
            rtol=1e-6,
            atol=1e-6,
        )


def test_velocity_jacobian_equals_phi_q_for_point_closures(five_bar):
    q = np.random.default_rng(1).uniform(-2, 2, 4)
    np.testing.assert_allclose(five_bar.velocity_jacobian(q), five_bar.constraint_jacobian(q))


def test_velocity_jacobian_spans_the_rows_of_phi_q_on_the_manifold(spatial_robot):
    q = spatial_robot.pose()
    a, b = spatial_robot.constraint_jacobian(q), spatial_robot.velocity_jacobian(q)
    assert np.linalg.matrix_rank(np.vstack([a, b]), tol=1e-8) == spatial_robot.constraint_rank


def test_projection_lands_on_the_manifold(five_bar, spatial_robot):
    rng = np.random.default_rng(2)
    for robot in (five_bar, spatial_robot):
        x = np.concatenate(
            [robot.pose() + 0.1 * rng.standard_normal(robot.nq), rng.standard_normal(robot.nv)]
        )
        y = robot.project_state(x)
        assert np.linalg.norm(robot.state_constraint(y)) < 1e-10


def test_projection_converges_at_the_singularity(five_bar):
    q = five_bar.pose("upright") + np.array([1e-3, -2e-3, 1e-3, 0.0])
    p = five_bar.project_configuration(q)
    assert np.linalg.norm(five_bar.residual(p)) < 1e-10
    assert np.linalg.norm(p - q) < 1e-2


def test_tangent_space_has_dimension_d_x(five_bar, spatial_robot):
    from parallel_lqr.tangent import tangent_basis

    for robot in (five_bar, spatial_robot):
        x = random_state(robot, np.random.default_rng(3))
        u_basis = tangent_basis(robot.state_constraint_jacobian(x))
        assert u_basis.shape == (robot.nx, robot.state_dim)


def test_forward_kinematics_holds_the_actuated_joints_and_assembles(five_bar):
    q0 = five_bar.pose("home")
    act = q0[five_bar.actuated_v] + np.array([0.04, -0.03])
    sol = five_bar.forward_kinematics(act, q0)
    np.testing.assert_array_equal(sol.q[five_bar.actuated_v], act)
    assert sol.residual < 1e-12 and sol.iterations >= 1
    assert np.linalg.norm(five_bar.residual(sol.q)) == pytest.approx(sol.residual, abs=1e-15)


def test_forward_kinematics_rejects_a_wrong_number_of_actuated_values(five_bar):
    with pytest.raises(ValueError, match=r"expected 2 actuated joint values \(q1, q5\)"):
        five_bar.forward_kinematics(np.zeros(3))


def test_assemble_reports_the_iterations_of_the_projection(five_bar):
    rng = np.random.default_rng(4)
    q = five_bar.pose("home") + 0.05 * rng.standard_normal(five_bar.nq)
    sol = five_bar.assemble(q)
    np.testing.assert_array_equal(sol.q, five_bar.project_configuration(q))
    assert sol.iterations >= 2 and sol.residual < 1e-12
    assert five_bar.assemble(sol.q).iterations == 0  # already assembled


def test_effort_limits_are_the_actuated_urdf_limits_in_the_order_of_u(five_bar):
    np.testing.assert_array_equal(five_bar.effort_limits(), [150.0, 150.0])
    assert five_bar.effort_limits().shape == (five_bar.nu,)


def test_the_robot_holds_no_dynamics_or_policy_of_its_own(five_bar):
    from parallel_lqr import dynamics_of

    assert not hasattr(type(five_bar), "dynamics") and not hasattr(five_bar, "equilibrium")
    assert dynamics_of(five_bar) is dynamics_of(five_bar)  # one per robot
    assert dynamics_of(five_bar.scaled(2.0)) is not dynamics_of(five_bar)


def test_a_point_mass_link_with_zero_inertia_loads(tmp_path):
    """Zero rotational inertia with a mass is a point mass, a physical body (Gepetto's
    models put them at their closure frames), so the URDF check accepts it."""
    import shutil

    from parallel_lqr.dynamics import dynamics_of

    shutil.copytree(ROOT / "robots" / "five_bar", tmp_path / "five_bar")
    urdf = tmp_path / "five_bar" / "five_bar.urdf"
    text = urdf.read_text()
    old = 'ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"'
    assert old in text
    urdf.write_text(text.replace(old, 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'))
    robot = load_robot(tmp_path / "five_bar" / "five_bar.yaml")
    x = robot.state(robot.pose("home"))
    assert np.all(np.isfinite(dynamics_of(robot).g(x, np.zeros(2))))


def test_a_link_with_zero_mass_written_out_loads_as_massless(tmp_path):
    """CAD exporters write massless links as <mass value="0"/> (Gepetto's models do)."""
    import shutil

    shutil.copytree(ROOT / "robots" / "five_bar", tmp_path / "five_bar")
    urdf = tmp_path / "five_bar" / "five_bar.urdf"
    text = urdf.read_text()
    zero = '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    text = text.replace(
        '<mass value="1.0"/>\n      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>',
        zero,
    )
    assert zero in text
    urdf.write_text(text)
    robot = load_robot(tmp_path / "five_bar" / "five_bar.yaml")
    frame = robot.model.frames[robot.model.getFrameId("end_effector")]
    assert robot.model.inertias[frame.parentJoint].mass == pytest.approx(0.5)  # the load is gone


@pytest.mark.parametrize("seed", range(3))
def test_drift_is_the_norm_of_the_state_constraint(five_bar, spatial_robot, ball_five_bar, seed):
    rng = np.random.default_rng(300 + seed)
    for robot in (five_bar, spatial_robot, ball_five_bar):
        # off the manifold along a random tangent vector (quaternions stay unit)
        x = robot.state_integrate(
            random_state(robot, rng, 0.1), 1e-3 * rng.standard_normal(robot.ndx)
        )
        f = robot.state_constraint(x)
        assert robot.drift(x) == pytest.approx(float(np.sqrt(f @ f)), rel=1e-14, abs=1e-300)
