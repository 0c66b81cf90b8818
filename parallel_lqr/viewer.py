"""3-D viewer of parallel robots in meshcat: poses, loop closures, animations.

The robot geometry is drawn by Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer`.
On top of it, :class:`RobotViewer` draws

* a small sphere at each loop-closure point (one per frame of each closure pair, so an
  opened loop shows as two separate spheres);
* the moving links tinted toward red as the pose nears a forward singularity;
* in an animation, the end-effector path (a line) and the disturbance force acting on
  the end effector (an arrow whose length is proportional to the force).

Animations are meshcat animations (:class:`meshcat.animation.Animation`): they play in
real time in the browser, with meshcat's play / pause / reset / time-scrubber controls.

Two modes
---------
``server=True``
    Starts meshcat's zmq + HTTP server as a child process, bound to the loopback
    interface only (127.0.0.1).  meshcat 0.3.2's own ``meshcat.Visualizer()`` binds its
    zmq socket to 127.0.0.1 but its HTTP / websocket server to *every* interface
    (``tornado.web.Application.listen(port)`` with no address), although it prints a
    127.0.0.1 URL; the server started here passes the address explicitly.
``server=False``
    No process, no port: the scene is only recorded in memory, for
    :meth:`RobotViewer.static_html` and :meth:`RobotViewer.save_html`.

In both modes the standalone HTML is built here from the recorded scene, with meshcat's
own JavaScript bundle inlined: it opens from a file with no server and no network.
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
import selectors
import subprocess
import sys
import tempfile
import time
import weakref
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack  # meshcat's wire format (u-msgpack-python, a meshcat dependency)
from meshcat.animation import Animation
from meshcat.servers.tree import SceneTree, find_node, walk
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer
from yourdfpy import filename_handler_magic

from parallel_lqr.description import resolve_package_path
from parallel_lqr.errors import ViewerError

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

__all__ = ["RobotViewer", "load_visual_model"]

# meshcat's JavaScript bundle (what meshcat.servers.zmqserver.VIEWER_ROOT points to;
# importing that module here would pull in its server stack for nothing).
_BUNDLE = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"

#: Colour that links blend toward at a forward singularity (RGB in [0, 1]).
SINGULAR_RGB: tuple[float, float, float] = (1.0, 0.0, 0.0)
_CLOSURE_RGB_A = 0x22CC44
_CLOSURE_RGB_B = 0xCC22CC
_PATH_RGB = 0x111111
_FORCE_RGB = 0xFF00AA
_UP_Z = np.array([0.0, 0.0, 1.0])
_Y = np.array([0.0, 1.0, 0.0])
_CAMERA = "/Cameras/default/rotated/<object>"  # meshcat's camera node
_TINY = 1e-6  # [m] length given to hidden arrows: a zero scale makes a singular matrix


# --------------------------------------------------------------------------------------
# Visual model
# --------------------------------------------------------------------------------------


def load_visual_model(urdf_path: str | Path, model: pin.Model) -> pin.GeometryModel:
    """Build the visual geometry model of ``model`` from its URDF.

    Mesh file names (``package://pkg/...``, ``file://...``, relative or absolute) are
    resolved first as installed packages (:func:`parallel_lqr.description.resolve_package_path`:
    ROS_PACKAGE_PATH, then the ``cmeel.prefix/share`` of wheels such as
    example-robot-data), then with yourdfpy's rules
    (:func:`yourdfpy.filename_handler_magic`): after dropping ``package://pkg/``,
    relative to the URDF's folder, then to each folder above it.  Every visual mesh
    must resolve to an existing file.

    Parameters
    ----------
    urdf_path:
        The URDF file that ``model`` was built from.
    model:
        The kinematic model whose joints the visuals are attached to.

    Returns
    -------
    pinocchio.GeometryModel
        The visual geometries, with absolute mesh paths.

    Raises
    ------
    ViewerError
        If the URDF cannot be read, a mesh file cannot be found (the message names the
        URDF and every missing mesh, as written in the URDF), or Pinocchio rejects the
        geometry.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise ViewerError(f"URDF file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ViewerError(f"{path}: not a well-formed URDF: {exc}") from exc

    missing: list[str] = []
    for visual in root.iter("visual"):
        for mesh in visual.iter("mesh"):
            name = mesh.get("filename", "")
            found = resolve_package_path(name) if name.startswith("package://") else None
            resolved = str(found) if found else filename_handler_magic(name, dir=str(path.parent))
            if not name or not os.path.isfile(resolved):
                missing.append(name)
            else:
                mesh.set("filename", str(Path(resolved).resolve()))
    if missing:
        listed = ", ".join(repr(m) for m in missing)
        raise ViewerError(
            f"{path}: cannot find mesh file(s) {listed} (looked in the installed packages, "
            f"then relative to {path.parent} and the folders above it, package:// prefix "
            "dropped)"
        )
    try:
        return pin.buildGeomFromUrdfString(
            model, ET.tostring(root, encoding="unicode"), pin.GeometryType.VISUAL
        )
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"{path}: Pinocchio cannot build the visual model: {exc}") from exc


# --------------------------------------------------------------------------------------
# Scene recording and the loopback server
# --------------------------------------------------------------------------------------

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


class _SceneRecorder:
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
        bundle = _BUNDLE.read_text(encoding="utf-8")
        commands = "\n".join(
            f'parallel_lqr_command("{base64.b64encode(c).decode("ascii")}");'
            for c in self.commands()
        )
        return _HTML_TEMPLATE.format(title="parallel_lqr", bundle=bundle, commands=commands)

    def wait(self) -> str:
        if self.upstream is None:
            raise ViewerError("an offline viewer (server=False) has no browser to wait for")
        return str(self.upstream.wait())


# Runs in the child process (python -c), so it imports nothing from parallel_lqr.
_SERVER_SCRIPT = r"""
import tornado.web
from meshcat.servers import zmqserver
from meshcat.servers.tree import walk


class LoopbackApplication(tornado.web.Application):
    # meshcat calls listen(port) with no address, which binds every interface.
    def listen(self, port, address=None, **kwargs):
        return super().listen(port, "127.0.0.1", **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    def make_app(self):
        return LoopbackApplication([
            (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache,
             {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}),
            (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
        ])

    # A browser that connects late gets the animation after the objects it drives.
    def send_scene(self, websocket):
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


bridge = LoopbackBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
bridge.run()
"""


def _start_loopback_server(timeout: float) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start a meshcat server bound to 127.0.0.1; return it with its zmq and web URLs."""
    env = dict(os.environ)
    # Like meshcat's own launcher: let the child find meshcat even if it was put on
    # sys.path by hand.
    paths = [str(Path(meshcat.__file__).resolve().parents[1])]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    stderr = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [sys.executable, "-u", "-c", _SERVER_SCRIPT],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=stderr,
        env=env,
        start_new_session=True,
    )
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
        _stop_server(proc)
        stderr.seek(0)
        err = stderr.read().decode("utf-8", "replace").strip()
        stderr.close()
        raise ViewerError(
            f"the meshcat server did not start (exit code {proc.returncode}, "
            f"waited up to {timeout:g} s): {err or 'no output'}"
        )
    stderr.close()
    return proc, urls["zmq_url"], urls["web_url"]


def _stop_server(proc: subprocess.Popen[bytes] | None) -> None:
    if proc is None:
        return
    if proc.stdout is not None:
        proc.stdout.close()
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=5.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _close(recorder: _SceneRecorder, proc: subprocess.Popen[bytes] | None) -> None:
    window = recorder.upstream
    if window is not None:
        window.zmq_socket.close(linger=0)
        recorder.upstream = None
    _stop_server(proc)


# --------------------------------------------------------------------------------------
# The viewer
# --------------------------------------------------------------------------------------


class RobotViewer:
    """A meshcat view of a (parallel) robot.

    Parameters
    ----------
    model:
        The kinematic model.
    visual_model:
        Its visual geometries, e.g. from :func:`load_visual_model`.
    closure_frames:
        Pairs ``(frame_a, frame_b)`` of frame ids of ``model`` that coincide when the
        loops are closed.  A sphere is drawn at each of the two frames.
    end_effector_frame:
        Frame id where the end-effector path is traced and disturbance forces are
        drawn, or ``None``.
    server:
        ``True`` starts a meshcat server on 127.0.0.1 (see :meth:`url`); ``False``
        records the scene for static HTML export only, with no process and no port.
    up:
        Direction of ``model``'s world frame drawn upward (meshcat's +z).  Default:
        against ``model.gravity``, or +z if gravity is zero.
    singularity_threshold:
        Value of the singularity measure below which links turn red: the colour is
        ``(1 - w) * base + w * red`` with ``w = clip(1 - s / threshold, 0, 1)``, so
        pure red at ``s = 0`` and the URDF colours for ``s >= threshold`` [same unit
        as the measure].
    marker_radius:
        Radius of the loop-closure spheres [m].  They are drawn over other geometry
        so that they stay visible inside an end-effector sphere.
    camera_position:
        Camera position in the displayed frame (``up`` along +z) [m].  The camera looks
        at the origin of ``model``'s world frame, which is meshcat's orbit centre.
        Default: 3.4 m in front along meshcat's -y, 1 m up.
    server_timeout:
        How long to wait for the server to start [s].

    Raises
    ------
    ViewerError
        If a frame id is out of range, ``up`` is zero, or the server does not start.
    """

    def __init__(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        closure_frames: Sequence[tuple[int, int]] = (),
        end_effector_frame: int | None = None,
        *,
        server: bool = True,
        up: ArrayLike | None = None,
        singularity_threshold: float = 0.1,
        marker_radius: float = 0.025,
        camera_position: ArrayLike = (0.0, -3.4, 1.0),
        server_timeout: float = 30.0,
    ) -> None:
        self.model = model
        self.visual_model = visual_model
        self.closure_frames = [(self._frame(a), self._frame(b)) for a, b in closure_frames]
        self.end_effector_frame = (
            None if end_effector_frame is None else self._frame(end_effector_frame)
        )
        if not singularity_threshold > 0.0:
            raise ViewerError(f"singularity_threshold must be > 0, got {singularity_threshold}")
        self.singularity_threshold = float(singularity_threshold)
        self._data = model.createData()
        up_transform = self._up_transform(up)  # checked before a server is started
        camera = self._camera_property(camera_position)

        self._proc: subprocess.Popen[bytes] | None = None
        upstream = None
        if server:
            self._proc, zmq_url, _ = _start_loopback_server(server_timeout)
            try:
                # meshcat prints the URL; url() gives it to whoever wants it.
                with contextlib.redirect_stdout(io.StringIO()):
                    upstream = meshcat.Visualizer(zmq_url=zmq_url).window
            except Exception as exc:
                _stop_server(self._proc)
                raise ViewerError(f"cannot connect to the meshcat server: {exc}") from exc
        self._recorder = _SceneRecorder(upstream)
        self._finalizer = weakref.finalize(self, _close, self._recorder, self._proc)
        self._vis = meshcat.Visualizer(window=self._recorder)
        self._root = self._vis["parallel_lqr"]

        self._root.set_transform(up_transform)
        self._vis[_CAMERA].set_property("position", camera)

        self._viz = MeshcatVisualizer(model, None, visual_model)
        self._viz.initViewer(viewer=self._root)
        self._viz.loadViewerModel(rootNodeName="robot")
        # Colour each tintable link shows in the browser; absent = unknown.
        self._sent_rgba: dict[int, tuple[float, ...]] = {
            i: tuple(float(c) for c in g.meshColor)
            for i, g in enumerate(visual_model.geometryObjects)
            if self._colourable(g)
        }
        self._animated = False

        for k, _ in enumerate(self.closure_frames):
            for tag, colour, r in (("a", _CLOSURE_RGB_A, 1.0), ("b", _CLOSURE_RGB_B, 0.6)):
                material = mg.MeshLambertMaterial(
                    color=colour, transparent=True, opacity=0.9, depthTest=False
                )
                self._root[f"closures/{k}/{tag}"].set_object(mg.Sphere(r * marker_radius), material)
        self._arrow_head = 0.06  # [m] full-size head length
        self._root["force/shaft"].set_object(
            mg.Cylinder(1.0, 0.012), mg.MeshLambertMaterial(color=_FORCE_RGB)
        )
        self._root["force/head"].set_object(
            mg.Cylinder(self._arrow_head, radiusTop=0.0, radiusBottom=0.03),
            mg.MeshLambertMaterial(color=_FORCE_RGB),
        )
        self._root["force"].set_property("visible", False)
        self.display(pin.neutral(model))

    # ------------------------------------------------------------------ public API

    @property
    def zmq_url(self) -> str | None:
        """The zmq URL of the meshcat server, or ``None`` for an offline viewer."""
        window = self._recorder.upstream
        return None if window is None else str(window.zmq_url)

    def url(self) -> str:
        """The URL to open in a browser (http://127.0.0.1:PORT/static/).

        Raises
        ------
        ViewerError
            For an offline viewer (``server=False``) or after :meth:`close`.
        """
        url = self._recorder.web_url
        if url is None:
            raise ViewerError(
                "this viewer has no server (server=False, or closed): "
                "use static_html() or save_html()"
            )
        return url

    def set_camera(self, position: ArrayLike) -> None:
        """Put the camera at ``position`` in the displayed frame (+z up) [m].

        The camera looks at the origin of the model's world frame.

        Raises
        ------
        ViewerError
            If ``position`` is not 3 finite numbers, or is the origin.
        """
        self._vis[_CAMERA].set_property("position", self._camera_property(position))

    def display(
        self,
        q: ArrayLike,
        singularity: float | None = None,
        force: ArrayLike | None = None,
        force_scale: float = 0.01,
    ) -> None:
        """Show the robot at configuration ``q``.

        Stops any animation and removes the end-effector path.

        Parameters
        ----------
        q:
            Configuration, shape ``(model.nq,)``.
        singularity:
            Forward-singularity measure (>= 0, 0 = singular), or ``None`` for the
            URDF colours.  See ``singularity_threshold``.
        force:
            World force on the end effector [N], drawn as an arrow, or ``None``.
        force_scale:
            Arrow length per unit force [m/N].

        Raises
        ------
        ViewerError
            If ``q``, ``singularity`` or ``force`` is malformed, or a force is given
            without an end-effector frame.
        """
        qv = self._check_q(q)
        s = None if singularity is None else self._check_singularity([singularity])[0]
        f = None if force is None else self._check_forces(np.reshape(force, (1, -1)), 1)[0]
        if not force_scale > 0.0:
            raise ViewerError(f"force_scale must be > 0, got {force_scale}")
        if self._animated:
            self._vis.set_animation(Animation(), play=False)
            self._animated = False
        self._root["ee_path"].delete()
        self._set_colours(s)
        self._viz.display(qv)
        pin.framesForwardKinematics(self.model, self._data, qv)
        for k, (a, b) in enumerate(self.closure_frames):
            self._root[f"closures/{k}/a"].set_transform(self._data.oMf[a].homogeneous)
            self._root[f"closures/{k}/b"].set_transform(self._data.oMf[b].homogeneous)
        if f is not None and np.any(f):
            self._place_arrow(self._root, f, force_scale)
            self._root["force"].set_property("visible", True)
        else:
            self._root["force"].set_property("visible", False)

    def animate(
        self,
        times: ArrayLike,
        qs: ArrayLike,
        *,
        forces: ArrayLike | None = None,
        singularity: ArrayLike | None = None,
        ee_path: bool = True,
        fps: float | None = None,
        force_scale: float = 0.01,
        play: bool = True,
        repetitions: int = 1,
    ) -> None:
        """Record a real-time meshcat animation of a trajectory.

        Parameters
        ----------
        times:
            Sample times, strictly increasing, shape ``(N,)`` [s].  The animation
            starts at ``times[0]`` and lasts ``times[-1] - times[0]`` at time scale 1.
        qs:
            Configurations, shape ``(N, model.nq)``.
        forces:
            World force on the end effector at each sample, shape ``(N, 3)`` [N];
            zero rows when no force acts.  Drawn as an arrow from the end effector,
            ``force_scale * |f|`` long, hidden while the force is zero.
        singularity:
            Forward-singularity measure at each sample, shape ``(N,)``, >= 0; links
            blend toward red below ``singularity_threshold``.
        ee_path:
            Draw the path of the end-effector frame (all N samples) as a line.
        fps:
            ``None`` keys the animation at the given samples.  A rate [1/s] resamples
            the trajectory at that rate (configurations interpolated on the manifold,
            forces and measure linearly), which bounds the file size of long, finely
            sampled trajectories; a force pulse shorter than ``1/fps`` may be missed.
        force_scale:
            Arrow length per unit force [m/N].
        play:
            Start playing as soon as a browser shows the scene.
        repetitions:
            How many times the animation plays.

        Raises
        ------
        ViewerError
            If the arrays have the wrong shapes or values, or forces are given without
            an end-effector frame.
        """
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
            raise ViewerError(
                f"times must be a non-empty 1-D array of finite values, got {t.shape}"
            )
        if np.any(np.diff(t) <= 0.0):
            raise ViewerError("times must be strictly increasing")
        n = t.size
        q = np.asarray(qs, dtype=float)
        if q.shape != (n, self.model.nq):
            raise ViewerError(f"qs must have shape (N, nq) = ({n}, {self.model.nq}), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ViewerError("qs holds non-finite values")
        f = None if forces is None else self._check_forces(forces, n)
        s = None if singularity is None else self._check_singularity(singularity, n)
        if not force_scale > 0.0:
            raise ViewerError(f"force_scale must be > 0, got {force_scale}")
        if fps is not None and not fps > 0.0:
            raise ViewerError(f"fps must be > 0, got {fps}")

        # The end-effector path uses every sample, whatever the animation rate.
        path_points = None
        if ee_path and self.end_effector_frame is not None:
            path_points = np.empty((n, 3))
            for i in range(n):
                pin.framesForwardKinematics(self.model, self._data, q[i])
                path_points[i] = self._data.oMf[self.end_effector_frame].translation

        if fps is not None:
            t, q, f, s = self._resample(t, q, f, s, float(fps))

        self.display(q[0], None if s is None else float(s[0]))
        if path_points is not None:
            self._root["ee_path"].set_object(
                mg.Line(
                    mg.PointsGeometry(path_points.T.astype(np.float32)),
                    mg.LineBasicMaterial(color=_PATH_RGB, linewidth=2.0),
                )
            )

        rate = 30.0 if fps is None else float(fps)
        anim = Animation(default_framerate=rate)
        colour_nodes = self._colour_nodes() if s is not None else []
        direction = _Y.copy()
        for i in range(t.size):
            # A frame number of (t - t0) * rate keys this sample at t - t0 seconds.
            frame = anim.at_frame(self._root, float((t[i] - t[0]) * rate))
            self._viz.viewer = frame
            try:
                self._viz.display(q[i])
            finally:
                self._viz.viewer = self._root
            pin.framesForwardKinematics(self.model, self._data, q[i])
            for k, (a, b) in enumerate(self.closure_frames):
                frame[f"closures/{k}/a"].set_transform(self._data.oMf[a].homogeneous)
                frame[f"closures/{k}/b"].set_transform(self._data.oMf[b].homogeneous)
            if s is not None:
                for node, base in colour_nodes:
                    rgb = self._blend(base, float(s[i]))
                    frame[f"{node}/<object>"].set_property("material.color", "color", rgb)
            if f is not None:
                fi = f[i]
                acting = bool(np.any(fi))
                if acting:
                    direction = fi / np.linalg.norm(fi)
                self._place_arrow(
                    frame, fi if acting else _TINY * direction / force_scale, force_scale
                )
                frame["force"].set_property("visible", "boolean", acting)

        # The animation changes materials in the browser: the next display() must
        # resend every colour.
        self._sent_rgba.clear()
        self._vis.set_animation(anim, play=play, repetitions=repetitions)
        self._animated = True

    def static_html(self) -> str:
        """The scene as standalone HTML: meshcat's viewer with the scene inlined.

        It needs no server and no network: the JavaScript bundle and every command
        are embedded, and no remote resource is referenced.
        """
        return self._recorder.get_scene()

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` and return the path."""
        out = Path(path)
        try:
            out.write_text(self.static_html(), encoding="utf-8")
        except OSError as exc:
            raise ViewerError(f"cannot write {out}: {exc}") from exc
        return out

    def close(self) -> None:
        """Stop the server, if any.  The recorded scene stays available."""
        self._finalizer()

    def __enter__(self) -> RobotViewer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ------------------------------------------------------------------ helpers

    def _frame(self, frame_id: int) -> int:
        fid = int(frame_id)
        if not 0 <= fid < self.model.nframes:
            names = ", ".join(f"{i}: {fr.name}" for i, fr in enumerate(self.model.frames))
            raise ViewerError(f"frame id {frame_id} is out of range; frames are {names}")
        return fid

    @staticmethod
    def _camera_property(position: ArrayLike) -> list[float]:
        p = np.asarray(position, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.any(p):
            raise ViewerError(f"camera position must be 3 finite numbers, not all 0; got {p}")
        # The camera node lives in three.js's y-up frame: (x, y, z) -> (x, z, -y).
        return [float(p[0]), float(p[2]), float(-p[1])]

    def _up_transform(self, up: ArrayLike | None) -> NDArray[np.float64]:
        if up is None:
            g = np.asarray(self.model.gravity.linear, dtype=float)
            u = -g if np.linalg.norm(g) > 0.0 else _UP_Z
        else:
            u = np.asarray(up, dtype=float)
            if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) == 0.0:
                raise ViewerError(f"up must be a non-zero 3-vector, got {u}")
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion.FromTwoVectors(u / np.linalg.norm(u), _UP_Z).matrix()
        return T

    def _check_q(self, q: ArrayLike) -> NDArray[np.float64]:
        qv = np.asarray(q, dtype=float)
        if qv.shape != (self.model.nq,) or not np.all(np.isfinite(qv)):
            raise ViewerError(
                f"q must be {self.model.nq} finite values "
                f"(joints {', '.join(self.model.names[1:])}), got shape {qv.shape}"
            )
        return qv

    def _check_singularity(self, s: ArrayLike, n: int | None = None) -> NDArray[np.float64]:
        sv = np.asarray(s, dtype=float)
        if sv.ndim != 1 or (n is not None and sv.shape != (n,)):
            raise ViewerError(f"singularity must have shape ({n},), got {sv.shape}")
        if not np.all(np.isfinite(sv)) or np.any(sv < 0.0):
            raise ViewerError("the singularity measure must be finite and >= 0")
        return sv

    def _check_forces(self, forces: ArrayLike, n: int) -> NDArray[np.float64]:
        if self.end_effector_frame is None:
            raise ViewerError("forces need an end_effector_frame to be drawn at")
        fv = np.asarray(forces, dtype=float)
        if fv.shape != (n, 3) or not np.all(np.isfinite(fv)):
            raise ViewerError(f"forces must be finite, with shape ({n}, 3); got {fv.shape}")
        return fv

    def _resample(
        self,
        t: NDArray[np.float64],
        q: NDArray[np.float64],
        f: NDArray[np.float64] | None,
        s: NDArray[np.float64] | None,
        fps: float,
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.float64] | None,
        NDArray[np.float64] | None,
    ]:
        tr = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * fps)) + 1) / fps
        if t[-1] - tr[-1] > 1e-9:
            tr = np.append(tr, t[-1])
        idx = np.clip(np.searchsorted(t, tr, side="right") - 1, 0, max(t.size - 2, 0))
        qr = np.empty((tr.size, q.shape[1]))
        for j, (i, tj) in enumerate(zip(idx, tr, strict=True)):
            if t.size == 1:
                qr[j] = q[0]
                continue
            alpha = float(np.clip((tj - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0))
            qr[j] = pin.interpolate(self.model, q[i], q[i + 1], alpha)
        fr = None if f is None else np.column_stack([np.interp(tr, t, f[:, c]) for c in range(3)])
        sr = None if s is None else np.interp(tr, t, s)
        return tr, qr, fr, sr

    @staticmethod
    def _colourable(g: pin.GeometryObject) -> bool:
        # The fixed base never nears a singularity; Collada meshes bring their own
        # materials.
        return bool(g.parentJoint != 0 and Path(g.meshPath).suffix.lower() != ".dae")

    def _colour_nodes(self) -> list[tuple[str, NDArray[np.float64]]]:
        """Viewer nodes of the links that can be tinted, with their base RGB."""
        nodes = []
        for g in self.visual_model.geometryObjects:
            if not self._colourable(g):
                continue
            node = self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            nodes.append((node, np.asarray(g.meshColor[:3], dtype=float)))
        return nodes

    def _blend(self, base: NDArray[np.float64], s: float) -> list[float]:
        w = float(np.clip(1.0 - s / self.singularity_threshold, 0.0, 1.0))
        rgb = (1.0 - w) * base + w * np.asarray(SINGULAR_RGB)
        return [float(c) for c in rgb]

    def _set_colours(self, s: float | None) -> None:
        """Reload the links whose colour differs from what the browser shows.

        meshcat 0.3.2 cannot set a material property of a loaded mesh, so a new
        colour means sending the mesh again.
        """
        for i, g in enumerate(self.visual_model.geometryObjects):
            if not self._colourable(g):
                continue
            base = np.asarray(g.meshColor, dtype=float)
            rgba = tuple(float(c) for c in base)
            if s is not None:
                rgba = (*self._blend(base[:3], s), rgba[3])
            if self._sent_rgba.get(i) != rgba:
                self._viz.loadViewerGeometryObject(g, pin.GeometryType.VISUAL, np.array(rgba))
                self._sent_rgba[i] = rgba

    def _place_arrow(self, vis: Any, force: NDArray[np.float64], scale: float) -> None:
        """Place the arrow at the end effector along ``force``, ``scale * |force|`` long."""
        assert self.end_effector_frame is not None
        length = max(scale * float(np.linalg.norm(force)), _TINY)
        head = min(self._arrow_head, 0.4 * length)
        shaft = length - head
        T = np.eye(4)
        T[:3, :3] = pin.Quaternion.FromTwoVectors(_Y, force / np.linalg.norm(force)).matrix()
        T[:3, 3] = self._data.oMf[self.end_effector_frame].translation
        vis["force"].set_transform(T)
        k = head / self._arrow_head
        if isinstance(vis, meshcat.Visualizer):
            S = np.diag([1.0, shaft, 1.0, 1.0])
            S[1, 3] = shaft / 2.0
            vis["force/shaft"].set_transform(S)
            H = np.diag([k, k, k, 1.0])
            H[1, 3] = shaft + head / 2.0
            vis["force/head"].set_transform(H)
        else:
            vis["force/shaft"].set_property("position", "vector3", [0.0, shaft / 2.0, 0.0])
            vis["force/shaft"].set_property("scale", "vector3", [1.0, shaft, 1.0])
            vis["force/head"].set_property("position", "vector3", [0.0, shaft + head / 2.0, 0.0])
            vis["force/head"].set_property("scale", "vector3", [k, k, k])


# ---------------------------------------------------------------- for robots


def robot_viewer(robot: ParallelRobot, *, server: bool = False) -> RobotViewer:
    """A :class:`RobotViewer` for a loaded robot: its URDF visuals, closures and end effector.

    Scaled to the robot at its first pose: the camera stands back by 1.7 times the
    farthest frame from the origin, and links turn red as the singularity measure
    falls below a quarter of its value there (0.1 when that value is not finite).
    """
    visual = load_visual_model(robot.description.urdf, robot.model)
    closures = [(c.frame_a, c.frame_b) for c in robot.closures]
    q = robot.pose()
    pin.framesForwardKinematics(robot.model, robot.data, q)
    extent = max(0.3, max(float(np.linalg.norm(m.translation)) for m in robot.data.oMf))
    measure = robot.singularity_measure(q)
    threshold = 0.25 * measure if np.isfinite(measure) and measure > 1e-9 else 0.1
    return RobotViewer(
        robot.model,
        visual,
        closures,
        robot.end_effector,
        server=server,
        singularity_threshold=threshold,
        camera_position=(0.0, -1.7 * extent, 0.5 * extent),
    )


def viewer_singularity(robot: ParallelRobot, q: ArrayLike) -> float:
    """The robot's forward-singularity measure, kept finite for colouring (no passive
    joint or no loop: ``inf``, drawn as far from any singularity)."""
    return min(robot.singularity_measure(np.asarray(q, dtype=float)), 1e3)


def animate_states(
    viewer: RobotViewer,
    robot: ParallelRobot,
    times: ArrayLike,
    states: ArrayLike,
    *,
    forces: ArrayLike | None = None,
    fps: float = 30.0,
) -> None:
    """Animate a run or a trajectory at ``fps`` frames per second of its own samples.

    Samples are picked (not interpolated), so every frame is an exact state of
    the record; links are coloured by the forward-singularity measure.
    """
    t = np.asarray(times, dtype=float)
    x = np.asarray(states, dtype=float)
    grid = np.arange(t[0], t[-1], 1.0 / fps)
    idx = np.unique(np.append(np.searchsorted(t, grid), t.size - 1))
    idx = idx[idx < t.size]
    qs = x[idx, : robot.nq]
    singular = np.array([viewer_singularity(robot, q) for q in qs])
    f = None if forces is None else np.asarray(forces, dtype=float)[idx]
    viewer.animate(t[idx], qs, forces=f, singularity=singular)


def write_animation(
    robot: ParallelRobot,
    times: ArrayLike,
    states: ArrayLike,
    path: str | Path,
    *,
    forces: ArrayLike | None = None,
    fps: float = 30.0,
) -> Path:
    """Standalone HTML animation (no server, no network) of a run or a trajectory."""
    viewer = robot_viewer(robot, server=False)
    try:
        animate_states(viewer, robot, times, states, forces=forces, fps=fps)
        return viewer.save_html(path)
    finally:
        viewer.close()
