"""Closed-loop shooting (parallel_lqr.planning.feedback): the law around a guess path, the
rollouts under it, their sensitivities, and the references it records."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import TrajectoryError, load_robot
from parallel_lqr import planning as P
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import EquilibriumError, PlanningError
from parallel_lqr.planning.feedback import Feedback, guess_reference, lqr_feedback
from parallel_lqr.trajectory import Trajectory

from .conftest import ROOT


@pytest.fixture(scope="module")
def acrobot():
    return load_robot("double_pendulum")


def straight_guess(robot, q0, q1, duration, step):
    """Min-jerk straight path q0 -> q1 with the holding actions at the ends (a guess: the
    actions in between are blended, not the inverse dynamics)."""
    times = step * np.arange(int(round(duration / step)) + 1)
    tau = times / duration
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    path = [robot.integrate(q0, si * robot.difference(q0, q1)) for si in s]
    dyn = dynamics_of(robot)
    u0, u1 = dyn.equilibrium(q0, check=False).u, dyn.equilibrium(q1, check=False).u
    actions = (1 - s)[:, None] * u0 + s[:, None] * u1
    return guess_reference(robot, times, path, actions)


def grid_derivative(duration, dt, knot_times, nu):
    grid = dt * np.arange(int(round(duration / dt)) + 1)
    weights = np.column_stack(
        [np.interp(grid, knot_times, np.eye(knot_times.size)[m]) for m in range(knot_times.size)]
    )
    return np.einsum("km,ab->kamb", weights, np.eye(nu)).reshape(
        grid.size, nu, knot_times.size * nu
    )


def test_a_closed_loop_rollout_without_gain_is_the_open_loop_rollout(acrobot):
    """Zero state weight on the hanging (stable, undamped) pendulum: no gain, so the law
    adds nothing and the closed-loop rollout is the open-loop one."""
    down = np.array([np.pi, 0.0])
    guess = straight_guess(acrobot, down, down, 0.4, 5e-3)
    fb = lqr_feedback(acrobot, guess, k_q=0.0, k_v=0.0)
    states, k_x, k_u = fb.on_grid(acrobot, 80, 5e-3)
    assert np.abs(k_x).max() < 1e-12 and np.abs(k_u).max() < 1e-12
    profile = P.TorqueProfile([0.0, 0.2, 0.4], [[0.0], [0.05], [-0.02]])
    x0 = acrobot.state(down)
    open_loop = P.integrate(acrobot, x0, profile, 0.4, 5e-3)
    closed = P.integrate(acrobot, x0, profile, 0.4, 5e-3, feedback=fb)
    np.testing.assert_allclose(closed.states, open_loop.states, atol=1e-13)
    np.testing.assert_allclose(closed.actions, open_loop.actions, atol=1e-13)


def test_the_law_holds_the_upright_acrobot_that_falls_open_loop(acrobot):
    """From 0.02 rad off the balance point, under the holding action alone, the acrobot
    falls; with the discrete LQR around the upright guess it comes back."""
    up = acrobot.pose("upright")
    guess = straight_guess(acrobot, up, up, 2.0, 5e-3)
    fb = lqr_feedback(acrobot, guess)
    hold = dynamics_of(acrobot).equilibrium(up).u
    profile = P.TorqueProfile([0.0, 2.0], np.tile(hold, (2, 1)))
    x0 = acrobot.state(up + np.array([0.02, 0.0]))
    fell = P.integrate(acrobot, x0, profile, 2.0, 1e-3)
    held = P.integrate(acrobot, x0, profile, 2.0, 1e-3, feedback=fb, bound=np.array([1.0]))
    assert fell.diverged or np.abs(fell.states[-1, :2] - up).max() > 1.0
    assert np.abs(held.states[-1, :2] - up).max() < 1e-3
    assert np.abs(held.actions).max() <= 1.0


def test_a_closed_loop_reference_is_the_open_loop_rollout_of_its_own_actions(acrobot):
    """The recorded actions, linear between grid points, reproduce the recorded states bit
    for bit: the reference is a forward-dynamics solution, not the law's."""
    up, bent = acrobot.pose("upright"), acrobot.pose("bent")
    guess = straight_guess(acrobot, up, bent, 1.0, 5e-3)
    fb = lqr_feedback(acrobot, guess)
    profile = P.TorqueProfile(guess.times[::20], guess.actions[::20])
    for dt in (5e-3, 1e-3):
        closed = P.integrate(acrobot, guess.states[0], profile, 1.0, dt, feedback=fb)
        again = P.integrate(
            acrobot, guess.states[0], P.TorqueProfile(closed.times, closed.actions), 1.0, dt
        )
        np.testing.assert_array_equal(again.states, closed.states)
        # and the law did act: the applied actions are not the profile's
        assert np.abs(closed.actions - profile.sample(closed.times)).max() > 1e-3


