"""Trajectory records: interpolation, resampling and files."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import TrajectoryError
from parallel_lqr.trajectory import Trajectory


def ramp(n=11):
    t = np.linspace(0.0, 1.0, n)
    states = np.column_stack([t, 2 * t, np.ones(n), np.zeros(n)])
    return Trajectory(t, states, np.column_stack([3 * t]), ("a", "b"), ("a",), {"task": "ramp"})


def test_interpolation_is_linear_and_held_outside():
    traj = ramp()
    x, u = traj.at(0.55)
    np.testing.assert_allclose(x, [0.55, 1.1, 1.0, 0.0])
    np.testing.assert_allclose(u, [1.65])
    np.testing.assert_allclose(traj.at(-1.0)[0], traj.states[0])
    np.testing.assert_allclose(traj.at(2.0)[0], traj.states[-1])


def test_non_uniform_knots_locate_the_right_interval():
    t = np.array([0.0, 0.1, 0.5, 1.0])
    traj = Trajectory(t, np.column_stack([t, t]), np.zeros((4, 1)))
    assert traj.locate(0.3) == (1, pytest.approx(0.5))
    np.testing.assert_allclose(traj.at(0.75)[0], [0.75, 0.75])


def test_resample_keeps_the_path():
    traj = ramp().resample(0.025)
    assert traj.times.size == 41
    np.testing.assert_allclose(traj.states[:, 1], 2 * traj.times)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_round_trip_through_files(tmp_path, suffix):
    traj = ramp()
    back = Trajectory.load(traj.save(tmp_path / f"ref{suffix}"))
    np.testing.assert_allclose(back.states, traj.states)
    np.testing.assert_allclose(back.actions, traj.actions)
    assert back.joint_names == ("a", "b") and back.actuated_names == ("a",)
    if suffix == ".npz":
        assert back.meta == {"task": "ramp"}


def test_bad_trajectories_are_reported(tmp_path):
    with pytest.raises(TrajectoryError, match="strictly increasing"):
        Trajectory(np.array([0.0, 0.0]), np.zeros((2, 4)), np.zeros((2, 1)))
    with pytest.raises(TrajectoryError, match="3 times but 2 states"):
        Trajectory(np.arange(3.0), np.zeros((2, 4)), np.zeros((3, 1)))
    with pytest.raises(TrajectoryError, match="file not found"):
        Trajectory.load(tmp_path / "none.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(TrajectoryError, match="not a trajectory file"):
        Trajectory.load(tmp_path / "junk.npz")
    with pytest.raises(TrajectoryError, match="expected a .npz or .csv"):
        ramp().save(tmp_path / "ref.txt")


def _ball_reference(robot) -> Trajectory:
    """Two knots at rest, home then upright: the ball elbow turns by about 1.7 rad."""
    states = np.array(
        [np.concatenate([robot.pose(p), np.zeros(robot.nv)]) for p in ("home", "upright")]
    )
    actions = np.zeros((2, robot.nu))
    return Trajectory(np.array([0.0, 1.0]), states, actions, robot.configuration_names)


def test_a_trajectory_loaded_for_a_ball_joint_robot_interpolates_on_the_manifold(
    ball_five_bar, tmp_path
):
    import pinocchio as pin

    robot = ball_five_bar
    assert robot.nq != robot.nv
    path = _ball_reference(robot).save(tmp_path / "ref.npz")
    bare = Trajectory.load(path)
    loaded = Trajectory.load(path, robot=robot)
    q0, q1 = (robot.split(x)[0] for x in bare.states)
    ball = slice(robot.model.joints[robot.model.getJointId("q2")].idx_q, None)
    for t in (0.25, 0.5, 0.9):
        x, _ = loaded.at(t)
        q, v = robot.split(x)
        assert np.allclose(q, pin.interpolate(robot.model, q0, q1, t), atol=1e-14)
        assert np.allclose(v, 0.0)
        quat = q[ball][:4]
        assert abs(np.linalg.norm(quat) - 1.0) < 1e-14  # the linear blend is not unit:
        linear = robot.split(bare.at(t)[0])[0][ball][:4]
        assert abs(np.linalg.norm(linear) - 1.0) > 1e-3
    # a reference checked for the robot by hand gets the same interpolation
    assert np.allclose(bare.on_manifold(robot).at(0.5)[0], loaded.at(0.5)[0], atol=1e-15)
    assert np.allclose(loaded.resample(0.25).states[2], loaded.at(0.5)[0], atol=1e-15)


def test_a_robot_without_ball_joints_keeps_linear_interpolation(five_bar, tmp_path):
    states = np.array(
        [np.concatenate([five_bar.pose(p), np.zeros(five_bar.nv)]) for p in ("home", "upright")]
    )
    traj = Trajectory(np.array([0.0, 1.0]), states, np.zeros((2, five_bar.nu)))
    loaded = Trajectory.load(traj.save(tmp_path / "ref.npz"), robot=five_bar)
    assert loaded.interpolate is None
    assert np.allclose(loaded.at(0.5)[0], 0.5 * (states[0] + states[1]))


def test_loading_for_a_robot_checks_the_sizes_against_it(five_bar, ball_five_bar, tmp_path):
    path = _ball_reference(ball_five_bar).save(tmp_path / "ball.npz")
    with pytest.raises(TrajectoryError, match=r"ball\.npz: expected 8 states per knot, got 13"):
        Trajectory.load(path, robot=five_bar)
