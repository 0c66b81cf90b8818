"""The exported estimator: the linear tangent-space Kalman filter in C.

The C filter equals its Python reference (:class:`parallel_lqr.export.LinearKalman`,
the same arithmetic in the same order) bit for bit; the tables are the Python
filter's design (the steady-state gain solves the dual DARE, Gamma is the
zero-order hold of B~), and on the linear model itself the estimation error decays.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from parallel_lqr import load_robot
from parallel_lqr.errors import ExportError
from parallel_lqr.export import (
    LinearKalman,
    compile_c,
    export_estimator_c,
    exported_estimator,
    load_compiled_estimator,
)
from parallel_lqr.export.estimator import AFTER_END, BEFORE_START, NOT_FINITE, OK
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

ROOT = Path(__file__).resolve().parents[1]
THROW = ROOT / "robots" / "five_bar" / "throw.npz"


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def kalman(five_bar):
    return SteadyStateKalman(five_bar, holding_equilibrium(five_bar, "upright"), sensors="actuated")


@pytest.fixture(scope="module")
def fixed_export(kalman, tmp_path_factory):
    folder = tmp_path_factory.mktemp("estimator_fixed")
    export = export_estimator_c(kalman, folder)
    return export, load_compiled_estimator(folder, sensors=kalman.sensors)


@pytest.fixture(scope="module")
def throw_export(five_bar, tmp_path_factory):
    reference = Trajectory.load(THROW)
    lqr = TrajectoryLQR(five_bar, reference)
    filt = TrajectoryKalman(five_bar, reference, "actuated", lqr=lqr)
    folder = tmp_path_factory.mktemp("estimator_throw")
    export = export_estimator_c(filt, folder, lqr=lqr)
    return filt, export, load_compiled_estimator(folder, sensors=filt.sensors)


def _run_both(tables, compiled, times, ys, us, x0, t0):
    """Both filters over the same readings and actions; their estimates and states."""
    python = LinearKalman(tables)
    a, b = [compiled.reset(x0, t0)], [python.reset(x0, t0).copy()]
    za, zb = [compiled.state[tables.nx :].copy()], [python.z.copy()]
    codes = []
    for i, (t, y) in enumerate(zip(times, ys, strict=True)):
        u = None if i == 0 else us[i]
        code_c, xa = compiled.step(t, y, u)
        code_py, xb = python.step(t, y, u)
        codes.append((code_c, code_py))
        a.append(xa)
        b.append(xb.copy())
        za.append(compiled.state[tables.nx :].copy())
        zb.append(python.z.copy())
    return np.array(a), np.array(b), np.array(za), np.array(zb), codes


# ------------------------------------------------------------- same filter
def test_c_filter_equals_the_python_linear_filter_bit_for_bit_at_the_fixed_point(
    kalman, fixed_export
):
    export, compiled = fixed_export
    tab = export.estimator
    rng = np.random.default_rng(0)
    n = 3000
    times = np.arange(n) / tab.rate
    ys = tab.readings[0] + 1e-3 * rng.standard_normal((n, tab.ny))
    us = tab.actions[0] + 5.0 * rng.standard_normal((n, tab.nu))
    x0 = kalman.robot.project_state(tab.states[0] + 1e-3 * rng.standard_normal(tab.nx))
    a, b, za, zb, codes = _run_both(tab, compiled, times, ys, us, x0, 0.0)
    assert all(c == (OK, OK) for c in codes)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(za, zb)
    # the 1e-12 of the issue, relative to each component's size, holds a fortiori
    assert (np.abs(a - b).max(axis=0) <= 1e-12 * (np.abs(b).max(axis=0) + 1e-300)).all()


def test_c_filter_equals_the_python_linear_filter_bit_for_bit_along_the_throw(throw_export):
    filt, export, compiled = throw_export
    tab = export.estimator
    rng = np.random.default_rng(1)
    # every knot, then samples before the start and after the end (the end knots held)
    times = np.concatenate([tab.times, tab.times[-1] + np.arange(1, 6) / tab.rate])
    n = times.size
    k = np.minimum(np.arange(n), tab.n_knots - 1)
    ys = tab.readings[k] + 1e-3 * rng.standard_normal((n, tab.ny))
    us = tab.actions[k] + 2.0 * rng.standard_normal((n, tab.nu))
    a, b, za, zb, codes = _run_both(tab, compiled, times, ys, us, tab.states[0], tab.times[0])
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(za, zb)
    assert [c for c, _ in codes[: tab.n_knots]] == [OK] * tab.n_knots
    assert [c for c, _ in codes[tab.n_knots :]] == [AFTER_END] * 5
    assert all(c == p for c, p in codes)
    code, _ = compiled.step(tab.times[0] - 0.01, tab.readings[0], None)
    assert code == BEFORE_START


def test_the_tables_are_the_python_filters_design(kalman, fixed_export, throw_export):
    tab = fixed_export[0].estimator
    res = kalman.result
    np.testing.assert_array_equal(tab.gains[0], res.L)
    np.testing.assert_array_equal(tab.phi[0], res.Phi)
    np.testing.assert_array_equal(tab.c[0], res.C)
    np.testing.assert_array_equal(tab.readings[0], kalman.sensors.h(res.x0))
    filt, export, _ = throw_export
    np.testing.assert_array_equal(export.estimator.gains, filt.result.L)
    np.testing.assert_array_equal(export.estimator.bases, filt.result.U)


def test_steady_state_gain_solves_the_dual_dare(kalman, fixed_export):
    tab = fixed_export[0].estimator
    phi, c, p = tab.phi[0], tab.c[0], kalman.result.P
    q, r = kalman.result.Q, kalman.result.R
    s = c @ p @ c.T + r
    residual = phi @ p @ phi.T - phi @ p @ c.T @ np.linalg.solve(s, c @ p @ phi.T) + q - p
    assert np.abs(residual).max() <= 1e-9 * np.abs(p).max()
    np.testing.assert_allclose(tab.gains[0], p @ c.T @ np.linalg.inv(s), rtol=1e-9, atol=1e-12)
    poles = np.linalg.eigvals((np.eye(tab.n_filter) - tab.gains[0] @ c) @ phi)
    assert np.abs(poles).max() < 1.0


def test_gamma_is_the_zero_order_hold_of_the_action_matrix(kalman, fixed_export):
    # Gamma = sum_k A^k dt^(k+1) / (k+1)! B, with B = [U^T g_u; 0] (A may be singular)
    tab = fixed_export[0].estimator
    robot, res = kalman.robot, kalman.result
    from parallel_lqr.dynamics import dynamics_of

    g_u = dynamics_of(robot).derivatives(res.x0, res.u0).g_u
    b = np.vstack([res.U.T @ g_u, np.zeros((tab.n_force, robot.nu))])
    dt = 1.0 / tab.rate
    term, gamma = b * dt, b * dt
    for k in range(1, 20):
        term = res.A @ term * dt / (k + 1)
        gamma = gamma + term
    np.testing.assert_allclose(tab.gamma[0], gamma, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(tab.phi[0], scipy.linalg.expm(res.A * dt), rtol=1e-10, atol=1e-13)


def test_estimation_error_decays_on_the_linear_model(five_bar, fixed_export):
    # the plant is the filter's own linear model, without noise, in the LQG loop with the
    # fixed-point law (the upright pose is open-loop unstable): the C filter's error
    # z_true - z_hat follows (I - L C) Phi and falls from a wrong start
    from parallel_lqr.lqr import FixedPointLQR

    export, compiled = fixed_export
    tab = export.estimator
    gain = FixedPointLQR(five_bar, holding_equilibrium(five_bar, "upright")).result.G
    phi, gamma, c = tab.phi[0], tab.gamma[0], tab.c[0]
    rng = np.random.default_rng(2)
    z_true = np.concatenate([1e-3 * rng.standard_normal(tab.n_error), [3.0] * tab.n_force])
    compiled.reset(tab.states[0])
    errors, du = [], None
    for k in range(600):
        if du is not None:
            z_true = phi @ z_true + gamma @ du
        y = tab.readings[0] + c @ z_true
        code, x_hat = compiled.step(k / tab.rate, y, None if du is None else tab.actions[0] + du)
        assert code == OK
        errors.append(np.linalg.norm(compiled.state[tab.nx :] - z_true))
        du = -gain @ (x_hat - tab.states[0])
    assert errors[-1] < 1e-8 * errors[0]  # then it reaches the rounding floor, ~1e-12
    rho = np.abs(np.linalg.eigvals((np.eye(tab.n_filter) - tab.gains[0] @ c) @ phi)).max()
    assert rho < 1.0
    # no slower than the error dynamics' spectral radius, up to a transient factor
    bound = 100 * rho ** np.arange(len(errors)) * errors[0]
    assert (np.array(errors) <= bound).all()


class _Shadow:
    """The Python filter closes the loop; the C filter sees the same noise-free readings."""

    name = "shadow"

    def __init__(self, python, compiled):
        self.python, self.compiled, self.sensors = python, compiled, python.sensors
        self.gap = 0.0

    def reset(self, x0, t=0.0):
        self.compiled.reset(x0, t)
        return self.python.reset(x0, t)

    def measure(self, x, t, rng):
        return self.sensors.h(x)

    def update(self, t, y, u):
        x_py = self.python.update(t, y, u)
        x_c = self.compiled.update(t, y, u)
        self.gap = max(self.gap, float(np.abs(x_py - x_c).max()))
        return x_py


def test_the_linear_filter_follows_the_python_filter_to_second_order(
    five_bar, kalman, fixed_export
):
    # the real (nonlinear) plant starts a distance delta from the fixed point: the two
    # filters' estimates part by O(delta^2), a tenfold smaller delta a hundredfold
    from parallel_lqr.lqr import FixedPointLQR
    from parallel_lqr.simulation import SimulationOptions, simulate

    eq = holding_equilibrium(five_bar, "upright")
    law = FixedPointLQR(five_bar, eq)
    direction = np.random.default_rng(4).standard_normal(five_bar.nx)
    gaps = []
    for delta in (1e-3, 1e-4):
        x0 = five_bar.project_state(eq.x + delta * direction)
        shadow = _Shadow(kalman, fixed_export[1])
        res = simulate(five_bar, law, x0, 0.5, SimulationOptions(), estimator=shadow)
        assert res.diverged_at is None
        gaps.append(shadow.gap / delta)
    kalman.reset(eq.x)
    assert gaps[0] < 0.05
    assert gaps[1] < 0.2 * gaps[0]


# ------------------------------------------------------------- codes and memory
def test_non_finite_inputs_leave_the_filter_state_untouched(fixed_export, throw_export):
    for compiled, tab in (
        (fixed_export[1], fixed_export[0].estimator),
        (throw_export[2], throw_export[1].estimator),
    ):
        compiled.reset(tab.states[0], float(tab.times[0]))
        compiled.step(float(tab.times[0]), tab.readings[0] + 1e-3, None)
        before = compiled.state.copy()
        y = tab.readings[0].copy()
        y[0] = np.nan
        assert compiled.step(float(tab.times[0]) + 1e-3, y, tab.actions[0])[0] == NOT_FINITE
        u = tab.actions[0].copy()
        u[-1] = np.inf
        assert compiled.step(float(tab.times[0]) + 1e-3, tab.readings[0], u)[0] == NOT_FINITE
        np.testing.assert_array_equal(compiled.state, before)
    compiled, tab = throw_export[2], throw_export[1].estimator
    assert compiled.step(np.nan, tab.readings[0], None)[0] == NOT_FINITE
    with pytest.raises(FloatingPointError, match="not finite"):
        compiled.update(0.0, np.full(tab.ny, np.nan), None)


def test_header_documents_the_memory_layout_and_what_the_linear_filter_gives_up(fixed_export):
    export = fixed_export[0]
    header = export.header.read_text()
    assert "x_hat points to PLQR_EST_NSTATE = 13 doubles" in header
    assert "x_hat[8 .. 12)  e = U_k^T (x (-) x_ref,k)" in header
    assert "x_hat[12 .. 13)  f, the estimated end-effector force [N]" in header
    assert "#define PLQR_EST_NSTATE 13" in header
    assert "y[  0]  angle:q1" in header and "sigma 0.0001" in header
    assert "What this linear filter gives up" in header
    assert "not\n *   on the loop-closure manifold" in header
    assert (
        "int plqr_estimator_update(double t, const double *y, const double *u_applied, double *x_hat);"
        in header
    )


def test_estimator_source_needs_only_math_h_and_holds_no_mutable_state(fixed_export, throw_export):
    for export in (fixed_export[0], throw_export[1]):
        source = export.source.read_text()
        assert re.findall(r"#include [<\"]([^>\"]+)", source) == ["plqr_estimator.h", "math.h"]
        for line in source.splitlines():
            if re.match(r"\s*static\s", line):
                assert re.match(r"\s*static (const|int|void|double) ", line), line
                if re.match(r"\s*static (int|void|double) ", line):
                    assert "(" in line, line
            if re.match(r"(const )?(double|char|int)\b.*=", line):
                assert line.startswith("const "), line  # public tables are const too
        assert not re.search(r"\b(malloc|calloc|realloc|free|printf)\b", source)


def test_estimator_code_is_clean_under_strict_warnings(fixed_export, tmp_path):
    strict = ("-Wextra", "-pedantic", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes")
    export = fixed_export[0]
    compile_c([export.source], tmp_path / "est.o", shared=False, extra=("-c", *strict))


def test_law_and_estimator_headers_go_into_one_program(five_bar, kalman, tmp_path):
    from parallel_lqr.export import export_c
    from parallel_lqr.lqr import FixedPointLQR

    export_c(FixedPointLQR(five_bar, holding_equilibrium(five_bar, "upright")), tmp_path)
    export_estimator_c(kalman, tmp_path)
    main = tmp_path / "main.c"
    main.write_text(
        '#include "plqr_law.h"\n#include "plqr_estimator.h"\n'
        "int main(void) { double x[PLQR_EST_NSTATE], u[PLQR_NU];\n"
        "  plqr_estimator_reset(0.0, plqr_estimator_start, x);\n"
        "  return plqr_control(0.0, x, u) + (PLQR_NX != PLQR_EST_NX); }\n"
    )
    exe = compile_c(
        [main, tmp_path / "plqr_law.c", tmp_path / "plqr_estimator.c"],
        tmp_path / "both",
        shared=False,
        extra=(f"-I{tmp_path}",),
    )
    assert subprocess.run([str(exe)], check=False).returncode == 0


# ------------------------------------------------------------- refusals
def test_on_a_ball_joint_robot_the_c_filter_equals_python_and_its_group_ops_pinocchio(tmp_path):
    # the RSSR linkage (a ball joint, nq 6, nv 5) on its crank's encoder: x ⊖ x_ref and
    # x_ref ⊕ U e on the quaternion, in C and in the Python reference, bit for bit;
    # both equal Pinocchio's difference and integrate to 1e-12
    import pinocchio as pin

    from parallel_lqr.export.estimator import _difference, _integrate

    robot = load_robot(ROOT / "tests" / "data" / "rssr" / "rssr_coupled.yaml")
    eq = holding_equilibrium(robot, "rest")
    export = export_estimator_c(SteadyStateKalman(robot, eq, sensors="actuated"), tmp_path)
    tab = export.estimator
    assert robot.nq != robot.nv and "#define PLQR_EST_NDX 10" in export.header.read_text()
    compiled = load_compiled_estimator(tmp_path)
    rng = np.random.default_rng(6)
    n = 500
    ys = tab.readings[0] + 1e-2 * rng.standard_normal((n, tab.ny))
    us = tab.actions[0] + rng.standard_normal((n, tab.nu))
    x0 = robot.state_integrate(eq.x, 0.05 * rng.standard_normal(robot.ndx))
    a, b, za, zb, _ = _run_both(tab, compiled, np.arange(n) / tab.rate, ys, us, x0, 0.0)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(za, zb)
    assert np.abs(za).max() > 1e-3  # the filter moved: the group operations were exercised
    for _ in range(200):
        x = robot.state_integrate(eq.x, rng.standard_normal(robot.ndx))
        dx = _difference(tab, x, eq.x)
        np.testing.assert_allclose(dx, robot.state_difference(eq.x, x), rtol=0, atol=1e-12)
        q = _integrate(tab, eq.x, dx)[: robot.nq]
        np.testing.assert_allclose(
            q, pin.integrate(robot.model, eq.x[: robot.nq], dx[: robot.nv]), rtol=0, atol=1e-12
        )


def test_other_estimators_are_refused(five_bar):
    from parallel_lqr.naive import NaiveEstimator

    with pytest.raises(ExportError, match="cannot export a NaiveEstimator"):
        exported_estimator(NaiveEstimator(five_bar, "actuated"))


def test_the_compiled_filter_needs_a_reset_and_a_reading_per_sample(fixed_export, tmp_path):
    export, compiled = fixed_export
    fresh = load_compiled_estimator(export.header.parent)
    with pytest.raises(ExportError, match="reset the compiled estimator"):
        fresh.update(0.0, np.zeros(2), None)
    fresh.reset(export.estimator.states[0])
    with pytest.raises(ExportError, match="runs once per sensor sample"):
        fresh.update(0.0005, None, None)
    with pytest.raises(ExportError, match="its sensors to simulate readings"):
        fresh.measure(export.estimator.states[0], 0.0, np.random.default_rng(0))
    with pytest.raises(ExportError, match=r"expected a reading of shape \(2,\)"):
        fresh.step(0.0, np.zeros(3), None)
    with pytest.raises(ExportError, match="no plqr_estimator.h here"):
        load_compiled_estimator(tmp_path)


# ------------------------------------------------------------- command line
def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *args], capture_output=True, text=True, cwd=ROOT
    )


def test_export_command_writes_the_estimator_beside_the_law(tmp_path):
    proc = _cli("export", "five_bar", "--c", str(tmp_path), "--sensors", "actuated", "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["estimator"]["sensors"] == ["angle:q1", "angle:q5"]
    assert summary["estimator"]["kind"] == "fixed_point"
    assert summary["estimator"]["n_state"] == 13
    assert load_compiled_estimator(tmp_path).kind == "fixed_point"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--mjcf", "{tmp}/r.xml", "--sensors", "actuated"), "give --c DIR"),
        (("--c", "{tmp}", "--sensors", "actuated", "--estimator", "naive"), "has no C export"),
        (("--c", "{tmp}", "--sensors", "{tmp}/none.yaml"), "none.yaml"),
    ],
)
def test_export_estimator_bad_input_is_one_line_and_exit_2(args, message, tmp_path):
    proc = _cli("export", "five_bar", *(a.format(tmp=tmp_path) for a in args))
    assert proc.returncode == 2, proc.stderr
    assert re.search(message, proc.stderr), proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "plqr_law.h").exists()  # a refusal writes nothing


def test_the_timing_loop_runs_the_compiled_filter(fixed_export):
    from parallel_lqr.export.timing import time_c_estimator

    export = fixed_export[0]
    tab = export.estimator
    n = 64
    mean, best = time_c_estimator(
        export.header.parent,
        np.arange(n) / tab.rate,
        np.repeat(tab.readings, n, axis=0),
        np.repeat(tab.actions, n, axis=0),
        repeats=2,
        rounds=2,
    )
    assert mean.shape == best.shape == (2,) and (best > 0).all() and (mean >= best).all()
    with pytest.raises(ExportError, match="timing samples"):
        time_c_estimator(export.header.parent, np.zeros(2), np.zeros((2, 5)), np.zeros((2, 2)))


SHIPPED = sorted((ROOT / "robots").glob("*/*.yaml"))
SHIPPED = [p for p in SHIPPED if p.stem == p.parent.name] + [
    ROOT / "robots" / "five_bar" / "gepetto" / "robot.yaml"
]


@pytest.mark.parametrize("path", SHIPPED, ids=[p.parent.name + "/" + p.stem for p in SHIPPED])
def test_estimator_export_works_for_every_shipped_robot(path, tmp_path):
    # one encoder (four-bar, double pendulum) to five (Cassie's leg): the C filter
    # equals its Python reference bit for bit on each robot's default sensors
    robot = load_robot(path)
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    export = export_estimator_c(
        SteadyStateKalman(robot, holding_equilibrium(robot, pose)), tmp_path
    )
    tab = export.estimator
    compiled = load_compiled_estimator(tmp_path)
    rng = np.random.default_rng(5)
    n = 300
    times = np.arange(n) / tab.rate
    ys = tab.readings[0] + 1e-3 * rng.standard_normal((n, tab.ny))
    us = tab.actions[0] + rng.standard_normal((n, tab.nu))
    a, b, za, zb, codes = _run_both(tab, compiled, times, ys, us, tab.states[0], 0.0)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(za, zb)
    assert all(c == (OK, OK) for c in codes)
