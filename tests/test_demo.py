"""``parallel-lqr demo`` end to end, its HTML animation in a real browser, and ``view``."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
import urllib.request

import pytest

from parallel_lqr.demo import run_demo

from .conftest import FIVE_BAR
from .helpers import listening_addresses, pixel_counts, screenshot, seek, wait_for_scene

THROW = FIVE_BAR.parent / "throw.npz"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The full demo (55 s on a loaded 2-core machine): the tests that use it are slow."""
    out = tmp_path_factory.mktemp("demo")
    return out, run_demo(out, progress=False)


@pytest.mark.slow
def test_demo_writes_figures_animations_records_and_summary(demo):
    out, summary = demo
    for stem in ("case_a_lqr", "case_a_ct"):
        for suffix in (".png", ".svg", ".npz", ".html"):
            assert (out / f"{stem}{suffix}").stat().st_size > 0
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(summary))
    a = summary["case_a_lqr"]
    assert a["recovered"] and a["final_error"] < 1e-3 and len(a["disturbances"]) == 10
    ct = summary["case_a_ct"]
    assert not ct["recovered"] and ct["max_commanded_action"] > 1e6


@pytest.mark.slow
@pytest.mark.skipif(not THROW.is_file(), reason="case B needs robots/five_bar/throw.npz")
def test_demo_case_b_lqr_tracks_and_ct_loses_the_throw(demo):
    out, summary = demo
    b = summary["case_b"]
    assert b["lqr"]["tracked"] and not b["ct"]["tracked"]
    assert len(b["lqr"]["singularity_crossings"]) >= 2
    for name in ("track.png", "track.svg", "track_lqr.npz", "track_ct.npz"):
        assert (out / "case_b" / name).stat().st_size > 0
    assert (out / "case_b.html").stat().st_size > 0 and (out / "case_b_ct.html").stat().st_size > 0


@pytest.mark.slow
def test_demo_animation_draws_the_robot_in_chromium(demo, browser):
    out, _ = demo
    browser.get((out / "case_a_lqr.html").as_uri())
    wait_for_scene(browser)
    seek(browser, 0.5)
    img = screenshot(browser)
    assert img.std() > 10  # not a blank page
    # at the singular upright pose every moving link is drawn red (singularity colouring)
    assert pixel_counts(img)["red"] > 500
    seek(browser, 7.6)  # during the third push: the force arrow is drawn
    assert pixel_counts(screenshot(browser))["magenta"] > 20


def test_view_serves_on_loopback(tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "view",
            str(FIVE_BAR),
            "--pose",
            "upright",
            "--exit-after",
            "20",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        match = re.search(r"(http://127\.0\.0\.1:\d+/static/)", line)
        assert match, line + proc.stderr.read() if proc.poll() is not None else line
        deadline = time.monotonic() + 10
        while True:
            try:
                page = urllib.request.urlopen(match.group(1), timeout=5).read()
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        assert b"meshcat" in page.lower() or b"<html" in page.lower()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    # SIGTERM ends `view` without its cleanup: the server stops when its stdin closes
    port = int(match.group(1).rsplit(":", 1)[1].split("/")[0])
    deadline = time.monotonic() + 10
    while listening_addresses(port) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert listening_addresses(port) == []


@pytest.mark.slow
def test_view_writes_html_of_a_run(tmp_path, demo):
    out, _ = demo
    html = tmp_path / "run.html"
    code = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "view",
            str(FIVE_BAR),
            "--run",
            str(out / "case_a_lqr.npz"),
            "--html",
            str(html),
        ],
        capture_output=True,
        text=True,
    )
    assert code.returncode == 0, code.stderr
    assert html.stat().st_size > 100_000


def test_view_draws_robots_with_package_meshes_and_without_loops(tmp_path):
    """Cassie's meshes come from example-robot-data (package://); the double pendulum has
    no loop, so no singularity measure: both must export."""
    for name in ("cassie_leg", "double_pendulum"):
        html = tmp_path / f"{name}.html"
        yaml_path = FIVE_BAR.parents[1] / name / f"{name}.yaml"
        proc = subprocess.run(
            [sys.executable, "-m", "parallel_lqr", "view", str(yaml_path), "--html", str(html)],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, proc.stderr
        assert html.stat().st_size > 100_000
