"""Helpers shared by the test modules: states and finite differences on the manifold,
headless Chromium, and listening sockets.

Fixtures live in conftest.py (``browser`` among them); these are plain functions and
constants, imported where needed.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.linalg import null_space
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.tangent import tangent_basis


def random_state(robot, rng, spread=0.05):
    """A random state on the manifold near the first pose: q projected, v in the null
    space of the velocity Jacobian."""
    q = robot.project_configuration(robot.pose() + spread * rng.standard_normal(robot.nq))
    v = null_space(robot.velocity_jacobian(q)) @ rng.standard_normal(
        robot.nv - robot.constraint_rank
    )
    return np.concatenate([q, v])


def lqr_states(robot, eq, x0, steps, dt=1e-3):
    """States and actions of the plant under the fixed-point LQR acting on the true state."""
    law = FixedPointLQR(robot, eq)
    plant = PinocchioPlant(robot)
    x = plant.reset(x0)
    out = [x]
    actions = []
    for _ in range(steps):
        u = law(x)
        x = plant.project(plant.step(u, {}, dt))
        out.append(x)
        actions.append(u)
    return out, actions


def perturbed_state(robot, x, scale, seed=0):
    """``x`` moved along a random tangent vector (``scale`` per basis column), back on X."""
    rng = np.random.default_rng(seed)
    basis = tangent_basis(robot.state_constraint_jacobian(x))
    return robot.project_state(
        robot.state_integrate(x, basis @ (scale * rng.standard_normal(basis.shape[1])))
    )


def fd4(f, x, directions, h=1e-3):
    """Fourth-order central differences of f along the given directions (columns)."""
    return np.column_stack(
        [
            (-f(x + 2 * h * d) + 8 * f(x + h * d) - 8 * f(x - h * d) + f(x - 2 * h * d)) / (12 * h)
            for d in directions.T
        ]
    )


def relative_error(a, b):
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
# Headless, offline and with software WebGL: SwiftShader through ANGLE, opted in
# explicitly (Chromium's silent fallback to it is deprecated).
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
    "--disable-quic",
    "--no-proxy-server",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--window-size=1000,800",
]
SCENE = ["meshcat", "parallel_lqr"]
"""Path of the package's root node in meshcat's scene tree."""


def wait_for_scene(driver: Any, animated: bool = True) -> None:
    """Wait until the page has built the robot (and loaded its animation)."""
    from selenium.webdriver.support.ui import WebDriverWait

    link = [*SCENE, "robot", "visuals", "right_proximal_0", "<object>"]
    script = (
        "return typeof viewer !== 'undefined'"
        " && viewer.scene_tree.find(arguments[0]).object.type === 'Mesh'"
        + (" && viewer.animator.actions.length > 0;" if animated else ";")
    )
    WebDriverWait(driver, 60).until(lambda d: d.execute_script(script, link))


def seek(driver: Any, t: float) -> None:
    """Pause the animation at ``t`` [s] and wait until that frame is on screen."""
    driver.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", t)
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "requestAnimationFrame(() => requestAnimationFrame(() => done(true)));"
    )


def link_rgb(driver: Any, geometry: str) -> np.ndarray:
    path = [*SCENE, "robot", "visuals", geometry, "<object>"]
    rgb = driver.execute_script(
        "const c = viewer.scene_tree.find(arguments[0]).object.material.color;"
        "return [c.r, c.g, c.b];",
        path,
    )
    return np.array(rgb)


def screenshot(driver: Any) -> np.ndarray:
    from PIL import Image

    image = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
    return np.asarray(image).astype(int)


def pixel_counts(img: np.ndarray) -> dict[str, int]:
    """Pixels of the robot's colours; meshcat's background is blue, its grid grey."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return {
        "orange": int(np.sum((r > 150) & (g > 60) & (g < 160) & (b < 90) & (r - g > 60))),
        "yellow": int(np.sum((r > 170) & (g > 140) & (b < 110) & (r - g < 80))),
        "red": int(np.sum((r > 120) & (g < 70) & (b < 70))),
        "magenta": int(np.sum((r > 180) & (g < 90) & (b > 100) & (b < 230))),  # force arrow
    }


def severe_console_messages(driver: Any) -> list[str]:
    """Errors logged by the page (the browser's own favicon request aside)."""
    return [
        e["message"]
        for e in driver.get_log("browser")
        if e["level"] == "SEVERE" and "favicon.ico" not in e["message"]
    ]


def listening_addresses(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port``, from /proc/net."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(table)
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            address, _, hex_port = fields[1].partition(":")
            if fields[3] == "0A" and int(hex_port, 16) == port:  # 0A = LISTEN
                found.append(address)
    return found
