"""The C export: the compiled law equals the Python law, on the manifold and off the schedule.

Every export is compiled with the system C compiler as ``cc -std=c99 -O2 -Wall -Werror``.
"Equal" means to 1e-12 relative to the size of the terms summed (|u0| + |G| |x ⊖ x0|),
and on robots whose configuration is a vector space, bit for bit: the Python laws sum
G (x ⊖ x0) in index order (parallel_lqr.linalg.index_order), as the C code does.  On
Lie-group joints the C quaternion difference may differ from Pinocchio's by an ulp.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from parallel_lqr import ControllerError, ExportError, load_robot
from parallel_lqr.export import (
    AFTER_END,
    BEFORE_START,
    NOT_FINITE,
    OK,
    compile_c,
    export_c,
    exported_law,
    joint_segments,
    load_compiled,
)
from parallel_lqr.export.codegen import difference_code, interpolate_code
from parallel_lqr.export.design import export_robot
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, paper_disturbances, simulate
from parallel_lqr.track import TrackOptions, track_run
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

ROOT = Path(__file__).resolve().parents[1]
THROW = ROOT / "robots" / "five_bar" / "throw.npz"
CASSIE = ROOT / "robots" / "cassie_leg" / "cassie_leg.yaml"
CASSIE_PLAN = ROOT / "robots" / "cassie_leg" / "plan.npz"
SHIPPED = sorted((ROOT / "robots").glob("*/*.yaml"))
SHIPPED = [p for p in SHIPPED if p.stem == p.parent.name] + [
    ROOT / "robots" / "five_bar" / "gepetto" / "robot.yaml"
]
RTOL = 1e-12


def assert_same_action(u_c, u_py, scale, *, exact=False):
    u_c, u_py, scale = np.atleast_2d(u_c), np.atleast_2d(u_py), np.atleast_2d(scale)
    err = np.abs(u_c - u_py) / scale
    assert np.all(np.isfinite(u_c))
    assert err.max() <= RTOL, f"largest relative difference {err.max():.3g}"
    if exact:
        assert np.array_equal(u_c, u_py), f"{np.count_nonzero(u_c != u_py)} actions differ"


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def fixed(five_bar):
    return FixedPointLQR(five_bar, holding_equilibrium(five_bar, "upright"))


@pytest.fixture(scope="module")
def fixed_c(fixed, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fixed")
    export_c(fixed, folder)
    return load_compiled(folder)


@pytest.fixture(scope="module")
def throw():
    return Trajectory.load(THROW)


@pytest.fixture(scope="module")
def tracking(five_bar, throw):
    return TrajectoryLQR(five_bar, throw)


@pytest.fixture(scope="module")
def tracking_c(tracking, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tracking")
    export_c(tracking, folder)
    return load_compiled(folder)


def _trajectory_scale(law: TrajectoryLQR, x: np.ndarray, t: float) -> np.ndarray:
    k, w = law.reference.locate(t)
    x0, u0 = law.reference.at(t)
    g = law.result.G
    gain = g[k] + w * (g[k + 1] - g[k])
    return np.abs(u0) + np.abs(gain) @ np.abs(x - x0)


# ------------------------------------------------------------- same law
def test_fixed_point_law_in_c_equals_python_on_10000_states_near_the_fixed_point(fixed, fixed_c):
    rng = np.random.default_rng(0)
    x0, u0, g = fixed.result.x0, fixed.result.u0, fixed.result.G
    for scale in (1e-6, 1e-3, 0.1):
        xs = x0 + scale * rng.standard_normal((10_000 // 3 + 1, x0.size))
        u_py = np.array([fixed(x) for x in xs])
        u_c = np.array([fixed_c(x) for x in xs])
        assert_same_action(u_c, u_py, np.abs(u0) + np.abs(xs - x0) @ np.abs(g).T, exact=True)


def test_fixed_point_law_in_c_returns_the_holding_action_at_the_fixed_point(fixed, fixed_c):
    code, u = fixed_c.control(fixed.result.x0, 0.0)
    assert code == OK
    assert np.array_equal(u, fixed.result.u0)


def test_trajectory_law_in_c_equals_python_on_10000_states_along_the_throw(
    tracking, tracking_c, throw
):
    rng = np.random.default_rng(1)
    ts = rng.uniform(throw.times[0], throw.times[-1], 10_000)
    for t in ts:
        x = throw.at(t)[0] + 0.02 * rng.standard_normal(throw.nx)
        scale = _trajectory_scale(tracking, x, t)
        assert_same_action(tracking_c(x, t), tracking(x, t), scale, exact=True)


def test_trajectory_law_in_c_equals_python_at_every_knot_and_midpoint(tracking, tracking_c, throw):
    rng = np.random.default_rng(2)
    mids = 0.5 * (throw.times[1:] + throw.times[:-1])
    for t in np.concatenate([throw.times, mids]):
        x = throw.at(t)[0] + 0.01 * rng.standard_normal(throw.nx)
        scale = _trajectory_scale(tracking, x, t)
        assert_same_action(tracking_c(x, t), tracking(x, t), scale, exact=True)


def test_at_the_knots_on_the_reference_the_c_law_gives_the_reference_action(tracking_c, throw):
    for t, x, u_ref in zip(throw.times, throw.states, throw.actions, strict=True):
        code, u = tracking_c.control(x, t)
        assert code == OK
        assert_same_action(u, u_ref, np.maximum(np.abs(u_ref), 1e-300))


def test_trajectory_law_on_non_uniform_knots_searches_as_python(five_bar, throw, tmp_path):
    # every other knot removed at random: the Python law then searches instead of dividing
    rng = np.random.default_rng(3)
    keep = np.sort(np.concatenate([[0, throw.times.size - 1], rng.choice(throw.times.size, 400)]))
    keep = np.unique(keep)
    ref = Trajectory(throw.times[keep], throw.states[keep], throw.actions[keep])
    assert not ref._uniform
    law = TrajectoryLQR(five_bar, ref)
    export_c(law, tmp_path)
    assert "searchsorted" in (tmp_path / "plqr_law.c").read_text()
    c_law = load_compiled(tmp_path)
    for t in np.concatenate([ref.times, rng.uniform(ref.times[0], ref.times[-1], 2000)]):
        x = ref.at(t)[0] + 0.01 * rng.standard_normal(ref.nx)
        assert_same_action(c_law(x, t), law(x, t), _trajectory_scale(law, x, t))


def test_discrete_time_design_exports_its_own_gain(five_bar, tmp_path):
    law = FixedPointLQR(five_bar, holding_equilibrium(five_bar, "home"), rate=500.0)
    export_c(law, tmp_path)
    header = (tmp_path / "plqr_law.h").read_text()
    assert "#define PLQR_RATE_HZ 500.0" in header
    c_law = load_compiled(tmp_path)
    x = law.result.x0 + 0.01
    assert_same_action(c_law(x), law(x), np.abs(law.result.u0) + np.abs(law.result.G).sum(1) * 0.01)


# ------------------------------------------------------------- codes
def test_times_outside_the_schedule_give_their_codes_and_hold_the_end_knots(
    tracking, tracking_c, throw
):
    x = throw.states[0] + 0.01
    for t, expected in (
        (-1.0, BEFORE_START),
        (throw.times[0], OK),
        (throw.times[-1], OK),
        (throw.times[-1] + 1e-9, AFTER_END),
        (50.0, AFTER_END),
        (np.inf, AFTER_END),
        (-np.inf, BEFORE_START),
    ):
        code, u = tracking_c.control(x, t)
        assert code == expected, t
        assert_same_action(u, tracking(x, t), _trajectory_scale(tracking, x, t))


def test_non_finite_inputs_give_not_finite_and_leave_u_unwritten(tracking_c, fixed_c, throw):
    ffi = tracking_c._ffi
    for law, t in ((tracking_c, 1.0), (fixed_c, 0.0)):
        for bad in (np.nan, np.inf, -np.inf):
            for i in (0, law.nx - 1):
                x = throw.states[100].copy()
                x[i] = bad
                u = np.full(law.nu, 1234.5)
                code = law._fn(t, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", u))
                assert code == NOT_FINITE
                assert np.all(u == 1234.5)
                assert np.all(np.isnan(law(x, t)))
    code, _ = tracking_c.control(throw.states[0], np.nan)
    assert code == NOT_FINITE
    code, u = fixed_c.control(throw.states[0], np.nan)  # the fixed point ignores t
    assert code == OK and np.all(np.isfinite(u))


def test_compiled_law_refuses_a_state_of_the_wrong_size(fixed_c):
    with pytest.raises(ExportError, match=r"expected a state of shape \(8,\)"):
        fixed_c(np.zeros(7))


# ------------------------------------------------------------- the files
def test_header_names_the_robot_joints_units_and_codes(fixed, tmp_path):
    export = export_c(fixed, tmp_path, info=("pose 'upright'",))
    header = export.header.read_text()
    for text in (
        '#define PLQR_ROBOT_NAME "five_bar"',
        "#define PLQR_NX 8",
        "#define PLQR_NU 2",
        "#define PLQR_NOT_FINITE 3",
        "int plqr_control(double t, const double *x, double *u);",
        "q:q1",
        "v:q4",
        "[rad/s]",
        "[N m]",
        "pose 'upright'",
    ):
        assert text in header, text


def test_source_needs_only_math_h_and_holds_no_mutable_state(tracking, tmp_path):
    source = export_c(tracking, tmp_path).source.read_text()
    includes = re.findall(r"#include [<\"]([^>\"]+)", source)
    assert includes == ["plqr_law.h", "math.h"]
    for line in source.splitlines():
        if re.match(r"\s*static\s", line):
            assert re.match(r"\s*static (const|int|void|double) ", line), line
            if re.match(r"\s*static (int|void|double) ", line):
                assert "(" in line, line  # a function, not a variable
    assert not re.search(r"\b(malloc|calloc|realloc|free|printf)\b", source)


def test_generated_code_is_clean_under_strict_warnings_and_as_cpp(tracking, coupled, tmp_path):
    eq = holding_equilibrium(coupled, "rest")
    ball = TrajectoryLQR(coupled, Trajectory.constant(eq.x, eq.u, 0.02, 0.01))
    for name, law in (("five_bar", tracking), ("ball", ball)):
        export = export_c(law, tmp_path / name)
        strict = ("-Wextra", "-pedantic", "-Wshadow", "-Wstrict-prototypes", "-Wmissing-prototypes")
        compile_c([export.source], tmp_path / f"{name}.o", shared=False, extra=("-c", *strict))
        if shutil.which("c++") is None:
            continue  # the C++ check needs a C++ compiler; the C one ran above
        cpp = subprocess.run(
            [
                "c++",
                "-x",
                "c++",
                "-std=c++11",
                "-Wall",
                "-Werror",
                "-c",
                str(export.source),
                "-o",
                str(tmp_path / f"{name}_cpp.o"),
            ],
            capture_output=True,
            text=True,
        )
        assert cpp.returncode == 0, cpp.stderr


def test_numbers_are_written_exactly(tracking, tmp_path):
    source = export_c(tracking, tmp_path).source.read_text()
    block = source.split("plqr_gains[")[1].split("};")[0]
    numbers = np.array(re.findall(r"-?\d+\.\d*(?:e[-+]?\d+)?|-?\d+e[-+]?\d+", block.split("=")[1]))
    assert np.array_equal(numbers.astype(float), tracking.result.G.ravel())


def test_prefix_renames_every_c_symbol(fixed, tmp_path):
    export = export_c(fixed, tmp_path, prefix="arm_a")
    assert export.header.name == "arm_a_law.h"
    assert "int arm_a_control(" in export.header.read_text()
    law = load_compiled(tmp_path, prefix="arm_a")
    assert np.array_equal(law(fixed.result.x0), fixed.result.u0)
    with pytest.raises(ExportError, match="expected a lower-case C identifier"):
        export_c(fixed, tmp_path, prefix="Bad-Name")


def test_load_compiled_refuses_a_folder_without_an_export(tmp_path):
    with pytest.raises(ExportError, match="no plqr_law.h here"):
        load_compiled(tmp_path)


def test_load_compiled_reports_a_missing_compiler(fixed, tmp_path, monkeypatch):
    export_c(fixed, tmp_path)
    monkeypatch.setenv("CC", "no-such-cc-here")
    with pytest.raises(ExportError, match="no C compiler: 'no-such-cc-here'"):
        load_compiled(tmp_path)


def test_load_compiled_reports_compiler_errors(fixed, tmp_path):
    export = export_c(fixed, tmp_path)
    export.source.write_text(export.source.read_text() + "\nint unused_and_broken(void) { x }\n")
    with pytest.raises(ExportError, match="C compilation failed"):
        load_compiled(tmp_path)


def test_export_refuses_a_file_as_folder(fixed, tmp_path):
    target = tmp_path / "a_file"
    target.write_text("mine")
    with pytest.raises(ExportError, match="exists and is not a directory"):
        export_c(fixed, target)
    assert target.read_text() == "mine"


def test_export_refuses_other_controllers(five_bar):
    from parallel_lqr.ct import ComputedTorque

    with pytest.raises(ExportError, match="expected a FixedPointLQR or a TrajectoryLQR"):
        exported_law(ComputedTorque(five_bar, holding_equilibrium(five_bar, "home").x))


# ------------------------------------------------- a trajectory law for a rate
def _header_text(path: Path) -> str:
    """The header with its comment lines joined, so that a phrase can be found across them."""
    return " ".join(path.read_text().replace("\n *", " ").split())


@pytest.fixture(scope="module")
def cassie_sampled(tmp_path_factory):
    """Cassie's shipped plan exported for a 1 kHz controller, with the Python law of that rate."""
    robot = load_robot(CASSIE)
    plan = Trajectory.load(CASSIE_PLAN)
    folder = tmp_path_factory.mktemp("cassie_sampled")
    export, summary = export_robot(robot, folder, trajectory=plan, rate=1000.0)
    law = TrajectoryLQR(robot, plan, rate=1000.0)
    return robot, plan, law, export, summary, load_compiled(folder)


