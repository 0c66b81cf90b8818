"""Tests of parallel_lqr.viewer.

The exported HTML and the live server are opened in a real headless Chromium (Debian's
``chromium`` and ``chromium-driver``, driven by selenium), which renders the scene with
software WebGL (SwiftShader); the screenshots are checked for the robot's colours.
Those tests skip when Chromium, its driver or selenium is missing.
"""

from __future__ import annotations

import base64
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from parallel_lqr.errors import ViewerError
from parallel_lqr.viewer import RobotViewer, load_visual_model
from parallel_lqr.viewer.process import running_servers

from .helpers import (
    SCENE,
    link_rgb,
    listening_addresses,
    pixel_counts,
    screenshot,
    seek,
    severe_console_messages,
    wait_for_scene,
)

FIVE_BAR_URDF = Path(__file__).resolve().parents[1] / "robots" / "five_bar" / "five_bar.urdf"
# Model joint order q1, q2, q5, q4: E at about (0, 1.5) m, elbows outward.
HOME = np.array([1.98, -1.45, 1.16, 1.45])
ORANGE = (0.9, 0.45, 0.1)  # right_proximal in the URDF


class FiveBar(NamedTuple):
    model: pin.Model
    visual_model: pin.GeometryModel
    end_effector: int
    right_tip: int


@pytest.fixture(scope="module")
def five_bar() -> FiveBar:
    model = pin.buildModelFromUrdf(str(FIVE_BAR_URDF))
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0, 0.0, 0.0, 0.0]))  # five_bar.yaml
    return FiveBar(
        model,
        load_visual_model(FIVE_BAR_URDF, model),
        model.getFrameId("end_effector"),
        model.getFrameId("right_tip"),
    )


