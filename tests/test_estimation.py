"""Sensors, observability and the tangent-space Kalman filters (issue 18)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

from parallel_lqr import load_robot
from parallel_lqr.cli import main
from parallel_lqr.description import SensorSpec, load_description, load_sensors
from parallel_lqr.ekf import ExtendedKalmanFilter
from parallel_lqr.errors import (
    ControllerError,
    DynamicsError,
    NotObservableError,
    RobotDescriptionError,
)
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.manifold_filter import discretize
from parallel_lqr.naive import NaiveEstimator
from parallel_lqr.observability import observability, observability_along
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.sensors import Sensors, encoders, sensors_for
from parallel_lqr.simulation import SimulationOptions, paper_disturbances, simulate
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory

ROOT = Path(__file__).resolve().parent.parent
FIVE_BAR = ROOT / "robots" / "five_bar" / "five_bar.yaml"
RSSR = Path(__file__).resolve().parent / "data" / "rssr" / "rssr_coupled.yaml"


@pytest.fixture(scope="module")
def upright(five_bar):
    return holding_equilibrium(five_bar, "upright")


@pytest.fixture(scope="module")
def weightless(tmp_path_factory):
    """The five-bar without gravity: at rest its positions drift unseen by velocity sensors."""
    folder = tmp_path_factory.mktemp("weightless")
    text = FIVE_BAR.read_text().replace("gravity: [0.0, -9.81, 0.0]", "gravity: [0.0, 0.0, 0.0]")
    text = text.replace("urdf: five_bar.urdf", f"urdf: {FIVE_BAR.parent / 'five_bar.urdf'}")
    (folder / "five_bar.yaml").write_text(text)
    return load_robot(folder / "five_bar.yaml")


def _true_run(robot, eq, x0, steps, dt=1e-3):
    """States of the plant under the fixed-point LQR acting on the true state."""
    law = FixedPointLQR(robot, eq)
    plant = PinocchioPlant(robot)
    x = plant.reset(x0)
    out = [x]
    actions = []
    for _ in range(steps):
        u = law(x)
        x = plant.project(plant.step(u, {}, dt))
        out.append(x)
        actions.append(u)
    return out, actions


def _perturbed(robot, x, scale, seed=0):
    rng = np.random.default_rng(seed)
    basis = tangent_basis(robot.state_constraint_jacobian(x))
    return robot.project_state(
        robot.state_integrate(x, basis @ (scale * rng.standard_normal(basis.shape[1])))
    )


# ----------------------------------------------------------------- sensors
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
    x = _perturbed(five_bar, upright.x, 0.1)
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


# ------------------------------------------------------------ observability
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


# ---------------------------------------------------------------- the filters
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


def test_van_loan_discretisation_of_a_double_integrator_is_the_closed_form():
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    w = np.diag([0.0, 3.0])
    phi, qd = discretize(a, w, 0.1)
    np.testing.assert_allclose(phi, [[1, 0.1], [0, 1]], atol=1e-14)
    np.testing.assert_allclose(
        qd, 3.0 * np.array([[0.1**3 / 3, 0.1**2 / 2], [0.1**2 / 2, 0.1]]), atol=1e-14
    )


def test_the_extended_filter_keeps_covariance_and_corrections_in_the_tangent_space(
    five_bar, upright
):
    states, actions = _true_run(five_bar, upright, _perturbed(five_bar, upright.x, 0.02), 60)
    kf = ExtendedKalmanFilter(five_bar, upright.x, "actuated")
    rng = np.random.default_rng(1)
    for k in range(1, 60):
        x_hat_minus = kf.predict(actions[k - 1], 1e-3)
        f_minus = five_bar.state_constraint_jacobian(x_hat_minus)
        kf.correct(kf.sensors.read(states[k], rng), k * 1e-3)
        scale = max(1.0, np.abs(kf.last_correction).max())
        assert np.abs(f_minus @ kf.last_correction).max() <= 1e-12 * scale
        f_x = five_bar.state_constraint_jacobian(kf.estimate)
        assert np.abs(f_x @ kf.covariance).max() <= 1e-12 * np.abs(kf.covariance).max()
        assert np.linalg.norm(five_bar.state_constraint(kf.estimate)) < 1e-10


@pytest.mark.parametrize("kind", ["steady", pytest.param("extended", marks=pytest.mark.slow)])
def test_noise_free_sensors_and_a_matched_model_converge_to_the_true_state(five_bar, kind):
    eq = holding_equilibrium(five_bar, "home")
    truth0 = _perturbed(five_bar, eq.x, 0.05)
    states, actions = _true_run(five_bar, eq, truth0, 3000)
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


def test_an_idle_motion_is_refused_as_seen_by_no_sensor():
    robot = load_robot(RSSR.with_name("rssr_ball.yaml"))
    eq = holding_equilibrium(robot, robot.default_pose_name())
    with pytest.raises(NotObservableError, match=r"moving ball_a.*no joint angle.*idle motion"):
        SteadyStateKalman(robot, eq, sensors=Sensors(robot, encoders(robot)))


def test_the_filter_converges_on_a_robot_with_ball_joints():
    """The rod's spin of the coupled RSSR is nearly idle, so nearly unobservable (filter
    pole 0.9999994 per ms): the crank and rocker converge, the spin only slowly."""
    robot = load_robot(RSSR)
    eq = holding_equilibrium(robot, robot.default_pose_name())
    kf = SteadyStateKalman(robot, eq, sensors=Sensors(robot, encoders(robot)))
    states, actions = _true_run(robot, eq, _perturbed(robot, eq.x, 0.03), 3000)
    kf.reset(eq.x)
    for k in range(1, len(states)):
        x_hat = kf.update(k * 1e-3, kf.sensors.h(states[k]), actions[k - 1])
        assert np.linalg.norm(robot.state_constraint(x_hat)) < 1e-10
    error = np.abs(robot.state_difference(states[-1], x_hat))
    joints = [i for i, j in enumerate(robot.velocity_joints) if j in ("crank", "rocker")]
    assert error[joints].max() < 1e-8
    assert error[[robot.nv + i for i in joints]].max() < 1e-5


def test_lqg_estimates_stay_on_the_manifold_and_hold_the_singular_pose(five_bar, upright):
    kf = SteadyStateKalman(five_bar, upright, sensors="actuated")
    pushes = paper_disturbances(2.5, seed=0)
    options = SimulationOptions(disturbances=pushes, effort_limit=True, seed=3)
    res = simulate(
        five_bar, FixedPointLQR(five_bar, upright), upright.x, 2.5, options, estimator=kf
    )
    assert res.estimator == "kalman" and res.estimates.shape == res.states.shape
    drift = max(np.linalg.norm(five_bar.state_constraint(x)) for x in res.estimates[::50])
    assert drift < 1e-10
    assert np.abs(res.states[-1, : five_bar.nq] - upright.x[: five_bar.nq]).max() < 1e-2
    assert res.estimation_error(five_bar.nq).max() < 0.05


def test_the_naive_estimator_needs_the_actuated_angles(five_bar):
    with pytest.raises(
        ControllerError, match="needs angle sensors on every actuated joint; missing: q5"
    ):
        NaiveEstimator(five_bar, Sensors(five_bar, [SensorSpec("angle", "q1", 1e-4)]))


def test_the_simulator_refuses_state_noise_with_an_estimator(five_bar, upright):
    kf = SteadyStateKalman(five_bar, upright, sensors="actuated")
    with pytest.raises(DynamicsError, match="with an estimator, the sensors' own noise applies"):
        simulate(
            five_bar,
            FixedPointLQR(five_bar, upright),
            upright.x,
            0.01,
            SimulationOptions(noise=1e-3),
            estimator=kf,
        )
    with pytest.raises(DynamicsError, match="estimator must implement"):
        simulate(five_bar, FixedPointLQR(five_bar, upright), upright.x, 0.01, estimator=object())


def test_the_trajectory_filter_refuses_knots_off_the_sensor_period(five_bar):
    throw = Trajectory.load(FIVE_BAR.parent / "throw.npz")
    sensors = Sensors(five_bar, encoders(five_bar, rate=500.0))
    with pytest.raises(ControllerError, match="spaced at the sensor period 0.002 s"):
        TrajectoryKalman(five_bar, throw, sensors)


# ----------------------------------------------------------------- commands
def test_check_json_reports_observability(capsys):
    assert main(["check", "five_bar", "--pose", "upright", "--json"]) == 0
    obs = json.loads(capsys.readouterr().out)["observability"]
    assert obs["sensors"] == ["angle:q1", "angle:q5"]
    assert obs["unobservable_modes"] == [] and obs["margin"] > 0.01


def test_stabilize_with_a_missing_sensors_file_exits_2(tmp_path, capsys):
    code = main(
        [
            "stabilize",
            "five_bar",
            "--duration",
            "0.1",
            "--sensors",
            str(tmp_path / "x.yaml"),
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 2
    assert "sensors file not found" in capsys.readouterr().err


def test_stabilize_with_sensors_reports_the_estimation_error(tmp_path, capsys):
    args = [
        "stabilize",
        "five_bar",
        "--duration",
        "0.3",
        "--sensors",
        "actuated",
        "--out",
        str(tmp_path),
        "--json",
    ]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["estimator"] == "kalman" and report["sensors"] == ["angle:q1", "angle:q5"]
    assert report["max_estimation_error"] < 0.05


def test_a_run_with_an_estimator_keeps_its_estimates_through_npz(five_bar, upright, tmp_path):
    kf = SteadyStateKalman(five_bar, upright, sensors="actuated")
    res = simulate(five_bar, FixedPointLQR(five_bar, upright), upright.x, 0.05, estimator=kf)
    back = type(res).load(res.save(tmp_path / "run.npz"))
    assert back.estimator == "kalman"
    np.testing.assert_array_equal(back.estimates, res.estimates)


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
