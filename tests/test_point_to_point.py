"""Point-to-point planning for any robot (parallel_lqr.planning.point_to_point) and the
``plan`` command around it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_lqr import load_robot, planning
from parallel_lqr.cases import TrackOptions, track_run
from parallel_lqr.cli import main
from parallel_lqr.errors import PlanningError, TrajectoryError
from parallel_lqr.trajectory import Trajectory


@pytest.fixture(scope="module")
def four_bar():
    return load_robot("four_bar")


@pytest.fixture(scope="module")
def four_bar_plan(four_bar):
    problem = planning.point_to_point_task(
        four_bar, four_bar.pose("home"), four_bar.pose("upright"), duration=1.0, max_iterations=6
    )
    return problem, problem.solve(four_bar)


def test_four_bar_plan_reaches_upright_at_rest_within_the_effort_limits(four_bar, four_bar_plan):
    problem, plan = four_bar_plan
    assert plan.success
    final = plan.trajectory.states[-1]
    q, v = four_bar.split(final)
    assert np.abs(four_bar.difference(four_bar.pose("upright"), q)).max() < 0.01
    assert np.abs(v).max() < 0.05
    assert plan.peak_action <= problem.bound.min()
    assert plan.crossings == ()
    # feasible by construction: every stored state is on the manifold
    assert max(np.abs(four_bar.state_constraint(x)).max() for x in plan.trajectory.states) < 1e-8


def test_four_bar_plan_is_tracked_by_the_lqr_under_pushes(four_bar, four_bar_plan):
    _, plan = four_bar_plan
    report = track_run(four_bar, plan.trajectory, TrackOptions(max_force=2.0, seed=1))
    assert report.tracked
    assert report.max_error < 0.1


def test_plan_summary_has_the_crossings_peak_action_and_residuals(four_bar, four_bar_plan):
    problem, plan = four_bar_plan
    summary = planning.plan_summary(four_bar, plan, problem)
    assert summary["singularity_crossings"] == []
    assert summary["requested_crossings"] == 0
    assert summary["max_action"] == pytest.approx(plan.peak_action)
    assert summary["worst_goal_residual"] <= 1.0
    assert planning.plan_failure(plan, problem) is None


def test_a_crossing_on_the_four_bar_is_refused_because_it_has_no_forward_singularity(four_bar):
    with pytest.raises(PlanningError, match="no forward singularity") as info:
        planning.point_to_point_task(
            four_bar, four_bar.pose("home"), four_bar.pose("upright"), duration=1.0, crossings=2
        )
    assert info.value.reason == "no crossing possible"


def test_an_odd_number_of_crossings_between_poses_of_one_mode_is_refused(four_bar):
    with pytest.raises(PlanningError, match="must be even"):
        planning.point_to_point_task(
            four_bar, four_bar.pose("home"), four_bar.pose("upright"), duration=1.0, crossings=1
        )


def test_an_unreachable_end_effector_point_is_named(four_bar):
    with pytest.raises(PlanningError, match="cannot reach") as info:
        planning.point_to_point_task(
            four_bar, four_bar.pose("home"), end_effector=(3.0, 3.0, 0.0), duration=1.0
        )
    assert info.value.reason == "unreachable"


def test_a_bound_below_the_holding_action_is_refused_as_limits(four_bar):
    with pytest.raises(PlanningError, match="holding the target needs") as info:
        planning.point_to_point_task(
            four_bar, four_bar.pose("upright"), four_bar.pose("home"), duration=1.0, bound=1e-3
        )
    assert info.value.reason == "limits"


def test_a_duration_off_the_millisecond_grid_is_refused(four_bar):
    with pytest.raises(TrajectoryError, match="multiple of 1 ms"):
        planning.point_to_point_task(
            four_bar, four_bar.pose("home"), four_bar.pose("upright"), duration=0.0005
        )


def test_rrr_3_plan_moves_the_platform_to_an_end_effector_point():
    robot = load_robot("rrr_3")
    target = np.array([0.03, 0.02, 0.0])
    problem = planning.point_to_point_task(
        robot, robot.pose("home"), end_effector=target, duration=1.0, max_iterations=8
    )
    plan = problem.solve(robot)
    assert plan.success
    end = robot.frame_position(robot.end_effector, plan.trajectory.states[-1][: robot.nq])
    assert np.abs(end - target).max() < 0.01


def test_plan_command_writes_the_plan_and_prints_its_figures(tmp_path, capsys):
    out = tmp_path / "plan.npz"
    status = main(
        [
            "plan", "four_bar", "--from", "home", "--to", "upright", "--duration", "1",
            "--iterations", "6", "--out", str(out), "--json",
        ]
    )  # fmt: skip
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert out.is_file()
    assert summary["success"] and summary["file"] == str(out)
    assert {"singularity_crossings", "max_action", "goal_residuals"} <= set(summary)


def test_plan_command_says_why_and_keeps_the_best_plan_when_the_goal_is_missed(tmp_path, capsys):
    out = tmp_path / "short.npz"
    status = main(
        [
            "plan", "four_bar", "--from", "home", "--to", "upright", "--duration", "0.1",
            "--iterations", "2", "--effort-limit", "0.8", "--out", str(out),
        ]
    )  # fmt: skip
    err = capsys.readouterr().err.strip().replace("\r", "\n").splitlines()[-1]
    assert status == 2
    assert err.startswith("parallel-lqr: error: no plan found")
    assert "the best plan found is in" in err
    assert out.is_file()


def test_plan_command_refuses_a_crossing_the_four_bar_cannot_make(tmp_path, capsys):
    status = main(
        [
            "plan", "four_bar", "--to", "upright", "--cross", "2",
            "--out", str(tmp_path / "x.npz"),
        ]
    )  # fmt: skip
    assert status == 2
    assert "no forward singularity" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_delta_plan_to_an_end_effector_point_is_tracked_by_the_lqr_under_pushes():
    robot = load_robot("delta")
    problem = planning.point_to_point_task(
        robot, robot.pose("home"), end_effector=(0.05, 0.03, -0.45), duration=1.0, max_iterations=6
    )
    plan = problem.solve(robot)
    assert plan.success
    report = track_run(robot, plan.trajectory, TrackOptions(max_force=2.0, seed=1))
    assert report.tracked


@pytest.mark.parametrize("name", ["four_bar", "rrr_3", "delta", "two_rpr"])
def test_every_shipped_robot_has_a_planned_reference_track_finds_by_default(name, tmp_path):
    from parallel_lqr.cli import _default_reference

    robot = load_robot(name)
    path = _default_reference(robot)
    assert path.name in ("throw.npz", "plan.npz")
    reference = Trajectory.load(path, nx=robot.nx, nu=robot.nu)
    assert reference.meta["success"]


def test_two_rpr_plan_with_prismatic_actuators_is_tracked_and_its_singular_line_is_found():
    from parallel_lqr.singularities import find_singular_poses

    robot = load_robot("two_rpr")
    problem = planning.point_to_point_task(
        robot, robot.pose("home"), robot.pose("reach"), duration=1.0, max_iterations=8
    )
    plan = problem.solve(robot)
    assert plan.success
    report = track_run(robot, plan.trajectory, TrackOptions(max_force=5.0, seed=1))
    assert report.tracked
    search = find_singular_poses(robot, samples=8, seed=0, max_poses=4)
    assert search.poses and all(p.singularity_measure < 1e-8 for p in search.poses)
