"""The viewer frames the whole robot and its whole motion (parallel_lqr.viewer.animation)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from parallel_lqr import load_robot
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.viewer import animate_states, robot_viewer
from parallel_lqr.viewer.animation import CAMERA_STAND_OFF, motion_extent


def _farthest(robot, qs) -> float:
    data = robot.model.createData()
    out = 0.0
    for q in qs:
        pin.framesForwardKinematics(robot.model, data, q)
        out = max(out, max(float(np.linalg.norm(m.translation)) for m in data.oMf))
    return out


def test_the_throw_animation_camera_stands_back_from_the_whole_motion():
    robot = load_robot("five_bar")
    throw = Trajectory.load(robot.description.path.parent / "throw.npz", nx=robot.nx, nu=robot.nu)
    qs = throw.states[::20, : robot.nq]
    viewer = robot_viewer(robot)
    try:
        before = float(np.linalg.norm(viewer.camera_position))
        animate_states(viewer, robot, throw.times[::20], throw.states[::20], fps=10.0)
        after = float(np.linalg.norm(viewer.camera_position))
    finally:
        viewer.close()
    # the load swings up to 1.75 m and more above the base: farther than the first pose
    assert _farthest(robot, qs) > _farthest(robot, [robot.pose()])
    assert after > before
    assert after >= 0.99 * CAMERA_STAND_OFF * _farthest(robot, qs)


def test_the_extent_scales_with_the_robot():
    small = load_robot("rrr_3")
    big = load_robot("five_bar")
    assert motion_extent(small, [small.pose()]) < motion_extent(big, [big.pose()])
    assert motion_extent(small, [small.pose()]) >= 0.05


def test_a_pose_shown_alone_is_framed_whole(tmp_path):
    from parallel_lqr.viewer import show_pose

    robot = load_robot("five_bar")
    q = robot.pose("upright")  # the load 2 m above the base, higher than at home
    assert _farthest(robot, [q]) > _farthest(robot, [robot.pose()])
    viewer = robot_viewer(robot)
    try:
        show_pose(viewer, robot, q)
        distance = float(np.linalg.norm(viewer.camera_position))
    finally:
        viewer.close()
    assert distance >= 0.99 * CAMERA_STAND_OFF * _farthest(robot, [q])
