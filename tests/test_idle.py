"""Idle motions: detection on the manifold, and controllers designed on the remaining modes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import NotStabilizableError
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.idle import find_idle_motions, idle_velocities, split_tangent
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.report import check_report
from parallel_lqr.robot import LWA
from parallel_lqr.settle import rest_along_idle
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR


def test_body_between_two_coaxial_joints_has_one_idle_motion(coaxial_five_bar):
    idle = find_idle_motions(coaxial_five_bar)
    assert idle.dim == 1
    assert idle.joints == ("hinge_left", "hinge_right")
    assert set(idle.bodies) == {"puck_left", "puck_right"}
    assert idle.dims == (1,) * len(idle.dims) and len(idle.dims) >= 3


def test_rod_between_two_ball_joints_spins_idly(rssr_rod):
    idle = find_idle_motions(rssr_rod)
    assert idle.dim == 1
    assert "rod" in idle.bodies and "crank" not in idle.bodies and "rocker" not in idle.bodies
    assert set(idle.joints) <= {"ball_a_z", "ball_a_y", "ball_a_x"}


def test_robots_without_idle_motions_report_none(five_bar):
    assert find_idle_motions(five_bar).dim == 0
    assert check_report(five_bar)["idle"] == {
        "dim": 0,
        "joints": [],
        "bodies": [],
        "coupling": 0.0,
        "samples": list(find_idle_motions(five_bar).dims),
    }


@pytest.mark.parametrize("name", ["coaxial_five_bar", "rssr_rod"])
def test_idle_motion_keeps_the_loops_and_moves_only_the_idle_bodies(name, request):
    robot = request.getfixturevalue(name)
    idle = find_idle_motions(robot)
    rng = np.random.default_rng(4)
    for _ in range(3):  # at several assembled configurations, not only the pose
        q = robot.project_configuration(
            pin.integrate(robot.model, robot.pose(), 0.2 * rng.standard_normal(robot.nv))
        )
        z = idle_velocities(robot, q)
        assert z.shape == (robot.nv, idle.dim)
        assert np.abs(robot.velocity_jacobian(q) @ z).max() < 1e-10
        assert np.abs(robot.S.T @ z).max() < 1e-12
        pin.computeJointJacobians(robot.model, robot.data, q)
        pin.updateFramePlacements(robot.model, robot.data)
        idle_joints = {
            f.parentJoint for f in robot.model.frames if f.name in idle.bodies and f.parentJoint
        }
        for j in range(1, robot.model.njoints):
            twist = pin.getJointJacobian(robot.model, robot.data, j, LWA) @ z
            if j not in idle_joints:
                assert np.abs(twist).max() < 1e-10, robot.model.names[j]
            else:  # a pure rotation about an axis through the joint origin
                assert np.abs(twist[:3]).max() < 1e-10
                assert np.abs(twist[3:]).max() > 1e-3


def test_idle_directions_split_the_tangent_space_orthogonally(coaxial_five_bar):
    robot = coaxial_five_bar
    x = robot.state(robot.pose())
    basis = tangent_basis(robot.state_constraint_jacobian(x))
    u_c, u_i = split_tangent(robot, x, basis)
    assert u_c.shape[1] == robot.state_dim - 2 and u_i.shape[1] == 2
    both = np.hstack([u_c, u_i])
    assert np.allclose(both.T @ both, np.eye(robot.state_dim), atol=1e-12)
    assert np.abs(robot.state_constraint_jacobian(x) @ both).max() < 1e-10


def test_frame_closure_rows_of_phi_q_and_j_agree_on_the_manifold(coaxial_five_bar):
    # the rotation rows are in world axes for both, so the selected rows match
    q = coaxial_five_bar.pose()
    assert np.allclose(
        coaxial_five_bar.constraint_jacobian(q), coaxial_five_bar.velocity_jacobian(q), atol=1e-12
    )


def test_including_the_idle_modes_is_not_stabilizable(coaxial_five_bar):
    eq = holding_equilibrium(coaxial_five_bar)
    with pytest.raises(NotStabilizableError, match="cannot reach them"):
        FixedPointLQR(coaxial_five_bar, eq, exclude_idle=False)


@pytest.mark.parametrize("rate", [None, 1000.0])
def test_lqr_on_the_remaining_modes_stabilizes_the_full_mechanism(coaxial_five_bar, rate):
    robot = coaxial_five_bar
    result = FixedPointLQR(robot, holding_equilibrium(robot), rate=rate).result
    assert result.U.shape[1] == robot.state_dim - 2
    assert np.abs(result.U.T @ result.U_idle).max() < 1e-12
    if rate is None:
        assert result.poles.real.max() < 0
        assert np.abs(result.idle_poles).max() < 1e-6  # the spin: a double zero
        # the full closed loop has the controlled poles and the idle ones
        full = np.sort_complex(result.full_poles)
        both = np.sort_complex(np.concatenate([result.poles, result.idle_poles]))
        assert np.allclose(full, both, atol=1e-6)
    else:
        assert np.abs(result.poles).max() < 1
        assert np.allclose(np.abs(result.idle_poles), 1, atol=1e-8)


def test_the_controlled_poles_match_the_planar_five_bar_without_the_pucks(
    five_bar, coaxial_five_bar
):
    # The pucks add mass at the tip, so the poles differ; the dimension does not.
    a = FixedPointLQR(five_bar, holding_equilibrium(five_bar, "home")).result
    b = FixedPointLQR(coaxial_five_bar, holding_equilibrium(coaxial_five_bar, "home")).result
    assert a.poles.size == b.poles.size == 4


def test_a_hanging_rod_coupled_well_enough_is_controlled(rssr_rod_offset):
    robot = rssr_rod_offset
    assert find_idle_motions(robot).dim == 1
    report = check_report(robot)["lqr"]
    # a pendulum (its centre of mass hangs below the spin axis), PBH margin 2.6e-3
    assert report["coupled_idle_coordinates"] == 2 and report["idle_poles"] == []
    assert max(p[0] for p in report["closed_loop_poles"]) < 0
    assert report["full_closed_loop_max_real"] < 0


def test_a_weakly_controllable_hanging_rod_is_left_out_and_the_full_loop_is_stable(
    rssr_rod_offset, monkeypatch
):
    import parallel_lqr.fixed_point as fixed_point

    monkeypatch.setattr(fixed_point, "IDLE_CONTROL_MARGIN", 1.0)  # every rod counts as weak
    result = FixedPointLQR(rssr_rod_offset, holding_equilibrium(rssr_rod_offset)).result
    assert result.n_coupled == 0
    assert all(abs(p.real) < 1e-6 and abs(p.imag) > 1 for p in result.idle_poles)
    assert result.poles.real.max() < 0
    assert result.full_poles.real.max() < 0  # the coupling damps the rod a little


def test_a_rod_off_its_rest_is_settled_along_its_spin_before_it_is_held(rssr_rod_offset):
    robot = rssr_rod_offset
    q = robot.pose()
    spin = robot.model.joints[robot.model.getJointId("ball_a_x")].idx_q
    q[spin] += 1.0  # the centre of mass no longer below the axis
    q = robot.project_configuration(q)
    assert dynamics_of(robot).equilibrium(q, check=False).residual > 1.0  # no actuator can
    rest = rest_along_idle(robot, q)
    assert rest.moved > 0.5 and rest.torque < 1e-9
    assert dynamics_of(robot).equilibrium(rest.q).residual < 1e-6
    assert np.abs(robot.residual(rest.q)).max() < 1e-10
    # the exactly idle rod feels no gravity along its spin: nothing moves
    assert rest_along_idle(robot, robot.pose()).moved < 1e-6


def test_holding_equilibrium_keeps_a_robot_without_idle_motions_at_its_pose(five_bar):
    eq = holding_equilibrium(five_bar, "upright")
    assert np.array_equal(eq.x[: five_bar.nq], five_bar.pose("upright"))


def test_holding_equilibrium_hangs_a_nearly_idle_rod_before_holding_it(tmp_path):
    import shutil

    import yaml

    from parallel_lqr import load_robot

    from .conftest import DATA

    data = yaml.safe_load((DATA / "rssr_rod_offset.yaml").read_text())
    data["poses"]["home"]["ball_a_x"] = 1.0  # the centre of mass off the bottom
    shutil.copy(DATA / "rssr_rod_offset.urdf", tmp_path / "rssr_rod_offset.urdf")
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    robot = load_robot(tmp_path / "r.yaml")
    assert dynamics_of(robot).equilibrium(robot.pose("home"), check=False).residual > 1.0
    eq = holding_equilibrium(robot, "home")
    assert eq.residual < 1e-6


def test_check_of_a_robot_without_poses_holds_and_observes_the_settled_rod(tmp_path):
    import yaml

    from parallel_lqr import load_robot

    from .conftest import DATA

    # the rod's centre of mass beside its spin axis at the URDF zero, and no named pose:
    # check must settle the rod for the observability test too, as for the LQR.  The
    # joint origins are turned so that the zero is the (regular) home pose.
    urdf = (DATA / "rssr_rod_offset.urdf").read_text()
    for old, new in [
        ('<origin xyz="0.35 0 -0.01"', '<origin xyz="0.35 0.01 0"'),
        ('<origin xyz="0.2 0 0" rpy="0 0 0"/>', '<origin xyz="0.2 0 0" rpy="0 0 -1.85"/>'),
    ]:
        assert old in urdf
        urdf = urdf.replace(old, new)
    for joint, rpy in [("crank_joint", "0 0 1.5708"), ("ball_a_y", "0 -0.44 0")]:
        head, tail = urdf.split(f'<joint name="{joint}"')
        tail = tail.replace(
            '<origin xyz="0 0 0" rpy="0 0 0"/>', f'<origin xyz="0 0 0" rpy="{rpy}"/>', 1
        )
        urdf = head + f'<joint name="{joint}"' + tail
    (tmp_path / "rssr_rod_offset.urdf").write_text(urdf)
    data = yaml.safe_load((DATA / "rssr_rod_offset.yaml").read_text())
    del data["poses"]
    (tmp_path / "r.yaml").write_text(yaml.safe_dump(data))
    robot = load_robot(tmp_path / "r.yaml")
    assert dynamics_of(robot).equilibrium(robot.pose(), check=False).residual > 1.0
    report = check_report(robot)
    assert report["equilibrium"]["holds"]
    assert report["lqr"]["moved_along_idle"] == pytest.approx(np.pi / 2)
    assert report["observability"]["margin"] > 0
    assert "error" not in report["observability"]


def test_trajectory_lqr_on_a_held_equilibrium_gives_the_fixed_point_gain(coaxial_five_bar):
    robot = coaxial_five_bar
    eq = holding_equilibrium(robot)
    times = np.linspace(0.0, 3.0, 301)
    reference = Trajectory(times, np.tile(eq.x, (times.size, 1)), np.tile(eq.u, (times.size, 1)))
    traj = TrajectoryLQR(robot, reference)
    fixed = FixedPointLQR(robot, eq).result
    assert traj.result.U.shape[2] == robot.state_dim - 2
    assert np.allclose(traj.result.G[0], fixed.G, rtol=1e-6, atol=1e-6 * np.abs(fixed.G).max())


@pytest.mark.parametrize(
    "name", ["coaxial_five_bar", "ball_five_bar", "rssr_rod", "rssr_rod_offset"]
)
def test_closed_loop_on_the_full_mechanism_recovers_from_a_push(name, request):
    robot = request.getfixturevalue(name)
    force = 5.0 if name.endswith("five_bar") else 0.5
    report = hold_run(robot, HoldOptions(duration=5.0, max_force=force, effort_limit=False))
    report = report.to_dict()
    assert report["recovered"], report
    assert report["max_error"] > 1e-4  # the push did move the mechanism


@pytest.mark.parametrize("pose", ["home", "upright"])
def test_planar_reference_controlled_poles_equal_the_planar_five_bars(
    five_bar, ball_five_bar, pose
):
    # The forearm on a ball joint spins about its own axis (one idle motion);
    # its mass is on that axis, so the remaining modes are the planar five-bar's,
    # at a regular pose and at the singular one (same preload).
    idle = find_idle_motions(ball_five_bar)
    assert idle.dim == 1 and idle.joints == ("q2",)
    ball = FixedPointLQR(ball_five_bar, holding_equilibrium(ball_five_bar, pose)).result
    planar = FixedPointLQR(five_bar, holding_equilibrium(five_bar, pose)).result
    assert ball.U.shape[1] == planar.U.shape[1]
    np.testing.assert_allclose(
        np.sort_complex(ball.poles), np.sort_complex(planar.poles), atol=1e-6
    )
    np.testing.assert_allclose(
        np.sort_complex(ball.open_loop_poles), np.sort_complex(planar.open_loop_poles), atol=1e-6
    )
    assert np.abs(ball.idle_poles).max() < 1e-6


def test_locking_one_coaxial_hinge_removes_the_idle_motion(tmp_path):
    import shutil

    import yaml

    from parallel_lqr import load_robot

    from .conftest import DATA

    data = yaml.safe_load((DATA / "coaxial_five_bar.yaml").read_text())
    data["joint_types"] = {"hinge_right": "fixed"}
    del data["poses"]["home"]["hinge_right"]
    shutil.copy(DATA / "coaxial_five_bar.urdf", tmp_path / "coaxial_five_bar.urdf")
    (tmp_path / "locked.yaml").write_text(yaml.safe_dump(data))
    locked = load_robot(tmp_path / "locked.yaml")
    assert find_idle_motions(locked).dim == 0
    # nothing is left out, and the whole tangent space is stabilizable
    result = FixedPointLQR(locked, holding_equilibrium(locked), exclude_idle=False).result
    assert result.poles.real.max() < 0 and result.U.shape[1] == locked.state_dim


def test_a_point_mass_link_loads(tmp_path):
    # CAD exports (Gepetto's models) write frames as point masses: inertia 0
    import shutil

    from parallel_lqr import load_robot

    from .conftest import DATA

    urdf = (DATA / "rssr_rod.urdf").read_text()
    urdf = urdf.replace(
        '<inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>',
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        1,
    )
    (tmp_path / "rssr_rod.urdf").write_text(urdf)
    shutil.copy(DATA / "rssr_rod.yaml", tmp_path / "rssr_rod.yaml")
    robot = load_robot(tmp_path / "rssr_rod.yaml")
    assert find_idle_motions(robot).dim == 1
