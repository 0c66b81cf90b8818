"""Shared fixtures: the five-bar, generated spatial mechanisms for other loop types, a
headless Chromium, and a check that no meshcat server outlives the suite."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import yaml

from parallel_lqr import ParallelRobot, load_robot, robot_path
from parallel_lqr.dynamics import Equilibrium
from parallel_lqr.preload import holding_equilibrium

from .helpers import CHROMEDRIVER, CHROMIUM, CHROMIUM_FLAGS

ROOT = Path(__file__).resolve().parents[1]
FIVE_BAR = robot_path("five_bar")


@pytest.fixture(scope="session", autouse=True)
def no_meshcat_server_outlives_the_suite() -> Iterator[None]:
    """Every meshcat server a test started is stopped by the end of the session."""
    yield
    from parallel_lqr.viewer.process import running_servers, stop_all_servers

    left = running_servers()
    stop_all_servers()
    assert not left, f"meshcat servers left running by the tests (pids {left})"


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if not CHROMIUM.exists() or not CHROMEDRIVER.exists():
        reason = f"needs {CHROMIUM} and {CHROMEDRIVER} (Debian: apt-get install chromium chromium-driver)"
        if os.environ.get("PARALLEL_LQR_REQUIRE_BROWSER"):  # CI: the browser tests must run
            pytest.fail(reason)
        pytest.skip(reason)
    webdriver = pytest.importorskip("selenium.webdriver", reason="needs selenium")
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="parallel_lqr_chromium_")
    options = Options()
    options.binary_location = str(CHROMIUM)
    for flag in [*CHROMIUM_FLAGS, f"--user-data-dir={profile}"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_script_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="session")
def five_bar() -> ParallelRobot:
    return load_robot(FIVE_BAR)


@pytest.fixture(scope="session")
def upright(five_bar) -> Equilibrium:
    """The five-bar's holding equilibrium at its singular pose ``upright``."""
    return holding_equilibrium(five_bar, "upright")


