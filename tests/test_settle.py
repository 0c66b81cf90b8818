"""Settling nearly idle motions: Newton on the potential energy along them, actuated joints held."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import load_robot
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.idle import IDLE_NEUTRAL, IDLE_TOL, find_idle_motions, idle_velocities
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.settle import idle_stiffness, on_fibre, rest_along_idle

from .conftest import DATA


@pytest.fixture(scope="module")
def rssr_coupled():
    """A Pinocchio ball joint (nq != nv) and a rod whose spin gravity holds at the zero pose."""
    return load_robot(DATA / "rssr" / "rssr_coupled.yaml")


def _joint_q(robot, name: str) -> int:
    return robot.model.joints[robot.model.getJointId(name)].idx_q


def test_a_rod_whose_ball_axes_miss_each_other_is_nearly_idle_and_drags_the_rocker(rssr_skew):
    idle = find_idle_motions(rssr_skew)
    assert idle.dim == 1 and 1e-4 < idle.coupling < IDLE_TOL
    z = idle_velocities(rssr_skew, rssr_skew.pose())[:, 0]
    rocker = rssr_skew.model.joints[rssr_skew.model.getJointId("rocker_joint")].idx_v
    assert 1e-5 < abs(z[rocker]) / np.abs(z).max() < 1e-2  # the spin drags the rocker


def test_settling_hangs_the_rod_with_the_crank_held(rssr_skew):
    robot = rssr_skew
    q = robot.pose()
    dyn = dynamics_of(robot)
    start = dyn.equilibrium(q, check=False)
    assert start.residual > 1e3 * start.tolerance  # gravity turns the rod: nothing holds it
    rest = rest_along_idle(robot, q)
    assert rest.torque < 1e-12 and rest.unstable_rate == 0.0 and rest.iterations > 0
    assert rest.moved > 0.5
    crank = _joint_q(robot, "crank_joint")
    assert rest.q[crank] == pytest.approx(q[crank], abs=1e-12)  # the actuated joint stays
    assert np.abs(robot.residual(rest.q)).max() < 1e-10
    held = dyn.equilibrium(rest.q)
    assert held.residual < 1e-6 * held.tolerance
    # the hessian is positive there: a minimum of the potential, the rod hangs
    assert idle_stiffness(robot, rest.q).hessian[0, 0] > 0


@pytest.mark.parametrize("name", ["rssr_skew", "rssr_coupled"])
def test_idle_hessian_equals_second_differences_of_the_potential_along_the_fibre(name, request):
    robot = request.getfixturevalue(name)
    q = rest_along_idle(robot, robot.pose()).q
    state = idle_stiffness(robot, q)
    data = robot.model.createData()

    def potential(s: float, w: np.ndarray) -> float:
        moved = on_fibre(robot, pin.integrate(robot.model, q, s * w))
        assert moved is not None
        return float(pin.computePotentialEnergy(robot.model, data, moved))

    rng = np.random.default_rng(3)
    for _ in range(3):
        c = rng.standard_normal(state.directions.shape[1])
        w = state.directions @ c
        h = 1e-3
        second = (potential(h, w) - 2 * potential(0.0, w) + potential(-h, w)) / h**2
        assert second == pytest.approx(c @ state.hessian @ c, rel=1e-4)


def test_idle_torque_is_the_gradient_of_the_potential_along_the_fibre(rssr_skew):
    robot = rssr_skew
    q = robot.pose()  # off the rest: the gradient is not zero
    state = idle_stiffness(robot, q)
    data = robot.model.createData()
    w = state.directions[:, 0]
    h = 1e-6
    values = [
        pin.computePotentialEnergy(
            robot.model, data, on_fibre(robot, pin.integrate(robot.model, q, s * w))
        )
        for s in (h, -h)
    ]
    assert (values[0] - values[1]) / (2 * h) == pytest.approx(state.torque[0], rel=1e-6)


def test_settling_steps_off_an_inverted_rod_and_hangs_it(rssr_rod_offset):
    robot = rssr_rod_offset
    q = robot.pose()
    spin = _joint_q(robot, "ball_a_x")
    q[spin] = np.pi  # the centre of mass straight above the axis: gravity has no torque
    q = robot.project_configuration(q)
    top = idle_stiffness(robot, q)
    assert np.abs(top.torque).max() < 1e-12 and top.modes()[3].max() > IDLE_NEUTRAL
    rest = rest_along_idle(robot, q)
    assert rest.unstable_rate == 0.0 and rest.torque < 1e-12
    assert rest.moved == pytest.approx(np.pi, abs=1e-6)  # half a turn, to the bottom


def test_a_spun_ball_joint_settles_back_to_its_rest(rssr_coupled):
    robot = rssr_coupled
    q = robot.pose("rest")
    assert robot.nq != robot.nv
    z = idle_velocities(robot, q)[:, 0]
    spun = robot.project_configuration(pin.integrate(robot.model, q, 0.5 * z))
    rest = rest_along_idle(robot, spun)
    assert np.abs(pin.difference(robot.model, q, rest.q)).max() < 1e-9
    assert rest.unstable_rate == 0.0


def test_robots_without_idle_motions_and_exactly_idle_ones_stay_where_they_are(five_bar, rssr_rod):
    for robot in (five_bar, rssr_rod):
        q = robot.pose()
        rest = rest_along_idle(robot, q)
        assert rest.moved == 0.0 and rest.iterations == 0
        assert np.array_equal(rest.q, q)


def test_the_skewed_rod_is_held_and_recovers_from_its_default_push(rssr_skew):
    eq = holding_equilibrium(rssr_skew)
    result = FixedPointLQR(rssr_skew, eq).result
    assert result.poles.real.max() < 0
    assert result.full_poles.real.max() < IDLE_NEUTRAL
    report = hold_run(rssr_skew, HoldOptions(duration=5.0, effort_limit=False)).to_dict()
    assert report["recovered"], report
    assert report["max_error"] > 1e-4  # the push did move the mechanism
