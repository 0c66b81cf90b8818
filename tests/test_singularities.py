"""The search for forward-singular poses, and the poses it writes into a description."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml

import parallel_lqr
from parallel_lqr.cli import main
from parallel_lqr.errors import DynamicsError, RobotDescriptionError
from parallel_lqr.singularities import find_singular_poses, write_poses

from .conftest import FIVE_BAR, ROOT


def _distal_angle(q: np.ndarray) -> float:
    """q3 of the paper: the angle between the five-bar's distal links, in [-pi, pi)."""
    return float((q[0] + q[1] - q[2] - q[3] + np.pi) % (2 * np.pi) - np.pi)


def _check_singular(robot, pose) -> None:
    q = pose.configuration
    assert np.linalg.norm(robot.residual(q)) < 1e-10
    phi_r = robot.constraint_jacobian(q)[:, robot.passive_v]
    assert pose.singularity_measure < 1e-8 * max(1.0, np.linalg.norm(phi_r, 2))
    assert np.linalg.norm(phi_r @ pose.motion) < 1e-8  # the motion the actuators cannot stop
    assert abs(np.linalg.norm(pose.motion) - 1.0) < 1e-12


def test_five_bar_search_finds_upright_and_both_singular_branches_the_throw_crosses():
    robot = parallel_lqr.load_robot(FIVE_BAR)
    search = find_singular_poses(robot)
    names = [p.name for p in search.poses]
    assert names[0] == "upright" and search.poses[0].named
    assert np.allclose(search.poses[0].configuration, robot.pose("upright"), atol=1e-12)
    for pose in search.poses:
        _check_singular(robot, pose)
    angles = [abs(_distal_angle(p.configuration)) for p in search.poses]
    # the throw crosses q3 = pi first, then q3 = 0 (robots/five_bar/throw.yaml)
    assert any(a < 1e-6 for a in angles) and any(abs(a - np.pi) < 1e-6 for a in angles)
    assert len(set(names)) == len(names)
    q = [p.configuration for p in search.poses]
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(q) for b in q[i + 1 :]]
    assert min(gaps) >= 0.25  # distinct poses


def test_found_angles_lie_in_one_turn_so_no_pose_is_another_a_full_turn_away():
    robot = parallel_lqr.load_robot(FIVE_BAR)
    search = find_singular_poses(robot)
    q = np.array([p.configuration for p in search.poses if not p.named])
    assert q.size and np.all(q >= -np.pi) and np.all(q < np.pi)  # within the URDF limits too
    # the same mechanism pose, with some angles a turn apart, is counted once
    wrapped = (q[:, None, :] - q[None, :, :] + np.pi) % (2 * np.pi) - np.pi
    gaps = np.linalg.norm(wrapped, axis=2) + np.eye(len(q))
    assert gaps.min() >= 0.25


@pytest.mark.parametrize("name", ["rrr_3", "delta", "cassie_leg"])
def test_found_poses_are_assembled_and_singular_on_other_robots(name):
    robot = parallel_lqr.load_robot(ROOT / f"robots/{name}/{name}.yaml")
    search = find_singular_poses(robot, samples=16)
    assert search.poses, f"no singular pose found on {name}"
    for pose in search.poses:
        _check_singular(robot, pose)


def test_a_crank_rocker_has_no_forward_singularity_and_the_search_says_how_close_it_gets():
    robot = parallel_lqr.load_robot(ROOT / "robots/four_bar/four_bar.yaml")
    search = find_singular_poses(robot, samples=24)
    assert search.poses == ()
    # a sweep of the crank over a full turn gives the smallest measure on the motion
    q, sweep = robot.pose("home"), []
    for crank in np.linspace(-np.pi, np.pi, 721):
        q[robot.actuated_v[0]] = crank
        q = robot.project_configuration(q)
        sweep.append(robot.singularity_measure(q))
    assert min(sweep) - 1e-4 < search.smallest_measure < min(sweep) + 1e-3


def test_write_poses_adds_new_poses_and_keeps_the_rest_of_the_file(tmp_path):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    path = tmp_path / "five_bar/five_bar.yaml"
    before = path.read_text()
    robot = parallel_lqr.load_robot(path)
    search = find_singular_poses(robot, samples=12, max_poses=4)
    written = write_poses(robot, search.poses)
    assert written == [p.name for p in search.poses if not p.named] and written
    after = path.read_text()
    old_lines = before.splitlines()
    new_lines = after.splitlines()
    assert [line for line in new_lines if line in old_lines] == old_lines  # nothing lost
    assert "# Paper Fig. 5" in after  # comments kept
    again = parallel_lqr.load_robot(path)
    for pose in search.poses:
        assert np.allclose(again.pose(pose.name), pose.configuration, atol=1e-9)
        assert again.singularity_measure(again.pose(pose.name)) < 1e-8
    assert yaml.safe_load(after)["poses"]["upright"]["preload"] == 100.45


def test_write_poses_creates_a_poses_block_when_there_is_none(tmp_path):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    path = tmp_path / "five_bar/five_bar.yaml"
    text = path.read_text()
    path.write_text(text[: text.index("poses:")])
    robot = parallel_lqr.load_robot(path)
    search = find_singular_poses(robot, samples=6, max_poses=2)
    write_poses(robot, search.poses)
    assert set(yaml.safe_load(path.read_text())["poses"]) == {p.name for p in search.poses}


