"""Singular equilibria: the holding-action family, its stabilizability and the preload choice."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import NotStabilizableError, RobotDescriptionError, load_robot
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import choose_holding_action, headroom_preload, holding_equilibrium
from parallel_lqr.stabilizability import stabilizability
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

from .conftest import make_five_bar


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    """A five-bar of other dimensions and load, with no preload in its YAML."""
    return load_robot(
        make_five_bar(tmp_path_factory.mktemp("fb"), d=0.5, big=1.0, small=0.7, load=0.5)
    )


def test_every_member_of_the_family_is_an_equilibrium(five_bar, variant):
    for robot in (five_bar, variant):
        q = robot.pose("upright")
        assert robot.singularity_measure(q) < 1e-6
        eq = dynamics_of(robot).equilibrium(q)
        assert eq.family_dim == 1
        for s in np.linspace(-120, 120, 7):
            assert dynamics_of(robot).equilibrium(q, preload=s).residual < 1e-9


def test_minimum_norm_action_fails_the_pbh_test_and_a_preload_cures_it(variant):
    q = variant.pose("upright")
    eq0 = dynamics_of(variant).equilibrium(q)
    report = stabilizability(*tangent_linearization(variant, eq0.x, eq0.u)[:2])
    assert not report.stabilizable and np.all(report.uncontrollable.real > 0)
    with pytest.raises(NotStabilizableError, match="preload"):
        FixedPointLQR(variant, eq0)
    eq = dynamics_of(variant).equilibrium(q, preload=10.0)
    assert stabilizability(*tangent_linearization(variant, eq.x, eq.u)[:2]).stabilizable


def test_trajectory_lqr_refuses_a_held_unstabilizable_equilibrium(five_bar):
    eq0 = holding_equilibrium(five_bar, "upright", preload=0.0)
    with pytest.raises(NotStabilizableError, match="preload"):
        TrajectoryLQR(five_bar, Trajectory.constant(eq0.x, eq0.u, 0.2, 1e-2))


@pytest.mark.slow  # over ~20 s on a loaded 2-core machine
def test_default_choice_uses_half_the_effort_and_gives_a_stable_loop(variant):
    q = variant.pose("upright")
    choice = choose_holding_action(variant, q)
    eq = choice.equilibrium
    limit = variant.effort_limits()
    assert np.abs(eq.u).max() == pytest.approx(0.5 * limit.max(), rel=1e-6)
    assert abs(eq.preload[0]) == pytest.approx(headroom_preload(variant, eq), rel=1e-9)
    assert set(choice.candidates) == {eq.preload[0], -eq.preload[0]}
    assert choice.margin == max(choice.candidates.values()) > 0
    assert np.all(FixedPointLQR(variant, eq).result.poles.real < 0)
    # holding_equilibrium uses the same choice when the YAML gives no preload
    np.testing.assert_allclose(holding_equilibrium(variant, "upright").u, eq.u)


def test_non_singular_pose_has_a_single_action(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    assert eq.unique and eq.preload.size == 0
    np.testing.assert_allclose(holding_equilibrium(five_bar, "home", preload=5.0).u, eq.u)


def test_the_default_choice_is_remembered_by_the_policy_not_by_the_robot(variant):
    first = holding_equilibrium(variant, "upright")
    assert holding_equilibrium(variant, "upright") is first  # chosen once per robot and pose
    assert not hasattr(variant, "equilibrium")
    assert not any("holding" in key or "preload" in key for key in vars(variant))


def test_the_preload_needs_effort_limits_and_says_which_joints_lack_them(tmp_path):
    path = make_five_bar(tmp_path, d=0.5, big=1.0, small=0.7, load=0.5)
    urdf = path.with_name("fb.urdf")
    urdf.write_text(urdf.read_text().replace('effort="150.0"', 'effort="0"'))
    robot = load_robot(path)
    eq = dynamics_of(robot).equilibrium(robot.pose("upright"))
    with pytest.raises(RobotDescriptionError, match=r"actuated joint\(s\) q1 \(0\), q5 \(0\)"):
        headroom_preload(robot, eq)


def test_at_a_folded_singular_pose_the_preload_sets_the_frequency_and_the_weights_the_damping(
    five_bar,
):
    """docs/cli-new-robot.md, 'Held, but not recovered': E at (0, 0.193) m on the five-bar."""
    from parallel_lqr.singularities import find_singular_poses

    (pose,) = [
        p
        for p in find_singular_poses(five_bar).poses
        if p.holds and np.allclose(p.end_effector[:2], [0.0, 0.193], atol=2e-3)
    ]
    q = pose.configuration

    def slowest(preload: float, **weights: float) -> complex:
        eq = dynamics_of(five_bar).equilibrium(q, preload=preload)
        poles = FixedPointLQR(five_bar, eq, **weights).result.poles
        return poles[np.argmax(poles.real)]

    modes = [slowest(s) for s in (25.0, 50.0, 100.0, 150.0)]
    assert all(-1.65 < m.real < -1.5 for m in modes)  # the damping hardly moves
    assert 10.0 < abs(modes[0].imag) < abs(modes[-1].imag) < 27.0  # the frequency does
    chosen = holding_equilibrium(five_bar, q)  # the default: half the effort limit
    assert abs(abs(chosen.preload[0]) - 100.45) < 0.1
    assert slowest(float(chosen.preload[0])).real > -1.6  # too slow for 1e-3 rad in 1.3 s
    assert slowest(float(chosen.preload[0]), k_v=30.0, k_u=0.5).real < -5.0
