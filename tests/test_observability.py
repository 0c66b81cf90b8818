"""Observability of the tangent-space linearisation through the sensors."""

from __future__ import annotations

from pathlib import Path

import pytest

from parallel_lqr import load_robot
from parallel_lqr.description import SensorSpec
from parallel_lqr.errors import (
    NotObservableError,
)
from parallel_lqr.kalman import SteadyStateKalman
from parallel_lqr.observability import observability, observability_along
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.sensors import Sensors, encoders
from parallel_lqr.trajectory import Trajectory

ROOT = Path(__file__).resolve().parent.parent
FIVE_BAR = ROOT / "robots" / "five_bar" / "five_bar.yaml"
RSSR = Path(__file__).resolve().parent / "data" / "rssr" / "rssr_coupled.yaml"


@pytest.fixture(scope="module")
def weightless(tmp_path_factory):
    """The five-bar without gravity: at rest its positions drift unseen by velocity sensors."""
    folder = tmp_path_factory.mktemp("weightless")
    text = FIVE_BAR.read_text().replace("gravity: [0.0, -9.81, 0.0]", "gravity: [0.0, 0.0, 0.0]")
    text = text.replace("urdf: five_bar.urdf", f"urdf: {FIVE_BAR.parent / 'five_bar.urdf'}")
    (folder / "five_bar.yaml").write_text(text)
    return load_robot(folder / "five_bar.yaml")


def test_encoders_on_the_actuated_joints_see_every_mode_at_the_singular_pose(five_bar, upright):
    angles = observability(five_bar, upright, sensors="actuated")
    both = observability(
        five_bar, upright, sensors=Sensors(five_bar, encoders(five_bar, velocity_noise=1e-2))
    )
    assert angles.observable and both.observable
    # the figures of the issue: 0.017 with angles alone, 0.38 with angles and velocities
    assert 0.01 < angles.margin < 0.03
    assert 0.3 < both.margin < 0.5


def test_unobservable_sensors_are_refused_naming_the_mode_and_a_sensor_that_would_see_it(
    weightless,
):
    eq = holding_equilibrium(weightless, "home")
    speeds = Sensors(
        weightless, [SensorSpec("velocity", "q1", 1e-2), SensorSpec("velocity", "q5", 1e-2)]
    )
    report = observability(weightless, eq, sensors=speeds)
    assert not report.observable
    assert report.as_dict()["unobservable_modes"][0]["seen_by"].startswith("angle:")
    with pytest.raises(
        NotObservableError, match=r"cannot see the mode .*\(moving q.*an angle sensor on q"
    ) as info:
        SteadyStateKalman(weightless, eq, sensors=speeds)
    assert info.value.modes.size >= 1


def test_observability_along_the_throw_reports_its_worst_knot(five_bar):
    throw = Trajectory.load(FIVE_BAR.parent / "throw.npz")
    report = observability_along(five_bar, throw, "actuated", every=200)
    assert report.observable and report.time is not None and report.margin > 0


def test_an_idle_motion_is_refused_as_seen_by_no_sensor():
    robot = load_robot(RSSR.with_name("rssr_ball.yaml"))
    eq = holding_equilibrium(robot, robot.default_pose_name())
    with pytest.raises(NotObservableError, match=r"moving ball_a.*no joint angle.*idle motion"):
        SteadyStateKalman(robot, eq, sensors=Sensors(robot, encoders(robot)))
