"""Shipped robots, found by name from the API and the command line."""

from __future__ import annotations

import json

import pytest

from parallel_lqr import RobotDescriptionError, load_robot, robot_path, shipped_robots
from parallel_lqr.cli import main


def test_every_shipped_robot_is_found_by_name():
    shipped = shipped_robots()
    assert {"five_bar", "four_bar", "delta", "rrr_3", "cassie_leg", "double_pendulum"} <= set(
        shipped
    )
    assert "five_bar_ball" in shipped and "throw" not in shipped  # variants yes, data no
    for name, path in shipped.items():
        assert path.name == f"{name}.yaml" and path.is_file()
        assert robot_path(name) == path


def test_load_robot_takes_a_name_or_a_path():
    by_name = load_robot("five_bar")
    by_path = load_robot(robot_path("five_bar"))
    assert by_name.name == by_path.name == "five_bar"
    assert by_name.description.path == by_path.description.path


def test_an_unknown_name_lists_the_shipped_robots():
    with pytest.raises(
        RobotDescriptionError, match=r"five_barr: no such file.*shipped robots are: .*five_bar"
    ):
        load_robot("five_barr")


def test_a_missing_path_is_still_reported_as_a_missing_file(tmp_path):
    with pytest.raises(RobotDescriptionError, match="file not found"):
        load_robot(tmp_path / "nothing.yaml")


def test_robots_command_lists_names_sizes_poses_and_files(capsys):
    assert main(["robots", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    five = rows["five_bar"]
    assert (five["mobility"], five["actuators"], five["closures"]) == (2, 2, 1)
    assert five["poses"] == ["home", "upright"] and five["file"].endswith("five_bar.yaml")
    assert main(["robots"]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0].split() == ["name", "mobility", "actuators", "poses", "file"]
    assert "five_bar" in text


def test_commands_take_a_shipped_robots_name(capsys):
    assert main(["check", "four_bar", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["name"] == "four_bar"
    assert main(["check", "no_such_robot"]) == 2
    assert "shipped robots are" in capsys.readouterr().err
