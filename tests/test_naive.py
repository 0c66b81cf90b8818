"""The naive estimator (forward kinematics of the measured angles)."""

from __future__ import annotations

import pytest

from parallel_lqr.description import SensorSpec
from parallel_lqr.errors import (
    ControllerError,
)
from parallel_lqr.naive import NaiveEstimator
from parallel_lqr.sensors import Sensors


def test_the_naive_estimator_needs_the_actuated_angles(five_bar):
    with pytest.raises(
        ControllerError, match="needs angle sensors on every actuated joint; missing: q5"
    ):
        NaiveEstimator(five_bar, Sensors(five_bar, [SensorSpec("angle", "q1", 1e-4)]))
