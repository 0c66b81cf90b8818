"""Every malformed description ends in a RobotDescriptionError naming file and key."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from parallel_lqr import AssemblyError, RobotDescriptionError, load_description, load_robot

from .conftest import FIVE_BAR

BASE = yaml.safe_load(FIVE_BAR.read_text())


def write(tmp_path: Path, data, name: str = "robot.yaml") -> Path:
    shutil.copy(FIVE_BAR.parent / "five_bar.urdf", tmp_path / "five_bar.urdf")
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def variant(**changes):
    data = yaml.safe_load(yaml.safe_dump(BASE))
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    return data


def test_native_description_reads_every_key():
    desc = load_description(FIVE_BAR)
    assert desc.name == "five_bar"
    assert desc.actuated == ("q1", "q5")
    assert desc.gravity == (0.0, -9.81, 0.0)
    assert desc.loop_closures[0].offset_a == (0.9, 0.0, 0.0)
    assert list(desc.poses) == ["home", "upright"]


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(RobotDescriptionError, match=r"nothere\.yaml: file not found"):
        load_description(tmp_path / "nothere.yaml")


def test_invalid_yaml_gives_line_and_column(tmp_path):
    path = write(tmp_path, "name: [unclosed\nurdf: x\n")
    with pytest.raises(RobotDescriptionError, match=r"robot\.yaml: invalid YAML at line \d+"):
        load_description(path)


def test_yaml_tags_that_would_run_code_are_refused(tmp_path):
    path = write(tmp_path, "name: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(RobotDescriptionError, match="invalid YAML"):
        load_description(path)


def test_empty_file_is_reported(tmp_path):
    with pytest.raises(RobotDescriptionError, match="expected a mapping.*empty file"):
        load_description(write(tmp_path, ""))


def test_unknown_top_level_key_lists_valid_keys(tmp_path):
    path = write(tmp_path, variant(actuators=["q1"]))
    with pytest.raises(
        RobotDescriptionError, match=r"key 'actuators': unknown key; valid keys.*actuated"
    ):
        load_description(path)


def test_unknown_closure_key_is_named(tmp_path):
    data = variant()
    data["loop_closures"][0]["offset_c"] = [0, 0, 0]
    with pytest.raises(
        RobotDescriptionError, match=r"key 'loop_closures\[0\]\.offset_c': unknown key"
    ):
        load_description(write(tmp_path, data))


@pytest.mark.parametrize("key", ["urdf", "actuated", "loop_closures"])
def test_missing_required_key(tmp_path, key):
    with pytest.raises(RobotDescriptionError, match=rf"key '{key}': missing required key"):
        load_description(write(tmp_path, variant(**{key: None})))


def test_missing_urdf_file(tmp_path):
    with pytest.raises(RobotDescriptionError, match=r"key 'urdf': URDF file not found"):
        load_description(write(tmp_path, variant(urdf="other.urdf")))


def test_bad_closure_type(tmp_path):
    data = variant()
    data["loop_closures"][0]["type"] = "hinge"
    with pytest.raises(
        RobotDescriptionError, match=r"loop_closures\[0\]\.type': expected 'point' or 'frame'"
    ):
        load_description(write(tmp_path, data))


def test_bad_offset_shape(tmp_path):
    data = variant()
    data["loop_closures"][0]["offset_a"] = [0.9, 0.0]
    with pytest.raises(RobotDescriptionError, match=r"offset_a': expected a list of 3 numbers"):
        load_description(write(tmp_path, data))


def test_bad_gravity(tmp_path):
    with pytest.raises(
        RobotDescriptionError, match=r"key 'gravity\[1\]': expected a number, got 'down'"
    ):
        load_description(write(tmp_path, variant(gravity=[0, "down", 0])))


def test_unknown_actuated_joint_lists_joints(tmp_path):
    with pytest.raises(
        RobotDescriptionError, match=r"actuated\[1\]': unknown joint 'q9'.*q1, q2, q5, q4"
    ):
        load_robot(write(tmp_path, variant(actuated=["q1", "q9"])))


def test_fixed_joint_cannot_be_actuated(tmp_path):
    with pytest.raises(RobotDescriptionError, match="it is a fixed joint"):
        load_robot(write(tmp_path, variant(actuated=["q1", "load"])))


def test_unknown_frame_lists_frames(tmp_path):
    data = variant()
    data["loop_closures"][0]["frame_b"] = "right_hand"
    with pytest.raises(
        RobotDescriptionError, match=r"frame_b': unknown frame 'right_hand'.*right_distal"
    ):
        load_robot(write(tmp_path, data))


def test_closure_on_one_body_is_refused(tmp_path):
    data = variant()
    data["loop_closures"][0]["frame_b"] = "left_distal"
    with pytest.raises(RobotDescriptionError, match="same rigid body"):
        load_robot(write(tmp_path, data))


def test_pose_that_cannot_assemble_reports_residual(tmp_path):
    data = variant()
    data["loop_closures"][0]["offset_a"] = [5.0, 0.0, 0.0]  # the loop cannot close
    robot = load_robot(write(tmp_path, data))
    with pytest.raises(
        AssemblyError,
        match=r"poses\.home': the loop closures could not be assembled from the guess: .*"
        r"the residual stayed at .*closures still open: tip \(",
    ) as info:
        robot.pose("home")
    assert info.value.residual > 0.1


def test_unknown_joint_in_pose(tmp_path):
    data = variant()
    data["poses"]["home"]["q7"] = 0.1
    robot = load_robot(write(tmp_path, data))
    with pytest.raises(RobotDescriptionError, match=r"poses\.home\.q7': unknown joint"):
        robot.pose("home")


def test_constraints_that_leave_no_freedom(tmp_path):
    data = variant()
    data["loop_closures"].append(
        {"name": "weld", "type": "frame", "frame_a": "left_proximal", "frame_b": "base_link"}
    )
    data["loop_closures"].append(
        {"name": "weld2", "type": "frame", "frame_a": "right_proximal", "frame_b": "base_link"}
    )
    with pytest.raises(RobotDescriptionError, match="remove all 4 degrees of freedom"):
        load_robot(write(tmp_path, data))


def test_urdf_that_does_not_parse(tmp_path):
    path = write(tmp_path, variant())
    (tmp_path / "five_bar.urdf").write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotDescriptionError, match=r"five_bar\.urdf: the URDF does not parse"):
        load_robot(path)


def test_unsupported_joint_type(tmp_path):
    path = write(tmp_path, variant())
    text = (
        (tmp_path / "five_bar.urdf")
        .read_text()
        .replace('name="q2" type="revolute"', 'name="q2" type="floating"')
    )
    (tmp_path / "five_bar.urdf").write_text(text)
    with pytest.raises(RobotDescriptionError, match=r"joint q2': joint type .* is not supported"):
        load_robot(path)


def test_bad_weights(tmp_path):
    with pytest.raises(RobotDescriptionError, match=r"weights\.k_u': expected a positive number"):
        load_description(write(tmp_path, variant(weights={"k_u": 0})))


def test_effort_limits_from_the_yaml_replace_the_urdf_ones(tmp_path):
    robot = load_robot(write(tmp_path, variant(effort_limits={"q5": 7.5})))
    urdf = load_robot(FIVE_BAR).effort_limits()
    assert robot.description.effort_limits == {"q5": 7.5}
    limits = robot.effort_limits()
    assert limits[robot.actuated_names.index("q5")] == 7.5
    assert limits[robot.actuated_names.index("q1")] == urdf[robot.actuated_names.index("q1")]


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (
            {"q2": 3.0},
            r"effort_limits\.q2': not an actuated joint; the actuated joints are: q1, q5",
        ),
        ({"q1": 0.0}, r"effort_limits\.q1': expected a positive effort limit \[N m or N\], got 0"),
        ({"q1": -2}, r"effort_limits\.q1': expected a positive effort limit"),
        ({"q1": "strong"}, r"effort_limits\.q1': expected a number, got 'strong'"),
        ({"q1": float("inf")}, r"effort_limits\.q1': expected a finite number"),
        ([5.0], r"effort_limits': expected a mapping of actuated joint name to effort limit"),
    ],
)
def test_bad_effort_limits_name_the_key_and_what_was_expected(tmp_path, value, message):
    with pytest.raises(RobotDescriptionError, match=message):
        load_description(write(tmp_path, variant(effort_limits=value)))


def test_a_zero_urdf_effort_limit_points_to_the_yaml_key(tmp_path):
    path = write(tmp_path, variant())
    text = (tmp_path / "five_bar.urdf").read_text()
    (tmp_path / "five_bar.urdf").write_text(text.replace('effort="', 'effort="0" x="', 1))
    robot = load_robot(path)
    with pytest.raises(RobotDescriptionError, match="or an effort_limits entry in the YAML"):
        robot.effort_limits()


def test_gepetto_dialect_errors_name_its_keys(tmp_path):
    data = {
        "closed_loop": [["end_effector"]],
        "type": ["3d"],
        "name_mot": ["q1", "q5"],
        "urdf": "five_bar.urdf",
    }
    with pytest.raises(
        RobotDescriptionError, match=r"closed_loop\[0\]': expected a pair of frame names"
    ):
        load_description(write(tmp_path, data))
    data = {
        "closed_loop": [["end_effector", "right_tip"]],
        "type": ["4d"],
        "name_mot": ["q1", "q5"],
        "urdf": "five_bar.urdf",
    }
    with pytest.raises(RobotDescriptionError, match=r"type\[0\]': expected '3d' or '6d'"):
        load_description(write(tmp_path, data))


def test_unreadable_file_is_reported(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_bytes(b"name: \xff\xfe\x00 broken")
    with pytest.raises(RobotDescriptionError, match=r"robot\.yaml: cannot read the file"):
        load_description(path)


def test_serial_robot_with_no_closure_is_accepted(tmp_path):
    robot = load_robot(write(tmp_path, variant(loop_closures=[])))
    assert robot.constraint_rank == 0 and robot.state_dim == 8
