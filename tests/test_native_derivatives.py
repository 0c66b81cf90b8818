"""The native fused derivative (parallel_lqr/native/derivatives.cpp): the Python fused
derivative's numbers to 1e-12 relative on every robot it serves, finite differences
along the state manifold through it, and the Python path wherever the core declines.

The core is built once per machine (tests/test_native.py's first test, or the first
one here, compiles it into the user cache).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import DynamicsError, load_robot, shipped_robots
from parallel_lqr.dynamics import ConstrainedDynamics
from parallel_lqr.native import NativeCore
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

from .conftest import DATA, ROOT
from .helpers import fd4, random_state, relative_error

TOLERANCE = 1e-12
"""Native against Python fused derivative, relative to max(1, the largest entry): they
are the same operations, rounded in other orders (measured at most 6.5e-15)."""

FUSED = [
    *(name for name in shipped_robots() if name != "cassie_leg"),
    ROOT / "robots" / "five_bar" / "five_bar_ball.yaml",  # ball joints, nq != nv
    DATA / "rssr_skew.yaml",
    DATA / "rssr" / "rsur.yaml",
    DATA / "rssr" / "rssr_coupled.yaml",  # ball joints
]
"""Robots whose derivative takes the fused path (cassie_leg is not among them: its
proximal iterations do not converge at its pose, so it keeps the KKT assembly)."""


def dynamics(robot, native=True) -> ConstrainedDynamics:
    """Dynamics of their own (not the robot's cached ones), with or without the core."""
    return ConstrainedDynamics(robot, native=native)


def loads(robot, rng):
    """No load, a force at the end effector, and a wrench there with a force on another
    body: the external-wrench terms of the derivative, on one joint and on two."""
    frame = robot.end_effector if robot.end_effector is not None else robot.model.nframes - 1
    other = robot.closures[0].frame_b if robot.closures else 0
    return [
        None,
        {frame: 3.0 * rng.standard_normal(3)},
        {frame: 3.0 * rng.standard_normal(6), other: rng.standard_normal(3)},
    ]


def assert_same(native, python, tolerance=TOLERANCE):
    for name in ("xdot", "g_x", "g_u"):
        a, b = getattr(native, name), getattr(python, name)
        assert a.shape == b.shape
        assert relative_error(a, b) <= tolerance, name


@pytest.mark.parametrize("name", FUSED, ids=lambda p: getattr(p, "stem", p))
def test_native_derivative_equals_the_python_fused_derivative(name):
    robot = load_robot(name)
    dyn = dynamics(robot)
    assert dyn._fused and dyn._native_derivatives is not None
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = random_state(robot, rng, 0.05)
        u = 3.0 * rng.standard_normal(robot.nu)
        for external in loads(robot, rng):
            native = dyn._native_derivatives(x, u, external)
            assert native is not None  # the core answered, not the Python fallback
            python = dyn._derivatives_fused(x[: robot.nq], x[robot.nq :], u, external)
            assert_same(native, python)
            assert_same(dyn.derivatives(x, u, external), python)


def test_native_derivative_of_frame_closures_equals_python_and_finite_differences(
    spatial_robot,
):
    """6D welds (anchored, and between two moving arms) and a 3D pin, with a wrench."""
    dyn = dynamics(spatial_robot)
    assert dyn._native_derivatives is not None
    rng = np.random.default_rng(4)
    for _ in range(3):
        x = random_state(spatial_robot, rng, 0.05)
        u = rng.standard_normal(spatial_robot.nu)
        for external in (None, {"tip": rng.standard_normal(6)}):
            native = dyn._native_derivatives(x, u, external)
            assert native is not None
            assert_same(native, dyn._derivatives_fused(x[: dyn._nq], x[dyn._nq :], u, external))
    basis = tangent_basis(spatial_robot.state_constraint_jacobian(x))
    fd = fd4(lambda y: dyn.g(y, u, external), x, basis)
    assert relative_error(native.g_x @ basis, fd) < 1e-6


def test_native_derivative_equals_the_python_one_on_twenty_loops():
    """80 velocities, 20 closures, ball joints: the KKT system of 130 rows."""
    robot = load_robot(DATA / "many_loops" / "many_loops.yaml")
    dyn = dynamics(robot)
    x = random_state(robot, np.random.default_rng(5), 0.02)
    u = np.random.default_rng(6).standard_normal(robot.nu)
    native = dyn._native_derivatives(x, u, None)
    assert native is not None
    assert_same(native, dyn._derivatives_fused(x[: robot.nq], x[robot.nq :], u, None))


@pytest.mark.parametrize(
    "name", ["five_bar", ROOT / "robots" / "five_bar" / "five_bar_ball.yaml"], ids=["flat", "ball"]
)
def test_native_g_x_matches_finite_differences_along_the_tangent_space(name):
    robot = load_robot(name)
    dyn = dynamics(robot)
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = random_state(robot, rng, 0.3)
        u = 3.0 * rng.standard_normal(robot.nu)
        external = {robot.end_effector: 3.0 * rng.standard_normal(6)}
        lin = dyn._native_derivatives(x, u, external)
        assert lin is not None
        basis = tangent_basis(robot.state_constraint_jacobian(x))
        fd = np.column_stack(
            [
                (
                    -dyn.g(robot.state_integrate(x, 2e-3 * d), u, external)
                    + 8 * dyn.g(robot.state_integrate(x, 1e-3 * d), u, external)
                    - 8 * dyn.g(robot.state_integrate(x, -1e-3 * d), u, external)
                    + dyn.g(robot.state_integrate(x, -2e-3 * d), u, external)
                )
                / 12e-3
                for d in basis.T
            ]
        )
        assert relative_error(lin.g_x @ basis, fd) < 1e-6
        fd_u = fd4(lambda w: dyn.g(x, w, external), u, np.eye(robot.nu))  # noqa: B023
        assert relative_error(lin.g_u, fd_u) < 1e-6


def test_proximal_iterations_that_do_not_converge_take_the_python_path(five_bar):
    dyn = dynamics(five_bar)
    # a core whose constraintDynamics stops after one iteration: never converged
    dyn.native = NativeCore(five_bar, pin.ProximalSettings(1e-12, 1e-10, 1))
    declining = dyn._bound_native_derivatives()
    x = random_state(five_bar, np.random.default_rng(9), 0.1)
    u = np.array([1.0, -2.0])
    assert declining(x, u, None) is None
    dyn._native_derivatives = declining
    python = dyn._derivatives_fused(x[:4], x[4:], u, None)
    lin = dyn.derivatives(x, u)
    for name in ("xdot", "g_x", "g_u"):  # the Python path's own numbers, bit for bit
        np.testing.assert_array_equal(getattr(lin, name), getattr(python, name))


def test_arrays_the_core_cannot_read_as_they_are_give_the_same_derivative(five_bar):
    dyn = dynamics(five_bar)
    x = random_state(five_bar, np.random.default_rng(10), 0.1)
    u = np.array([0.5, 1.5])
    reference = dyn.derivatives(x, u)
    strided = np.empty(2 * x.size)[::2]
    strided[:] = x
    assert_same(dyn.derivatives(strided, u), reference)
    assert_same(dyn.derivatives(x.tolist(), u.tolist()), reference)
    assert_same(dyn.derivatives(x, np.array([1, 2])), dyn.derivatives(x, np.array([1.0, 2.0])))


def test_a_bad_wrench_is_refused_on_the_native_path(five_bar):
    dyn = dynamics(five_bar)
    x = random_state(five_bar, np.random.default_rng(11), 0.1)
    with pytest.raises(DynamicsError, match="expected 3 \\(force\\) or 6 \\(wrench\\) numbers"):
        dyn.derivatives(x, np.zeros(2), {"end_effector": [1.0, 2.0]})


def test_robots_off_the_fused_path_and_baumgarte_terms_keep_the_python_derivative(five_bar):
    assert dynamics(five_bar, native=False)._native_derivatives is None
    assert ConstrainedDynamics(five_bar, baumgarte=(5.0, 10.0))._native_derivatives is None
    # an ill-conditioned closure, and proximal iterations that do not converge at the pose
    for robot in (load_robot(DATA / "coaxial_five_bar.yaml"), load_robot("cassie_leg")):
        dyn = dynamics(robot)
        assert not dyn._fused and dyn._native_derivatives is None


def test_trajectory_lqr_gains_are_the_same_with_the_native_derivative(five_bar):
    """The synthesis takes a derivative at every knot: its gains through the core equal
    those through the Python path (same reference, same basis)."""
    eq = holding_equilibrium(five_bar, "home")
    times = np.arange(0.0, 0.5 + 1e-9, 1e-3)
    states = np.array([eq.x] * times.size)
    actions = eq.u + np.outer(np.sin(2 * np.pi * times), [2.0, -1.0])
    reference = Trajectory(times, states, actions)
    gains = {}
    for native in (True, False):
        robot = load_robot("five_bar")
        robot._constrained_dynamics = dynamics(robot, native)  # what dynamics_of returns
        gains[native] = TrajectoryLQR(robot, reference).result.G
    assert relative_error(gains[True], gains[False]) < 1e-10


def knots(robot, rng, n=7):
    states = np.array([random_state(robot, rng, 0.1) for _ in range(n)])
    return states, 3.0 * rng.standard_normal((n, robot.nu))


@pytest.mark.parametrize(
    "name", ["five_bar", ROOT / "robots" / "five_bar" / "five_bar_ball.yaml"], ids=["flat", "ball"]
)
def test_derivatives_along_a_trajectory_are_the_knot_by_knot_derivatives(name):
    robot = load_robot(name)
    states, actions = knots(robot, np.random.default_rng(12))
    for native in (True, False):
        dyn = dynamics(robot, native)
        along = dyn.derivatives_along(states, actions)
        for k in range(states.shape[0]):
            one = dyn.derivatives(states[k], actions[k])
            for field in ("xdot", "g_x", "g_u"):  # the same call per knot: bit for bit
                np.testing.assert_array_equal(getattr(along, field)[k], getattr(one, field))


def test_knots_the_core_declines_are_done_on_the_python_path(five_bar):
    dyn = dynamics(five_bar)
    dyn.native = NativeCore(five_bar, pin.ProximalSettings(1e-12, 1e-10, 1))  # never converges
    dyn._native_derivatives = dyn._bound_native_derivatives()
    states, actions = knots(five_bar, np.random.default_rng(13))
    along = dyn.derivatives_along(states, actions)
    for k in range(states.shape[0]):
        python = dyn._derivatives_fused(states[k, :4], states[k, 4:], actions[k], None)
        np.testing.assert_array_equal(along.g_x[k], python.g_x)
        np.testing.assert_array_equal(along.g_u[k], python.g_u)


def test_derivatives_along_refuse_arrays_of_the_wrong_shape(five_bar):
    dyn = dynamics(five_bar)
    states, actions = knots(five_bar, np.random.default_rng(14), 3)
    with pytest.raises(
        DynamicsError, match=r"expected states of shape \(N, 8\), got shape \(3, 7\)"
    ):
        dyn.derivatives_along(states[:, :7], actions)
    with pytest.raises(DynamicsError, match=r"expected actions of shape \(3, 2\) for 3 states"):
        dyn.derivatives_along(states, actions[:2])