def test_trajectory_export_for_a_rate_keeps_the_discrete_gains_of_the_python_law(cassie_sampled):
    robot, plan, law, export, summary, _ = cassie_sampled
    assert law.discrete and summary["gains"] == "discrete" and summary["rate"] == 1000.0
    assert summary["fastest_pole"] == law.fastest_pole > 0.1 * 1000.0
    np.testing.assert_array_equal(export.law.gains, law.result.G)
    assert export.law.discrete and export.law.rate == 1000.0
    header = _header_text(export.header)
    assert "Discrete-time design for a controller at 1000 Hz" in header
    assert "zero-order hold, knots every 1 ms" in header
    assert "#define PLQR_RATE_HZ 1000.0" in header and "#define PLQR_DISCRETE 1" in header


def test_trajectory_law_for_a_rate_in_c_equals_python_bit_for_bit_along_cassies_plan(
    cassie_sampled,
):
    robot, plan, law, _, _, c_law = cassie_sampled
    rng = np.random.default_rng(5)
    mids = 0.5 * (plan.times[1:] + plan.times[:-1])
    ts = np.concatenate([plan.times[::7], mids[::11], rng.uniform(-0.01, 3.01, 2000)])
    for t in ts:
        x = plan.at(t)[0] + 0.01 * rng.standard_normal(robot.nx)
        assert_same_action(c_law(x, t), law(x, t), _trajectory_scale(law, x, t), exact=True)