def _link(name: str, mass: float, com: tuple[float, float, float]) -> str:
    c = " ".join(map(str, com))
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{c}"/><mass value="{mass}"/>
      <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0.002" izz="0.015"/></inertial>
    <visual><origin xyz="{c}"/><geometry><box size="0.05 0.05 0.2"/></geometry></visual>
  </link>"""


def _joint(name: str, parent: str, child: str, xyz, axis, kind="revolute", rpy=(0, 0, 0)) -> str:
    limit = '<limit lower="-6.3" upper="6.3" effort="50" velocity="10"/>' if kind != "fixed" else ""
    ax = f'<axis xyz="{" ".join(map(str, axis))}"/>' if kind != "fixed" else ""
    return f"""
  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>{ax}{limit}</joint>"""


AXES = [(0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 0), (0, 1, 0)]


def make_spatial_robot(tmp: Path, kind: str) -> Path:
    """A generated spatial mechanism with a loop of the given kind.

    ``anchored_frame``: a 7R chain whose tip is welded (6D) to a fixed base frame;
    ``moving_frame``: two 4R arms whose tips are welded (6D) to each other;
    ``anchored_point``: a 4R chain whose tip is pinned (3D) to a base point.
    """
    rng = np.random.default_rng({"anchored_frame": 1, "moving_frame": 2, "anchored_point": 3}[kind])
    body = ['<robot name="gen">', '  <link name="base_link"/>']
    arms = {"anchored_frame": [7], "moving_frame": [4, 4], "anchored_point": [4]}[kind]
    names, tips = [], []
    for a, n in enumerate(arms):
        parent = "base_link"
        for i in range(n):
            child = f"arm{a}_link{i}"
            xyz = (0.3 * a, 0, 0) if i == 0 else (0.05, 0.02, 0.25)
            body.append(_link(child, 0.5 + 0.1 * i, (0.0, 0.0, 0.12)))
            body.append(_joint(f"arm{a}_j{i}", parent, child, xyz, AXES[(i + a) % 7]))
            names.append(f"arm{a}_j{i}")
            parent = child
        tips.append(parent)
    q0 = rng.uniform(-0.6, 0.6, len(names))
    tree = "\n".join([*body, "</robot>"])
    model = pin.buildModelFromXML(tree)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    tip_a = data.oMf[model.getFrameId(tips[0])] * pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.25]))
    other = "base_link" if len(tips) == 1 else tips[1]
    m_other = data.oMf[model.getFrameId(other)]
    rel = m_other.inverse() * tip_a
    rpy = pin.rpy.matrixToRpy(rel.rotation)
    body.append('  <link name="target"/>')
    body.append(_joint("target_fixed", other, "target", rel.translation, None, "fixed", rpy))
    body.append('  <link name="tip"/>')
    body.append(_joint("tip_fixed", tips[0], "tip", (0.0, 0.0, 0.25), None, "fixed"))
    (tmp / "gen.urdf").write_text("\n".join([*body, "</robot>"]))
    dof = len(names) - (3 if kind == "anchored_point" else 6)
    actuated = names[:dof]
    desc = {
        "name": kind,
        "urdf": "gen.urdf",
        "actuated": actuated,
        "loop_closures": [
            {
                "name": "weld",
                "type": "point" if kind == "anchored_point" else "frame",
                "frame_a": "tip",
                "frame_b": "target",
            }
        ],
        "poses": {"start": {n: float(v) for n, v in zip(names, q0, strict=True)}},
    }
    path = tmp / "gen.yaml"
    path.write_text(yaml.safe_dump(desc))
    return path


@pytest.fixture(scope="session", params=["anchored_frame", "moving_frame", "anchored_point"])
def spatial_robot(request, tmp_path_factory) -> ParallelRobot:
    return load_robot(make_spatial_robot(tmp_path_factory.mktemp(request.param), request.param))


def make_five_bar(tmp: Path, d: float, big: float, small: float, load: float) -> Path:
    """A symmetric five-bar of other dimensions [m] and load [kg], with its upright pose
    (distal links coincident above the elbows: a forward singularity that is an equilibrium)."""
    text = (ROOT / "robots" / "five_bar" / "five_bar.urdf").read_text()
    for old, new in (
        ("0.3236", f"{d / 2}"),
        ("1.14", f"{big}"),
        ("0.57", f"{big / 2}"),
        ("0.9 ", f"{small} "),
        ("0.45", f"{small / 2}"),
        ('<mass value="1.0"/>', f'<mass value="{load}"/>'),
    ):
        text = text.replace(old, new)
    (tmp / "fb.urdf").write_text(text)
    q1 = float(np.arctan2(np.sqrt(big**2 - d**2 / 4), d / 2))
    desc = yaml.safe_load(FIVE_BAR.read_text())
    desc["urdf"] = "fb.urdf"
    desc["name"] = "five_bar_variant"
    desc["loop_closures"][0]["offset_a"] = [small, 0.0, 0.0]
    desc["loop_closures"][0]["offset_b"] = [small, 0.0, 0.0]
    desc["poses"] = {
        "upright": {"q1": q1, "q2": np.pi / 2 - q1, "q5": np.pi - q1, "q4": q1 - np.pi / 2}
    }
    path = tmp / "fb.yaml"
    path.write_text(yaml.safe_dump(desc))
    return path


def make_five_bar_variant(
    tmp: Path,
    *,
    gravity: tuple[float, float, float] | None = None,
    effort: str | None = None,
    extra_pendulum: bool = False,
) -> Path:
    """The shipped five-bar with one thing changed (issue 15's honest statics):

    ``gravity`` (e.g. along the singular motion at ``upright``, horizontal);
    ``effort`` written as every joint's URDF effort limit (``"1"``, a placeholder);
    ``extra_pendulum``: an unactuated pendulum hinged to the ground, balanced upright
    at every pose, whose unstable mode no actuator reaches.
    """
    text = (ROOT / "robots" / "five_bar" / "five_bar.urdf").read_text()
    if effort is not None:
        text = text.replace('effort="150.0"', f'effort="{effort}"')
    if extra_pendulum:
        text = text.replace(
            "</robot>",
            """  <link name="pendulum">
    <inertial><origin xyz="0 0.5 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="pendulum_hinge" type="revolute">
    <parent link="base_link"/><child link="pendulum"/>
    <origin xyz="2.0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="0" velocity="10"/>
  </joint>
</robot>""",
        )
    (tmp / "variant.urdf").write_text(text)
    desc = yaml.safe_load(FIVE_BAR.read_text())
    desc["urdf"] = "variant.urdf"
    desc["name"] = "five_bar_variant"
    if gravity is not None:
        desc["gravity"] = list(gravity)
        desc["poses"]["upright"]["preload"] = 0.0
    path = tmp / "variant.yaml"
    path.write_text(yaml.safe_dump(desc))
    return path


@pytest.fixture(scope="session")
def five_bar_sideways(tmp_path_factory) -> Path:
    """The five-bar with gravity along -x: at ``upright`` gravity acts along the singular
    motion (the end effector's horizontal motion), so no action holds that pose."""
    return make_five_bar_variant(tmp_path_factory.mktemp("sideways"), gravity=(-9.81, 0.0, 0.0))


@pytest.fixture(scope="session")
def five_bar_effort_one(tmp_path_factory) -> Path:
    """The five-bar whose URDF says effort="1" for every joint (a placeholder)."""
    return make_five_bar_variant(tmp_path_factory.mktemp("effort_one"), effort="1")


DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="session")
def coaxial_five_bar() -> ParallelRobot:
    """The five-bar with its tip hinge as a body between two coaxial revolutes (one idle motion)."""
    return load_robot(DATA / "coaxial_five_bar.yaml")


@pytest.fixture(scope="session")
def rssr_rod() -> ParallelRobot:
    """A spatial RSSR linkage whose rod, between two ball joints, spins idly."""
    return load_robot(DATA / "rssr_rod.yaml")


@pytest.fixture(scope="session")
def rssr_rod_offset() -> ParallelRobot:
    """The RSSR linkage with the rod's centre of mass off its axis: a nearly idle spin."""
    return load_robot(DATA / "rssr_rod_offset.yaml")


@pytest.fixture(scope="session")
def rssr_skew() -> ParallelRobot:
    """The RSSR linkage whose ball axes miss each other: a nearly idle spin that drags the rocker."""
    return load_robot(DATA / "rssr_skew.yaml")


@pytest.fixture(scope="session")
def ball_five_bar() -> ParallelRobot:
    """The shipped five-bar with its left elbow a ball joint: the left forearm spins idly."""
    return load_robot(ROOT / "robots" / "five_bar" / "five_bar_ball.yaml")
