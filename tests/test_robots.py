"""Every shipped robot: loads, assembles, passes the derivative checks, is held under a push
and tracks a short reference with the tangent-space LQR."""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cache

import numpy as np
import pytest
import scipy.linalg

from parallel_lqr import load_robot
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import Disturbance, SimulationOptions, simulate
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

from .conftest import ROOT
from .helpers import fd4, relative_error


@dataclass(frozen=True)
class Case:
    name: str
    pose: str
    push: float  # [N] at the end effector, 0.1 s
    settle: float  # [s] after the push
    lqr: tuple = ()  # FixedPointLQR options (the light Cassie foot needs the 1 kHz design)
    track: tuple = ()  # TrajectoryLQR weights
    dof: int = 0
    decay: float = 0.2  # tracking error after 1 s, relative to the initial one


CASES = [
    Case("four_bar", "upright", 2.0, 2.0, dof=1),
    Case("rrr_3", "home", 5.0, 2.0, dof=3),
    Case("delta", "home", 5.0, 2.0, dof=3),
    # the slowest closed-loop pole of the leg is about -1.45 rad/s: 1 s decays it ~4x
    Case(
        "cassie_leg",
        "standing",
        5.0,
        4.0,
        lqr=(("rate", 1000.0),),
        track=(("k_u", 200.0),),
        dof=5,
        decay=0.5,
    ),
    Case("five_bar", "upright", 15.0, 2.5, dof=2),
]


@cache
def robot(name):
    return load_robot(name)  # shipped robots, by name


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_robot_assembles_with_the_expected_mobility(case):
    r = robot(case.name)
    q = r.pose(case.pose)
    assert np.linalg.norm(r.residual(q)) < 1e-10
    assert r.nv - r.constraint_rank == case.dof == r.nu
    assert r.state_dim == 2 * case.dof


DERIVATIVE_CASES = [*CASES, Case("double_pendulum", "upright", 0.0, 0.0, dof=2)]


@pytest.mark.parametrize("case", DERIVATIVE_CASES, ids=lambda c: c.name)
def test_robot_derivatives_match_finite_differences_on_the_manifold(case):
    r = robot(case.name)
    rng = np.random.default_rng(5)
    q = r.project_configuration(r.pose(case.pose) + 0.02 * rng.standard_normal(r.nq))
    basis_v = tangent_basis(r.velocity_jacobian(q))
    x = np.concatenate([q, basis_v @ rng.standard_normal(basis_v.shape[1])])
    u = holding_equilibrium(r, case.pose).u + rng.standard_normal(r.nu)
    ext = {r.end_effector: rng.standard_normal(3)}
    lin = dynamics_of(r).derivatives(x, u, ext)
    basis = tangent_basis(r.state_constraint_jacobian(x))
    assert (
        relative_error(lin.g_x @ basis, fd4(lambda y: dynamics_of(r).g(y, u, ext), x, basis)) < 1e-6
    )
    assert (
        relative_error(lin.g_u, fd4(lambda w: dynamics_of(r).g(x, w, ext), u, np.eye(r.nu))) < 1e-6
    )


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_robot_is_held_at_its_equilibrium_under_a_push(case):
    r = robot(case.name)
    eq = holding_equilibrium(r, case.pose)
    assert eq.residual < 1e-9
    ctrl = FixedPointLQR(r, eq, **dict(case.lqr))
    assert (
        np.all(np.abs(ctrl.result.poles) < 1)
        if ctrl.result.dt
        else np.all(ctrl.result.poles.real < 0)
    )
    push = Disturbance(0.1, 0.1, (case.push, 0.0, 0.0))
    res = simulate(
        r, ctrl, eq.x, 0.2 + case.settle, SimulationOptions(disturbances=[push], effort_limit=True)
    )
    err = np.abs(res.states[:, : r.nq] - eq.x[: r.nq]).max(axis=1)
    assert err.max() > 1e-3  # the push did move it
    assert err[-1] < 1e-2


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_robot_tracks_a_short_reference_from_a_perturbed_start(case):
    r = robot(case.name)
    eq = holding_equilibrium(r, case.pose)
    hold = FixedPointLQR(r, eq, rate=1000.0)
    amp = 0.05 * r.effort_limits()
    # a feasible reference: the held robot driven by an extra sinusoidal torque
    swing = simulate(
        r,
        lambda x, t: hold(x, t) + amp * np.sin(2 * np.pi * t),
        eq.x,
        1.0,
        SimulationOptions(rate=500),
        plant=PinocchioPlant(r, substeps=2),
    )
    ref = Trajectory(swing.times, swing.states, swing.actions)
    ctrl = TrajectoryLQR(r, ref, **dict(case.track))
    x0 = r.project_state(ref.states[0] + np.concatenate([0.01 * np.ones(r.nq), np.zeros(r.nv)]))
    res = simulate(r, ctrl, x0, ref.duration)
    err = np.abs(res.states[:, : r.nq] - np.array([ref.at(t)[0][: r.nq] for t in res.times])).max(
        axis=1
    )
    assert err[0] > 1e-3 and err[-1] < case.decay * err[0]


