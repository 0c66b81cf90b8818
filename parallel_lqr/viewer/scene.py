"""The meshcat scene of a robot: its links, loop-closure points, paths and forces.

The robot geometry is drawn by Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer`.
On top of it, :class:`RobotViewer` draws

* a small sphere at each loop-closure point (one per frame of each closure pair, so an
  opened loop shows as two separate spheres);
* the moving links tinted toward red as the pose nears a forward singularity;
* in an animation, the end-effector path (a line) and the disturbance force acting on
  the end effector (an arrow whose length is proportional to the force).

Animations are meshcat animations (:class:`meshcat.animation.Animation`): they play in
real time in the browser, with meshcat's play / pause / reset / time-scrubber controls.
The scene is recorded (:mod:`parallel_lqr.viewer.recording`) for standalone HTML, and
sent to a loopback server (:mod:`parallel_lqr.viewer.server`) when there is one.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import weakref
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer

from parallel_lqr.errors import ViewerError
from parallel_lqr.files import write_file
from parallel_lqr.viewer.process import start_server, stop_server
from parallel_lqr.viewer.recording import SceneRecorder
from parallel_lqr.viewer.resample import resample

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


def _close(recorder: SceneRecorder, proc: subprocess.Popen[bytes] | None) -> None:
    window = recorder.upstream
    if window is not None:
        window.zmq_socket.close(linger=0)
        recorder.upstream = None
    stop_server(proc)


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
            self._proc, zmq_url, _ = start_server(server_timeout)
            try:
                # meshcat prints the URL; url() gives it to whoever wants it.
                with contextlib.redirect_stdout(io.StringIO()):
                    upstream = meshcat.Visualizer(zmq_url=zmq_url).window
            except Exception as exc:
                stop_server(self._proc)
                raise ViewerError(f"cannot connect to the meshcat server: {exc}") from exc
        self._recorder = SceneRecorder(upstream)
        self._finalizer = weakref.finalize(self, _close, self._recorder, self._proc)
        self._vis = meshcat.Visualizer(window=self._recorder)
        self._root = self._vis["parallel_lqr"]

        self._root.set_transform(up_transform)
        self._vis[_CAMERA].set_property("position", camera)
        self.camera_position = np.asarray(camera_position, dtype=float)
        """Where the camera is, in the displayed frame (+z up) [m]."""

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
        self.camera_position = np.asarray(position, dtype=float)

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
            t, q, f, s = resample(self.model, t, q, float(fps), f, s)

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
        return write_file(path, self.static_html(), "animation")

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