def test_cassies_exported_law_for_1_khz_tracks_where_the_continuous_export_diverges(
    cassie_sampled, tmp_path
):
    robot, plan, law, _, _, c_law = cassie_sampled
    rng = np.random.default_rng(6)
    x0 = robot.state_integrate(plan.states[0], 1e-3 * rng.standard_normal(robot.ndx))
    options = SimulationOptions(rate=1000.0, raise_on_divergence=False)
    runs = [simulate(robot, ctrl, x0, 0.3, options) for ctrl in (law, c_law)]
    assert runs[0].diverged_at is None
    np.testing.assert_array_equal(runs[0].states, runs[1].states)  # the same law, bit for bit
    ref = np.array([plan.at(t)[0] for t in runs[1].times])
    errors = np.abs(runs[1].states[:, : robot.nq] - ref[:, : robot.nq]).max(axis=1)
    assert errors[-1] < errors[0] and errors.max() < 1e-2  # [rad]
    # what the export wrote before it took the rate: the continuous gains, lost in ms
    export_robot(robot, tmp_path, trajectory=plan)
    continuous = simulate(robot, load_compiled(tmp_path), x0, 0.3, options)
    assert continuous.diverged_at is not None and continuous.diverged_at < 0.05


def test_the_throw_exported_for_1_khz_keeps_its_continuous_gains_bit_for_bit(
    five_bar, throw, tracking, tmp_path
):
    export, summary = export_robot(five_bar, tmp_path, trajectory=throw, rate=1000.0)
    assert summary["gains"] == "continuous" and not export.law.discrete
    np.testing.assert_array_equal(export.law.gains, tracking.result.G)
    header = _header_text(export.header)
    assert "Continuous-time design, kept for a controller at 1000 Hz" in header
    assert "#define PLQR_DISCRETE 0" in header