def test_double_pendulum_tangent_lqr_equals_the_classical_lqr():
    """No loop: the tangent space is the whole state space and the gain is the classical one,
    computed here from Pinocchio's ABA derivatives, an independent path."""
    import pinocchio as pin

    r = robot("double_pendulum")
    assert r.constraint_rank == 0 and r.state_dim == 4
    eq = holding_equilibrium(r, "upright")
    assert eq.residual < 1e-9
    ctrl = FixedPointLQR(r, eq)
    q, v = eq.x[:2], eq.x[2:]
    tau = r.S @ eq.u
    data = r.model.createData()
    da_dq, da_dv, da_dtau = pin.computeABADerivatives(r.model, data, q, v, tau)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [da_dq, da_dv]])
    b = np.vstack([np.zeros((2, 1)), da_dtau @ r.S])
    qw, rw = np.diag([300.0, 300, 10, 10]), np.diag([2.0])
    s = scipy.linalg.solve_continuous_are(a, b, qw, rw)
    k_classical = np.linalg.solve(rw, b.T @ s)
    np.testing.assert_allclose(
        ctrl.result.G, k_classical, rtol=1e-8, atol=1e-8 * np.abs(k_classical).max()
    )


def test_cassie_leg_comes_from_example_robot_data_sdf():
    from parallel_lqr.description import resolve_package_path
    from parallel_lqr.sdf import read_sdf

    sdf = resolve_package_path(
        "package://example-robot-data/robots/cassie_description/robots/cassie.sdf"
    )
    assert sdf is not None
    spec = importlib.util.spec_from_file_location(
        "cassie_generate", ROOT / "robots" / "cassie_leg" / "generate.py"
    )
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)
    model = read_sdf(
        sdf,
        root_link="pelvis",
        include=generate.LINKS,
        exclude_joints=generate.EXCLUDED,
        freeze=generate.FROZEN,
        axis_overrides=generate.AXIS_OVERRIDES,
    )
    r = robot("cassie_leg")
    # the shipped closures are the SDF's ball joints, as the reader finds them
    assert [c.spec.type for c in r.closures] == ["point", "point"]  # achilles, plantar rods
    assert len(model.closures) == len(r.closures)
    for found, shipped in zip(model.closures, r.closures, strict=True):
        assert found["name"] == shipped.spec.name and found["type"] == shipped.spec.type
        assert (found["frame_a"], found["frame_b"]) == (shipped.spec.frame_a, shipped.spec.frame_b)
        np.testing.assert_allclose(found["offset_a"], shipped.spec.offset_a, atol=1e-9)
        np.testing.assert_allclose(found["offset_b"], shipped.spec.offset_b, atol=1e-9)
    assert set(model.links) == set(generate.LINKS)
