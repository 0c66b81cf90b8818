"""3-D viewer of parallel robots in meshcat: poses, loop closures, animations.

Modules:

* :mod:`~parallel_lqr.viewer.meshes`: the visual model from the URDF
  (:func:`load_visual_model`), every mesh file found first;
* :mod:`~parallel_lqr.viewer.scene`: :class:`RobotViewer`, the robot drawn with its
  loop-closure points, singularity colouring, end-effector path and force arrow;
* :mod:`~parallel_lqr.viewer.recording`: the scene kept as meshcat commands, and
  standalone HTML built from them;
* :mod:`~parallel_lqr.viewer.resample`: animation frames at a given rate;
* :mod:`~parallel_lqr.viewer.animation`: views and animations of a loaded robot
  (:func:`robot_viewer`, :func:`animate_states`, :func:`write_animation`);
* :mod:`~parallel_lqr.viewer.server`: the meshcat server, bound to 127.0.0.1, run as
  ``python -m parallel_lqr.viewer.server``;
* :mod:`~parallel_lqr.viewer.process`: that server as a child process that never
  outlives its viewer.

Two modes
---------
``server=True``
    Starts the server as a child process, bound to the loopback interface only
    (127.0.0.1).  meshcat 0.3.2's own ``meshcat.Visualizer()`` binds its zmq socket to
    127.0.0.1 but its HTTP / websocket server to *every* interface.  The server stops
    on :meth:`RobotViewer.close`, at interpreter exit, and when the viewer's process
    ends in any other way (it watches its standard input).
``server=False``
    No process, no port: the scene is only recorded in memory, for
    :meth:`RobotViewer.static_html` and :meth:`RobotViewer.save_html`.

In both modes the standalone HTML is built from the recorded scene, with meshcat's
own JavaScript bundle inlined: it opens from a file with no server and no network.
"""

from parallel_lqr.viewer.animation import (
    animate_states,
    robot_viewer,
    show_pose,
    viewer_singularity,
    write_animation,
)
from parallel_lqr.viewer.meshes import load_visual_model
from parallel_lqr.viewer.resample import Frames, resample
from parallel_lqr.viewer.scene import SINGULAR_RGB, RobotViewer

__all__ = [
    "SINGULAR_RGB",
    "Frames",
    "RobotViewer",
    "animate_states",
    "load_visual_model",
    "resample",
    "robot_viewer",
    "show_pose",
    "viewer_singularity",
    "write_animation",
]
