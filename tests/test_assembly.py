"""Assembly from the URDF zero: damped least squares with restarts where Gauss-Newton stalls."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import AssemblyError, load_robot
from parallel_lqr.assembly import solve_assembly
from parallel_lqr.report import check_report
from parallel_lqr.robot import ASSEMBLED_POSE, ASSEMBLY_TOL

DATA = Path(__file__).resolve().parent / "data"
MANY = DATA / "many_loops" / "many_loops.yaml"


@pytest.fixture(scope="module")
def many():
    return load_robot(MANY)


def test_the_twenty_loop_model_has_ten_ball_joints_and_the_expected_rank(many):
    assert len(many.closures) == 20
    assert (many.nq, many.nv) == (90, 80)
    assert many.constraint_rank == 10 * 2 + 10 * 3  # planar loops lose their y row
    assert many.state_dim == 2 * (10 * 1 + 10 * 2)


def test_gauss_newton_cannot_leave_the_stretched_urdf_zero(many):
    """Each chain's residual (0.5, 0, 0) m is along the chain: Phi_q^T Phi = 0 there."""
    q0 = pin.neutral(many.model)
    assert np.linalg.norm(many.constraint_jacobian(q0).T @ many.residual(q0)) < 1e-12
    with pytest.raises(AssemblyError, match="residual stayed at 2.24") as info:
        many.project_configuration(q0)
    assert info.value.residual == pytest.approx(0.5 * np.sqrt(20))


def test_damped_least_squares_with_restarts_assembles_it_from_zero(many):
    sol = many.find_assembly()
    assert sol.residual <= ASSEMBLY_TOL
    assert np.linalg.norm(many.residual(sol.q)) <= ASSEMBLY_TOL
    assert max(many.closure_residuals(sol.q).values()) <= ASSEMBLY_TOL
    for j in range(1, many.model.njoints):
        joint = many.model.joints[j]
        if joint.nq == 4:
            assert np.linalg.norm(sol.q[joint.idx_q : joint.idx_q + 4]) == pytest.approx(
                1, abs=1e-14
            )


def test_the_assembly_is_reproducible_for_a_seed(many):
    np.testing.assert_array_equal(many.find_assembly().q, many.find_assembly().q)


def test_a_model_without_poses_gets_the_assembled_pose(many):
    assert many.default_pose_name() is None
    assert many.default_pose_label == ASSEMBLED_POSE == "assembled"
    q = many.pose()
    np.testing.assert_array_equal(q, many.pose(ASSEMBLED_POSE))
    assert np.linalg.norm(many.residual(q)) <= ASSEMBLY_TOL
    report = check_report(many)
    assert report["pose"] == "assembled"
    assert report["residual"] <= ASSEMBLY_TOL


def test_a_pose_guess_gauss_newton_cannot_assemble_goes_to_the_robust_solver(tmp_path):
    text = MANY.read_text().replace(
        "loop_closures:", "poses:\n  stretched: {j0_1: 0.0}\nloop_closures:"
    )
    path = tmp_path / "many.yaml"
    path.write_text(text.replace("urdf: many_loops.urdf", f"urdf: {MANY.with_suffix('.urdf')}"))
    robot = load_robot(path)
    assert np.linalg.norm(robot.residual(robot.pose("stretched"))) <= ASSEMBLY_TOL


def test_failure_names_the_closures_that_stay_open_with_their_residuals(tmp_path):
    """Chain 3's ground point moved out of reach (2.0 m from its pivot, reach 1.5 m)."""
    urdf = MANY.with_suffix(".urdf").read_text()
    urdf = urdf.replace('<origin xyz="1.0 1.2 0"/>', '<origin xyz="2.0 1.2 0"/>')
    (tmp_path / "many_loops.urdf").write_text(urdf)
    (tmp_path / "many.yaml").write_text(MANY.read_text())
    robot = load_robot(tmp_path / "many.yaml")
    with pytest.raises(AssemblyError, match=r"closures still open: chain3 \(0\.5\)$") as info:
        robot.pose()
    assert "many.yaml" in str(info.value)
    assert "from the URDF zero" in str(info.value)
    assert info.value.residual == pytest.approx(0.5, abs=1e-6)


def test_solve_assembly_gets_a_two_link_arm_off_its_stationary_point():
    """A planar 2R arm (links 1 m) stretched along x must reach (1, 0): the closed form is
    q1 = -pi/3, q2 = 2 pi/3 (or its mirror); at q = 0 the gradient vanishes."""

    def residual(q):
        x = np.cos(q[0]) + np.cos(q[0] + q[1])
        y = np.sin(q[0]) + np.sin(q[0] + q[1])
        return np.array([x - 1.0, y])

    def jacobian(q):
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
        return np.array([[-s1 - s12, -s12], [c1 + c12, c12]])

    result = solve_assembly(residual, jacobian, lambda q, dq: q + dq, np.zeros(2), 2)
    assert result.converged and result.restarts >= 1
    assert abs(abs(result.q[1]) - 2 * np.pi / 3) < 1e-9
    assert abs(result.q[0] + result.q[1] / 2) < 1e-9
