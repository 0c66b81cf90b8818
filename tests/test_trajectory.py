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
