"""The meshcat scene as recorded commands, and standalone HTML built from them.

:class:`SceneRecorder` is a meshcat window (what ``meshcat.Visualizer(window=...)``
talks to) that keeps the scene in the same tree as meshcat's server keeps, and
forwards every command to a server if it has one.  :func:`standalone_html` turns the
recorded commands into one page with meshcat's own JavaScript bundle inlined: it
opens from a file, with no server and no network.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

import meshcat
import umsgpack  # meshcat's wire format (u-msgpack-python, a meshcat dependency)
from meshcat.servers.tree import SceneTree, find_node, walk

from parallel_lqr.errors import ViewerError

# meshcat's JavaScript bundle (what meshcat.servers.zmqserver.VIEWER_ROOT points to;
# importing that module here would pull in its server stack for nothing).
BUNDLE = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"

_HTML_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{bundle}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function parallel_lqr_command(b64) {{
    var s = atob(b64);
    var bytes = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) {{ bytes[i] = s.charCodeAt(i); }}
    viewer.handle_command_bytearray(bytes);
}}
{commands}
</script>
</body>
</html>
"""


class SceneRecorder:
    """A meshcat window that keeps the scene, and forwards to a server if given one.

    ``meshcat.Visualizer(window=...)`` accepts any object with this interface.  The
    scene is kept in the same tree as meshcat's server keeps (last object, transform
    and animation per path, properties in order), so the static HTML shows what a
    browser connected to the server shows.
    """

    def __init__(self, upstream: Any | None = None) -> None:
        self.upstream = upstream
        self.tree = SceneTree()

    @property
    def web_url(self) -> str | None:
        return None if self.upstream is None else str(self.upstream.web_url)

    def send(self, command: Any) -> None:
        data = command.lower()
        packed = umsgpack.packb(data)
        kind = data["type"]
        path = [p for p in str(data.get("path", "")).split("/") if p]
        if kind == "set_object":
            node = find_node(self.tree, path)
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            find_node(self.tree, path).transform = packed
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = packed if data["animations"] else None
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        if self.upstream is not None:
            self.upstream.send(command)

    def commands(self) -> list[bytes]:
        """The scene as msgpack commands, animations last.

        A meshcat animation binds its tracks when it starts; an animation replayed
        before the objects it drives (meshcat keeps it at the root of the tree, which
        is walked first) would drive placeholders instead.
        """
        scene: list[bytes] = []
        animations: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                scene.append(node.object)
            scene.extend(node.properties)
            if node.transform is not None:
                scene.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return scene + animations

    def get_scene(self) -> str:
        """The recorded scene as standalone HTML (:func:`standalone_html`)."""
        return standalone_html(self.commands())

    def wait(self) -> str:
        if self.upstream is None:
            raise ViewerError("an offline viewer (server=False) has no browser to wait for")
        return str(self.upstream.wait())


def standalone_html(commands: list[bytes], title: str = "parallel_lqr") -> str:
    """One HTML page that replays meshcat ``commands`` (msgpack) in meshcat's viewer.

    The JavaScript bundle and every command are inlined; no remote resource is
    referenced.
    """
    bundle = BUNDLE.read_text(encoding="utf-8")
    calls = "\n".join(
        f'parallel_lqr_command("{base64.b64encode(c).decode("ascii")}");' for c in commands
    )
    return _HTML_TEMPLATE.format(title=title, bundle=bundle, commands=calls)
