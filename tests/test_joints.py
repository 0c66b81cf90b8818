"""Ball and universal joints (nq != nv): both YAML dialects, Lie-group state, derivatives, LQR."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import RobotDescriptionError, load_robot
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.joints import JOINT_TYPES
from parallel_lqr.linalg import null_space
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

DATA = Path(__file__).resolve().parent / "data" / "rssr"


@pytest.fixture(scope="module")
def ball():
    return load_robot(DATA / "rssr_ball.yaml")


@pytest.fixture(scope="module")
def coupled():
    """Two balls, but the spin of the rod is coupled to the crank: an LQR exists."""
    return load_robot(DATA / "rssr_coupled.yaml")


@pytest.fixture(scope="module")
def universal():
    return load_robot(DATA / "rsur.yaml")


def manifold_state(robot, rng, spread=0.3):
    q = robot.project_configuration(
        robot.integrate(robot.pose(), spread * rng.standard_normal(robot.nv))
    )
    v = null_space(robot.velocity_jacobian(q)) @ rng.standard_normal(
        robot.nv - robot.constraint_rank
    )
    return np.concatenate([q, v])


def fd4_along(robot, f, x, directions, h=1e-3):
    """Fourth-order central differences of f(x (+) s d) in s, for each column d."""

    def at(s, d):
        return f(robot.state_integrate(x, s * d))

    return np.column_stack(
        [
            (-at(2 * h, d) + 8 * at(h, d) - 8 * at(-h, d) + at(-2 * h, d)) / (12 * h)
            for d in directions.T
        ]
    )


def relative_error(a, b):
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


# ------------------------------------------------------------------ loading
def test_a_ball_joint_becomes_pinocchio_spherical_with_four_coordinates_and_three_rates(ball):
    assert (ball.nq, ball.nv, ball.nu) == (6, 5, 1)
    joint = ball.model.joints[ball.model.getJointId("ball_a")]
    assert joint.shortname() == "JointModelSpherical"
    assert ball.velocity_names == ("crank", "ball_a:x", "ball_a:y", "ball_a:z", "rocker")
    assert ball.configuration_names[1:5] == ("ball_a:qx", "ball_a:qy", "ball_a:qz", "ball_a:qw")
    # the rod hangs on the ball's axes (0 mobility + 1 + idle spin): d_X = 2 (5 - 3)
    assert ball.state_dim == 4


def test_a_universal_joint_becomes_two_revolutes_named_after_their_axes(universal):
    assert universal.joint_names == ("crank", "ball_a_Z", "ball_a_X", "rocker")
    model = universal.model
    first, second = (model.joints[model.getJointId(n)] for n in ("ball_a_Z", "ball_a_X"))
    assert (first.shortname(), second.shortname()) == ("JointModelRZ", "JointModelRX")
    # the rod (and the frames of the URDF joint) hang on the second revolute, at the same point
    assert model.frames[model.getFrameId("rod")].parentJoint == model.getJointId("ball_a_X")
    assert model.jointPlacements[model.getJointId("ball_a_X")].isIdentity()
    assert model.inertias[model.getJointId("ball_a_Z")].mass == 0.0
    assert model.inertias[model.getJointId("ball_a_X")].mass == pytest.approx(0.3)
    assert universal.state_dim == 2


@pytest.mark.parametrize(
    ("native", "gepetto"), [("rssr_ball", "rssr_ball_gepetto"), ("rsur", "rsur_gepetto")]
)
def test_gepetto_joint_keys_give_the_same_model_as_the_native_joint_types(native, gepetto):
    a, b = load_robot(DATA / f"{native}.yaml"), load_robot(DATA / f"{gepetto}.yaml")
    assert (a.nq, a.nv, a.joint_names, a.constraint_rank) == (
        b.nq,
        b.nv,
        b.joint_names,
        b.constraint_rank,
    )
    assert b.description.dialect == "gepetto"
    assert [f.name for f in a.model.frames][:-2] == [f.name for f in b.model.frames][:-2]
    q = a.pose("home")
    np.testing.assert_allclose(a.residual(q), b.residual(q), atol=1e-15)
    np.testing.assert_allclose(a.constraint_jacobian(q), b.constraint_jacobian(q), atol=1e-15)
    x = a.state(q)
    u = np.array([0.7])
    np.testing.assert_allclose(dynamics_of(a).g(x, u), dynamics_of(b).g(x, u), atol=1e-12)


def test_a_fixed_joint_type_locks_the_joint_at_its_urdf_zero(tmp_path):
    text = (DATA / "rssr_ball.yaml").read_text()
    text = text.replace("ball_a: spherical", "ball_a: spherical\n  rocker: fixed")
    text = text.replace("home: {crank: 0.3, ball_a: [0.0, 0.0, -0.3]}", "home: {crank: 0.0}")
    path = tmp_path / "locked.yaml"
    path.write_text(text.replace("urdf: rssr.urdf", f"urdf: {DATA / 'rssr.urdf'}"))
    robot = load_robot(path)
    assert robot.joint_names == ("crank", "ball_a")
    assert (robot.nq, robot.nv) == (5, 4)
    frame = robot.model.frames[robot.model.getFrameId("rocker")]
    assert frame.type == pin.FrameType.FIXED_JOINT
    np.testing.assert_allclose(robot.frame_position("rocker_end", robot.pose()), [0.5, 0.4, 0.0])


@pytest.mark.parametrize(
    ("edit", "key", "match"),
    [
        (("ball_a: spherical", "ball_a: ball"), "joint_types.ball_a", "unknown joint type 'ball'"),
        (("ball_a: spherical", "nope: spherical"), "joint_types.nope", "unknown joint 'nope'"),
        (
            ("joint_types:\n  ball_a: spherical", "joint_types: [ball_a]"),
            "joint_types",
            "expected a mapping",
        ),
        (("actuated: [crank]", "actuated: [ball_a]"), r"actuated\[0\]", "is a ball joint"),
        (("ball_a: [0.0, 0.0, -0.2]", "ball_a: 0.3"), "ball_a", "rotation vector"),
    ],
)
def test_bad_native_joint_types_are_reported_with_file_and_key(tmp_path, edit, key, match):
    text = (DATA / "rssr_ball.yaml").read_text().replace(*edit)
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace("urdf: rssr.urdf", f"urdf: {DATA / 'rssr.urdf'}"))
    with pytest.raises(RobotDescriptionError, match=match) as info:
        load_robot(path).pose("home")
    assert "bad.yaml" in str(info.value)
    assert key.replace("\\", "") in str(info.value)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            ('joint_type: ["SPHERICAL"]', 'joint_type: ["BALL"]'),
            r"joint_type\[0\].*unknown joint type 'BALL'",
        ),
        (
            ('joint_type: ["SPHERICAL"]', 'joint_type: ["spherical"]'),
            "valid types are: SPHERICAL, FIXED, UJOINT_XY",
        ),
        (('joint_type: ["SPHERICAL"]', 'joint_type: ["SPHERICAL", "FIXED"]'), "expected 1 entries"),
        (('joint_type: ["SPHERICAL"]', ""), "joint_type': missing key"),
        (
            ('joint_name: ["ball_a"]', 'joint_name: ["ball_b"]'),
            r"joint_name\[0\].*unknown joint 'ball_b'",
        ),
    ],
)
def test_bad_gepetto_joint_keys_are_reported_with_file_and_key(tmp_path, edit, match):
    text = (DATA / "rssr_ball_gepetto.yaml").read_text().replace(*edit)
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace("urdf: rssr.urdf", f"urdf: {DATA / 'rssr.urdf'}"))
    with pytest.raises(RobotDescriptionError, match=match):
        load_robot(path)


def test_every_universal_axis_pair_is_a_valid_type():
    assert {"spherical", "fixed", "universal_xy", "universal_zy", "universal_yz"} <= set(
        JOINT_TYPES
    )
    assert "universal_xx" not in JOINT_TYPES


# ------------------------------------------------------------ Lie-group state
def test_state_difference_and_integrate_are_inverse_and_keep_unit_quaternions(ball):
    rng = np.random.default_rng(0)
    x0, x1 = manifold_state(ball, rng), manifold_state(ball, rng)
    dx = ball.state_difference(x0, x1)
    assert dx.shape == (2 * ball.nv,)
    np.testing.assert_allclose(ball.state_integrate(x0, dx), x1, atol=1e-12)
    np.testing.assert_allclose(ball.state_difference(x0, x0), 0, atol=1e-15)
    mid = ball.state_interpolate(x0, x1, 0.5)
    assert np.linalg.norm(mid[1:5]) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(ball.state_difference(x0, mid), 0.5 * dx, atol=1e-12)
    np.testing.assert_allclose(ball.state_interpolate(x0, x1, 1.0), x1, atol=1e-12)


def test_trajectory_interpolation_follows_the_manifold(ball):
    rng = np.random.default_rng(1)
    x0, x1 = manifold_state(ball, rng), manifold_state(ball, rng)
    traj = Trajectory([0.0, 1.0], [x0, x1], [[0.0], [0.0]], interpolate=ball.state_interpolate)
    x_mid = traj.at(0.25)[0]
    np.testing.assert_allclose(x_mid, ball.state_interpolate(x0, x1, 0.25), atol=1e-15)
    assert np.linalg.norm(traj.resample(0.1).states[:, 1:5], axis=1) == pytest.approx(
        1.0, abs=1e-14
    )


# -------------------------------------------------------------- derivatives
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("name", ["rssr_ball", "rsur"])
def test_state_constraint_jacobian_matches_finite_differences_along_the_retraction(name, seed):
    robot = load_robot(DATA / f"{name}.yaml")
    rng = np.random.default_rng(seed)
    x = manifold_state(robot, rng) + 0.0
    x = robot.state_integrate(x, 0.05 * rng.standard_normal(robot.ndx))  # off the manifold too
    fd = fd4_along(robot, robot.state_constraint, x, np.eye(robot.ndx))
    assert relative_error(robot.state_constraint_jacobian(x), fd) < 1e-8


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("name", ["rssr_ball", "rsur"])
def test_g_x_along_the_tangent_space_matches_finite_differences_with_the_retraction(name, seed):
    robot = load_robot(DATA / f"{name}.yaml")
    rng = np.random.default_rng(10 + seed)
    x = manifold_state(robot, rng)
    u = rng.standard_normal(robot.nu)
    ext = {"rod": rng.standard_normal(6)}
    lin = dynamics_of(robot).derivatives(x, u, ext)
    basis = tangent_basis(robot.state_constraint_jacobian(x))
    fd = fd4_along(robot, lambda y: dynamics_of(robot).g(y, u, ext), x, basis)
    assert lin.g_x.shape == (robot.ndx, robot.ndx)
    assert relative_error(lin.g_x @ basis, fd) < 1e-6
    fd_u = np.column_stack(
        [
            (
                dynamics_of(robot).g(x, u + 1e-6 * e, ext)
                - dynamics_of(robot).g(x, u - 1e-6 * e, ext)
            )
            / 2e-6
            for e in np.eye(robot.nu)
        ]
    )
    assert relative_error(lin.g_u, fd_u) < 1e-6


def test_finite_difference_baseline_perturbs_along_the_tangent_coordinates(ball):
    x = manifold_state(ball, np.random.default_rng(3))
    u = np.array([0.4])
    basis = tangent_basis(ball.state_constraint_jacobian(x))
    exact = dynamics_of(ball).derivatives(x, u)
    fd = dynamics_of(ball).finite_difference_derivatives(x, u)
    assert fd.g_x.shape == (ball.ndx, ball.ndx)
    assert relative_error(fd.g_x @ basis, exact.g_x @ basis) < 1e-5


def test_transport_term_gives_the_error_dynamics_of_a_moving_reference(ball):
    """e = x (-) x_ref: with both moving at their own rates, de/dt = ([[0, I], [0, 0]] + C) e."""
    rng = np.random.default_rng(4)
    x_ref = manifold_state(ball, rng)
    e0 = 1e-6 * rng.standard_normal(ball.ndx)
    x = ball.state_integrate(x_ref, e0)
    dt = 1e-5

    def drift(y, h):
        return ball.state_integrate(y, h * np.concatenate([y[ball.nq :], np.zeros(ball.nv)]))

    ahead = ball.state_difference(drift(x_ref, dt), drift(x, dt))
    behind = ball.state_difference(drift(x_ref, -dt), drift(x, -dt))
    rate = (ahead - behind) / (2 * dt)
    kinematic = np.zeros((ball.ndx, ball.ndx))
    kinematic[: ball.nv, ball.nv :] = np.eye(ball.nv)
    c = ball.state_transport(x_ref)
    scale = np.abs(c @ e0).max()
    assert scale > 0.1 * np.abs(e0).max()  # the ball turns: the term matters
    assert np.abs(rate - kinematic @ e0).max() > 0.5 * scale
    assert np.abs(rate - (kinematic + c) @ e0).max() < 1e-4 * scale
    np.testing.assert_allclose(ball.state_transport(ball.state(ball.pose())), 0)


# ------------------------------------------------- controllers and simulation
def test_the_idle_spin_of_a_rod_between_two_balls_is_refused_by_the_pbh_test(ball):
    from parallel_lqr import NotStabilizableError

    with pytest.raises(NotStabilizableError, match="cannot reach them"):
        FixedPointLQR(ball, holding_equilibrium(ball, "home"), exclude_idle=False)


def test_the_lqr_on_the_modes_other_than_the_idle_spin_is_stable(ball):
    result = FixedPointLQR(ball, holding_equilibrium(ball, "home")).result
    assert result.U.shape[1] == ball.state_dim - 2
    assert np.all(result.poles.real < 0)
    assert np.abs(result.idle_poles).max() < 1e-6


def test_fixed_point_lqr_on_a_ball_joint_robot_is_stable_and_acts_on_x_minus_x0(coupled):
    lqr = FixedPointLQR(coupled, holding_equilibrium(coupled, "rest"))
    assert lqr.result.G.shape == (1, coupled.ndx)
    assert np.all(lqr.result.poles.real < 0)
    x0 = lqr.result.x0
    dx = 1e-6 * tangent_basis(coupled.state_constraint_jacobian(x0))[:, 0]
    x = coupled.state_integrate(x0, dx)
    np.testing.assert_allclose(lqr(x) - lqr.result.u0, -lqr.result.G @ dx, atol=1e-12)


def test_lqr_brings_the_ball_robot_back_after_a_push_in_simulation(coupled):
    from parallel_lqr.simulation import Disturbance

    lqr = FixedPointLQR(coupled, holding_equilibrium(coupled, "rest"))
    push = Disturbance(start=0.1, duration=0.05, force=(0.5, 0.0, 0.0), frame="rod_end")
    res = simulate(
        coupled, lqr, lqr.result.x0, 4.0, SimulationOptions(rate=1000, disturbances=[push])
    )
    assert res.diverged_at is None
    quat = res.states[:, 1:5]
    assert np.abs(np.linalg.norm(quat, axis=1) - 1).max() < 1e-12
    assert res.residuals.max() < 1e-8
    errors = np.array(
        [np.abs(coupled.state_difference(lqr.result.x0, x)).max() for x in res.states]
    )
    peak = errors.max()
    assert peak > 1e-3  # the push moved it
    assert errors[-1] < 0.2 * peak  # slowest closed-loop pole -0.18 rad/s: decaying, not settled


def test_unactuated_ball_robot_conserves_energy_in_simulation(ball):
    """u = 0: RK4 on the manifold, with projection, keeps the energy to 1e-6 relative over 1 s."""
    rng = np.random.default_rng(5)
    x0 = manifold_state(ball, rng)
    res = simulate(
        ball,
        lambda x, t: np.zeros(1),
        x0,
        1.0,
        SimulationOptions(rate=2000),
        plant=PinocchioPlant(ball, substeps=2),
    )
    energy = np.array([dynamics_of(ball).energy(x) for x in res.states])
    assert np.abs(energy - energy[0]).max() < 1e-6 * max(1.0, abs(energy[0]))


def test_trajectory_lqr_on_a_held_ball_pose_tends_to_the_fixed_point_gain(coupled):
    eq = holding_equilibrium(coupled, "rest")
    ref = Trajectory.constant(eq.x, eq.u, 30.0, 0.05)
    traj = TrajectoryLQR(coupled, ref)
    fixed = FixedPointLQR(coupled, eq)
    np.testing.assert_allclose(traj.result.G[0], fixed.result.G, rtol=1e-3, atol=1e-6)
    x = coupled.state_integrate(eq.x, 1e-6 * fixed.result.U[:, 0])
    np.testing.assert_allclose(traj(x, 0.0), fixed(x), rtol=1e-3, atol=1e-9)


# ------------------------------------------------------- the planar reference
@pytest.mark.parametrize("pose", ["home", "upright"])
def test_five_bar_with_a_ball_forearm_has_the_planar_modes_plus_an_idle_spin(pose):
    """Same holding action, same E, and open-loop poles = the planar five-bar's + {0, 0}."""
    from parallel_lqr.fixed_point import tangent_linearization
    from parallel_lqr.preload import holding_equilibrium

    root = Path(__file__).resolve().parents[1] / "robots" / "five_bar"
    planar, ball = load_robot(root / "five_bar.yaml"), load_robot(root / "five_bar_ball.yaml")
    assert (ball.nq, ball.nv, ball.constraint_rank, ball.state_dim) == (7, 6, 3, 6)
    eq_p, eq_b = holding_equilibrium(planar, pose), holding_equilibrium(ball, pose)
    np.testing.assert_allclose(eq_b.u, eq_p.u, atol=1e-9)
    e_p = planar.frame_position("end_effector", eq_p.x[: planar.nq])
    np.testing.assert_allclose(
        ball.frame_position("end_effector", eq_b.x[: ball.nq]), e_p, atol=1e-12
    )
    a_p = tangent_linearization(planar, eq_p.x, eq_p.u)[0]
    a_b = tangent_linearization(ball, eq_b.x, eq_b.u)[0]
    expected = np.concatenate([np.linalg.eigvals(a_p), [0.0, 0.0]])
    got = np.linalg.eigvals(a_b)

    def ordered(values):  # by real part rounded, then imaginary part: robust to 1e-13 noise
        return values[np.lexsort((values.imag, np.round(values.real, 6)))]

    np.testing.assert_allclose(ordered(got), ordered(expected), atol=1e-6)


