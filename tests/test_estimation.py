"""Estimators in the loop: LQG runs, their records, and the command line's sensors options (issue 18)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_lqr.cli import main
from parallel_lqr.errors import (
    DynamicsError,
)
from parallel_lqr.kalman import SteadyStateKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.simulation import SimulationOptions, paper_disturbances, simulate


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
