"""The tangent-space Kalman filters: steady state at a fixed point, time-varying along a trajectory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from parallel_lqr import load_robot
from parallel_lqr.ekf import ExtendedKalmanFilter
from parallel_lqr.errors import (
    ControllerError,
)
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.sensors import Sensors, encoders
from parallel_lqr.trajectory import Trajectory

from .helpers import lqr_states, perturbed_state

ROOT = Path(__file__).resolve().parent.parent
FIVE_BAR = ROOT / "robots" / "five_bar" / "five_bar.yaml"
RSSR = Path(__file__).resolve().parent / "data" / "rssr" / "rssr_coupled.yaml"


def test_the_steady_state_gain_equals_the_classical_dare_of_a_serial_double_pendulum():
    robot = load_robot("double_pendulum")
    eq = holding_equilibrium(robot, "upright")
    sensors = Sensors(robot, encoders(robot, robot.joint_names, noise=1e-3, velocity_noise=1e-2))
    kf = SteadyStateKalman(
        robot, eq, sensors=sensors, process_noise=2.0, force_noise=0.0, force_walk=None
    )
    # classical: the unconstrained linearisation from Pinocchio's ABA derivatives
    model, data = robot.model, robot.model.createData()
    q, v = eq.x[: robot.nq], eq.x[robot.nq :]
    tau = robot.S @ eq.u
    pin.computeABADerivatives(model, data, q, v, tau)
    n = robot.nv
    a = np.block([[np.zeros((n, n)), np.eye(n)], [data.ddq_dq, data.ddq_dv]])
    c = np.eye(2 * n)[[0, 1, 2, 3]]  # angles then velocities, as the sensors list them
    w = np.diag([0, 0, 4.0, 4.0])
    dt = 1e-3
    block = scipy.linalg.expm(np.block([[-a, w], [np.zeros((4, 4)), a.T]]) * dt)
    phi = block[4:, 4:].T
    qd = phi @ block[:4, 4:]
    r = np.diag(sensors.noise**2)
    p = scipy.linalg.solve_discrete_are(phi.T, c.T, 0.5 * (qd + qd.T), r)
    gain = p @ c.T @ np.linalg.inv(c @ p @ c.T + r)
    # compare the full-state gains U L, which do not depend on the basis
    np.testing.assert_allclose(kf.result.U @ kf.result.L, gain, rtol=1e-7, atol=1e-10)
    assert np.abs(kf.result.poles).max() < 1


def test_the_force_estimate_keeps_only_forces_the_encoders_can_tell_apart(five_bar, upright):
    kf = SteadyStateKalman(five_bar, upright, sensors="actuated")
    # planar robot: no out-of-plane force; at the singular pose one in-plane direction is
    # taken by the structure without moving the encoders' joints, and is left out
    assert kf._directions.shape == (3, 1)
    assert abs(kf._directions[2, 0]) < 1e-12
    assert np.abs(kf.result.poles).max() < 1 - 1e-6


@pytest.mark.parametrize("kind", ["steady", pytest.param("extended", marks=pytest.mark.slow)])
def test_noise_free_sensors_and_a_matched_model_converge_to_the_true_state(five_bar, kind):
    eq = holding_equilibrium(five_bar, "home")
    truth0 = perturbed_state(five_bar, eq.x, 0.05)
    states, actions = lqr_states(five_bar, eq, truth0, 3000)
    kf = (
        SteadyStateKalman(five_bar, eq, sensors="actuated")
        if kind == "steady"
        else ExtendedKalmanFilter(five_bar, eq.x, "actuated", sigma0=0.05)
    )
    kf.reset(eq.x)
    errors = []
    for k in range(1, len(states)):
        x_hat = kf.update(k * 1e-3, kf.sensors.h(states[k]), actions[k - 1])
        errors.append(np.abs(five_bar.state_difference(states[k], x_hat)).max())
    assert errors[0] > 1e-3
    assert errors[-1] < 1e-8


def test_the_filter_converges_on_a_robot_with_ball_joints():
    """The rod's spin of the coupled RSSR is nearly idle, so nearly unobservable (filter
    pole 0.9999994 per ms): the crank and rocker converge, the spin only slowly."""
    robot = load_robot(RSSR)
    eq = holding_equilibrium(robot, robot.default_pose_name())
    kf = SteadyStateKalman(robot, eq, sensors=Sensors(robot, encoders(robot)))
    states, actions = lqr_states(robot, eq, perturbed_state(robot, eq.x, 0.03), 3000)
    kf.reset(eq.x)
    for k in range(1, len(states)):
        x_hat = kf.update(k * 1e-3, kf.sensors.h(states[k]), actions[k - 1])
        assert np.linalg.norm(robot.state_constraint(x_hat)) < 1e-10
    error = np.abs(robot.state_difference(states[-1], x_hat))
    joints = [i for i, j in enumerate(robot.velocity_joints) if j in ("crank", "rocker")]
    assert error[joints].max() < 1e-8
    assert error[[robot.nv + i for i in joints]].max() < 1e-5


def test_the_trajectory_filter_refuses_knots_off_the_sensor_period(five_bar):
    throw = Trajectory.load(FIVE_BAR.parent / "throw.npz")
    sensors = Sensors(five_bar, encoders(five_bar, rate=500.0))
    with pytest.raises(ControllerError, match="spaced at the sensor period 0.002 s"):
        TrajectoryKalman(five_bar, throw, sensors)


def test_the_trajectory_filter_tracks_the_throw_from_two_encoders(five_bar):
    from parallel_lqr.track import TrackOptions, track_run

    throw = Trajectory.load(FIVE_BAR.parent / "throw.npz")
    report = track_run(five_bar, throw, TrackOptions(seed=0, sensors="actuated"))
    assert report.tracked and report.estimation["estimator"] == "kalman"
    assert report.estimation["max_estimation_error"] < 1e-2
    assert len(report.singularity_crossings) == 2


def test_the_doubling_fallback_finds_scipys_dare_solution(monkeypatch):
    from parallel_lqr import kalman

    rng = np.random.default_rng(0)
    phi = np.eye(3) + 0.01 * rng.standard_normal((3, 3))
    c = rng.standard_normal((2, 3))
    q, r = 1e-3 * np.eye(3), 1e-2 * np.eye(2)
    expected = scipy.linalg.solve_discrete_are(phi.T, c.T, q, r)

    def refuse(*args):
        raise ValueError("refused")

    monkeypatch.setattr(kalman.scipy.linalg, "solve_discrete_are", refuse)
    np.testing.assert_allclose(kalman.filter_dare(phi, c, q, r), expected, rtol=1e-9)