@pytest.mark.parametrize("rate", [0.0, -1.0, float("inf"), float("nan")])
def test_trajectory_export_refuses_a_rate_that_is_not_positive_and_finite(
    five_bar, throw, rate, tmp_path
):
    with pytest.raises(ControllerError, match="rate must be a positive number of Hz"):
        export_robot(five_bar, tmp_path, trajectory=throw, rate=rate)
    assert not any(tmp_path.iterdir())  # nothing written


# ------------------------------------------------------------- every robot
@pytest.mark.parametrize("path", SHIPPED, ids=[p.parent.name + "/" + p.stem for p in SHIPPED])
def test_export_works_for_every_shipped_robot(path, tmp_path):
    robot = load_robot(path)
    export, summary = export_robot(robot, tmp_path / "fixed")
    law = load_compiled(tmp_path / "fixed")
    ctrl = FixedPointLQR(robot, holding_equilibrium(robot, summary["pose"]))
    rng = np.random.default_rng(4)
    for _ in range(200):
        x = ctrl.result.x0 + 0.01 * rng.standard_normal(robot.nx)
        scale = np.abs(ctrl.result.u0) + np.abs(ctrl.result.G) @ np.abs(x - ctrl.result.x0)
        assert_same_action(law(x), ctrl(x), scale, exact=robot.nq == robot.nv)
    # a short held reference exercises the trajectory law on the same robot (the light
    # Cassie foot needs heavier action weights there, as in test_robots)
    ref = Trajectory.constant(ctrl.result.x0, ctrl.result.u0, 0.05, 0.001)
    weights = {"k_u": 200.0} if path.parent.name == "cassie_leg" else {}
    tracking = TrajectoryLQR(robot, ref, **weights)
    export_c(tracking, tmp_path / "tracking")
    c_tracking = load_compiled(tmp_path / "tracking")
    for t in rng.uniform(-0.01, 0.06, 50):
        x = ref.states[0] + 0.01 * rng.standard_normal(robot.nx)
        scale = _trajectory_scale(tracking, x, t)
        assert_same_action(c_tracking(x, t), tracking(x, t), scale, exact=robot.nq == robot.nv)


