"""MuJoCo as a second engine: the model equals Pinocchio's, the export loads, the loops close.

Real MuJoCo throughout (the ``mujoco`` wheel), no mocks.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import load_robot
from parallel_lqr.campaigns import read_table
from parallel_lqr.cli import main
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import DynamicsError, MujocoError
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.mujoco import MujocoModel, MujocoOptions, MujocoPlant, robot_mjcf
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import (
    SimulationOptions,
    SimulationResult,
    paper_disturbances,
    simulate,
)
from parallel_lqr.track import TrackOptions, track_run
from parallel_lqr.trajectory import Trajectory

mujoco = pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ["five_bar", "four_bar", "rrr_3", "delta", "cassie_leg", "double_pendulum"]


def _robot(name: str):
    return load_robot(ROOT / "robots" / name / f"{name}.yaml")


@pytest.fixture(scope="module", params=SHIPPED)
def shipped(request):
    return _robot(request.param)


def _pinocchio_mass(robot, q):
    m = pin.crba(robot.model, robot.data, q)
    return np.triu(m) + np.triu(m, 1).T


def _states(robot, n=3, seed=0):
    """Random configurations (assembled or not) and velocities."""
    rng = np.random.default_rng(seed)
    q0 = robot.pose()
    return [
        (
            pin.integrate(robot.model, q0, 0.4 * rng.standard_normal(robot.nv)),
            rng.standard_normal(robot.nv),
        )
        for _ in range(n)
    ]


# ----------------------------------------------------------------------------- the model
def test_mass_matrix_bias_forces_and_closures_equal_pinocchio_on_every_shipped_robot(shipped):
    engine = MujocoModel(shipped)
    for q, v in _states(shipped):
        m_pin = _pinocchio_mass(shipped, q)
        assert np.abs(engine.mass_matrix(q) - m_pin).max() <= 1e-12 * np.abs(m_pin).max()
        h_pin = pin.rnea(shipped.model, shipped.data, q, v, np.zeros(shipped.nv))
        h = engine.bias_forces(np.concatenate([q, v]))
        assert np.abs(h - h_pin).max() <= 1e-12 * max(1.0, np.abs(h_pin).max())
        pin.framesForwardKinematics(shipped.model, shipped.data, q)
        for c, (a, b) in zip(shipped.closures, engine.closure_placements(q), strict=True):
            for mine, theirs in ((a, c.frame_a), (b, c.frame_b)):
                ref = shipped.data.oMf[theirs]
                assert np.abs(mine.translation - ref.translation).max() < 1e-12
                assert np.abs(mine.rotation - ref.rotation).max() < 1e-12
        residual = np.concatenate(
            [
                shipped.data.oMf[c.frame_a].translation - shipped.data.oMf[c.frame_b].translation
                for c in shipped.closures
            ]
            or [np.zeros(0)]
        )
        assert np.abs(engine.closure_residual(q) - residual).max(initial=0.0) < 1e-12


@pytest.mark.parametrize("name", ["rssr_ball", "rssr_ball_gepetto", "rsur", "rssr_coupled"])
def test_ball_and_universal_joints_of_a_description_match_pinocchio(name):
    robot = load_robot(ROOT / "tests" / "data" / "rssr" / f"{name}.yaml")
    engine = MujocoModel(robot)
    assert (engine.model.nq, engine.model.nv) == (robot.nq, robot.nv)
    if name.startswith("rssr"):
        assert robot.nq == robot.nv + 1  # the ball's quaternion
        assert "mjJNT_BALL" in {mujoco.mjtJoint(t).name for t in engine.model.jnt_type}
    else:
        assert engine.mjcf.absorbed == ("ball_a_Z",)  # the universal joint's massless middle
    for q, v in _states(robot):
        m_pin = _pinocchio_mass(robot, q)
        assert np.abs(engine.mass_matrix(q) - m_pin).max() <= 1e-12 * np.abs(m_pin).max()
        h_pin = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))
        h = engine.bias_forces(np.concatenate([q, v]))
        assert np.abs(h - h_pin).max() <= 1e-12 * max(1.0, np.abs(h_pin).max())
        pin.framesForwardKinematics(robot.model, robot.data, q)
        c = robot.closures[0]
        residual = robot.data.oMf[c.frame_a].translation - robot.data.oMf[c.frame_b].translation
        assert np.abs(engine.closure_residual(q) - residual).max() < 1e-12
        x = np.concatenate([q, v])
        assert np.array_equal(engine.state_map.from_mujoco(*engine.state_map.to_mujoco(x)), x)


def test_frame_closures_become_welds_whose_sites_are_pinocchios_frames(spatial_robot):
    engine = MujocoModel(spatial_robot)
    kinds = {mujoco.mjtEq(t).name for t in engine.model.eq_type}
    assert kinds == {"mjEQ_CONNECT" if spatial_robot.closures[0].size == 3 else "mjEQ_WELD"}
    for q, _ in _states(spatial_robot):
        pin.framesForwardKinematics(spatial_robot.model, spatial_robot.data, q)
        (a, b), c = engine.closure_placements(q)[0], spatial_robot.closures[0]
        assert np.abs(a.homogeneous - spatial_robot.data.oMf[c.frame_a].homogeneous).max() < 1e-12
        assert np.abs(b.homogeneous - spatial_robot.data.oMf[c.frame_b].homogeneous).max() < 1e-12
        m_pin = _pinocchio_mass(spatial_robot, q)
        assert np.abs(engine.mass_matrix(q) - m_pin).max() <= 1e-12 * np.abs(m_pin).max()


@pytest.mark.parametrize("name", ["five_bar", "delta", "cassie_leg"])
def test_accelerations_converge_to_the_packages_at_the_rate_one_minus_d_over_d(name):
    robot = _robot(name)
    rng = np.random.default_rng(1)
    x = robot.project_state(np.concatenate([robot.pose(), rng.standard_normal(robot.nv)]))
    u = rng.standard_normal(robot.nu)
    a_pkg = dynamics_of(robot).g(x, u)[robot.nq :]
    scaled = []
    for d in (0.99, 0.999, 0.9999):
        engine = MujocoModel(robot, MujocoOptions(solimp=(d, d, 0.001, 0.5, 2.0)))
        error = np.linalg.norm(engine.acceleration(x, u) - a_pkg) / np.linalg.norm(a_pkg)
        scaled.append(error * d / (1 - d))
    # error = C (1 - d)/d: the scaled errors agree to a few per cent
    assert max(scaled) < 1.05 * min(scaled)
    assert scaled[-1] * 1e-4 < 2e-4  # 0.9999, MuJoCo's stiffest, gives ~1e-4 relative or better


def test_solref_does_not_change_accelerations_at_an_assembled_state(five_bar):
    x = five_bar.project_state(np.concatenate([five_bar.pose("home"), [0.3, -0.2, 0.1, 0.5]]))
    u = np.array([3.0, -2.0])
    a, b = (
        MujocoModel(five_bar, MujocoOptions(solref=s)).acceleration(x, u)
        for s in ((0.02, 1.0), (0.004, 0.5))
    )
    assert np.abs(a - b).max() < 1e-9 * np.abs(a).max()


def test_pushes_through_xfrc_applied_are_the_packages_external_forces(five_bar):
    engine = MujocoModel(five_bar)
    q = five_bar.pose("home")
    x = np.concatenate([q, np.zeros(4)])
    wrench = np.array([-7.0, 2.0, 0.5, 0.1, -0.3, 0.2])
    engine.forward(x, np.zeros(2))
    free = engine.data.qfrc_smooth.copy()
    engine.forward(x, np.zeros(2), {five_bar.end_effector: wrench})
    tau = engine.data.qfrc_smooth - free  # MuJoCo adds xfrc_applied's J^T w into qfrc_smooth
    pin.computeJointJacobians(five_bar.model, five_bar.data, q)
    pin.updateFramePlacements(five_bar.model, five_bar.data)
    jac = pin.getFrameJacobian(
        five_bar.model, five_bar.data, five_bar.end_effector, pin.LOCAL_WORLD_ALIGNED
    )
    assert np.abs(engine.state_map.velocity_vector(tau) - jac.T @ wrench).max() < 1e-12


def test_massless_links_are_absorbed_exactly_and_named(shipped):
    mjcf = robot_mjcf(shipped)
    if shipped.name == "delta":
        assert set(mjcf.absorbed) == {
            "leg1_elbow_u",
            "leg2_elbow_u",
            "leg3_elbow_u",
            "platform_x",
            "platform_y",
        }
    # every moving mass is on a MuJoCo body (Pinocchio's universe keeps the fixed base's)
    body_masses = MujocoModel(shipped).model.body_mass
    assert body_masses.sum() == pytest.approx(
        sum(i.mass for i in shipped.model.inertias[1:]), rel=1e-14
    )


def _tree_robot():
    """A Pinocchio tree with a ball joint, a universal joint, a massless chain ending in a
    ball joint, and a rotated prismatic joint, wrapped as the writer reads a robot."""
    model = pin.Model()
    rng = np.random.default_rng(3)

    def placement():
        return pin.SE3(pin.exp3(rng.standard_normal(3)), rng.standard_normal(3) * 0.3)

    def inertia():
        box = pin.Inertia.FromBox(rng.uniform(0.5, 2.0), *rng.uniform(0.05, 0.4, 3))
        rot = pin.exp3(rng.standard_normal(3))
        return pin.Inertia(box.mass, rng.standard_normal(3) * 0.1, rot @ box.inertia @ rot.T)

    j1 = model.addJoint(0, pin.JointModelRY(), placement(), "hip")
    model.appendBodyToJoint(j1, inertia(), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelSpherical(), placement(), "ball")
    model.appendBodyToJoint(j2, inertia(), pin.SE3.Identity())
    j3 = model.addJoint(
        j2, pin.JointModelUniversal(np.array([1.0, 0, 0]), np.array([0, 0, 1.0])), placement(), "u"
    )
    model.appendBodyToJoint(j3, inertia(), pin.SE3.Identity())
    # a massless revolute, then a massless prismatic, then a ball carrying the mass
    j4 = model.addJoint(
        j1, pin.JointModelRevoluteUnaligned(np.array([0.6, 0.8, 0.0])), placement(), "m1"
    )
    j5 = model.addJoint(j4, pin.JointModelPZ(), placement(), "m2")
    j6 = model.addJoint(j5, pin.JointModelSpherical(), placement(), "end_ball")
    model.appendBodyToJoint(j6, inertia(), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    names = tuple(model.names[j] for j in range(1, model.njoints))
    robot = SimpleNamespace(
        name="tree",
        model=model,
        data=model.createData(),
        closures=[],
        actuated_names=("hip", "m2"),
        joint_names=names,
        pose_names=(),
        nq=model.nq,
        nv=model.nv,
        description=SimpleNamespace(path=Path("tree.yaml")),
    )
    return robot


def test_ball_universal_and_massless_chains_with_a_ball_match_pinocchio():
    robot = _tree_robot()
    mjcf = robot_mjcf(robot)
    assert set(mjcf.absorbed) == {"m1", "m2"}
    kinds = {j.name: j.kind for j in mjcf.joints}
    assert kinds["ball"] == kinds["end_ball"] == "ball" and kinds["u"] == "universal"
    engine = MujocoModel(robot, mjcf=mjcf)
    assert (engine.model.nq, engine.model.nv) == (robot.nq, robot.nv) == (13, 11)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = pin.randomConfiguration(robot.model, -np.ones(13), np.ones(13))
        v = rng.standard_normal(robot.nv)
        m_pin = _pinocchio_mass(robot, q)
        assert np.abs(engine.mass_matrix(q) - m_pin).max() < 1e-12 * np.abs(m_pin).max()
        h_pin = pin.rnea(robot.model, robot.data, q, v, np.zeros(robot.nv))
        assert np.abs(engine.bias_forces(np.concatenate([q, v])) - h_pin).max() < 1e-11
        # body placements: MuJoCo's body of the end ball is Pinocchio's joint frame
        pin.forwardKinematics(robot.model, robot.data, q)
        body = mujoco.mj_name2id(engine.model, mujoco.mjtObj.mjOBJ_BODY, "end_ball")
        assert np.abs(engine.data.xpos[body] - robot.data.oMi[6].translation).max() < 1e-12


def test_the_state_map_reorders_quaternions_and_round_trips():
    robot = _tree_robot()
    engine = MujocoModel(robot)
    q = pin.randomConfiguration(robot.model, -np.ones(13), np.ones(13))
    x = np.concatenate([q, np.arange(robot.nv, dtype=float)])
    qpos, qvel = engine.state_map.to_mujoco(x)
    ball = mujoco.mj_name2id(engine.model, mujoco.mjtObj.mjOBJ_JOINT, "ball")
    adr = engine.model.jnt_qposadr[ball]
    idx = robot.model.joints[2].idx_q
    assert qpos[adr] == q[idx + 3]  # w first in MuJoCo, last in Pinocchio
    assert np.array_equal(qpos[adr + 1 : adr + 4], q[idx : idx + 3])
    assert np.array_equal(engine.state_map.from_mujoco(qpos, qvel), x)


def test_realism_options_reach_mujocos_model(five_bar):
    options = MujocoOptions(
        frictionloss=0.3, armature={"q1": 0.05}, damping=0.1, actuator_delay=0.003
    )
    engine = MujocoModel(five_bar, options)
    dof = engine.state_map.dof_of_v
    assert np.allclose(engine.model.dof_frictionloss[dof], 0.3)
    assert np.allclose(engine.model.dof_armature[dof], [0.05, 0, 0, 0])
    assert np.allclose(engine.model.dof_damping[dof], 0.1)
    assert np.allclose(engine.model.actuator_delay, 0.003)
    # the armature is in MuJoCo's mass matrix and nowhere in Pinocchio's
    q = five_bar.pose("home")
    extra = engine.mass_matrix(q) - _pinocchio_mass(five_bar, q)
    assert np.allclose(extra, np.diag([0.05, 0, 0, 0]), atol=1e-12)


def test_actuator_delay_holds_the_torque_back(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    step_at = 0.01

    def ctrl(x, t):
        return eq.u + (np.array([20.0, 0.0]) if t >= step_at else 0.0)

    def hold(x, t):
        return eq.u

    runs = {}
    for delay in (0.0, 0.005):
        # (the delay line starts empty: a delayed plant first falls for `delay` s, so
        # the step's effect is measured against the same plant without the step)
        options = MujocoOptions(actuator_delay=delay)
        stepped = simulate(five_bar, ctrl, eq.x, 0.03, plant=MujocoPlant(five_bar, options))
        held = simulate(five_bar, hold, eq.x, 0.03, plant=MujocoPlant(five_bar, options))
        moved = np.abs(stepped.states[:, 0] - held.states[:, 0]) > 1e-12
        runs[delay] = stepped.times[np.argmax(moved)]
    assert runs[0.0] == pytest.approx(step_at + 0.001)
    assert runs[0.005] - runs[0.0] == pytest.approx(0.005, abs=1.01e-3)


def test_bad_mujoco_options_are_refused_with_the_reason(five_bar):
    with pytest.raises(MujocoError, match="integrator must be one of RK4"):
        MujocoOptions(integrator="rk5")
    with pytest.raises(MujocoError, match="solimp must be five numbers"):
        MujocoOptions(solimp=(1.0, 0.9, 0.001, 0.5, 2.0))
    with pytest.raises(MujocoError, match="frictionloss must be >= 0"):
        MujocoOptions(frictionloss=-1.0)
    with pytest.raises(MujocoError, match="actuator_delay must be >= 0"):
        MujocoOptions(actuator_delay=-0.1)
    with pytest.raises(MujocoError, match="unknown joint.*q9.*joints are: q1"):
        robot_mjcf(five_bar, MujocoOptions(armature={"q9": 0.1}))
    with pytest.raises(MujocoError, match="must divide the control period"):
        MujocoPlant(five_bar, MujocoOptions(timestep=0.0007))
    with pytest.raises(DynamicsError, match="plant must be one of pinocchio, mujoco"):
        hold_run(five_bar, HoldOptions(duration=0.1, plant="bullet"))


def test_a_massless_link_with_two_children_is_refused_by_name():
    robot = _tree_robot()
    model = robot.model
    hub = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hub")
    for k in range(2):
        j = model.addJoint(hub, pin.JointModelRX(), pin.SE3.Identity(), f"spoke{k}")
        model.appendBodyToJoint(j, pin.Inertia.FromBox(1.0, 0.1, 0.2, 0.3), pin.SE3.Identity())
    robot.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
    with pytest.raises(MujocoError, match="joint 'hub' moves a massless link with 2 child"):
        robot_mjcf(robot)


def test_a_missing_mujoco_is_reported_with_the_install_command(monkeypatch, five_bar):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # what Python does when it is absent
    with pytest.raises(MujocoError, match=r"pip install 'parallel-lqr\[mujoco\]'"):
        MujocoModel(five_bar)


# ----------------------------------------------------------------------------- export
def test_an_exported_mjcf_loads_back_to_the_same_model(tmp_path, capsys):
    path = tmp_path / "cassie.xml"
    assert (
        main(
            [
                "export",
                str(ROOT / "robots/cassie_leg/cassie_leg.yaml"),
                "--mjcf",
                str(path),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out)["mjcf"]
    assert summary["file"] == str(path)
    assert summary["actuators"] == [
        "left-roll-op",
        "left-yaw-op",
        "left-pitch-op",
        "left-knee-op",
        "left-foot-op",
    ]
    loaded = mujoco.MjModel.from_xml_path(str(path))
    robot = _robot("cassie_leg")
    built = MujocoModel(robot).model
    for field in (
        "body_mass",
        "body_inertia",
        "body_ipos",
        "body_pos",
        "body_quat",
        "jnt_axis",
        "jnt_pos",
        "dof_armature",
    ):
        assert np.array_equal(getattr(loaded, field), getattr(built, field)), field
    assert loaded.nmesh == 13 and loaded.ngeom == 13  # the viewer's STL meshes
    # MuJoCo's own stepping from the written keyframe keeps the loops closed
    data = mujoco.MjData(loaded)
    mujoco.mj_resetDataKeyframe(loaded, data, 0)
    mujoco.mj_forward(loaded, data)
    assert np.abs(data.efc_pos).max() < 1e-10
    for _ in range(500):
        mujoco.mj_step(loaded, data)
    assert np.abs(data.efc_pos).max() < 1e-5


def test_export_writes_full_precision_floats(tmp_path, five_bar):
    text = robot_mjcf(five_bar).xml
    assert "1.9798834983170415" in text  # the home keyframe, all 17 digits
    loaded = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(loaded)
    mujoco.mj_resetDataKeyframe(loaded, data, 1)  # upright
    mujoco.mj_forward(loaded, data)
    assert np.abs(data.efc_pos).max() < 1e-15


def test_export_without_an_output_exits_2():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "export",
            str(ROOT / "robots/five_bar/five_bar.yaml"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "--mjcf FILE" in proc.stderr and "Traceback" not in proc.stderr


# ----------------------------------------------------------------------------- closed loop
@pytest.mark.parametrize(
    ("name", "pose", "force"),
    [
        ("five_bar", "upright", 15.0),
        ("four_bar", None, 3.0),
        ("rrr_3", None, 3.0),
        ("delta", None, 3.0),
    ],
)
def test_the_fixed_point_lqr_holds_under_pushes_on_mujoco_as_on_the_packages_plant(
    name, pose, force
):
    robot = _robot(name)
    eq = holding_equilibrium(robot, pose)
    lqr = FixedPointLQR(robot, eq)
    pushes = paper_disturbances(3.0, seed=4, max_force=force, first=0.2, period=1.0)
    options = SimulationOptions(disturbances=pushes)
    ours = simulate(robot, lqr, eq.x, 3.0, options)
    theirs = simulate(robot, lqr, eq.x, 3.0, options, plant=MujocoPlant(robot))
    assert theirs.plant == "mujoco" and ours.plant == "pinocchio"
    assert theirs.plant_settings["solimp"][0] == 0.9999
    q = slice(0, robot.nq)
    peak = np.abs(ours.states[:, q] - eq.x[q]).max()
    assert peak > 1e-3  # the pushes moved it
    assert np.abs(theirs.states[-1, q] - eq.x[q]).max() < 0.1 * peak  # and it came back
    assert np.abs(theirs.states[:, q] - ours.states[:, q]).max() < 1e-3 * peak
    assert theirs.residuals.max() < 1e-4  # MuJoCo's soft closures stay closed


def test_case_a_on_mujoco_reports_the_plant_and_keeps_it_in_the_record(five_bar, tmp_path):
    run = hold_run(five_bar, HoldOptions(duration=3.0, plant="mujoco"))
    res, report = run.result, run.to_dict()
    assert report["recovered"] and report["plant"] == "mujoco"
    assert report["plant_settings"]["solimp"][0] == 0.9999
    path = res.save(tmp_path / "run.npz")
    loaded = SimulationResult.load(path)
    assert (loaded.plant, loaded.plant_settings) == (res.plant, res.plant_settings)


def test_case_b_on_mujoco_lqr_tracks_and_computed_torque_diverges_at_the_first_crossing(five_bar):
    reference = Trajectory.load(ROOT / "robots/five_bar/throw.npz", nx=five_bar.nx)
    options = TrackOptions(plant="mujoco")
    lqr = track_run(five_bar, reference, options).to_dict()
    ct = track_run(five_bar, reference, replace(options, controller="ct")).to_dict()
    assert lqr["tracked"] and lqr["plant"] == "mujoco"
    assert (
        lqr["plant_settings"]["ctrl_limited"] is False
    )  # unbounded torques, as the paper's case B
    first = lqr["singularity_crossings"][0]
    assert not ct["tracked"]
    assert first <= ct["diverged_at"] < first + 0.01


def test_stabilize_and_track_take_the_mujoco_plant_from_the_command_line(tmp_path, capsys):
    robot = str(ROOT / "robots/five_bar/five_bar.yaml")
    out = tmp_path / "a"
    assert (
        main(
            [
                "stabilize",
                robot,
                "--plant",
                "mujoco",
                "--duration",
                "2",
                "--joint-friction",
                "0.1",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert report["plant"] == "mujoco" and report["plant_settings"]["frictionloss"] == 0.1
    assert (out / "hold_lqr.png").is_file() and (out / "hold_lqr.npz").is_file()


def test_a_campaign_sweeps_mujoco_settings_and_each_trial_runs_with_its_own(tmp_path, capsys):
    robot = str(ROOT / "robots/five_bar/five_bar.yaml")
    args = ["stabilize", robot, "--plant", "mujoco", "--duration", "3", "--trials", "1"]
    args += ["--sweep", "joint-friction=0:0.5:2", "--workers", "2", "--out", str(tmp_path)]
    assert main([*args, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["map"]["sweeps"] == {"joint-friction": [0.0, 0.5]}
    rows = read_table(summary["csv"])
    for row in rows:  # the row is the run with that friction, bit for bit
        options = HoldOptions(
            duration=3.0, plant="mujoco", mujoco=MujocoOptions(frictionloss=row["joint-friction"])
        )
        assert hold_run(_robot("five_bar"), options).final_error == row["final_error"]
    assert rows[0]["final_error"] != rows[1]["final_error"]


def test_a_mujoco_sweep_without_the_mujoco_plant_is_refused(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "stabilize",
            str(ROOT / "robots/five_bar/five_bar.yaml"),
            "--trials",
            "1",
            "--sweep",
            "armature=0:0.05:2",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "a setting of the MuJoCo plant; add --plant mujoco" in proc.stderr


def test_model_error_composes_with_mujoco_the_plant_being_built_from_the_scaled_robot(five_bar):
    options = HoldOptions(duration=3.0, plant="mujoco", mass_scale=1.1, length_scale=1.05)
    run = hold_run(five_bar, options)
    res, report = run.result, run.to_dict()
    assert report["recovered"] and report["offset"] > 1e-4
    assert res.residuals.max() < 1e-4  # the drift of the scaled loop, measured on it


def test_export_never_writes_the_mjcf_over_an_input_of_the_command(tmp_path):
    import shutil

    folder = tmp_path / "five_bar"
    shutil.copytree(ROOT / "robots" / "five_bar", folder)
    description = folder / "five_bar.yaml"
    before = description.read_bytes()
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "export",
            str(description),
            "--mjcf",
            str(description),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert description.read_bytes() == before
