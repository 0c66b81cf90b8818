"""The meshcat server of the viewer, bound to the loopback interface only.

Run it as a program::

    python -m parallel_lqr.viewer.server

It prints ``zmq_url=tcp://127.0.0.1:PORT`` and ``web_url=http://127.0.0.1:PORT/static/``
and serves until it is stopped (Ctrl-C, SIGTERM, or, with ``--exit-on-eof``, the end
of its standard input).  :class:`~parallel_lqr.viewer.RobotViewer` starts one per
viewer (:mod:`parallel_lqr.viewer.process`) with ``--exit-on-eof`` on a pipe, so the
server stops with its viewer's process however that process ends.

It differs from meshcat 0.3.2's own server (``meshcat-server``) in two ways:

* both sockets are bound to 127.0.0.1: meshcat's ``tornado.web.Application.listen(port)``
  passes no address, which binds the HTTP / websocket server to *every* interface
  although meshcat prints a 127.0.0.1 URL;
* a browser that connects late gets each animation after the objects it drives (a
  meshcat animation binds its tracks when it starts).

This module imports nothing else from :mod:`parallel_lqr`.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Sequence
from typing import Any

import tornado.web
from meshcat.servers import zmqserver
from meshcat.servers.tree import walk

HOST = "127.0.0.1"
"""The only interface the server listens on."""


class LoopbackApplication(tornado.web.Application):
    """A tornado application that listens on :data:`HOST` whatever address it is given."""

    def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
        return super().listen(port, HOST, **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's zmq-to-websocket bridge, on :data:`HOST`, replaying animations last."""

    def __init__(self) -> None:
        super().__init__(host=HOST)

    def make_app(self) -> LoopbackApplication:
        return LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    zmqserver.StaticFileHandlerNoCache,
                    {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                ),
                (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
            ]
        )

    def send_scene(self, websocket: Any) -> None:
        animations = []
        for node in walk(self.tree):
            if node.object is not None:
                websocket.write_message(node.object, binary=True)
            for p in node.properties:
                websocket.write_message(p, binary=True)
            if node.transform is not None:
                websocket.write_message(node.transform, binary=True)
            if node.animation is not None:
                animations.append(node.animation)
        for a in animations:
            websocket.write_message(a, binary=True)

    def stop(self) -> None:
        """Stop serving; safe to call from any thread."""
        self.ioloop.add_callback(self.ioloop.stop)


def _stop_at_eof(bridge: LoopbackBridge) -> None:
    """Block until standard input ends (the parent closed the pipe or died), then stop."""
    stream = sys.stdin.buffer
    while stream.read(4096):
        pass
    bridge.stop()


def main(argv: Sequence[str] | None = None) -> int:
    """Serve until stopped; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m parallel_lqr.viewer.server",
        description="meshcat's zmq + HTTP server, bound to 127.0.0.1 only",
    )
    parser.add_argument(
        "--exit-on-eof",
        action="store_true",
        help="stop when standard input ends (for a server started by another process)",
    )
    args = parser.parse_args(argv)
    bridge = LoopbackBridge()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    if args.exit_on_eof:
        threading.Thread(target=_stop_at_eof, args=(bridge,), daemon=True).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
