"""Interrupts: Ctrl-C, SIGTERM and SIGHUP stop a command cleanly, and leave no process behind."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import FIVE_BAR, ROOT


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out.extend(int(c) for c in text)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def _wait_gone(pid: int, timeout: float = 15.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not _alive(pid):
            return True
        time.sleep(0.05)
    return False


def _read_line(proc: subprocess.Popen[bytes], timeout: float) -> str:
    assert proc.stdout is not None
    fd = proc.stdout.fileno()
    data = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(fd, selectors.EVENT_READ)
        while b"\n" not in data:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                break
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            data += chunk
    return data.decode("utf-8", "replace")


@pytest.mark.parametrize(
    "sig,code,message",
    [
        (signal.SIGINT, 130, "parallel-lqr: interrupted"),
        (signal.SIGTERM, 128 + signal.SIGTERM, "parallel-lqr: stopped by SIGTERM"),
        (signal.SIGHUP, 128 + signal.SIGHUP, "parallel-lqr: stopped by SIGHUP"),
    ],
    ids=["SIGINT", "SIGTERM", "SIGHUP"],
)
def test_a_signal_to_view_stops_it_and_its_meshcat_server(sig, code, message):
    proc = subprocess.Popen(
        [sys.executable, "-m", "parallel_lqr", "view", str(FIVE_BAR)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    try:
        line = _read_line(proc, timeout=120)
        assert "meshcat viewer at http://127.0.0.1:" in line, line
        servers = _children(proc.pid)
        assert servers, "the viewer started no server process"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.decode()
    assert proc.returncode == code, text
    assert "Traceback" not in text and text.strip().splitlines() == [message]
    for pid in servers:
        assert _wait_gone(pid), f"server {pid} outlived the viewer"


def _read_until(stream_fd: int, needle: bytes, timeout: float) -> bytes:
    data = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(stream_fd, selectors.EVENT_READ)
        while needle not in data:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                break
            chunk = os.read(stream_fd, 4096)
            if not chunk:
                break
            data += chunk
    return data


@pytest.mark.parametrize(
    "sig,code,message",
    [
        (signal.SIGINT, 130, "parallel-lqr: interrupted; kept the run up to t = "),
        (signal.SIGTERM, 128 + signal.SIGTERM, "parallel-lqr: stopped by SIGTERM; kept the run"),
    ],
    ids=["SIGINT", "SIGTERM"],
)
def test_an_interrupted_stabilize_keeps_the_run_so_far(sig, code, message, tmp_path):
    from parallel_lqr.simulation import SimulationResult

    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "stabilize",
            str(FIVE_BAR),
            "--duration",
            "600",
            "--out",
            str(out),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    try:
        assert proc.stderr is not None
        seen = _read_until(proc.stderr.fileno(), b"step/s", timeout=180)
        assert b"step/s" in seen, seen[-2000:]
        time.sleep(1.0)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.decode(errors="replace")
    assert proc.returncode == code, text[-2000:]
    assert "Traceback" not in text
    last = text.replace("\r", "\n").strip().splitlines()[-1]
    assert last.startswith(message), last
    res = SimulationResult.load(out / "hold_lqr.npz")
    assert 0 < res.times[-1] < 600
    assert res.events[-1]["kind"] == "interrupted"
    assert (out / "hold_lqr.csv").stat().st_size > 0
    assert len(res.times) == len(res.states) == len(res.actions)