def test_ball_robot_records_and_errors_use_tangent_coordinates(coupled, tmp_path):
    """CSV columns match nq + nv; hold errors are |q (-) q0|, not quaternion differences."""
    from parallel_lqr.runs import joint_errors

    eq = holding_equilibrium(coupled, "rest")
    lqr = FixedPointLQR(coupled, eq)
    spin = np.concatenate([[0.0], 0.01 * np.array([0.6, 0.8, 0.0]), [0.0], np.zeros(5)])
    turned = coupled.state_integrate(eq.x, spin)  # the rod turned about its own axis
    assert np.linalg.norm(coupled.residual(turned[: coupled.nq])) < 1e-12
    res = simulate(coupled, lqr, turned, 0.05, SimulationOptions(rate=1000))
    path = res.save(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert sum(h.startswith("q:") for h in header) == coupled.nq
    assert sum(h.startswith("v:") for h in header) == coupled.nv
    err = joint_errors(coupled, res.states, eq.x)
    assert err[0] == pytest.approx(0.008, rel=1e-9)  # its largest component, 0.8 x 0.01 rad


def test_viewer_animates_a_ball_robot_with_unit_quaternions_between_samples(coupled, tmp_path):
    from parallel_lqr.viewer.animation import write_animation
    from parallel_lqr.viewer.resample import resample

    rng = np.random.default_rng(7)
    x0 = manifold_state(coupled, rng)
    res = simulate(coupled, lambda x, t: np.zeros(1), x0, 0.2, SimulationOptions(rate=200))
    times, qs = res.times[::10], res.states[::10, : coupled.nq]  # samples 50 ms apart
    frames = resample(coupled.model, times, qs, 90.0, None)
    assert frames.qs.shape[0] > 3 * times.size  # frames between the samples
    assert np.abs(np.linalg.norm(frames.qs[:, 1:5], axis=1) - 1).max() < 1e-12
    path = write_animation(coupled, res.times, res.states, tmp_path / "ball.html")
    assert path.stat().st_size > 10_000