# ------------------------------------------------------------- Lie groups
def _lie_model() -> pin.Model:
    """A chain with every joint kind the generator knows: revolute, prismatic and
    spherical (nq 4, nv 3)."""
    model = pin.Model()
    parent = 0
    for i, joint in enumerate(
        [pin.JointModelRZ(), pin.JointModelSpherical(), pin.JointModelPX(), pin.JointModelRY()]
        + [pin.JointModelSpherical(), pin.JointModelRX()]
    ):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    return model


_DIFF_MAIN = r"""#include <math.h>
#include <stdio.h>
%(helpers)s
static void lie_difference(const double *x, const double *x0, double *dx)
{
    int i;
%(body)s
}
static void lie_interpolate(const double *a, const double *b, double w, double *x0)
{
    int i;
%(interpolate)s
}
int main(void)
{
    double x[%(nx)d], x0[%(nx)d], xi[%(nx)d], dx[%(ndx)d], w;
    int i;
    while (fread(x0, sizeof x0, 1, stdin) == 1 && fread(x, sizeof x, 1, stdin) == 1
           && fread(&w, sizeof w, 1, stdin) == 1) {
        lie_difference(x, x0, dx);
        for (i = 0; i < %(ndx)d; ++i) printf("%%.17g\n", dx[i]);
        lie_interpolate(x0, x, w, xi);
        for (i = 0; i < %(nx)d; ++i) printf("%%.17g\n", xi[i]);
    }
    return 0;
}
"""


def test_c_difference_and_interpolation_equal_pinocchio_on_lie_group_joints(tmp_path):
    from parallel_lqr.export.codegen import _QUAT, _QUAT_INTEGRATE, _QUAT_INTERPOLATE

    pin.seed(5)  # Pinocchio's random models and configurations, reproducible
    model = _lie_model()
    segments = joint_segments(model)
    assert {s.kind for s in segments} == {"vector", "spherical"}
    helpers = (_QUAT + _QUAT_INTEGRATE + _QUAT_INTERPOLATE).format(p="lie")
    source = _DIFF_MAIN % {
        "helpers": helpers,
        "body": difference_code(segments, model.nq, model.nv, "lie"),
        "interpolate": interpolate_code(segments, model.nq, model.nv, "lie"),
        "nx": model.nq + model.nv,
        "ndx": 2 * model.nv,
    }
    (tmp_path / "diff.c").write_text(source)
    exe = compile_c([tmp_path / "diff.c"], tmp_path / "diff", shared=False)
    rng = np.random.default_rng(5)
    pairs, expected, interpolated = [], [], []
    for i in range(2000):
        q0 = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        # near q0 (small differences), anywhere, and near half a turn of the quaternions
        step = [1e-6, 0.3, 3.0][i % 3] * rng.standard_normal(model.nv)
        q = pin.integrate(model, q0, step)
        v0, v = rng.standard_normal(model.nv), rng.standard_normal(model.nv)
        w = rng.uniform()
        pairs += [np.concatenate([q0, v0]), np.concatenate([q, v]), [w]]
        expected.append(np.concatenate([pin.difference(model, q0, q), v - v0]))
        interpolated.append(np.concatenate([pin.interpolate(model, q0, q, w), v0 + w * (v - v0)]))
    proc = subprocess.run(
        [str(exe)], input=np.concatenate(pairs).tobytes(), capture_output=True, check=True
    )
    got = np.array(proc.stdout.split(), dtype=float).reshape(len(expected), -1)
    n = 2 * model.nv
    expected, interpolated = np.array(expected), np.array(interpolated)
    assert np.abs(got[:, :n] - expected).max() <= RTOL * max(1.0, np.abs(expected).max())
    # interpolated configurations compared as rotations (a quaternion and its opposite agree)
    for x_c, x_py in zip(got[:, n:], interpolated, strict=True):
        gap = pin.difference(model, x_py[: model.nq], x_c[: model.nq])
        assert np.abs(gap).max() <= RTOL
        assert np.abs(x_c[model.nq :] - x_py[model.nq :]).max() <= RTOL * max(
            1.0, np.abs(x_py).max()
        )


@pytest.fixture(scope="module")
def coupled():
    """The RSSR linkage with two ball joints (tests/data/rssr, issue 14)."""
    return load_robot(ROOT / "tests" / "data" / "rssr" / "rssr_coupled.yaml")