def check_closed_loop_sensitivities(robot, x0, fb, knot_values, duration, dt, difference):
    knot_times = np.linspace(0.0, duration, knot_values.shape[0])
    du = grid_derivative(duration, dt, knot_times, robot.nu)
    profile = P.TorqueProfile(knot_times, knot_values)
    rollout, sens, d_act = P.integrate_with_sensitivities(
        robot, x0, profile, duration, dt, du, feedback=fb, with_actions=True
    )
    assert not rollout.diverged
    h = 1e-5
    for j in range(knot_values.size):
        step = np.zeros(knot_values.size)
        step[j] = h
        step = step.reshape(knot_values.shape)
        plus = P.integrate(
            robot, x0, P.TorqueProfile(knot_times, knot_values + step), duration, dt, feedback=fb
        )
        minus = P.integrate(
            robot, x0, P.TorqueProfile(knot_times, knot_values - step), duration, dt, feedback=fb
        )
        fd = np.array([difference(m, p) for m, p in zip(minus.states, plus.states, strict=True)])
        fd /= 2 * h
        assert np.abs(sens[:, :, j] - fd).max() < 1e-5 * max(1.0, np.abs(fd).max())
        fd_u = (plus.actions - minus.actions) / (2 * h)
        assert np.abs(d_act[:, :, j] - fd_u).max() < 1e-5 * max(1.0, np.abs(fd_u).max())


def test_closed_loop_sensitivities_match_finite_differences(acrobot):
    """With the law in the loop the knots move the actions through the state too: the
    exact sensitivities of states and applied actions against central differences."""
    up, bent = acrobot.pose("upright"), acrobot.pose("bent")
    guess = straight_guess(acrobot, up, bent, 0.3, 5e-3)
    fb = lqr_feedback(acrobot, guess)
    rng = np.random.default_rng(4)
    knots = guess.actions[::30] + 0.01 * rng.standard_normal((3, 1))
    check_closed_loop_sensitivities(
        acrobot, guess.states[0], fb, knots, 0.3, 5e-3, lambda a, b: b - a
    )


def test_closed_loop_sensitivities_match_along_the_retraction_with_ball_joints():
    """The law's state error x (-) x_g through Pinocchio's dDifference (nq != nv)."""
    robot = load_robot(ROOT / "tests" / "data" / "rssr" / "rssr_ball.yaml")
    assert robot.nq != robot.nv
    q0 = robot.pose()
    q1 = robot.project_configuration(robot.integrate(q0, 0.1 * np.ones(robot.nv)))
    guess = straight_guess(robot, q0, q1, 0.2, 5e-3)
    fb = lqr_feedback(robot, guess)
    knots = guess.actions[::20] + 0.01
    check_closed_loop_sensitivities(
        robot, guess.states[0], fb, knots, 0.2, 5e-3, robot.state_difference
    )


def test_closed_loop_shooting_plans_the_acrobot_that_open_loop_shooting_misses(acrobot):
    """Rest to rest from upright to the bent balance pose in 1 s: through the unstable
    dynamics, the open-loop search misses; the closed-loop one meets the goal within the
    1 N m bound, and its reference re-integrates to itself."""
    up, bent = acrobot.pose("upright"), acrobot.pose("bent")
    results = {}
    for mode in ("open-loop", "closed-loop"):
        problem = P.point_to_point_task(acrobot, up, bent, duration=1.0, shooting=mode)
        results[mode] = problem.solve(acrobot)
    assert not results["open-loop"].success
    plan = results["closed-loop"]
    assert plan.success and plan.peak_action <= 1.0
    assert plan.trajectory.meta["shooting"] == "closed-loop"
    traj = plan.trajectory
    again = P.integrate(acrobot, traj.states[0], P.TorqueProfile(traj.times, traj.actions), 1.0)
    np.testing.assert_array_equal(again.states, traj.states)


