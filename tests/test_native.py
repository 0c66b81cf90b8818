"""The native core: the same doubles as the Python path, and its build cache.

The core is built once per machine into the user cache (the first test that
needs it compiles it, about a minute); the cache's own behaviour (concurrent
builds, corrupt files, missing compilers) is checked on a small C++ folder of
its own, in temporary caches, so that the suite compiles the core only once.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from parallel_lqr import (
    FixedPointLQR,
    PinocchioPlant,
    SimulationOptions,
    holding_equilibrium,
    load_robot,
    shipped_robots,
    simulate,
)
from parallel_lqr.dynamics import ConstrainedDynamics
from parallel_lqr.errors import NativeCoreError
from parallel_lqr.native import library, load_library, native_status
from parallel_lqr.native.build import build_key, cache_dir, toolchain
from parallel_lqr.simulation import Disturbance

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="session")
def core_library():
    """The core library, built once (or found in the cache)."""
    return library()


def pair(robot):
    """(native, Python) dynamics of one robot."""
    return ConstrainedDynamics(robot, native=True), ConstrainedDynamics(robot, native=False)


def every_robot():
    robots = [load_robot(name) for name in shipped_robots()]
    robots += [load_robot(ROOT / "robots" / "five_bar" / "five_bar_ball.yaml")]
    robots += [load_robot(DATA / name) for name in ("coaxial_five_bar.yaml", "rssr_skew.yaml")]
    robots += [load_robot(DATA / "rssr" / "rssr_ball.yaml")]
    return robots


def random_states(robot, rng, n):
    """States around the robot's pose, with velocities (on the manifold or not: g is
    defined everywhere), and random actions."""
    q0 = robot.project_configuration(robot.pose())
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    for _ in range(n):
        dx = np.concatenate([0.05 * rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)])
        yield robot.state_integrate(x0, dx), rng.standard_normal(robot.nu)


@pytest.fixture(scope="module")
def robots(core_library):
    return every_robot()


def test_native_g_equals_the_python_g_bit_for_bit_on_every_robot(robots):
    rng = np.random.default_rng(0)
    kinds = set()
    for robot in robots:
        native, python = pair(robot)
        assert native.native is not None and python.native is None
        kinds |= {c.size for c in robot.closures} | {"ball" if robot.nq != robot.nv else "flat"}
        for x, u in random_states(robot, rng, 30):
            np.testing.assert_array_equal(native.g(x, u), python.g(x, u), err_msg=robot.name)
    assert kinds == {3, 6, "ball", "flat"}  # point and frame closures, nq != nv


def test_native_g_with_odd_inputs_takes_the_python_path_with_the_same_results(five_bar):
    native, python = pair(five_bar)
    x = np.concatenate([five_bar.pose(), 0.1 * np.ones(five_bar.nv)])
    u = np.array([0.3, -0.2])
    expected = python.g(x, u)
    strided = np.zeros((x.size, 2))
    strided[:, 0] = x
    for xi, ui in ((x.tolist(), u), (strided[:, 0], u), (x, u.astype(np.float32).astype(float))):
        np.testing.assert_array_equal(native.g(xi, ui), python.g(xi, ui))
    np.testing.assert_array_equal(native.g(x, [0.3, -0.2]), expected)
    with pytest.raises(Exception, match="expected an action of 2 values"):
        native.g(x, np.zeros(3))


def test_native_step_equals_the_python_step_with_and_without_wrenches(robots):
    rng = np.random.default_rng(1)
    for robot in robots:
        native = PinocchioPlant(robot, native=True, substeps=2)
        python = PinocchioPlant(robot, native=False, substeps=2)
        frame = robot.end_effector if robot.end_effector is not None else robot.closures[0].frame_a
        for k, (x, u) in enumerate(random_states(robot, rng, 6)):
            external = {} if k % 2 == 0 else {frame: rng.standard_normal(6 if k % 4 == 1 else 3)}
            native._x = python._x = x
            x_native = native.step(u, external, 1e-3)
            x_python = python.step(u, external, 1e-3)
            np.testing.assert_array_equal(x_native, x_python, err_msg=robot.name)
            drift = python.residual(x_python)
            assert native.residual(x_native) == pytest.approx(drift, rel=1e-14, abs=1e-18)


def test_a_step_whose_proximal_iterations_do_not_converge_is_redone_in_python(core_library):
    robot = load_robot("cassie_leg")  # its proximal iterations stop at max_iter at the pose
    native = PinocchioPlant(robot, native=True)
    python = PinocchioPlant(robot, native=False)
    x = robot.project_state(np.concatenate([robot.pose(), np.zeros(robot.nv)]))
    u = np.zeros(robot.nu)
    assert native._dyn.native.step(x, u, [], 1e-3, 1) is None  # the core reports it
    native._x = python._x = x
    np.testing.assert_array_equal(native.step(u, {}, 1e-3), python.step(u, {}, 1e-3))
    np.testing.assert_array_equal(native._dyn.g(x, u), python._dyn.g(x, u))


def closed_loop(robot, plant, duration, disturbances=()):
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    eq = holding_equilibrium(robot, pose)
    controller = FixedPointLQR(robot, eq.x, eq.u)
    rng = np.random.default_rng(3)
    dq = 0.02 * rng.standard_normal(robot.nq)
    x0 = robot.project_state(eq.x + np.concatenate([dq, np.zeros(robot.nv)]))
    options = SimulationOptions(disturbances=list(disturbances), effort_limit=None)
    return simulate(robot, controller, x0, duration, options, plant=plant)


@pytest.mark.parametrize("name", ["five_bar", "five_bar_ball", "coaxial_five_bar"])
def test_a_closed_loop_run_is_bit_identical_on_the_native_plant(name, core_library):
    paths = {
        "five_bar": ROOT / "robots" / "five_bar" / "five_bar.yaml",
        "five_bar_ball": ROOT / "robots" / "five_bar" / "five_bar_ball.yaml",
        "coaxial_five_bar": DATA / "coaxial_five_bar.yaml",
    }
    robot = load_robot(paths[name])
    # case A's kind of pushes: a force at the end effector over a window, twice
    pushes = [Disturbance(0.05, 0.05, (-4.0, 0.0, 0.0)), Disturbance(0.15, 0.03, (0.0, 3.0, 0.0))]
    native = closed_loop(robot, PinocchioPlant(robot, native=True), 0.3, pushes)
    python = closed_loop(robot, PinocchioPlant(robot, native=False), 0.3, pushes)
    assert np.any(native.forces != 0)
    np.testing.assert_array_equal(native.states, python.states)
    np.testing.assert_array_equal(native.actions, python.actions)
    # the drift ||F|| is summed in another order than numpy's dot products, and a frame
    # closure's rotation error comes from other matrix products: rounding apart
    np.testing.assert_allclose(native.residuals, python.residuals, rtol=1e-14, atol=1e-18)


def test_a_native_simulation_conserves_energy_and_stays_on_the_manifold(five_bar, core_library):
    plant = PinocchioPlant(five_bar, native=True)
    dyn = ConstrainedDynamics(five_bar, native=True)
    q = five_bar.project_configuration(five_bar.pose())
    x0 = five_bar.project_state(np.concatenate([q, np.array([1.0, 0.0, 0.0, 0.0])]))
    run = simulate(five_bar, lambda x, t: np.zeros(five_bar.nu), x0, 1.0, plant=plant)
    energy = np.array([dyn.energy(x) for x in run.states])
    at_rest = [np.concatenate([x[: five_bar.nq], np.zeros(five_bar.nv)]) for x in run.states]
    exchanged = np.ptp([dyn.energy(x) for x in at_rest])  # potential energy swing [J]
    assert exchanged > 10.0  # it swung
    # measured: 3.7e-7 J of 23.5 J exchanged; 9.8e-9 drift in the worst step
    assert np.abs(energy - energy[0]).max() <= 1e-7 * exchanged
    assert run.residuals.max() <= 1e-7


def test_native_status_names_the_library_compiler_and_flags(core_library):
    status = native_status()
    assert status["used"] is True
    assert "-ffp-contract=off" in status["flags"]
    assert Path(status["library"]).is_file()


# ------------------------------------------------------------------ the build cache
ANSWER_H = """\
#pragma once
#ifdef __cplusplus
extern "C" {
#endif
/* cdef begin */
int plq_answer(void);
/* cdef end */
#ifdef __cplusplus
}
#endif
"""

ANSWER_CPP = """\
#include <Eigen/Dense>
#include "api.h"
extern "C" int plq_answer(void) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity() * 6.0;
  return (int)(m.trace() * 7.0 / 3.0) + %d;
}
"""


def answer_folder(tmp: Path, offset: int = 0, broken: bool = False) -> Path:
    src = tmp / "src"
    src.mkdir(exist_ok=True)
    (src / "api.h").write_text(ANSWER_H)
    (src / "answer.cpp").write_text(ANSWER_CPP % offset + ("not C++" if broken else ""))
    return src


LOADER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from parallel_lqr.native import load_library
    src, cache, go = map(Path, sys.argv[1:4])
    while not go.exists():
        time.sleep(0.01)
    lib = load_library(src, cache)
    print(lib.lib.plq_answer(), lib.path)
    """
)