def test_laws_on_a_ball_joint_robot_equal_python_in_c(coupled, tmp_path):
    eq = holding_equilibrium(coupled, "rest")
    fixed = FixedPointLQR(coupled, eq)
    export_c(fixed, tmp_path / "fixed")
    assert "quaternion_difference" in (tmp_path / "fixed" / "plqr_law.c").read_text()
    c_fixed = load_compiled(tmp_path / "fixed")
    rng = np.random.default_rng(6)
    for _ in range(500):
        dx = 0.05 * rng.standard_normal(coupled.ndx)
        x = coupled.state_integrate(eq.x, dx)
        d = coupled.state_difference(eq.x, x)
        scale = np.abs(eq.u) + np.abs(fixed.result.G) @ np.abs(d)
        assert_same_action(c_fixed(x), fixed(x), scale)
    # a moving reference: the held robot driven by an extra sinusoidal torque
    swing = simulate(coupled, lambda x, t: fixed(x, t) + 0.05 * np.sin(4 * np.pi * t), eq.x, 0.5)
    ref = Trajectory(swing.times, swing.states, swing.actions)
    tracking = TrajectoryLQR(coupled, ref)
    export_c(tracking, tmp_path / "tracking")
    assert "quaternion_interpolate" in (tmp_path / "tracking" / "plqr_law.c").read_text()
    c_tracking = load_compiled(tmp_path / "tracking")
    g = tracking.result.G
    for t in np.concatenate([ref.times[::10], rng.uniform(-0.01, 0.51, 500)]):
        k, w = ref.locate(t)
        x_ref = coupled.state_interpolate(ref.states[k], ref.states[k + 1], w)
        x = coupled.state_integrate(x_ref, 0.02 * rng.standard_normal(coupled.ndx))
        gain = g[k] + w * (g[k + 1] - g[k])
        u0 = ref.actions[k] + w * (ref.actions[k + 1] - ref.actions[k])
        scale = np.abs(u0) + np.abs(gain) @ np.abs(coupled.state_difference(x_ref, x))
        assert_same_action(c_tracking(x, t), tracking(x, t), scale)


@pytest.mark.parametrize("joint", [pin.JointModelFreeFlyer(), pin.JointModelRUBZ()])
def test_joint_types_without_c_difference_are_refused(joint):
    # an unbounded revolute's (cos, sin) is left out on purpose: Pinocchio's difference
    # returned 0 for steps of 4e-10 and 7e-9 rad in our checks, which C would have to imitate
    model = pin.Model()
    model.addJoint(0, joint, pin.SE3.Identity(), "base")
    with pytest.raises(ExportError, match=f"joint 'base' of type {joint.shortname()} has no C"):
        joint_segments(model)


# ------------------------------------------------------------- in the loop
@pytest.mark.slow  # over ~20 s on a loaded 2-core machine
def test_case_a_with_the_compiled_law_in_the_loop_gives_the_python_record(five_bar, fixed, fixed_c):
    eq = holding_equilibrium(five_bar, "upright")
    pushes = paper_disturbances(30.0, seed=0)
    runs = [
        simulate(
            five_bar, ctrl, eq.x, 30.0, SimulationOptions(disturbances=pushes, effort_limit=True)
        )
        for ctrl in (fixed, fixed_c)
    ]
    # over the whole 30 s protocol: the two laws sum G (x - x0) in the same order, so
    # the chaotic run (one ulp at t = 1 s moves the state by 8e-12 at 30 s) cannot part them
    _assert_same_records(*runs)
    np.testing.assert_array_equal(runs[0].states, runs[1].states)


def test_case_b_with_the_compiled_law_in_the_loop_gives_the_python_record(
    five_bar, throw, tracking, tracking_c
):
    rep_py, rep_c = (
        track_run(five_bar, throw, TrackOptions(), lqr=law) for law in (tracking, tracking_c)
    )
    assert rep_py.tracked and rep_c.tracked
    _assert_same_records(rep_py.result, rep_c.result)
    np.testing.assert_array_equal(rep_py.result.states, rep_c.result.states)


def _assert_same_records(a, b, *, rtol=RTOL, until=np.inf):
    """States and actions equal to ``rtol`` relative to each column's largest value."""
    assert a.times.size == b.times.size and a.diverged_at == b.diverged_at
    np.testing.assert_array_equal(a.times, b.times)
    rows = a.times <= until
    for name in ("states", "actions", "commanded"):
        x, y = getattr(a, name), getattr(b, name)
        scale = np.abs(x).max(axis=0) + 1e-300
        err = (np.abs(x[rows] - y[rows]) / scale).max()
        assert err <= rtol, f"{name}: {err:.3g}"


# ------------------------------------------------------------- hardware loop
def _build_loop(folder: Path, out: Path, *, estimator: bool = False, extra=()) -> Path:
    sources = [ROOT / "examples" / "hardware_loop.c", folder / "plqr_law.c"]
    if estimator:
        sources.append(folder / "plqr_estimator.c")
    else:
        extra = ("-DPLQR_LOOP_FULL_STATE", *extra)
    return compile_c(sources, out, shared=False, extra=(f"-I{folder}", *extra))


class _PipeController:
    """The plant's side of the pipe: send (t, x), read u, as a simulator controller."""

    def __init__(self, proc: subprocess.Popen, nu: int) -> None:
        self.proc, self.nu = proc, nu

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        self.proc.stdin.write(np.concatenate([[t], x]).tobytes())
        self.proc.stdin.flush()
        return np.frombuffer(self.proc.stdout.read(8 * self.nu), dtype=float).copy()