def test_write_poses_refuses_a_flow_style_poses_mapping_and_leaves_the_file(tmp_path):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    path = tmp_path / "five_bar/five_bar.yaml"
    text = path.read_text()
    text = (
        text[: text.index("poses:")] + "poses: {home: {q1: 1.98, q2: -1.45, q5: 1.16, q4: 1.45}}\n"
    )
    path.write_text(text)
    robot = parallel_lqr.load_robot(path)
    search = find_singular_poses(robot, samples=4, max_poses=2)
    with pytest.raises(RobotDescriptionError, match="block mapping"):
        write_poses(robot, search.poses)
    assert path.read_text() == text


def test_write_poses_works_in_the_gepetto_dialect_too(tmp_path):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    path = tmp_path / "five_bar/gepetto/robot.yaml"
    robot = parallel_lqr.load_robot(path)
    search = find_singular_poses(robot, samples=6, max_poses=3)
    written = write_poses(robot, search.poses)
    again = parallel_lqr.load_robot(path)
    assert written and set(written) <= set(again.pose_names)
    assert "closed_loop" in path.read_text()


def test_write_poses_refuses_a_file_that_names_no_urdf(tmp_path):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    robot = parallel_lqr.load_robot(tmp_path / "five_bar/five_bar.yaml")
    search = find_singular_poses(robot, samples=4, max_poses=2)
    other = tmp_path / "five_bar/five_bar.yaml"
    other.write_text("name: x\n")
    with pytest.raises(RobotDescriptionError, match="'urdf' key"):
        write_poses(robot, search.poses)
    assert other.read_text() == "name: x\n"


def test_a_robot_without_loops_has_no_forward_singularities():
    robot = parallel_lqr.load_robot(ROOT / "robots/double_pendulum/double_pendulum.yaml")
    with pytest.raises(DynamicsError, match="no loop closures"):
        find_singular_poses(robot)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"samples": -1}, "samples >= 0"),
        ({"max_poses": 0}, "max_poses >= 1"),
        ({"tol": 2.0}, "tol"),
    ],
)
def test_bad_search_settings_are_refused(kwargs, match):
    robot = parallel_lqr.load_robot(FIVE_BAR)
    with pytest.raises(DynamicsError, match=match):
        find_singular_poses(robot, **kwargs)


def test_singularities_command_prints_the_json_record(capsys):
    assert main(["singularities", str(FIVE_BAR), "--samples", "8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    first = out["singular_poses"][0]
    assert set(first) >= {"name", "configuration", "singularity_measure", "end_effector"}
    assert first["name"] == "upright" and first["singularity_measure"] < 1e-8
    assert set(first["configuration"]) == {"q1", "q2", "q5", "q4"}
    assert out["search"]["seeds"] == 10 and out["written"] == []


def test_singularities_command_writes_poses_and_the_text_names_them(tmp_path, capsys):
    shutil.copytree(ROOT / "robots/five_bar", tmp_path / "five_bar")
    path = tmp_path / "five_bar/five_bar.yaml"
    assert (
        main(["singularities", str(path), "--samples", "6", "--max-poses", "3", "--write-poses"])
        == 0
    )
    out = capsys.readouterr().out
    assert "upright" in out and "wrote 2 pose(s)" in out and "singular_1" in out
    assert "singular_2" in yaml.safe_load(path.read_text())["poses"]


def test_singularities_command_on_a_robot_without_loops_exits_2(capsys):
    code = main(["singularities", str(ROOT / "robots/double_pendulum/double_pendulum.yaml")])
    assert code == 2
    err = capsys.readouterr().err
    assert "no loop closures" in err and len(err.strip().splitlines()) == 1


def test_write_poses_gives_ball_joints_as_rotation_vectors_that_load_back(tmp_path):
    shutil.copytree(ROOT / "tests/data/rssr", tmp_path / "rssr")
    path = tmp_path / "rssr/rssr_coupled.yaml"
    robot = parallel_lqr.load_robot(path)
    search = find_singular_poses(robot, samples=6, max_poses=2)
    written = write_poses(robot, search.poses)
    assert written
    ball = yaml.safe_load(path.read_text())["poses"][written[0]]["ball_a"]
    assert len(ball) == 3  # a rotation vector, as poses take for a ball joint
    again = parallel_lqr.load_robot(path)
    for pose in search.poses:
        if pose.name in written:
            dq = again.difference(pose.configuration, again.pose(pose.name))
            assert np.abs(dq).max() < 1e-9  # the same configuration (a quaternion or its negative)


def test_write_poses_refuses_a_shipped_robot_given_by_name(capsys):
    before = FIVE_BAR.read_text()
    assert main(["singularities", "five_bar", "--samples", "2", "--write-poses"]) == 2
    err = capsys.readouterr().err
    assert "copy its folder" in err and len(err.strip().splitlines()) == 1
    assert FIVE_BAR.read_text() == before


def test_each_pose_says_whether_an_action_holds_it_and_held_poses_come_first():
    from parallel_lqr.dynamics import dynamics_of

    robot = parallel_lqr.load_robot(FIVE_BAR)
    search = find_singular_poses(robot, max_poses=8)
    flags = [p.holds for p in search.poses]
    for pose in search.poses:
        eq = dynamics_of(robot).equilibrium(pose.configuration, check=False)
        assert pose.holds == eq.holds
    unnamed = [p.holds for p in search.poses if not p.named]
    assert unnamed == sorted(unnamed, reverse=True)  # held ones before the others
    assert search.poses[0].holds  # upright is held (with its preload family)
    assert any(flags)


def test_singularities_json_and_text_say_whether_a_pose_is_held(capsys):
    assert main(["singularities", str(FIVE_BAR), "--samples", "8", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert all(isinstance(p["holds"], bool) for p in out["singular_poses"])
    assert main(["singularities", str(FIVE_BAR), "--samples", "8"]) == 0
    text = capsys.readouterr().out
    assert "held at rest, named pose" in text
