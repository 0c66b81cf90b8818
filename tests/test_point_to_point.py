"""Point-to-point planning for any robot (parallel_lqr.planning.point_to_point) and the
``plan`` command around it."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from parallel_lqr import load_robot, planning
from parallel_lqr.cli import main
from parallel_lqr.errors import PlanningError, TrajectoryError
from parallel_lqr.track import TrackOptions, track_run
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


@pytest.mark.parametrize(
    "name", ["four_bar", "rrr_3", "delta", "two_rpr", "cassie_leg", "double_pendulum"]
)
def test_every_shipped_robot_has_a_planned_reference_track_finds_by_default(name, tmp_path):
    from parallel_lqr.cli.plans import default_reference

    robot = load_robot(name)
    path = default_reference(robot)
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


# --------------------------------------------------------------- crossing the locus (#17)
CROSSINGS = {
    "rrr_3": 1,
    "two_rpr": 1,
    "four_bar": 0,
    "delta": 0,
    "cassie_leg": 0,
    "double_pendulum": 0,
}
"""Forward-singularity crossings of each shipped plan: one where the mechanism has a forward
singularity within its joint limits, none where it has not (robots/make_plans.py says why)."""


@pytest.fixture(scope="module", params=sorted(CROSSINGS))
def shipped_plan(request):
    from parallel_lqr.cli.plans import default_reference

    robot = load_robot(request.param)
    reference = Trajectory.load(default_reference(robot), nx=robot.nx, nu=robot.nu)
    return robot, reference


def test_each_shipped_plan_crosses_the_locus_where_the_mechanism_allows(shipped_plan):
    robot, reference = shipped_plan
    crossings = planning.singularity_crossings(robot, reference)
    assert len(crossings) == CROSSINGS[robot.name]
    assert reference.meta["success"]
    assert reference.meta["crossings"] == pytest.approx(crossings)
    # rest to rest, on the manifold F(x) = 0 at every sample, within the URDF limits
    for x in (reference.states[0], reference.states[-1]):
        assert np.abs(robot.split(x)[1]).max() < 0.05
    assert max(np.abs(robot.state_constraint(x)).max(initial=0.0) for x in reference.states) < 1e-8
    for name, (lo, hi) in robot.position_limits().items():
        idx = robot.model.joints[robot.model.getJointId(name)].idx_q
        assert lo <= reference.states[:, idx].min() and reference.states[:, idx].max() <= hi


def test_each_shipped_plan_is_an_exact_forward_dynamics_solution(shipped_plan):
    """The stored states are the rollout of the stored actions (linear between samples)
    by the package's integrator, bit for bit, and an independent adaptive integrator
    (DOP853) from the start of 50 ms windows stays within 1e-6 of them."""
    from scipy.integrate import solve_ivp

    from parallel_lqr.dynamics import dynamics_of

    robot, reference = shipped_plan
    dt = float(reference.times[1] - reference.times[0])
    again = planning.integrate(
        robot,
        reference.states[0],
        planning.TorqueProfile(reference.times, reference.actions),
        reference.duration,
        dt,
    )
    np.testing.assert_array_equal(again.states, reference.states)
    g = dynamics_of(robot).g
    nq = robot.nq
    for t0 in (0.0, 0.5 * reference.duration, reference.duration - 0.05):
        k0 = int(round(t0 / dt))
        x = reference.states[k0].copy()
        worst = 0.0
        for k in range(k0, k0 + 50):
            sol = solve_ivp(
                lambda t, y: g(y, reference.at(t)[1]),
                (reference.times[k], reference.times[k + 1]),
                x,
                method="DOP853",
                rtol=1e-12,
                atol=1e-13,
            )
            x = sol.y[:, -1]
            worst = max(worst, float(np.abs(x[:nq] - reference.states[k + 1, :nq]).max()))
        assert worst < 1e-6, (robot.name, t0, worst)


def test_each_shipped_plan_is_tracked_by_the_lqr_under_the_default_pushes(shipped_plan):
    robot, reference = shipped_plan
    report = track_run(robot, reference, TrackOptions(seed=1))
    assert report.tracked, report.to_dict()
    assert report.diverged_at is None
    assert report.result.residuals.max() < 1e-8  # the plant stays on the manifold


@pytest.mark.parametrize("name", ["rrr_3", "two_rpr"])
def test_computed_torque_diverges_at_the_crossing_the_lqr_tracks_through(name):
    from parallel_lqr.cli.plans import default_reference

    robot = load_robot(name)
    reference = Trajectory.load(default_reference(robot), nx=robot.nx, nu=robot.nu)
    (crossing,) = planning.singularity_crossings(robot, reference)
    # the paper's case B pushes, stated: the figures below were measured with them
    lqr = track_run(robot, reference, TrackOptions(seed=0, max_force=10.0))
    ct = track_run(robot, reference, TrackOptions(seed=0, max_force=10.0, controller="ct"))
    assert lqr.tracked and not ct.tracked
    # computed torque inverts the dynamics, which has no bounded solution on the locus
    assert ct.max_commanded_action > 1e4 * np.abs(reference.actions).max()
    assert lqr.max_action < 1.5 * np.abs(reference.actions).max()
    # and diverges right there (within 3 ms of the crossing on both robots, seed 0)
    assert abs(ct.diverged_at - crossing) < 0.01


def test_two_rpr_plan_through_the_line_of_its_pivots_crosses_once_and_prints_newtons(
    tmp_path, capsys
):
    out = tmp_path / "below.npz"
    status = main(
        [
            "plan", "two_rpr", "--from", "home", "--to", "below", "--duration", "1",
            "--iterations", "30", "--out", str(out), "--json",
        ]
    )  # fmt: skip
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["success"] and len(summary["singularity_crossings"]) == 1
    assert summary["actuator_units"] == {"p1": "N", "p2": "N"}
    assert set(summary["max_action_by_unit"]) == {"N"}
    assert summary["max_action_by_unit"]["N"] == pytest.approx(summary["max_action"])
    robot = load_robot("two_rpr")
    plan = Trajectory.load(out, nx=robot.nx, nu=robot.nu)
    assert planning.singularity_crossings(robot, plan) == pytest.approx(
        summary["singularity_crossings"], abs=1e-4
    )
    # the text says N for the prismatic actuators (and the crossing time)
    again = tmp_path / "again.npz"
    main(["plan", "two_rpr", "--to", "below", "--iterations", "30", "--out", str(again)])
    text = capsys.readouterr().out
    assert re.search(r"singularity crossings at 0\.\d{3} s, max \|u\| [\d.]+ N, ", text), text


def test_plan_text_keeps_n_m_for_revolute_actuators_and_says_no_crossing(tmp_path, capsys):
    out = tmp_path / "plan.npz"
    main(["plan", "four_bar", "--to", "upright", "--iterations", "6", "--out", str(out)])
    text = capsys.readouterr().out
    assert re.search(r"no singularity crossing, max \|u\| [\d.]+ N m, ", text), text


def test_a_bound_below_a_prismatic_holding_force_is_named_in_newtons():
    robot = load_robot("two_rpr")
    with pytest.raises(PlanningError, match=r"needs 9\.22 N, 9\.22 N on p1, p2, beyond 5 N, 5 N"):
        planning.point_to_point_task(
            robot, robot.pose("home"), robot.pose("below"), duration=1.0, bound=5.0
        )


def test_the_guess_for_one_crossing_keeps_each_mode_between_the_crossings():
    robot = load_robot("rrr_3")
    problem = planning.point_to_point_task(
        robot, robot.pose("home"), robot.pose("twisted"), duration=0.8
    )
    stays = [g for g in problem.goal if isinstance(g, planning.ModeStay)]
    assert [g.mode for g in stays] == [1, -1]
    # a gap around the crossing the guess path makes, inside the motion
    assert 0.0 < stays[0].stop < stays[1].start < 0.8
    assert problem.options["meta"]["requested_crossings"] == 1
    # joint limits are goal terms too
    assert {g.joint for g in problem.goal if isinstance(g, planning.JointRange)} == set(
        robot.position_limits()
    )


def test_rrr_3_plan_turning_the_platform_crosses_exactly_once_and_meets_its_goal():
    robot = load_robot("rrr_3")
    problem = planning.point_to_point_task(
        robot, robot.pose("home"), robot.pose("twisted"), duration=0.8, max_iterations=8
    )
    plan = problem.solve(robot)
    assert plan.success
    assert len(plan.crossings) == 1
    assert planning.plan_failure(plan, problem, robot.actuator_units) is None


def test_the_delta_has_no_forward_singularity_within_its_joint_limits():
    """The claim of robots/make_plans.py: motors over their whole range (a 5 x 5 x 5 grid,
    corners included), each configuration continued from home with the motors locked."""
    import itertools

    robot = load_robot("delta")
    act = [robot.configuration_names.index(n) for n in robot.actuated_names]
    home = robot.pose("home")
    limits = robot.position_limits()
    low, high = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    grid = np.linspace(low[act[0]], high[act[0]], 5)
    smallest = np.inf
    for motors in itertools.product(grid, repeat=3):
        q = home
        for s in np.linspace(0.1, 1.0, 10):
            q = _locked_motor_assembly(robot, q, (1 - s) * home[act] + s * np.array(motors))
        assert np.abs(robot.residual(q)).max() < 1e-10
        for name, (lo, hi) in limits.items():
            idx = robot.model.joints[robot.model.getJointId(name)].idx_q
            assert lo - 1e-9 <= q[idx] <= hi + 1e-9, name
        smallest = min(smallest, robot.singularity_measure(q))
    assert 0.08 < smallest < robot.singularity_measure(home)
    # and every singular pose the search finds leaves some joint limit
    from parallel_lqr.singularities import find_singular_poses

    search = find_singular_poses(robot, samples=16, seed=0, max_poses=8)
    assert search.poses
    for pose in search.poses:
        q = pose.configuration
        assert any(
            not lo - 1e-6 <= q[robot.model.joints[robot.model.getJointId(n)].idx_q] <= hi + 1e-6
            for n, (lo, hi) in limits.items()
        ), pose.name
    with pytest.raises(PlanningError, match="no crossing possible|crossing"):
        planning.point_to_point_task(
            robot, home, end_effector=(0.05, 0.03, -0.45), duration=1.0, crossings=1
        )


def test_the_four_bar_crank_sweep_stays_away_from_a_forward_singularity():
    robot = load_robot("four_bar")
    q = robot.pose("home")
    smallest = np.inf
    for crank in np.linspace(1.0, 1.0 + 2 * np.pi, 361):
        q = _locked_motor_assembly(robot, q, np.array([crank]))
        smallest = min(smallest, robot.singularity_measure(q))
    assert smallest == pytest.approx(0.19696, abs=1e-4)


def _locked_motor_assembly(robot, q, motors):
    """Close the loops with the actuated joints held at ``motors``: Newton on the passive ones."""
    act = [robot.configuration_names.index(n) for n in robot.actuated_names]
    q = np.array(q, dtype=float)
    q[act] = motors
    for _ in range(30):
        r = robot.residual(q)
        if np.abs(r).max() < 1e-12:
            break
        step = np.zeros(robot.nv)
        step[robot.passive_v] = -np.linalg.lstsq(
            robot.constraint_jacobian(q)[:, robot.passive_v], r, rcond=None
        )[0]
        q = robot.integrate(q, step)
    return q


@pytest.mark.slow
def test_two_crossings_from_home_back_to_home_are_planned_in_two_swings_on_the_two_rpr():
    robot = load_robot("two_rpr")
    home = robot.pose("home")
    problem = planning.point_to_point_task(
        robot, home, home, duration=1.5, crossings=2, max_iterations=30
    )
    assert len(problem.stages) == 2
    assert sum(stage.n_knots - 1 for stage in problem.stages) + 1 == problem.n_knots
    plan = problem.solve(robot)
    assert plan.success
    assert len(plan.crossings) == 2
    assert plan.peak_action <= problem.bound.max()
    assert plan.trajectory.meta["stages"] == 2


def test_stages_whose_knots_do_not_add_up_are_refused():
    from dataclasses import replace

    robot = load_robot("two_rpr")
    home = robot.pose("home")
    problem = planning.point_to_point_task(robot, home, home, duration=1.5, crossings=2)
    broken = replace(problem, stages=problem.stages[:1])
    with pytest.raises(TrajectoryError, match="do not add up"):
        broken.solve(robot)


def test_two_crossings_from_home_back_to_home_swing_to_the_pose_across_the_locus():
    """rrr_3 home -> home twice: the swing goes through the crossing on the way to its pose
    ``twisted`` (across the locus) and turns back at rest there, not through the nearest
    singular configuration of home, where the first swing missed at the 20 N m bound."""
    from parallel_lqr.planning.point_to_point import _guess_segments, _path_crossings

    robot = load_robot("rrr_3")
    home, twisted = robot.pose("home"), robot.pose("twisted")
    segments = _guess_segments(robot, home, home, 2, None, 0)
    (crossing,) = _path_crossings(robot, home, twisted)
    assert len(segments) == 2
    np.testing.assert_allclose(segments[0][1], crossing)
    np.testing.assert_allclose(segments[0][2], twisted)
    np.testing.assert_allclose(segments[1][2], home)
    assert robot.singularity_measure(segments[0][1]) < 1e-8


@pytest.mark.slow
def test_two_crossings_from_home_back_to_home_are_planned_on_the_rrr_3():
    robot = load_robot("rrr_3")
    home = robot.pose("home")
    problem = planning.point_to_point_task(robot, home, home, duration=1.6, crossings=2)
    plan = problem.solve(robot)
    assert plan.success, planning.plan_failure(plan, problem, robot.actuator_units)
    assert len(plan.crossings) == 2
    assert plan.peak_action <= problem.bound.max()


def test_cassie_leg_has_no_forward_singularity_within_its_joint_limits():
    """The claim of robots/make_plans.py: over knee and toe within their limits (the loops
    hang below the hip pitch), continued from standing with the motors locked, the measure
    keeps one sign and stays above 0.02 wherever every joint is within its limits; every
    singular pose the search finds leaves a limit."""
    robot = load_robot("cassie_leg")
    names = robot.configuration_names
    knee, toe = names.index("left-knee-op"), names.index("left-foot-op")
    limits = robot.position_limits()
    act = [names.index(n) for n in robot.actuated_names]
    q = robot.pose("standing")
    measures, signs = [], set()
    for k in np.linspace(*limits["left-knee-op"], 9):
        row = q
        for f in np.linspace(*limits["left-foot-op"], 9):
            motors = row[act].copy()
            motors[act.index(knee)], motors[act.index(toe)] = k, f
            row = _locked_motor_assembly(robot, row, motors)
            assert np.abs(robot.residual(row)).max() < 1e-10
            if all(  # the knee's low end bends the shin-tarsus past its own limit
                lo - 1e-9 <= row[robot.model.joints[robot.model.getJointId(n)].idx_q] <= hi + 1e-9
                for n, (lo, hi) in limits.items()
            ):
                measures.append(robot.singularity_measure(row))
                signs.add(np.sign(robot.singularity_sign(row)))
        q = _locked_motor_assembly(robot, q, np.where(np.arange(5) == act.index(knee), k, q[act]))
    assert len(measures) >= 60 and min(measures) > 0.02 and signs == {1.0}
    from parallel_lqr.singularities import find_singular_poses

    search = find_singular_poses(robot, samples=16, seed=0, max_poses=8)
    assert search.poses
    for pose in search.poses:
        qp = pose.configuration
        assert any(
            not lo - 1e-6 <= qp[robot.model.joints[robot.model.getJointId(n)].idx_q] <= hi + 1e-6
            for n, (lo, hi) in limits.items()
        ), pose.name