def run_python(code: str, *args: str, env: dict | None = None, wait: bool = True):
    full = {k: v for k, v in os.environ.items() if k != "PARALLEL_LQR_NATIVE"}
    full = {**full, "PYTHONPATH": str(ROOT), **(env or {})}
    cmd = [sys.executable, "-c", code, *args]
    if not wait:
        return subprocess.Popen(
            cmd, env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
    return subprocess.run(cmd, env=full, capture_output=True, text=True, timeout=300)


def test_two_processes_building_at_once_build_once_and_both_load_it(tmp_path):
    src, cache, go = answer_folder(tmp_path), tmp_path / "cache", tmp_path / "go"
    procs = [run_python(LOADER, str(src), str(cache), str(go), wait=False) for _ in range(2)]
    go.touch()
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    outputs = [out.split() for out, _ in results]
    assert [o[0] for o in outputs] == ["42", "42"]
    assert outputs[0][1] == outputs[1][1]  # one library file
    notices = sum(err.count("compiling the native core") for _, err in results)
    assert notices == 1
    assert len(list(cache.glob("*.so"))) == 1
    assert not list(cache.glob(".build-*"))  # no temporary folder left behind


def test_a_corrupt_cached_library_is_rebuilt(tmp_path):
    src, cache, go = answer_folder(tmp_path, offset=1), tmp_path / "cache", tmp_path / "go"
    go.touch()
    first = run_python(LOADER, str(src), str(cache), str(go))
    assert first.returncode == 0, first.stderr
    path = Path(first.stdout.split()[1])
    path.write_bytes(b"\x7fELF not a library")
    again = run_python(LOADER, str(src), str(cache), str(go))
    assert again.returncode == 0, again.stderr
    assert again.stdout.split()[0] == "43"
    assert "compiling the native core" in again.stderr
    third = run_python(LOADER, str(src), str(cache), str(go))  # now cached: no build
    assert third.stdout.split()[0] == "43" and "compiling" not in third.stderr


def test_a_compile_error_is_a_native_core_error_naming_the_failure(tmp_path):
    src = answer_folder(tmp_path, broken=True)
    with pytest.raises(NativeCoreError, match="compiling the native core failed.*error"):
        load_library(src, tmp_path / "cache")


def test_the_build_key_follows_the_sources(tmp_path):
    tools = toolchain()
    src = answer_folder(tmp_path, 1)
    one = build_key(src, tools)
    assert build_key(src, tools) == one
    answer_folder(tmp_path, 2)
    assert build_key(src, tools) != one


def test_the_cache_folder_follows_its_environment_variable(tmp_path, monkeypatch):
    monkeypatch.setenv("PARALLEL_LQR_CACHE", str(tmp_path / "here"))
    assert cache_dir() == tmp_path / "here"
    monkeypatch.delenv("PARALLEL_LQR_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "parallel_lqr"


PROBE = textwrap.dedent(
    """
    import warnings
    import numpy as np
    import parallel_lqr as pl
    from parallel_lqr.dynamics import dynamics_of
    robot = pl.load_robot("five_bar")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        dyn = dynamics_of(robot)
    x = np.concatenate([robot.pose(), np.zeros(robot.nv)])
    print("native" if dyn.native is not None else "python", np.abs(dyn.g(x, np.zeros(2))).max() > 0)
    for w in caught:
        print(w.category.__name__, w.message)
    """
)


def test_no_compiler_gives_a_clear_warning_and_the_python_path(tmp_path):
    env = {"CXX": "/nonexistent", "PARALLEL_LQR_CACHE": str(tmp_path)}
    run = run_python(PROBE, env=env)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == "python True"
    assert lines[1].startswith("NativeCoreWarning")
    assert "no C++ compiler: '/nonexistent' is not on the PATH" in lines[1]
    assert "apt-get install g++" in lines[1] and "PARALLEL_LQR_NATIVE=0" in lines[1]


def test_a_required_core_without_compiler_is_an_error(tmp_path):
    env = {"CXX": "/nonexistent", "PARALLEL_LQR_CACHE": str(tmp_path), "PARALLEL_LQR_NATIVE": "1"}
    run = run_python(PROBE, env=env)
    assert run.returncode != 0
    assert "NativeCoreError: the native core is unavailable: no C++ compiler" in run.stderr


def test_parallel_lqr_native_0_takes_the_python_path_without_warning(tmp_path):
    env = {"CXX": "/nonexistent", "PARALLEL_LQR_CACHE": str(tmp_path), "PARALLEL_LQR_NATIVE": "0"}
    run = run_python(PROBE, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["python True"]


def test_a_misspelt_parallel_lqr_native_ends_the_command_in_one_line(tmp_path):
    env = {**os.environ, "PARALLEL_LQR_NATIVE": "banana", "PARALLEL_LQR_CACHE": str(tmp_path)}
    run = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", "check", "five_bar"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr
    assert "PARALLEL_LQR_NATIVE is 'banana'" in lines[0] and "set it to 0" in lines[0]
