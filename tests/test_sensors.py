"""The sensors: what they measure, how they are described, and their Jacobians."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from parallel_lqr.description import SensorSpec, load_description, load_sensors
from parallel_lqr.errors import (
    ControllerError,
    RobotDescriptionError,
)
from parallel_lqr.sensors import Sensors, sensors_for
from parallel_lqr.tangent import tangent_basis

from .helpers import perturbed_state

ROOT = Path(__file__).resolve().parent.parent
FIVE_BAR = ROOT / "robots" / "five_bar" / "five_bar.yaml"


def test_default_sensors_are_encoders_on_the_actuated_joints(five_bar):
    sensors = sensors_for(five_bar)
    assert sensors.names == ("angle:q1", "angle:q5")
    assert sensors.rate == 1000.0
    np.testing.assert_allclose(sensors.noise, 1e-4)


def test_all_sensors_measure_angle_and_velocity_of_every_joint(five_bar):
    sensors = sensors_for(five_bar, "all")
    assert len(sensors.names) == 2 * five_bar.nv


def test_sensors_are_read_from_the_description_and_from_a_file(tmp_path, five_bar):
    spec = (
        "sensors:\n"
        "  - {type: angle, joint: q1, noise: 2.0e-4, rate: 500}\n"
        "  - {type: position, frame: end_effector, noise: 1.0e-3, rate: 500}\n"
    )
    (tmp_path / "s.yaml").write_text(spec)
    specs = load_sensors(tmp_path / "s.yaml")
    assert specs[0] == SensorSpec("angle", "q1", 2e-4, 500.0)
    sensors = Sensors(five_bar, specs)
    assert sensors.size == 4 and sensors.rate == 500.0
    text = FIVE_BAR.read_text().replace(
        "urdf: five_bar.urdf", f"urdf: {FIVE_BAR.parent / 'five_bar.urdf'}"
    )
    (tmp_path / "robot.yaml").write_text(text + spec)
    assert load_description(tmp_path / "robot.yaml").sensors == specs


@pytest.mark.parametrize(
    ("entry", "match"),
    [
        ("{type: torque, joint: q1}", r"sensors\[0\].type.*angle, velocity, position"),
        ("{type: angle}", r"sensors\[0\].joint.*needs a joint name"),
        ("{type: position, joint: q1}", r"sensors\[0\].frame.*needs a frame name"),
        ("{type: angle, joint: q1, noise: -1}", r"sensors\[0\].noise.*positive"),
        ("{type: angle, joint: q1, rate: 0}", r"sensors\[0\].rate.*positive"),
        ("{type: angle, joint: q1, colour: red}", r"sensors\[0\].colour.*unknown key"),
    ],
)
def test_bad_sensor_entries_are_refused_naming_the_key(tmp_path, entry, match):
    (tmp_path / "s.yaml").write_text(f"sensors:\n  - {entry}\n")
    with pytest.raises(RobotDescriptionError, match=match):
        load_sensors(tmp_path / "s.yaml")


def test_a_missing_sensors_file_is_refused(tmp_path):
    with pytest.raises(RobotDescriptionError, match="sensors file not found"):
        load_sensors(tmp_path / "nope.yaml")


def test_sensors_on_unknown_joints_or_at_two_rates_are_refused(five_bar):
    with pytest.raises(ControllerError, match="unknown joint 'q9'; joints are: q1"):
        Sensors(five_bar, [SensorSpec("angle", "q9", 1e-4)])
    with pytest.raises(ControllerError, match="share one rate"):
        Sensors(
            five_bar, [SensorSpec("angle", "q1", 1e-4, 1000), SensorSpec("angle", "q5", 1e-4, 100)]
        )


def test_the_position_sensor_jacobian_matches_finite_differences_along_the_manifold(
    five_bar, upright
):
    sensors = Sensors(five_bar, [SensorSpec("position", "end_effector", 1e-3)])
    x = perturbed_state(five_bar, upright.x, 0.1)
    basis = tangent_basis(five_bar.state_constraint_jacobian(x))
    h = 1e-6
    fd = np.column_stack(
        [
            (
                sensors.h(five_bar.state_integrate(x, h * d))
                - sensors.h(five_bar.state_integrate(x, -h * d))
            )
            / (2 * h)
            for d in basis.T
        ]
    )
    np.testing.assert_allclose(sensors.jacobian(x) @ basis, fd, atol=1e-8)
