"""Every shipped robot end to end through the command line (issue 17, "How it is shown").

For four_bar, rrr_3, delta and two_rpr, in a subprocess as a user runs it: ``plan`` from
one pose to another, ``track`` that plan under pushes with the trajectory LQR, and
``singularities --json`` for the forward-singular poses (the four-bar, a crank-rocker,
has none and says how close it gets).

rrr_3 and delta ship a single pose, ``home``; their copies here get a second one,
``moved``, a rough guess the loader projects onto the loop closures, as a user would
add one to the YAML.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from parallel_lqr import load_robot

from .conftest import ROOT

# robot -> (from, to, the pose added to a copy's YAML (after 'poses:') or None)
MOVES: dict[str, tuple[str, str, str | None]] = {
    "four_bar": ("home", "upright", None),
    "two_rpr": ("home", "reach", None),
    "rrr_3": (
        "home",
        "moved",
        "  moved: {leg1_base: 2.598092, leg1_elbow: -1.854590, leg1_platform: -0.643501,\n"
        "          leg2_base: -1.690699, leg2_elbow: -1.854590, leg3_base: 0.403696,\n"
        "          leg3_elbow: -1.854590}\n",
    ),
    "delta": (
        "home",
        "moved",
        "  moved: {platform_x: 0.0, platform_y: 0.0, platform_z: -0.5,\n"
        "          leg1_motor: 0.55, leg1_elbow_u: 1.913849, leg1_elbow_v: 0.0,\n"
        "          leg2_motor: 0.35, leg2_elbow_u: 1.913849, leg2_elbow_v: 0.0,\n"
        "          leg3_motor: 0.416298, leg3_elbow_u: 1.913849, leg3_elbow_v: 0.0}\n",
    ),
}
SLOW = {"delta"}  # its plan alone takes about 20 s


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), TQDM_DISABLE="1", MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def cli_json(*args: str, cwd: Path) -> dict:
    proc = cli(*args, "--json", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def robot_copy(name: str, folder: Path) -> Path:
    """A copy of the robot's folder, with the second pose of :data:`MOVES` if it needs one."""
    shutil.copytree(ROOT / "robots" / name, folder / name)
    path = folder / name / f"{name}.yaml"
    extra = MOVES[name][2]
    if extra is not None:
        text = path.read_text(encoding="utf-8")
        start = text.index("\nposes:\n") + len("\nposes:\n")
        path.write_text(text[:start] + extra + text[start:], encoding="utf-8")
    return path


def _params(names):
    return [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in names]


@pytest.mark.parametrize("name", _params(MOVES))
def test_a_plan_from_pose_to_pose_is_tracked_by_the_lqr_under_pushes(name, tmp_path):
    yaml_path = robot_copy(name, tmp_path)
    start, goal, _ = MOVES[name]
    plan = cli_json(
        "plan", str(yaml_path), "--from", start, "--to", goal, "--duration", "1",
        "--out", "plan.npz", cwd=tmp_path,
    )  # fmt: skip
    assert plan["success"] and plan["worst_goal_residual"] <= 1.0
    assert (tmp_path / "plan.npz").is_file()
    robot = load_robot(yaml_path)
    assert set(plan["max_action_by_unit"]) == set(robot.actuator_units)
    summary = cli_json(
        "track", str(yaml_path), "--trajectory", "plan.npz", "--controller", "lqr",
        "--out", "track", cwd=tmp_path,
    )  # fmt: skip
    lqr = summary["lqr"]
    assert lqr["disturbances"], "no pushes"
    assert lqr["tracked"] and lqr["diverged_at"] is None
    assert lqr["final_error"] < 1e-2


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "start", "goal"),
    [("cassie_leg", "standing", "crouch"), ("double_pendulum", "upright", "bent")],
)
def test_a_closed_loop_plan_of_a_light_or_underactuated_robot_is_tracked_under_pushes(
    name, start, goal, tmp_path
):
    """Cassie's crouch (a light foot crank) and the acrobot between two balance points (only
    the elbow driven), planned as robots/make_plans.py does (closed-loop shooting, the
    default), then tracked by the LQR under the default pushes, which move them."""
    shutil.copytree(ROOT / "robots" / name, tmp_path / name)
    yaml_path = tmp_path / name / f"{name}.yaml"
    plan = cli_json(
        "plan", str(yaml_path), "--from", start, "--to", goal, "--duration", "3",
        "--out", "plan.npz", cwd=tmp_path,
    )  # fmt: skip
    assert plan["success"] and plan["singularity_crossings"] == []
    assert max(plan["max_action_by_unit"].values()) <= min(plan["bound"])
    summary = cli_json(
        "track", str(yaml_path), "--trajectory", "plan.npz", "--controller", "lqr",
        "--out", "track", cwd=tmp_path,
    )  # fmt: skip
    lqr = summary["lqr"]
    assert lqr["disturbances"] and lqr["tracked"] and lqr["diverged_at"] is None
    assert lqr["max_error"] > 10 * lqr["final_error"]  # the pushes did move it


def test_open_loop_shooting_is_still_offered_and_recorded(tmp_path):
    plan = cli_json(
        "plan", "four_bar", "--to", "upright", "--shooting", "open-loop", "--iterations", "6",
        "--out", "plan.npz", cwd=tmp_path,
    )  # fmt: skip
    assert plan["success"] and "open-loop shooting" in plan["description"]
    proc = cli("plan", "four_bar", "--to", "upright", "--shooting", "sideways",
               "--out", "x.npz", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2 and "invalid choice: 'sideways'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_crossings_of_a_robot_without_loops_are_refused_in_one_line(tmp_path):
    proc = cli("plan", "double_pendulum", "--from", "upright", "--to", "bent", "--cross", "1",
               "--out", "x.npz", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "parallel-lqr: error: 1 crossing(s) are not possible: double_pendulum has no loop "
        "closure with passive joints, so no forward singularity"
    ]
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.parametrize("name", ["rrr_3", "delta", "two_rpr"])
def test_singularities_json_finds_assembled_forward_singular_poses(name, tmp_path):
    out = cli_json("singularities", name, cwd=tmp_path)
    poses = out["singular_poses"]
    assert poses and out["written"] == []
    robot = load_robot(name)
    for pose in poses:
        assert {"name", "configuration", "singularity_measure", "end_effector"} <= set(pose)
        q = robot.configuration(pose["configuration"])
        assert np.linalg.norm(robot.residual(q)) < 1e-9
        assert robot.singularity_measure(q) < 1e-8
        assert abs(pose["singularity_measure"] - robot.singularity_measure(q)) < 1e-8
    assert any(p["holds"] for p in poses)


def test_singularities_on_the_four_bar_reports_none_and_the_smallest_measure(tmp_path):
    out = cli_json("singularities", "four_bar", cwd=tmp_path)
    assert out["singular_poses"] == []
    assert 0.19 < out["search"]["smallest_measure"] < 0.2  # a full crank sweep gives 0.19696
    text = cli("singularities", "four_bar", cwd=tmp_path)
    assert text.returncode == 0
    assert "0 forward-singular pose(s)" in text.stdout
    assert "smallest singularity measure reached: 0.197" in text.stdout