class _PipeLQG:
    """The plant's side of the output-feedback loop: the simulator's estimator and
    controller at once.  Each period it sends (t, y, u applied), reads (u, x_hat)."""

    name = "hardware_loop"

    def __init__(self, proc: subprocess.Popen, sensors, nu: int, nx: int) -> None:
        self.proc, self.sensors, self.nu, self.nx = proc, sensors, nu, nx
        self.u = np.zeros(nu)

    def reset(self, x0, t=0.0):
        return x0

    def measure(self, x, t, rng):
        return self.sensors.read(x, rng)

    def update(self, t, y, u):
        applied = np.zeros(self.nu) if u is None else u
        self.proc.stdin.write(np.concatenate([[t], y, applied]).tobytes())
        self.proc.stdin.flush()
        out = np.frombuffer(self.proc.stdout.read(8 * (self.nu + self.nx)), dtype=float)
        self.u = out[: self.nu].copy()
        return out[self.nu :].copy()

    def __call__(self, x, t):
        return self.u


def test_hardware_loop_skeleton_holds_the_five_bar_over_a_pipe(five_bar, fixed, tmp_path):
    export_c(fixed, tmp_path / "law")
    exe = _build_loop(tmp_path / "law", tmp_path / "loop")
    # the real-time variant builds too
    assert _build_loop(tmp_path / "law", tmp_path / "loop_rt", extra=("-DPLQR_LOOP_REALTIME",))
    eq = holding_equilibrium(five_bar, "upright")
    pushes = paper_disturbances(3.0, seed=0)
    with subprocess.Popen(
        [str(exe)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        res_pipe = simulate(
            five_bar,
            _PipeController(proc, five_bar.nu),
            eq.x,
            3.0,
            SimulationOptions(disturbances=pushes, effort_limit=True),
        )
        proc.stdin.close()
        log = proc.stderr.read().decode()
        assert proc.wait(timeout=10) == 0
    assert "hardware_loop: five_bar, 3000 periods, 0 refused inputs" in log
    res_py = simulate(
        five_bar, fixed, eq.x, 3.0, SimulationOptions(disturbances=pushes, effort_limit=True)
    )
    _assert_same_records(res_py, res_pipe)
    np.testing.assert_array_equal(res_py.states, res_pipe.states)


def test_hardware_loop_with_the_estimator_holds_the_five_bar_on_encoders_over_a_pipe(
    five_bar, fixed, tmp_path
):
    # output feedback: the loop reads the two encoders and the applied torque, runs the
    # exported filter and the law at 1 kHz; the record equals the Python run of the same
    # law and the same linear filter (LinearKalman) bit for bit, estimates included.
    # Case A's pushes scaled to 2 N: the linear filter's range at the singular pose
    # (docs/export.md: it loses the pose under the paper's 15 N pushes)
    from parallel_lqr.export import LinearKalman, export_estimator_c
    from parallel_lqr.kalman import SteadyStateKalman

    eq = holding_equilibrium(five_bar, "upright")
    kalman = SteadyStateKalman(five_bar, eq, sensors="actuated")
    export_c(fixed, tmp_path / "law")
    tables = export_estimator_c(kalman, tmp_path / "law").estimator
    exe = _build_loop(tmp_path / "law", tmp_path / "loop", estimator=True)
    assert _build_loop(
        tmp_path / "law", tmp_path / "loop_rt", estimator=True, extra=("-DPLQR_LOOP_REALTIME",)
    )
    pushes = paper_disturbances(3.0, seed=0, max_force=2.0)
    options = SimulationOptions(disturbances=pushes, effort_limit=True, seed=3)
    with subprocess.Popen(
        [str(exe)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        pipe = _PipeLQG(proc, kalman.sensors, five_bar.nu, five_bar.nx)
        res_pipe = simulate(five_bar, pipe, eq.x, 3.0, options, estimator=pipe)
        proc.stdin.close()
        log = proc.stderr.read().decode()
        assert proc.wait(timeout=10) == 0
    # 3001 samples: the filter also takes the last one, where the run ends
    assert "hardware_loop: five_bar, 3001 periods, 0 refused inputs" in log
    res_py = simulate(
        five_bar, fixed, eq.x, 3.0, options, estimator=LinearKalman(tables, kalman.sensors)
    )
    nq = five_bar.nq
    assert res_py.diverged_at is None and np.abs(res_py.states[:, :nq] - eq.x[:nq]).max() < 0.1
    np.testing.assert_array_equal(res_py.states, res_pipe.states)
    np.testing.assert_array_equal(res_py.actions, res_pipe.actions)
    np.testing.assert_array_equal(res_py.estimates, res_pipe.estimates)


def test_hardware_loop_keeps_the_last_command_on_a_nan_state(fixed, tmp_path):
    export_c(fixed, tmp_path / "law")
    exe = _build_loop(tmp_path / "law", tmp_path / "loop")
    x = fixed.result.x0 + 0.01
    bad = x.copy()
    bad[2] = np.nan
    frames = np.concatenate([[0.0], x, [0.001], bad]).tobytes()
    proc = subprocess.run([str(exe)], input=frames, capture_output=True, check=True)
    u = np.frombuffer(proc.stdout, dtype=float).reshape(2, -1)
    assert np.array_equal(u[0], u[1])
    assert "2 periods, 1 refused inputs" in proc.stderr.decode()


def test_hardware_loop_keeps_the_last_estimate_on_a_nan_reading(fixed, five_bar, tmp_path):
    from parallel_lqr.export import export_estimator_c
    from parallel_lqr.kalman import SteadyStateKalman

    eq = holding_equilibrium(five_bar, "upright")
    kalman = SteadyStateKalman(five_bar, eq, sensors="actuated")
    export_c(fixed, tmp_path / "law")
    export_estimator_c(kalman, tmp_path / "law")
    exe = _build_loop(tmp_path / "law", tmp_path / "loop", estimator=True)
    y = kalman.sensors.h(fixed.result.x0) + 1e-3
    u = fixed.result.u0
    frames = np.concatenate([[0.0], y, u, [0.001], [np.nan, y[1]], u]).tobytes()
    proc = subprocess.run([str(exe)], input=frames, capture_output=True, check=True)
    out = np.frombuffer(proc.stdout, dtype=float).reshape(2, -1)
    assert np.array_equal(out[0], out[1])  # the same estimate, so the same command
    assert "2 periods, 1 refused inputs" in proc.stderr.decode()


# ------------------------------------------------------------- command line
def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *args], capture_output=True, text=True, cwd=ROOT
    )


def test_export_command_writes_a_law_that_compiles(tmp_path):
    five = str(ROOT / "robots" / "five_bar" / "five_bar.yaml")
    proc = _cli(
        "export",
        five,
        "--c",
        str(tmp_path),
        "--pose",
        "home",
        "--rate",
        "1000",
        "--k-q",
        "q1=300,q5=300",
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["law"] == "fixed_point" and summary["pose"] == "home"
    header = (tmp_path / "plqr_law.h").read_text()
    assert "Discrete-time design at 1000 Hz" in header and "k_q = {q1: 300, q5: 300}" in header
    assert load_compiled(tmp_path).kind == "fixed_point"


def test_export_command_writes_the_trajectory_law(tmp_path):
    five = str(ROOT / "robots" / "five_bar" / "five_bar.yaml")
    proc = _cli("export", five, "--c", str(tmp_path), "--trajectory", str(THROW), "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["knots"] == 3401
    # without --rate, for track's 1000 Hz: the throw's design is slow enough to stay continuous
    assert summary["rate"] == 1000.0 and summary["gains"] == "continuous"
    header = (tmp_path / "plqr_law.h").read_text()
    assert "#define PLQR_N_KNOTS 3401" in header and "#define PLQR_RATE_HZ 1000.0" in header


def test_export_command_writes_cassies_trajectory_law_with_the_discrete_gains(tmp_path):
    proc = _cli("export", str(CASSIE), "--c", str(tmp_path), "--trajectory", str(CASSIE_PLAN))
    assert proc.returncode == 0, proc.stderr
    assert "(discrete gains for 1000 Hz)" in proc.stdout
    header = _header_text(tmp_path / "plqr_law.h")
    assert "Discrete-time design for a controller at 1000 Hz" in header
    assert "#define PLQR_DISCRETE 1" in header


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "nothing to write; give --c DIR"),
        (
            ("--c", "{tmp}", "--trajectory", str(THROW), "--rate", "0"),
            r"argument --rate: expected a number in \[1, 1e\+06\] Hz",
        ),
        (
            ("--c", "{tmp}", "--trajectory", str(THROW), "--rate", "nan"),
            "argument --rate: expected a finite number",
        ),
        (
            ("--c", "{tmp}", "--trajectory", str(THROW), "--rate", "-5"),
            r"argument --rate: expected a number in \[1, 1e\+06\] Hz",
        ),
        (
            ("--c", "{tmp}", "--trajectory", str(THROW), "--rate", "inf"),
            "argument --rate: expected a finite number",
        ),
        (
            ("--c", "{tmp}", "--rate", "0"),
            r"argument --rate: expected a number in \[1, 1e\+06\] Hz",
        ),
        (("--c", "{tmp}", "--pose", "nowhere"), "nowhere"),
        (("--c", "{tmp}", "--k-u", "-1"), "expected a finite weight >= 0"),
        (("--c", "{tmp}", "--k-q", "q9=1"), r"unknown joint\(s\) 'q9'"),
        (("--c", "{tmp}/file"), "exists and is not a directory"),
    ],
)
def test_export_command_bad_input_is_one_line_and_exit_2(args, message, tmp_path):
    (tmp_path / "file").write_text("keep")
    five = str(ROOT / "robots" / "five_bar" / "five_bar.yaml")
    proc = _cli("export", five, *(a.format(tmp=tmp_path) for a in args))
    assert proc.returncode == 2
    assert re.search(message, proc.stderr), proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert (tmp_path / "file").read_text() == "keep"
