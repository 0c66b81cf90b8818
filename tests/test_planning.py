"""Single-shooting planner and the stored five-bar throw (robots/five_bar/throw.npz)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from parallel_lqr import DynamicsError, TrajectoryError, load_robot
from parallel_lqr import planning as P
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.integration import rk4_step
from parallel_lqr.tangent import null_space
from parallel_lqr.trajectory import Trajectory

from .conftest import ROOT

THROW = ROOT / "robots" / "five_bar" / "throw.npz"
THROW_YAML = ROOT / "robots" / "five_bar" / "throw.yaml"

OPEN_LOOP_TOL = 1e-6
"""Open-loop reproduction bound over 50 ms windows [rad].  The stored states are a
1 ms RK4 rollout under the stored actions (linear between knots, exactly what
Trajectory.at returns); RK4's error over 50 steps is below 1e-9 rad on this motion
and the projection moves states by ~1e-12, so 1e-6 has a wide margin, while
an action error of 1 N m shows up as ~1e-4 rad (see the test that checks that)."""


@pytest.fixture(scope="module")
def throw() -> Trajectory:
    return Trajectory.load(THROW)


def open_loop_error(robot, ref: Trajectory, t0: float, window: float = 0.05) -> float:
    """Largest joint-angle gap [rad] between x0(t) and the motion integrated from
    x0(t0) under u0(t) alone, by an independent adaptive integrator (DOP853),
    interval by interval because u0 has a kink at every knot."""
    k0 = int(round(t0 / (ref.times[1] - ref.times[0])))
    k1 = k0 + int(round(window / (ref.times[1] - ref.times[0])))
    x = ref.states[k0].copy()
    worst = 0.0
    for k in range(k0, k1):
        sol = solve_ivp(
            lambda t, y: dynamics_of(robot).g(y, ref.at(t)[1]),
            (ref.times[k], ref.times[k + 1]),
            x,
            method="DOP853",
            rtol=1e-12,
            atol=1e-13,
        )
        x = sol.y[:, -1]
        worst = max(worst, float(np.abs(x[: robot.nq] - ref.states[k + 1, : robot.nq]).max()))
    return worst


def window_starts(ref: Trajectory) -> list[float]:
    crossings = ref.meta["crossings"]
    return [0.0, 1.0, 2.0, *(round(c - 0.025, 3) for c in crossings), ref.duration - 0.05]


# ------------------------------------------------------------ stored reference
def test_stored_throw_follows_the_dynamics_open_loop(five_bar, throw):
    for t0 in window_starts(throw):
        assert open_loop_error(five_bar, throw, t0) < OPEN_LOOP_TOL, t0


def test_open_loop_check_detects_a_wrong_action(five_bar, throw):
    wrong = Trajectory(throw.times, throw.states, throw.actions + np.array([1.0, 0.0]))
    assert open_loop_error(five_bar, wrong, 1.0) > 100 * OPEN_LOOP_TOL


def test_stored_throw_stays_on_the_state_manifold(five_bar, throw):
    residual = max(np.linalg.norm(five_bar.state_constraint(x)) for x in throw.states)
    assert residual < 1e-9


def test_stored_throw_respects_the_actuator_bound(five_bar, throw):
    limit = five_bar.effort_limits()
    # linear between knots, so the knots bound the whole profile
    assert np.all(np.abs(throw.actions) <= limit)
    assert np.allclose(limit, 150.0)


def test_stored_throw_crosses_the_forward_singularity_locus_twice(five_bar, throw):
    crossings = P.singularity_crossings(five_bar, throw)
    assert len(crossings) >= 2
    np.testing.assert_allclose(crossings, throw.meta["crossings"], atol=1e-9)
    for t in crossings:
        before, _ = throw.at(t - 0.01)
        after, _ = throw.at(t + 0.01)
        s0 = five_bar.singularity_sign(before[:4])
        s1 = five_bar.singularity_sign(after[:4])
        assert s0 * s1 < 0
    # the sign returns to the starting one: an excursion, not a single crossing
    s_start = five_bar.singularity_sign(throw.states[0, :4])
    s_end = five_bar.singularity_sign(throw.states[-1, :4])
    assert s_start * s_end > 0


def test_stored_throw_starts_at_rest_low_and_ends_high_and_fast(five_bar, throw):
    x_start, x_end = throw.states[0], throw.states[-1]
    assert np.all(x_start[five_bar.nq :] == 0.0)
    # the first action holds the load: the start is an equilibrium
    assert np.linalg.norm(dynamics_of(five_bar).g(x_start, throw.actions[0])) < 1e-10
    p0, _ = P.frame_motion(five_bar, "end_effector", x_start)
    p1, v1 = P.frame_motion(five_bar, "end_effector", x_end)
    assert p0[1] < -2.0
    assert p1[1] > 1.6
    assert np.linalg.norm(v1) > 2.0
    assert 3.0 <= throw.duration <= 5.0
    np.testing.assert_allclose(np.diff(throw.times), 1e-3, atol=1e-12)


def test_stored_throw_keeps_one_working_mode(five_bar, throw):
    q2, q4 = throw.states[:, 1], throw.states[:, 3]
    assert q2.min() > 0.14 and q2.max() < np.pi - 0.14
    assert q4.max() < -0.14 and q4.min() > -np.pi + 0.14


def test_stored_throw_balances_energy_with_actuator_work(five_bar, throw):
    # dE/dt = u . v_actuated for the conservative constrained dynamics
    energy = np.array([dynamics_of(five_bar).energy(x) for x in throw.states])
    v_act = throw.states[:, five_bar.nq + five_bar.actuated_v]
    power = np.einsum("ka,ka->k", throw.actions, v_act)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(throw.times))])
    gap = np.abs(energy - energy[0] - work).max()
    assert gap < 1e-3 * np.abs(energy - energy[0]).max()


def test_yaml_summary_matches_the_stored_trajectory(five_bar, throw):
    summary = yaml.safe_load(THROW_YAML.read_text())
    assert summary["duration"] == pytest.approx(throw.duration)
    times = [c["time"] for c in summary["crossings"]]
    np.testing.assert_allclose(times, P.singularity_crossings(five_bar, throw), atol=1e-5)
    assert {c["q3"] < 1.0 for c in summary["crossings"]} == {True, False}
    p1, v1 = P.frame_motion(five_bar, "end_effector", throw.states[-1])
    np.testing.assert_allclose(summary["end"]["position"], p1[:2], atol=1e-4)
    assert summary["end"]["speed"] == pytest.approx(np.linalg.norm(v1), abs=1e-4)
    assert summary["max_abs_action"] == pytest.approx(np.abs(throw.actions).max(), abs=1e-4)
    assert summary["generation"]["seed"] == throw.meta["seed"]


def test_stored_throw_is_tracked_through_both_crossings(five_bar, throw):
    from parallel_lqr.tangent import tangent_basis
    from parallel_lqr.trajectory_lqr import TrajectoryLQR

    ctrl = TrajectoryLQR(five_bar, throw)
    rng = np.random.default_rng(7)
    basis = tangent_basis(five_bar.state_constraint_jacobian(throw.states[0]))
    dx = basis @ rng.standard_normal(basis.shape[1])
    x = five_bar.project_state(throw.states[0] + 0.02 * dx / np.linalg.norm(dx))
    dt = 1e-3

    def closed_loop(t, y):
        return dynamics_of(five_bar).g(y, ctrl(y, t))

    errors = []
    for k in range(throw.times.size - 1):
        x = five_bar.project_state(rk4_step(closed_loop, throw.times[k], x, dt))
        errors.append(np.abs(x[:4] - throw.states[k + 1, :4]).max())
    errors = np.array(errors)
    for c in throw.meta["crossings"]:
        assert errors[int(round(c / dt))] < 1e-3
    assert errors[-1] < 1e-2


# ---------------------------------------------------------------- planner
def test_planner_reaches_a_point_goal_on_a_small_problem(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    goal = [P.FrameGoal("end_effector", position=(0.2, 1.4, np.nan), velocity=(0.0, 0.0, np.nan))]
    result = P.plan_shooting(
        five_bar, x0, goal, 0.4, 5, fixed_knots=(0,), dt=5e-3, effort_weight=0.0, seed=3
    )
    assert result.success
    np.testing.assert_array_equal(result.profile.values[0], 0.0)
    p, v = P.frame_motion(five_bar, "end_effector", result.trajectory.states[-1])
    np.testing.assert_allclose(p[:2], [0.2, 1.4], atol=1e-3)
    np.testing.assert_allclose(v[:2], 0.0, atol=5e-3)
    assert result.peak_action <= 150.0
    # the reference is the rollout of the returned profile
    again = P.integrate(five_bar, x0, result.profile, 0.4, 5e-3)
    np.testing.assert_allclose(again.states, result.trajectory.states, atol=1e-12)


def test_planner_finds_a_crossing_on_a_short_problem(five_bar):
    problem = P.throw_task(five_bar)
    hold = np.tile(problem.initial[0], (4, 1))
    goal = [P.ModeVisit(-1, margin=0.2)]
    result = P.plan_shooting(
        five_bar, problem.x_start, goal, 0.6, 4, initial=hold, dt=5e-3, effort_weight=0.0
    )
    assert result.success
    assert len(result.crossings) >= 1


def test_shooting_sensitivities_match_finite_differences(five_bar):
    rng = np.random.default_rng(11)
    x0 = five_bar.state(five_bar.pose("home"))
    times = np.linspace(0.0, 0.2, 3)
    values = 10 * rng.standard_normal((3, 2))
    dt = 5e-3
    grid = dt * np.arange(41)
    weights = np.column_stack([np.interp(grid, times, np.eye(3)[m]) for m in range(3)])
    du = np.einsum("km,ab->kamb", weights, np.eye(2)).reshape(grid.size, 2, 6)
    rollout, sens = P.integrate_with_sensitivities(
        five_bar, x0, P.TorqueProfile(times, values), 0.2, dt, du
    )
    h = 1e-4
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        plus = P.integrate(
            five_bar, x0, P.TorqueProfile(times, values + step.reshape(3, 2)), 0.2, dt
        )
        minus = P.integrate(
            five_bar, x0, P.TorqueProfile(times, values - step.reshape(3, 2)), 0.2, dt
        )
        fd = (plus.states - minus.states) / (2 * h)
        assert np.abs(sens[:, :, j] - fd).max() < 1e-6 * max(1.0, np.abs(fd).max())
    # and they stay tangent to the manifold
    assert np.abs(five_bar.state_constraint_jacobian(rollout.states[-1]) @ sens[-1]).max() < 1e-10


def test_singularity_crossings_are_refined_by_linear_interpolation(five_bar):
    times = np.arange(7.0)
    signs = np.array([1.0, 0.5, -0.5, -1.0, 0.0, -1.0, 1.0])
    rollout = P.Rollout(times, np.zeros((7, 8)), np.zeros((7, 2)), signs)
    # the exact zero at t = 4 is a touch, not a crossing
    assert P.singularity_crossings(five_bar, rollout) == pytest.approx([1.5, 5.5])


def test_torque_profile_is_linear_between_knots_and_held_outside():
    profile = P.TorqueProfile([0.0, 1.0, 3.0], [[0.0, 2.0], [10.0, -2.0], [-10.0, 0.0]])
    np.testing.assert_allclose(profile(0.5), [5.0, 0.0])
    np.testing.assert_allclose(profile(2.0), [0.0, -1.0])
    np.testing.assert_allclose(profile(5.0), [-10.0, 0.0])
    assert profile.peak == 10.0


def test_lowest_configuration_is_the_stretched_corner_without_bounds(five_bar):
    q = P.lowest_configuration(five_bar, guess=five_bar.configuration({"q1": -1.4, "q5": -1.7}))
    y = five_bar.frame_position("end_effector", q)[1]
    # both legs stretched: E at distance L + l = 2.04 m from both base pivots
    assert y == pytest.approx(-np.sqrt(2.04**2 - 0.3236**2), abs=1e-7)
    np.testing.assert_allclose(q[[1, 3]], 0.0, atol=1e-4)


def test_lowest_configuration_respects_joint_bounds(five_bar):
    bounds = {"q2": (0.2, np.pi - 0.2), "q4": (-np.pi + 0.2, -0.2)}
    q = P.lowest_configuration(
        five_bar, guess=five_bar.configuration({"q1": -1.5, "q2": 0.4}), bounds=bounds
    )
    assert np.linalg.norm(five_bar.residual(q)) < 1e-10
    np.testing.assert_allclose([q[1], q[3]], [0.2, -0.2], atol=1e-6)
    y = five_bar.frame_position("end_effector", q)[1]
    assert -2.0142 < y < -2.0


# ------------------------------------------------------------- bad inputs
def test_knot_spacing_off_the_integration_grid_is_rejected(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    with pytest.raises(TrajectoryError, match="multiple of the step"):
        P.plan_shooting(five_bar, x0, [], 0.4, 4, dt=1e-3, search_dt=5e-3)


def test_initial_knots_of_the_wrong_shape_are_rejected(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    with pytest.raises(TrajectoryError, match=r"shape \(5, 2\)"):
        P.plan_shooting(five_bar, x0, [], 0.4, 5, initial=np.zeros((5, 3)))


def test_a_start_off_the_manifold_is_rejected(five_bar):
    x0 = five_bar.state(five_bar.pose("home")) + 0.1
    with pytest.raises(DynamicsError, match="not on the state manifold"):
        P.plan_shooting(five_bar, x0, [], 0.4, 5)


def test_a_non_positive_bound_is_rejected(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    with pytest.raises(TrajectoryError, match="bound must be positive"):
        P.plan_shooting(five_bar, x0, [], 0.4, 5, bound=0.0)


def test_goal_terms_check_their_arguments(five_bar):
    with pytest.raises(TrajectoryError, match=r"\+1 or -1"):
        P.ModeVisit(0)
    rollout = P.integrate(
        five_bar,
        five_bar.state(five_bar.pose("home")),
        P.TorqueProfile([0, 0.01], [[0, 0]] * 2),
        0.01,
    )
    with pytest.raises(TrajectoryError, match="unknown joint 'q9'.*q1, q2, q5, q4"):
        P.JointRange("q9", 0.0, 1.0).residuals(five_bar, rollout)
    with pytest.raises(TrajectoryError, match="residuals"):
        P.plan_shooting(five_bar, rollout.states[0], [object()], 0.01, 2)


def test_mode_stay_is_met_only_by_a_window_without_a_crossing(five_bar):
    times = np.linspace(0.0, 1.0, 11)
    signs = np.linspace(0.5, -0.5, 11)  # one crossing, at 0.5 s
    states = np.tile(five_bar.state(five_bar.pose("home")), (11, 1))
    rollout = P.Rollout(times, states, np.zeros((11, five_bar.nu)), signs)
    before = P.ModeStay(+1, stop=0.3, margin=0.1, tol=0.05)
    across = P.ModeStay(+1, stop=0.7, margin=0.1, tol=0.05)
    after = P.ModeStay(-1, start=0.8, margin=0.1, tol=0.05)
    assert before.residuals(five_bar, rollout) == pytest.approx([0.0])
    assert after.residuals(five_bar, rollout) == pytest.approx([0.0])
    # min depth over the window is -0.2 (the wrong side): (0.1 + 0.2) / 0.05
    assert across.residuals(five_bar, rollout) == pytest.approx([6.0])
    # met (|r| <= 1) means the depth stayed above margin - tol > 0: no crossing
    assert P.ModeStay(+1, stop=0.4, margin=0.1, tol=0.05).residuals(
        five_bar, rollout
    ) == pytest.approx([0.0])


def test_mode_stay_refuses_a_tolerance_that_would_allow_a_crossing():
    with pytest.raises(TrajectoryError, match="0 < tol < margin"):
        P.ModeStay(+1, margin=0.1, tol=0.1)
    with pytest.raises(TrajectoryError, match=r"\+1 or -1"):
        P.ModeStay(2)


def test_throw_task_needs_the_five_bar(spatial_robot):
    with pytest.raises(TrajectoryError, match="needs the five-bar"):
        P.throw_task(spatial_robot)


def test_action_derivatives_of_the_wrong_shape_are_rejected(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    profile = P.TorqueProfile([0.0, 0.1], [[0.0, 0.0]] * 2)
    with pytest.raises(TrajectoryError, match=r"du_dp must have shape \(21, 2, P\)"):
        P.integrate_with_sensitivities(five_bar, x0, profile, 0.1, 5e-3, np.zeros((20, 2, 3)))


# ------------------------------------------------------- quaternions (nq != nv)
BALL = ROOT / "tests" / "data" / "rssr" / "rssr_ball.yaml"


@pytest.fixture(scope="module")
def ball_robot():
    return load_robot(BALL)


def ball_state(robot, seed=5, spread=0.3):
    rng = np.random.default_rng(seed)
    q = robot.project_configuration(
        robot.integrate(robot.pose(), spread * rng.standard_normal(robot.nv))
    )
    v = null_space(robot.velocity_jacobian(q)) @ rng.standard_normal(
        robot.nv - robot.constraint_rank
    )
    return np.concatenate([q, v])


def test_integrate_moves_a_ball_joint_robot_along_its_retraction(ball_robot):
    assert ball_robot.nq != ball_robot.nv
    x0 = ball_state(ball_robot)
    rollout = P.integrate(ball_robot, x0, P.TorqueProfile([0.0, 0.5], np.zeros((2, 1))), 0.5)
    assert not rollout.diverged
    quat = rollout.states[:, 1:5]  # the ball joint, after the crank
    assert np.abs(np.linalg.norm(quat, axis=1) - 1.0).max() < 1e-12
    assert max(np.linalg.norm(ball_robot.state_constraint(x)) for x in rollout.states) < 1e-9
    # unactuated and undamped: RK4 at 1 ms with projection keeps the energy
    energy = np.array([dynamics_of(ball_robot).energy(x) for x in rollout.states])
    assert np.abs(energy - energy[0]).max() < 1e-6 * max(1.0, abs(energy[0]))


def test_ball_joint_sensitivities_match_finite_differences_along_the_retraction(ball_robot):
    """Tangent sensitivities (2 nv rows) against central differences of x (-) x_ref."""
    rng = np.random.default_rng(12)
    x0 = ball_state(ball_robot)
    times = np.linspace(0.0, 0.2, 3)
    values = 0.2 * rng.standard_normal((3, 1))
    dt = 5e-3
    grid = dt * np.arange(41)
    du = np.column_stack([np.interp(grid, times, np.eye(3)[m]) for m in range(3)])[:, None, :]
    profile = P.TorqueProfile(times, values)
    rollout, sens = P.integrate_with_sensitivities(ball_robot, x0, profile, 0.2, dt, du)
    assert sens.shape == (41, 2 * ball_robot.nv, 3)
    h = 1e-4
    for j in range(3):
        step = np.zeros((3, 1))
        step[j] = h
        plus = P.integrate(ball_robot, x0, P.TorqueProfile(times, values + step), 0.2, dt)
        minus = P.integrate(ball_robot, x0, P.TorqueProfile(times, values - step), 0.2, dt)
        fd = np.array(
            [
                ball_robot.state_difference(m, p) / (2 * h)
                for m, p in zip(minus.states, plus.states, strict=True)
            ]
        )
        assert np.abs(sens[:, :, j] - fd).max() < 1e-6 * max(1.0, np.abs(fd).max())
    f_x = ball_robot.state_constraint_jacobian(rollout.states[-1])
    assert np.abs(f_x @ sens[-1]).max() < 1e-9


def test_single_shooting_plans_on_a_robot_with_ball_joints(tmp_path):
    """The coupled RSSR (two balls) is driven to a rocker tip position by shooting: the
    rocker turned 0.1 rad about its pivot (0.5, 0.7, 0) m (length 0.3 m)."""
    robot = load_robot(ROOT / "tests" / "data" / "rssr" / "rssr_coupled.yaml")
    x0 = robot.state(robot.pose("rest"))
    target = np.array([0.5 + 0.3 * np.sin(0.1), 0.7 - 0.3 * np.cos(0.1), 0.0])
    goal = P.FrameGoal(frame="rod_end", time=0.3, position=tuple(target), position_tol=1e-3)
    plan = P.plan_shooting(robot, x0, [goal], 0.3, 4, bound=2.0, dt=0.01, max_iterations=30)
    reached = robot.frame_position("rod_end", plan.trajectory.states[-1, : robot.nq])
    assert np.linalg.norm(reached - target) < 2e-3
    quat = plan.trajectory.states[:, 1:5]
    assert np.abs(np.linalg.norm(quat, axis=1) - 1).max() < 1e-12
    # its file labels nq configuration and nv velocity columns, and reads back
    path = plan.trajectory.save(tmp_path / "plan.csv")
    back = Trajectory.load(path)
    assert back.joint_names == robot.configuration_names
    np.testing.assert_array_equal(back.states, plan.trajectory.states)
    # and between knots the reference stays on the manifold (unit quaternion)
    t_mid = 0.5 * (plan.trajectory.times[0] + plan.trajectory.times[1])
    assert np.linalg.norm(plan.trajectory.at(t_mid)[0][1:5]) == pytest.approx(1, abs=1e-15)


def test_joint_range_refuses_a_ball_joint(ball_robot):
    x0 = ball_state(ball_robot)
    rollout = P.integrate(ball_robot, x0, P.TorqueProfile([0.0, 0.1], np.zeros((2, 1))), 0.1)
    with pytest.raises(TrajectoryError, match="'ball_a' is a ball joint"):
        P.JointRange("ball_a", -1.0, 1.0).residuals(ball_robot, rollout)


def test_trajectory_lqr_tracks_a_planned_motion_of_a_ball_joint_robot():
    """Plan on the two-ball RSSR, start 0.02 off the reference along the tangent space, and
    track: the error x (-) x0(t) shrinks, on the manifold, with no divergence."""
    from parallel_lqr.runs import joint_errors
    from parallel_lqr.simulation import SimulationOptions, simulate
    from parallel_lqr.trajectory_lqr import TrajectoryLQR

    robot = load_robot(ROOT / "tests" / "data" / "rssr" / "rssr_coupled.yaml")
    x0 = robot.state(robot.pose("rest"))
    target = np.array([0.5 + 0.3 * np.sin(0.1), 0.7 - 0.3 * np.cos(0.1), 0.0])
    goal = P.FrameGoal(frame="rod_end", time=0.3, position=tuple(target), position_tol=1e-3)
    plan = P.plan_shooting(
        robot, x0, [goal], 0.3, 4, bound=2.0, dt=1e-3, search_dt=0.01, max_iterations=30
    )
    ref = plan.trajectory
    lqr = TrajectoryLQR(robot, ref)
    start = robot.state_integrate(ref.states[0], 0.02 * lqr.result.U[0][:, 0])
    res = simulate(robot, lqr, start, ref.duration, SimulationOptions(rate=1000))
    err = joint_errors(robot, res.states, np.array([ref.at(t)[0] for t in res.times]))
    assert err[-1] < 0.7 * err[0]
    assert err.max() <= err[0] * (1 + 1e-9)
    assert np.abs(np.linalg.norm(res.states[:, 1:5], axis=1) - 1).max() < 1e-12
