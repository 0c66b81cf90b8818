"""The benchmark runner in quick mode: the structure of its results and its numerical checks.

No timing is asserted here: the figures depend on the machine and its load.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_lqr import AssemblyError, load_robot
from parallel_lqr.bench import (
    SECTIONS,
    TARGETS,
    ProximalProjector,
    five_bar_chain,
    format_report,
    pinocchio_forward_kinematics,
    plot_scaling,
    run_benchmarks,
    scipy_forward_kinematics,
)
from tests.conftest import FIVE_BAR


# the tests that read ``results`` run the whole quick bench (every section): slow
@pytest.fixture(scope="module")
def results() -> dict:
    return run_benchmarks([str(FIVE_BAR)], quick=True)


def _timings(node):
    """Every timing record (a dict with median_s and rounds) in a nested result."""
    if isinstance(node, dict):
        if "median_s" in node and "rounds" in node:
            yield node
        for value in node.values():
            yield from _timings(value)
    elif isinstance(node, list):
        for value in node:
            yield from _timings(value)


@pytest.mark.slow
def test_quick_run_has_every_section_and_is_json_ready(results):
    assert set(results) >= {"machine", "settings", "targets", "robots", "scaling", "elapsed_s"}
    assert results["settings"]["quick"] is True
    assert json.loads(json.dumps(results)) == results
    (five_bar,) = results["robots"]
    assert five_bar["robot"] == "five_bar"
    for section in SECTIONS[:-1]:
        assert section in five_bar and "error" not in five_bar[section], section
    records = list(_timings(results))
    assert len(records) > 30
    for record in records:
        assert 0 < record["min_s"] <= record["median_s"] <= record["max_s"]
        assert record["rounds"] >= 1


@pytest.mark.slow
def test_targets_are_reported_with_a_verdict(results):
    five_bar = results["robots"][0]
    targets = [t for s in SECTIONS[:-1] for t in five_bar[s]["targets"]]
    # law ratio, law time, FD ratio, 2 syntheses, real-time factor, g / constraintDynamics
    assert sorted(t["key"] for t in targets) == sorted([*TARGETS, "synthesis_time"])
    for target in targets:
        assert isinstance(target["met"], bool) and target["op"] in (">=", "<=")
        op, threshold = TARGETS[target["key"]]
        assert (target["op"], target["threshold"]) == (op, threshold)
        value = target["value"]
        assert target["met"] == (value >= threshold if op == ">=" else value <= threshold)
    text = format_report(results)
    assert f"Targets: {sum(t['met'] for t in targets)} of {len(targets)} met" in text
    # once under its section, once in the summary
    assert text.count("NOT MET") == 2 * sum(not t["met"] for t in targets)


@pytest.mark.slow
def test_exact_derivatives_agree_with_finite_differences(results):
    diff = results["robots"][0]["linearisation"]["max_relative_difference"]
    assert diff["g_x"] < 1e-6 and diff["g_u"] < 1e-6 and diff["g_x_tangent"] < 1e-6


@pytest.mark.slow
def test_projection_methods_all_assemble_and_the_minimum_norm_ones_agree(results):
    projection = results["robots"][0]["kinematics"]["projection"]
    for name, entry in projection.items():
        assert entry["max_residual"] < 1e-10, name
    # Pinocchio's proximal step is the package's minimum-norm Gauss-Newton step
    assert projection["pinocchio_proximal"]["max_distance_to_package"] < 1e-8
    # least squares (trust region) stops at another assembled point nearby
    assert projection["scipy_least_squares"]["max_distance_to_package"] < 0.05


@pytest.mark.slow
def test_forward_kinematics_methods_find_the_same_configuration(results):
    fk = results["robots"][0]["kinematics"]["forward_kinematics"]
    for name, entry in fk.items():
        assert entry["max_residual"] < 1e-10, name
        assert entry["max_distance_to_package_gauss_newton"] < 1e-9, name


@pytest.mark.slow
def test_simulation_stays_on_the_manifold_and_pinocchio_floor_matches_g(results):
    sim = results["robots"][0]["simulation"]
    assert sim["pose"] == "upright" and sim["steps"] == 500
    assert sim["max_drift"] < 1e-6
    assert 0 <= sim["projections"] <= sim["steps"]
    assert sim["floor"]["max_abs_difference_to_g"] < 1e-8
    assert sim["floor"]["g/pin_constraint_dynamics"]["median_x"] > 0


@pytest.mark.slow
def test_synthesis_reports_the_parts_the_controller_timed(results):
    for entry in results["robots"][0]["synthesis"]["references"].values():
        assert entry["knots"] == 1001
        for part in ("basis", "linearisation", "riccati"):
            assert entry["parts"][part]["median_s"] > 0
            assert 0 < entry["parts"][part]["share"] < 1
        # "other" is the remainder by definition (weights, checks, gains): never negative,
        # because the three parts are disjoint intervals inside the total
        assert entry["parts"]["other"]["min_s"] >= 0


@pytest.mark.slow
def test_scaling_family_assembles_with_as_many_dof_as_actuators(results):
    rows = results["scaling"]["rows"]
    assert [r["k"] for r in rows] == [1, 2, 3]
    for r in rows:
        assert r["mobility_ok"] and r["dof"] == r["nu"] == 2 * r["k"]
        assert r["nq"] == r["d_X"] == 4 * r["k"]
        assert r["assembly_residual"] < 1e-10 and r["singularity_measure"] > 0.1
        assert r["timings"]["riccati_per_knot"] is not None
    assert results["scaling"]["fits"]["derivatives"]["exponent_all"] is not None


@pytest.mark.slow
def test_report_and_plot_are_written(results, tmp_path):
    text = format_report(results)
    for title in (
        "1. Control law",
        "2. Linearisation",
        "3. Gain synthesis",
        "4. Closed-loop",
        "5. Kinematics",
        "6. Scaling",
    ):
        assert title in text
    path = plot_scaling(results, tmp_path / "scaling.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_first_chain_is_the_five_bar_linkage(tmp_path):
    chain = load_robot(five_bar_chain(1, tmp_path))
    five_bar = load_robot(FIVE_BAR)
    assert chain.state_dim == five_bar.state_dim == 4
    np.testing.assert_allclose(chain.pose("home"), five_bar.pose("home"), atol=1e-12)


def test_chain_of_three_loops_has_three_independent_closures(tmp_path):
    chain = load_robot(five_bar_chain(3, tmp_path))
    assert (chain.nq, chain.nu, chain.constraint_rank, chain.state_dim) == (12, 6, 6, 12)
    with pytest.raises(ValueError, match="at least one loop"):
        five_bar_chain(0, tmp_path)


def test_forward_kinematics_agree_and_hold_the_actuated_joints(five_bar):
    q0 = five_bar.pose("home")
    act = q0[five_bar.actuated_v] + np.array([0.04, -0.03])
    ours = five_bar.forward_kinematics(act, q0)
    np.testing.assert_array_equal(ours.q[five_bar.actuated_v], act)
    for other in (
        scipy_forward_kinematics(five_bar, act, q0),
        pinocchio_forward_kinematics(five_bar, act, q0),
    ):
        np.testing.assert_allclose(other.q, ours.q, atol=1e-10)


def test_forward_kinematics_outside_the_workspace_raises(five_bar):
    with pytest.raises(AssemblyError, match="forward kinematics did not converge"):
        five_bar.forward_kinematics(np.array([np.pi, 0.0]), five_bar.pose("home"))


def test_proximal_projection_handles_frame_closures(spatial_robot):
    q0 = spatial_robot.pose()
    rng = np.random.default_rng(5)
    sol = ProximalProjector.for_robot(spatial_robot).solve(q0 + 0.02 * rng.standard_normal(q0.size))
    assert np.linalg.norm(spatial_robot.residual(sol.q)) < 1e-9


def test_bad_sections_and_repeats_are_rejected():
    with pytest.raises(ValueError, match="unknown section.*'bogus'.*sections are: control_law"):
        run_benchmarks(sections=["bogus"])
    with pytest.raises(ValueError, match="repeats must be at least 1, got 0"):
        run_benchmarks(repeats=0)