def test_a_feedback_of_the_wrong_size_is_refused(acrobot, five_bar):
    up = acrobot.pose("upright")
    fb = lqr_feedback(acrobot, straight_guess(acrobot, up, up, 0.1, 5e-3))
    with pytest.raises(TrajectoryError, match="five_bar needs 8 and 2"):
        P.integrate(
            five_bar,
            five_bar.state(five_bar.pose("home")),
            P.TorqueProfile([0.0, 0.1], np.zeros((2, 2))),
            0.1,
            feedback=fb,
        )


def test_feedback_arrays_are_checked(acrobot):
    up = acrobot.pose("upright")
    fb = lqr_feedback(acrobot, straight_guess(acrobot, up, up, 0.1, 5e-3))
    with pytest.raises(TrajectoryError, match="strictly increasing knot times"):
        Feedback(fb.times[::-1], fb.states, fb.basis, fb.A, fb.B, fb.Q, fb.R)
    with pytest.raises(TrajectoryError, match="the feedback's A needs one entry per knot"):
        Feedback(fb.times, fb.states, fb.basis, fb.A[:-1], fb.B, fb.Q, fb.R)
    bad = fb.B.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(TrajectoryError, match="the feedback's B must be finite"):
        Feedback(fb.times, fb.states, fb.basis, fb.A, bad, fb.Q, fb.R)
    with pytest.raises(TrajectoryError, match="fewer than 2 feedback knots"):
        fb.window(0.05, 0.051)


def test_a_guess_needs_one_configuration_and_action_per_time(acrobot):
    up = acrobot.pose("upright")
    with pytest.raises(TrajectoryError, match="3 times, 2 configurations, 3 actions"):
        guess_reference(acrobot, np.array([0.0, 0.1, 0.2]), [up, up], np.zeros((3, 1)))


def test_a_window_of_the_feedback_starts_at_zero_on_its_knots(acrobot):
    up, bent = acrobot.pose("upright"), acrobot.pose("bent")
    fb = lqr_feedback(acrobot, straight_guess(acrobot, up, bent, 1.0, 5e-3))
    part = fb.window(0.2, 0.6)
    assert part.times[0] == 0.0 and part.times[-1] == pytest.approx(0.4)
    np.testing.assert_array_equal(part.states[0], fb.states[40])
    np.testing.assert_array_equal(part.A[-1], fb.A[120])


def test_unknown_shooting_and_crossings_of_a_robot_without_loops_are_refused(acrobot):
    up, bent = acrobot.pose("upright"), acrobot.pose("bent")
    with pytest.raises(TrajectoryError, match="unknown shooting 'sideways'; valid choices"):
        P.point_to_point_task(acrobot, up, bent, duration=1.0, shooting="sideways")
    with pytest.raises(PlanningError, match="has no loop closure with passive joints") as info:
        P.point_to_point_task(acrobot, up, bent, duration=1.0, crossings=1)
    assert info.value.reason == "no crossing possible"


def test_a_pose_no_action_holds_is_refused_before_planning(acrobot):
    """The elbow cannot hold the shoulder off its balance point: no plan to rest there."""
    with pytest.raises(EquilibriumError, match="no action holds it at rest"):
        P.point_to_point_task(acrobot, acrobot.pose("upright"), np.array([0.3, 0.0]), duration=1.0)


def test_guess_velocities_are_tangent_and_zero_at_the_ends(five_bar):
    q0 = five_bar.pose("home")
    q1 = five_bar.project_configuration(five_bar.integrate(q0, 0.2 * np.ones(4)))
    guess = straight_guess(five_bar, q0, q1, 0.5, 5e-3)
    assert isinstance(guess, Trajectory)
    assert max(np.linalg.norm(five_bar.state_constraint(x)) for x in guess.states[[0, -1]]) < 1e-9
    np.testing.assert_array_equal(guess.states[[0, -1], 4:], 0.0)
    jv = [five_bar.velocity_jacobian(x[:4]) @ x[4:] for x in guess.states]
    assert np.abs(jv).max() < 1e-9
