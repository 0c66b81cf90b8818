"""The meshcat server as a child process: started, found, and never left behind.

:func:`start_server` runs the program of :mod:`parallel_lqr.viewer.server` with
``--exit-on-eof`` and a pipe on its standard input, and reads the two URLs it prints.  Three things
stop the server, so none outlives the viewer that started it:

* :func:`stop_server`, called by :meth:`RobotViewer.close` (and its finalizer);
* :func:`stop_all_servers` at interpreter exit (``atexit``);
* the end of its standard input, which the kernel closes when this process ends
  in any way, SIGKILL included: the server stops itself then.
"""

from __future__ import annotations

import atexit
import os
import selectors
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

import meshcat

from parallel_lqr.errors import ViewerError

_SERVER_FILE = Path(__file__).resolve().with_name("server.py")
"""The server program, :mod:`parallel_lqr.viewer.server`."""

_SERVERS: weakref.WeakSet[subprocess.Popen[bytes]] = weakref.WeakSet()
"""Servers started by this process and not stopped yet."""


def start_server(timeout: float) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start a meshcat server bound to 127.0.0.1.

    Parameters
    ----------
    timeout:
        How long to wait for the server to print its URLs [s].

    Returns
    -------
    process, zmq_url, web_url

    Raises
    ------
    ViewerError
        If the server does not start in time; the message holds its error output.
    """
    env = dict(os.environ)
    # Like meshcat's own launcher: the child finds meshcat even if it was put on
    # sys.path by hand.
    paths = [str(Path(meshcat.__file__).resolve().parents[1])]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    stderr = tempfile.TemporaryFile()
    # The server module's own file, run as a script: the same program as
    # `python -m parallel_lqr.viewer.server`, without importing this package and
    # Pinocchio first (measured: 1.2 s instead of 4.1 s to start, on a loaded
    # 2-core machine).  -P keeps the module's folder off sys.path.
    proc = subprocess.Popen(
        [sys.executable, "-u", "-P", str(_SERVER_FILE), "--exit-on-eof"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=stderr,
        env=env,
        start_new_session=True,  # a Ctrl-C meant for the viewer's terminal is ours to handle
    )
    _SERVERS.add(proc)
    assert proc.stdout is not None
    # Read the raw pipe: a buffered readline could swallow both lines while select()
    # waits for more.
    fd = proc.stdout.fileno()
    urls: dict[str, str] = {}
    pending = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(fd, selectors.EVENT_READ)
        while len(urls) < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                break
            chunk = os.read(fd, 4096)
            if not chunk:  # the server exited
                break
            pending += chunk
            *lines, pending = pending.split(b"\n")
            for line in lines:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    if len(urls) < 2:
        stop_server(proc)
        stderr.seek(0)
        err = stderr.read().decode("utf-8", "replace").strip()
        stderr.close()
        raise ViewerError(
            f"the meshcat server did not start (exit code {proc.returncode}, "
            f"waited up to {timeout:g} s): {err or 'no output'}"
        )
    stderr.close()
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen[bytes] | None) -> None:
    """Stop a server started by :func:`start_server` and reap it; idempotent."""
    if proc is None:
        return
    _SERVERS.discard(proc)
    for pipe in (proc.stdin, proc.stdout):
        if pipe is not None:
            pipe.close()
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=5.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def running_servers() -> list[int]:
    """Process ids of the servers this process started that are still running."""
    return sorted(p.pid for p in list(_SERVERS) if p.poll() is None)


def stop_all_servers() -> None:
    """Stop every server this process started (run at interpreter exit)."""
    for proc in list(_SERVERS):
        stop_server(proc)


atexit.register(stop_all_servers)
