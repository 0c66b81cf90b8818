"""Command-line conventions: --version, help pages, units, "did you mean", the URDF mistake."""

from __future__ import annotations

from pathlib import Path

import pytest

from parallel_lqr import load_robot
from parallel_lqr.cli import main
from parallel_lqr.errors import DynamicsError, RobotDescriptionError
from parallel_lqr.version import __version__

ROBOTS = Path(__file__).resolve().parents[1] / "robots"


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"parallel-lqr {__version__}"


def test_plan_help_has_a_description_an_example_units_and_defaults(capsys):
    assert main(["plan", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "example: parallel-lqr plan" in text
    assert "--duration S" in text and "(default: 1.0)" in text
    assert "--end-effector X Y Z" in text


def test_a_misspelled_robot_name_gets_a_suggestion():
    with pytest.raises(RobotDescriptionError, match="did you mean 'four_bar'"):
        load_robot("four_barr")


def test_a_misspelled_pose_name_gets_a_suggestion():
    with pytest.raises(RobotDescriptionError, match="did you mean 'upright'"):
        load_robot("four_bar").pose("uprite")


def test_a_misspelled_joint_name_gets_a_suggestion():
    with pytest.raises(DynamicsError, match="did you mean 'crank'"):
        load_robot("four_bar").configuration({"crnak": 0.1})


def test_passing_the_urdf_says_to_pass_the_yaml(capsys):
    assert main(["check", str(ROBOTS / "four_bar" / "four_bar.urdf")]) == 2
    err = capsys.readouterr().err
    assert "this is a URDF; pass the robot description YAML" in err
    assert len(err.strip().splitlines()) == 1


def test_every_command_help_has_a_description_and_an_example(capsys):
    from parallel_lqr.cli.parser import make_parser

    sub = next(a for a in make_parser()._actions if a.dest == "==SUPPRESS==" or a.choices)
    for name, command in sub.choices.items():
        assert command.description, f"{name} has no description"
        assert command.epilog and "example: parallel-lqr" in command.epilog, name


def test_stabilize_and_track_metavars_carry_units_and_defaults(capsys):
    for command in ("stabilize", "track"):
        assert main([command, "--help"]) == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "--duration S" in text or command == "track"
        assert "--disturbance-max N" in text and "--rate HZ" in text
        assert "controller (" in text and f"output folder (parallel-lqr-{command})" in text


def test_pole_parts_at_rounding_level_print_as_zero():
    from parallel_lqr.cli.output import format_poles

    assert (
        format_poles([(-2.34e-14, -20.6), (-21.9, 0.0), (-5.17, 13.7)])
        == "0-20.6j, -21.9, -5.17+13.7j"
    )
    assert format_poles([(1e-3, 1e-13)]) == "0.001"
