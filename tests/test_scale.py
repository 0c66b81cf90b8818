"""Scale-aware defaults: LQR weights, pushes and the end effector of robots that are not the five-bar."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from parallel_lqr import ControllerError, RobotDescriptionError, load_robot
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.lqr import sampled_fixed_point_lqr
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.pushes import default_push, horizontal_push_direction
from parallel_lqr.scale import RobotScale, robot_scale, scaled_push, scaled_weights
from parallel_lqr.weights import default_weights

from .conftest import DATA, FIVE_BAR


def test_the_rule_gives_the_five_bar_the_papers_weights_and_push():
    five_bar = load_robot(FIVE_BAR)
    scale = robot_scale(five_bar)
    assert scale.mass == pytest.approx(3.0) and scale.size == pytest.approx(1.873, abs=1e-3)
    # exactly: case A and case B keep their figures
    assert scaled_weights(scale) == {"k_q": 300.0, "k_v": 10.0, "k_u": 2.0}
    assert five_bar.description.weights == {}  # from the rule, not from the YAML
    assert default_weights(five_bar) == {"k_q": 300.0, "k_v": 10.0, "k_u": 2.0}
    assert scaled_push(scale) == pytest.approx(0.1 * 3.0 * 9.81)
    # its YAML states the paper's push, half its weight
    assert default_push(five_bar) == (15.0, None, (1.0, 0.0, 0.0))


def test_weights_follow_the_torque_and_time_scales():
    base = scaled_weights(RobotScale(3.0, 1.873, 9.81))
    heavy = scaled_weights(RobotScale(30.0, 1.873, 9.81))  # 10x the torque scale
    small = scaled_weights(RobotScale(3.0, 1.873 / 4, 9.81))  # 1/4 the torque, 1/2 the time
    assert heavy["k_q"] == pytest.approx(100 * base["k_q"])
    assert heavy["k_v"] == pytest.approx(100 * base["k_v"])
    assert small["k_q"] == pytest.approx(base["k_q"] / 16)
    assert small["k_v"] == pytest.approx(base["k_v"] / 64)
    assert scaled_push(RobotScale(30.0, 1.0, 9.81)) == pytest.approx(0.1 * 30.0 * 9.81)


def test_weights_left_out_of_the_yaml_follow_the_rule(tmp_path):
    data = yaml.safe_load((DATA / "rssr_rod.yaml").read_text())
    data["weights"] = {"k_u": 5.0}
    shutil.copy(DATA / "rssr_rod.urdf", tmp_path / "rssr_rod.urdf")
    (tmp_path / "rssr_rod.yaml").write_text(yaml.safe_dump(data))
    robot = load_robot(tmp_path / "rssr_rod.yaml")
    rule = scaled_weights(robot_scale(robot))
    assert default_weights(robot) == {"k_q": rule["k_q"], "k_v": rule["k_v"], "k_u": 5.0}


def write_push(tmp_path: Path, push) -> Path:
    data = yaml.safe_load((DATA / "rssr_rod.yaml").read_text())
    data["push"] = push
    shutil.copy(DATA / "rssr_rod.urdf", tmp_path / "rssr_rod.urdf")
    path = tmp_path / "rssr_rod.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_yaml_push_wins_over_the_rule(tmp_path):
    robot = load_robot(
        write_push(tmp_path, {"max_force": 2.5, "frame": "rod", "direction": [0, 1, 0]})
    )
    assert default_push(robot) == (2.5, "rod", (0.0, 1.0, 0.0))


@pytest.mark.parametrize(
    ("push", "message"),
    [
        ({"max_force": -1}, r"key 'push.max_force': expected a positive number"),
        ({"force": 1}, r"key 'push.force': unknown key; valid keys here are: max_force, frame"),
        ({"direction": [0, 0, 0]}, r"key 'push.direction': expected a non-zero vector"),
        ({"direction": [1, 0]}, r"key 'push.direction': expected a list of 3 numbers"),
        ({"frame": 3}, r"key 'push.frame': expected a frame name"),
        ("strong", r"key 'push': expected a mapping"),
    ],
)
def test_bad_push_keys_are_reported_with_the_key(tmp_path, push, message):
    with pytest.raises(RobotDescriptionError, match=message):
        load_robot(write_push(tmp_path, push))


def test_the_default_push_is_horizontal_along_the_most_mobile_direction(rssr_rod):
    direction = np.array(horizontal_push_direction(rssr_rod))
    gravity = np.array(rssr_rod.description.gravity)
    assert abs(direction @ gravity) < 1e-12 and np.linalg.norm(direction) == pytest.approx(1.0)
    # the rocker tip moves in the x-z plane (the rocker turns about y): pushed along x
    assert abs(direction[0]) == pytest.approx(1.0, abs=1e-6)


def test_the_end_effector_defaults_to_a_frame_named_effector_else_the_farthest(tmp_path):
    data = yaml.safe_load(FIVE_BAR.read_text())
    data.pop("end_effector")
    shutil.copy(FIVE_BAR.parent / "five_bar.urdf", tmp_path / "five_bar.urdf")
    (tmp_path / "a.yaml").write_text(yaml.safe_dump(data))
    # the URDF has a link named end_effector: the name says it
    robot = load_robot(tmp_path / "a.yaml")
    assert robot.model.frames[robot.end_effector].name == "end_effector"
    urdf = (FIVE_BAR.parent / "five_bar.urdf").read_text().replace("end_effector", "load_mass")
    (tmp_path / "five_bar.urdf").write_text(urdf)
    robot = load_robot(tmp_path / "a.yaml")
    name = robot.model.frames[robot.end_effector].name
    # the loop's own frames are not candidates: the farthest other frame is a distal tip
    assert name not in ("left_distal", "right_distal") and not name.startswith("closure:")
    assert name in ("load_mass", "load", "right_tip", "right_tip_joint")


def test_stabilize_pushes_at_the_frame_and_direction_asked(capsys, tmp_path):
    from parallel_lqr.cli import main

    args = ["stabilize", str(DATA / "rssr_rod.yaml"), "--duration", "3", "--json"]
    args += ["--push-frame", "rod", "--push-direction", "0", "2", "0", "--disturbance-max", "0.5"]
    args += ["--no-effort-limit", "--out", str(tmp_path)]
    assert main(args) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["push_frame"] == "rod"
    force = np.array(out["push_forces"][0])
    assert force[0] == 0 and force[2] == 0 and -0.5 <= force[1] < 0
    assert out["recovered"] is True


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--push-frame", "nowhere"], "unknown frame 'nowhere'; frames are:"),
        (["--push-direction", "0", "0", "0"], "the push direction must be a non-zero vector"),
    ],
)
def test_bad_push_options_exit_2_without_traceback(tmp_path, extra, message):
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", "stabilize", str(DATA / "rssr_rod.yaml")]
        + ["--duration", "1", "--out", str(tmp_path), *extra],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_a_zero_push_direction_is_refused_from_python(rssr_rod):
    with pytest.raises(ControllerError, match="non-zero vector"):
        hold_run(rssr_rod, HoldOptions(duration=1.0, push_direction=(0.0, 0.0, 0.0)))


def test_a_controller_too_fast_for_its_rate_is_designed_in_discrete_time(rssr_rod):
    eq = holding_equilibrium(rssr_rod)
    continuous = sampled_fixed_point_lqr(rssr_rod, eq, None)
    assert continuous.result.dt is None
    fastest = np.abs(continuous.result.poles).max()
    slow_rate = 5.0 * fastest  # the fastest pole is 0.2 of the rate: discrete
    assert sampled_fixed_point_lqr(rssr_rod, eq, slow_rate).result.dt == pytest.approx(
        1 / slow_rate
    )
    assert sampled_fixed_point_lqr(rssr_rod, eq, 20.0 * fastest).result.dt is None
