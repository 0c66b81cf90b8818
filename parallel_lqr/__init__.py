"""parallel_lqr: singularity-robust LQR control of parallel robots on Pinocchio.

The tangent-space LQR of Bordalba, Porta and Ros stabilizes fixed points and
trajectories of robots with closed kinematic chains, forward singularities
included.  Robots are described as a URDF tree plus a YAML file of loop
closures (:func:`load_robot`).
"""

import os

# The package works on small matrices in tight loops, where BLAS threads cost far
# more than they give (measured: up to 25x slower on a loaded 2-core machine).
# Applies only if numpy is not imported yet; an explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from parallel_lqr.description import LoopClosureSpec, RobotDescription, load_description  # noqa: E402
from parallel_lqr.errors import (  # noqa: E402
    AssemblyError,
    ControllerError,
    DynamicsError,
    ExportError,
    NotStabilizableError,
    ParallelLQRError,
    RobotDescriptionError,
    SimulationDiverged,
    SingularityError,
    TrajectoryError,
    ViewerError,
)
from parallel_lqr.robot import ParallelRobot, load_robot  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "AssemblyError",
    "ControllerError",
    "DynamicsError",
    "ExportError",
    "LoopClosureSpec",
    "NotStabilizableError",
    "ParallelLQRError",
    "ParallelRobot",
    "RobotDescription",
    "RobotDescriptionError",
    "SimulationDiverged",
    "SingularityError",
    "TrajectoryError",
    "ViewerError",
    "load_description",
    "load_robot",
]