def scripted_motion(n: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A short, smooth motion about HOME: times [s], qs, forces [N], singularity."""
    times = np.linspace(0.0, 1.0, n)
    qs = HOME + 0.05 * np.outer(np.sin(np.pi * times), [1.0, -1.0, 1.0, -1.0])
    forces = np.zeros((n, 3))
    forces[2:4] = [10.0, 5.0, 0.0]
    singularity = np.linspace(0.3, 0.0, n)  # ends at a forward singularity
    return times, qs, forces, singularity


# ------------------------------------------------------------------------- HTML export


def test_static_html_references_no_remote_resource(five_bar: FiveBar) -> None:
    viewer = RobotViewer(
        five_bar.model,
        five_bar.visual_model,
        [(five_bar.end_effector, five_bar.right_tip)],
        five_bar.end_effector,
        server=False,
    )
    viewer.display(HOME)
    html = viewer.static_html()
    assert "MeshCat.Viewer" in html
    # Any scheme followed by a host name (meshcat's websocket URL is built from
    # ${location.host}, and only by viewer.connect(), which this page never calls).
    urls = set(re.findall(r"[a-z][a-z0-9+.-]*://[a-z0-9][a-z0-9.-]*", html, flags=re.IGNORECASE))
    # XML namespace names inside the bundled three.js are identifiers, never fetched.
    assert urls <= {"http://www.w3.org"}, urls
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)\s*=", html, re.IGNORECASE)


def test_exported_animation_shows_the_robot_in_chromium(
    five_bar: FiveBar, browser: Any, tmp_path: Path
) -> None:
    times, qs, forces, singularity = scripted_motion()
    viewer = RobotViewer(
        five_bar.model,
        five_bar.visual_model,
        [(five_bar.end_effector, five_bar.right_tip)],
        five_bar.end_effector,
        server=False,
    )
    viewer.animate(times, qs, forces=forces, singularity=singularity, force_scale=0.05)
    page = viewer.save_html(tmp_path / "five_bar.html")

    browser.get(page.as_uri())
    wait_for_scene(browser)
    assert severe_console_messages(browser) == []
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0
    # Keys are at the sample times: the clip lasts as long as the motion, in seconds.
    assert browser.execute_script("return viewer.animator.duration") == pytest.approx(1.0)
    path_type = "return viewer.scene_tree.find(arguments[0]).object.type"
    assert browser.execute_script(path_type, [*SCENE, "ee_path", "<object>"]) == "Line"

    seek(browser, 0.0)
    img = screenshot(browser)
    assert img.std() > 10.0 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    counts = pixel_counts(img)
    assert counts["orange"] > 300, counts
    assert counts["yellow"] > 300, counts
    assert counts["red"] > 50, counts  # the end-effector sphere
    np.testing.assert_allclose(link_rgb(browser, "right_proximal_0"), ORANGE, atol=0.01)
    force_node = [*SCENE, "force"]
    visible = "return viewer.scene_tree.find(arguments[0]).object.visible"
    assert browser.execute_script(visible, force_node) is False

    assert counts["magenta"] < 50, counts  # only the small closure sphere

    seek(browser, 0.5)  # between the samples where the 10 N push acts
    assert browser.execute_script(visible, force_node) is True
    pushed = pixel_counts(screenshot(browser))
    assert pushed["magenta"] > 100, pushed  # a 0.5 m arrow

    seek(browser, 1.0)  # singularity measure 0: every moving link red
    np.testing.assert_allclose(link_rgb(browser, "right_proximal_0"), (1.0, 0.0, 0.0), atol=0.01)
    singular = pixel_counts(screenshot(browser))
    # What orange is left is antialiasing of meshcat's red x axis at the base.
    assert singular["orange"] < counts["orange"] / 4, singular
    assert singular["red"] > counts["orange"] + counts["yellow"], singular
    assert browser.execute_script(visible, force_node) is False
    assert severe_console_messages(browser) == []


def test_displayed_pose_near_a_singularity_is_tinted_toward_red(
    five_bar: FiveBar, browser: Any, tmp_path: Path
) -> None:
    viewer = RobotViewer(five_bar.model, five_bar.visual_model, server=False)
    # Half the threshold (0.1): halfway between the URDF colour and red.
    viewer.display(HOME, singularity=0.05)
    browser.get(viewer.save_html(tmp_path / "near_singular.html").as_uri())
    wait_for_scene(browser, animated=False)
    halfway = 0.5 * (np.array(ORANGE) + (1.0, 0.0, 0.0))
    # pinocchio sends colours as 8-bit integers.
    np.testing.assert_allclose(link_rgb(browser, "right_proximal_0"), halfway, atol=1 / 255)
    # The fixed base is not tinted.
    np.testing.assert_allclose(link_rgb(browser, "base_link_0"), (0.5, 0.5, 0.5), atol=1 / 255)
    assert severe_console_messages(browser) == []


# ------------------------------------------------------------------------- live server


def test_live_server_answers_on_loopback_only(five_bar: FiveBar) -> None:
    if not Path("/proc/net/tcp").exists():
        pytest.skip("needs Linux's /proc/net/tcp to list listening sockets")
    with RobotViewer(five_bar.model, five_bar.visual_model, server=True) as viewer:
        url = viewer.url()
        match = re.fullmatch(r"http://127\.0\.0\.1:(\d+)/static/", url)
        assert match, url
        no_proxy = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with no_proxy.open(url, timeout=10) as reply:
            assert reply.status == 200
            assert b"MeshCat.Viewer" in reply.read()

        zmq_url = viewer.zmq_url
        assert zmq_url is not None and zmq_url.startswith("tcp://127.0.0.1:")
        for port in (int(match.group(1)), int(zmq_url.rsplit(":", 1)[1])):
            # 0100007F is 127.0.0.1 as /proc/net/tcp writes it; nothing in tcp6.
            assert listening_addresses(port) == ["0100007F"], port


def test_live_server_page_shows_the_animation(five_bar: FiveBar, browser: Any) -> None:
    times, qs, forces, singularity = scripted_motion()
    with RobotViewer(
        five_bar.model,
        five_bar.visual_model,
        [(five_bar.end_effector, five_bar.right_tip)],
        five_bar.end_effector,
        server=True,
    ) as viewer:
        viewer.animate(times, qs, forces=forces, singularity=singularity)
        browser.get(viewer.url())  # joins late: the server replays the whole scene
        wait_for_scene(browser)
        seek(browser, 1.0)
        np.testing.assert_allclose(
            link_rgb(browser, "right_proximal_0"), (1.0, 0.0, 0.0), atol=0.01
        )
        assert severe_console_messages(browser) == []


def test_offline_viewer_has_no_url(five_bar: FiveBar) -> None:
    viewer = RobotViewer(five_bar.model, five_bar.visual_model, server=False)
    with pytest.raises(ViewerError, match="server=False"):
        viewer.url()


def test_closed_viewer_has_no_url_but_keeps_its_scene(five_bar: FiveBar) -> None:
    viewer = RobotViewer(five_bar.model, five_bar.visual_model, server=True)
    viewer.display(HOME)
    viewer.close()
    with pytest.raises(ViewerError, match="closed"):
        viewer.url()
    assert "MeshCat.Viewer" in viewer.static_html()


# ------------------------------------------------------------------------- meshes


ASCII_STL = """solid part
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
endsolid part
"""


def one_link_urdf(*mesh_names: str) -> str:
    visuals = "".join(
        f'<visual><geometry><mesh filename="{name}"/></geometry></visual>' for name in mesh_names
    )
    return f"""<?xml version="1.0"?>
<robot name="one_link">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    {visuals}
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_missing_mesh_raises_viewer_error_naming_urdf_and_mesh(tmp_path: Path) -> None:
    urdf = tmp_path / "one_link.urdf"
    urdf.write_text(one_link_urdf("package://one_link/meshes/arm.stl", "meshes/forearm.stl"))
    model = pin.buildModelFromUrdf(str(urdf))
    with pytest.raises(ViewerError, match=r"one_link\.urdf") as info:
        load_visual_model(urdf, model)
    assert "package://one_link/meshes/arm.stl" in str(info.value)
    assert "meshes/forearm.stl" in str(info.value)


def test_package_and_relative_mesh_paths_resolve_next_to_the_urdf(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "arm.stl").write_text(ASCII_STL)
    urdf = tmp_path / "one_link.urdf"
    urdf.write_text(one_link_urdf("package://one_link/meshes/arm.stl", "meshes/arm.stl"))
    model = pin.buildModelFromUrdf(str(urdf))
    visual_model = load_visual_model(urdf, model)
    expected = str((tmp_path / "meshes" / "arm.stl").resolve())
    assert [g.meshPath for g in visual_model.geometryObjects] == [expected, expected]


def test_missing_urdf_raises_viewer_error(tmp_path: Path) -> None:
    with pytest.raises(ViewerError, match="nowhere.urdf"):
        load_visual_model(tmp_path / "nowhere.urdf", pin.Model())


# ------------------------------------------------------------------------- bad input


@pytest.fixture()
def offline(five_bar: FiveBar) -> RobotViewer:
    return RobotViewer(five_bar.model, five_bar.visual_model, server=False)


def test_display_rejects_a_configuration_of_the_wrong_size(offline: RobotViewer) -> None:
    with pytest.raises(ViewerError, match="q must be 4 finite values"):
        offline.display(np.zeros(3))


def test_display_rejects_a_negative_singularity_measure(offline: RobotViewer) -> None:
    with pytest.raises(ViewerError, match=">= 0"):
        offline.display(HOME, singularity=-1.0)


def test_forces_need_an_end_effector_frame(offline: RobotViewer) -> None:
    times, qs, forces, _ = scripted_motion()
    with pytest.raises(ViewerError, match="end_effector_frame"):
        offline.animate(times, qs, forces=forces)


def test_animate_rejects_times_that_do_not_increase(offline: RobotViewer) -> None:
    _, qs, _, _ = scripted_motion()
    with pytest.raises(ViewerError, match="strictly increasing"):
        offline.animate(np.zeros(len(qs)), qs)


def test_animate_rejects_configurations_of_the_wrong_shape(offline: RobotViewer) -> None:
    times, qs, _, _ = scripted_motion()
    with pytest.raises(ViewerError, match=r"qs must have shape \(N, nq\) = \(6, 4\)"):
        offline.animate(times, qs[:, :3])


def test_unknown_frame_id_lists_the_frames(five_bar: FiveBar) -> None:
    with pytest.raises(ViewerError, match="out of range; frames are 0: universe"):
        RobotViewer(five_bar.model, five_bar.visual_model, [(0, 999)], server=False)


def exported_commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands inlined in an exported page, in replay order."""
    blobs = re.findall(r'parallel_lqr_command\("([A-Za-z0-9+/=]+)"\);', html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def animation_key_times(html: str) -> list[float]:
    """Key times [s] of the first track of the exported animation (the last command)."""
    command = exported_commands(html)[-1]
    assert command["type"] == "set_animation"
    clip = command["animations"][0]["clip"]
    return [key["time"] / clip["fps"] for key in clip["tracks"][0]["keys"]]


def test_animation_keys_sit_at_the_sample_times(offline: RobotViewer) -> None:
    times, qs, _, _ = scripted_motion()
    offline.animate(5.0 + times, qs)
    np.testing.assert_allclose(animation_key_times(offline.static_html()), times, atol=1e-12)


def test_display_after_an_animation_stops_it(offline: RobotViewer) -> None:
    times, qs, _, _ = scripted_motion()
    offline.animate(times, qs)
    offline.display(HOME)
    kinds = [command["type"] for command in exported_commands(offline.static_html())]
    assert "set_animation" not in kinds
    assert "set_object" in kinds


def test_resampled_animation_keys_sit_at_the_given_rate(offline: RobotViewer) -> None:
    times, qs, _, singularity = scripted_motion(n=11)
    offline.animate(2.0 * times, qs, singularity=singularity, fps=7.0)
    expected = np.arange(15) / 7.0  # 0 to 2 s at 7 frames per second
    np.testing.assert_allclose(animation_key_times(offline.static_html()), expected, atol=1e-12)


# ------------------------------------------------------------------------- server process


def process_gone(pid: int) -> bool:
    """True once ``pid`` has exited (a zombie waiting to be reaped counts as gone)."""
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except (FileNotFoundError, ProcessLookupError):
        return True


def wait_until_gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while not process_gone(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_server_module_serves_on_loopback_and_stops_at_the_end_of_its_input() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "parallel_lqr.viewer.server", "--exit-on-eof"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        zmq_line, web_line = proc.stdout.readline(), proc.stdout.readline()
        assert re.fullmatch(r"zmq_url=tcp://127\.0\.0\.1:\d+\n", zmq_line), zmq_line
        assert re.fullmatch(r"web_url=http://127\.0\.0\.1:\d+/static/\n", web_line), web_line
        proc.stdin.close()
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_closing_a_viewer_stops_its_server(five_bar: FiveBar) -> None:
    viewer = RobotViewer(five_bar.model, five_bar.visual_model, server=True)
    (pid,) = running_servers()
    viewer.close()
    assert process_gone(pid)
    assert running_servers() == []


def test_server_does_not_outlive_a_killed_viewer_process() -> None:
    # A process that starts a server and is then killed with SIGKILL: no atexit, no
    # close; the server sees its stdin end and stops.
    script = (
        "from parallel_lqr.viewer.process import start_server\n"
        "proc, _, _ = start_server(30.0)\n"
        "print(proc.pid, flush=True)\n"
        "import time; time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        server_pid = int(parent.stdout.readline())
        assert not process_gone(server_pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        assert wait_until_gone(server_pid), f"server {server_pid} outlived its viewer process"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_server_program_imports_nothing_from_the_package() -> None:
    # The viewer runs it from its file (python -P server.py) to start fast: an import
    # of parallel_lqr there would pull in Pinocchio, or fail outside an installed tree.
    import ast

    import parallel_lqr.viewer.server as server

    tree = ast.parse(Path(server.__file__).read_text())
    modules = [
        name
        for node in ast.walk(tree)
        for name in (
            [a.name for a in node.names]
            if isinstance(node, ast.Import)
            else [node.module or ""]
            if isinstance(node, ast.ImportFrom)
            else []
        )
    ]
    assert modules and not [m for m in modules if m.split(".")[0] == "parallel_lqr"], modules
