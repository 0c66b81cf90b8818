"""Views and animations of a loaded :class:`~parallel_lqr.robot.ParallelRobot`.

:func:`robot_viewer` builds a :class:`~parallel_lqr.viewer.scene.RobotViewer` from a
robot's URDF visuals, closures and end effector, scaled to the robot;
:func:`animate_states` animates a run or a trajectory (states x = (q, v) at sample
times) at a frame rate, coloured by the forward-singularity measure;
:func:`write_animation` writes it as standalone HTML.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from parallel_lqr.errors import ViewerError
from parallel_lqr.viewer.meshes import load_visual_model
from parallel_lqr.viewer.resample import resample
from parallel_lqr.viewer.scene import RobotViewer

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot


def robot_viewer(robot: ParallelRobot, *, server: bool = False) -> RobotViewer:
    """A :class:`RobotViewer` for a loaded robot: its URDF visuals, closures and end effector.

    Scaled to the robot at its first pose: the camera stands back by 1.7 times the
    farthest frame from the origin, and links turn red as the singularity measure
    falls below a quarter of its value there (0.1 when that value is not finite).

    Parameters
    ----------
    robot:
        The robot.
    server:
        Start a meshcat server on 127.0.0.1 (see :class:`RobotViewer`); close the
        viewer (or use it as a context manager) to stop it.
    """
    visual = load_visual_model(robot.description.urdf, robot.model)
    closures = [(c.frame_a, c.frame_b) for c in robot.closures]
    q = robot.pose()
    extent = motion_extent(robot, [q])
    measure = robot.singularity_measure(q)
    threshold = 0.25 * measure if np.isfinite(measure) and measure > 1e-9 else 0.1
    return RobotViewer(
        robot.model,
        visual,
        closures,
        robot.end_effector,
        server=server,
        singularity_threshold=threshold,
        camera_position=framing_camera(extent),
    )


CAMERA_STAND_OFF = 2.0
"""Camera distance over the extent of what is shown: meshcat's 75 degree view then
covers 1.5 times the extent around the origin, room for the links' visuals."""


def motion_extent(robot: ParallelRobot, qs: ArrayLike, samples: int = 60) -> float:
    """Farthest frame origin from the world origin over configurations (at most
    ``samples`` of them, evenly spread) [m]; at least 0.05 m."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    pick = np.unique(np.linspace(0, qs.shape[0] - 1, min(samples, qs.shape[0])).astype(int))
    data = robot.model.createData()
    extent = 0.05
    for q in qs[pick]:
        pin.framesForwardKinematics(robot.model, data, q)
        extent = max(extent, max(float(np.linalg.norm(m.translation)) for m in data.oMf))
    return extent


def framing_camera(extent: float) -> tuple[float, float, float]:
    """A camera position (displayed frame, +z up) [m] that frames a ball of radius
    ``extent`` [m] around the origin, seen from the front and a little above."""
    d = CAMERA_STAND_OFF * extent
    return (0.0, -0.96 * d, 0.28 * d)


def viewer_singularity(robot: ParallelRobot, q: ArrayLike) -> float:
    """The robot's forward-singularity measure, kept finite for colouring (no passive
    joint or no loop: ``inf``, drawn as far from any singularity)."""
    return min(robot.singularity_measure(np.asarray(q, dtype=float)), 1e3)


def show_pose(viewer: RobotViewer, robot: ParallelRobot, q: ArrayLike) -> None:
    """Show the robot at configuration ``q``, coloured by its singularity measure, with
    the camera standing back from it (and from the first pose, as for a motion)."""
    q = np.asarray(q, dtype=float)
    extent = motion_extent(robot, np.vstack([robot.pose()[None, :], q[None, :]]))
    viewer.set_camera(framing_camera(extent))
    viewer.display(q, viewer_singularity(robot, q))


def animate_states(
    viewer: RobotViewer,
    robot: ParallelRobot,
    times: ArrayLike,
    states: ArrayLike,
    *,
    forces: ArrayLike | None = None,
    fps: float = 30.0,
) -> None:
    """Animate a run or a trajectory at ``fps`` frames per second [1/s].

    The motion is resampled first (:func:`~parallel_lqr.viewer.resample.resample`), so
    the singularity measure that colours the links is evaluated at the frames only.

    Parameters
    ----------
    viewer:
        The viewer of ``robot``.
    robot:
        The robot.
    times:
        Sample times, strictly increasing (N,) [s].
    states:
        States x = (q, v) at the samples (N, nx).
    forces:
        World force on the end effector at the samples (N, 3) [N], or ``None``.
    fps:
        Frame rate [1/s].

    Raises
    ------
    ViewerError
        If the arrays have the wrong shapes or values.
    """
    t = np.asarray(times, dtype=float)
    x = np.asarray(states, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ViewerError(f"times must be a non-empty, strictly increasing 1-D array, got {t}")
    if x.ndim != 2 or x.shape[0] != t.size or x.shape[1] < robot.nq:
        raise ViewerError(f"states must have shape (N, nx) = ({t.size}, {robot.nx}), got {x.shape}")
    if not fps > 0.0:
        raise ViewerError(f"fps must be > 0, got {fps}")
    f = None
    if forces is not None:
        f = np.asarray(forces, dtype=float)
        if f.shape != (t.size, 3):
            raise ViewerError(f"forces must have shape ({t.size}, 3), got {f.shape}")
    frames = resample(robot.model, t, x[:, : robot.nq], float(fps), f)
    singular = np.array([viewer_singularity(robot, q) for q in frames.qs])
    extent = motion_extent(robot, np.vstack([robot.pose()[None, :], frames.qs]))
    viewer.set_camera(framing_camera(extent))  # the whole robot along the whole motion
    viewer.animate(frames.times, frames.qs, forces=frames.forces, singularity=singular)


def write_animation(
    robot: ParallelRobot,
    times: ArrayLike,
    states: ArrayLike,
    path: str | Path,
    *,
    forces: ArrayLike | None = None,
    fps: float = 30.0,
) -> Path:
    """Standalone HTML animation (no server, no network) of a run or a trajectory.

    Parameters are those of :func:`animate_states`; returns the path written.
    """
    viewer = robot_viewer(robot, server=False)
    try:
        animate_states(viewer, robot, times, states, forces=forces, fps=fps)
        return viewer.save_html(path)
    finally:
        viewer.close()
