"""parallel_lqr: singularity-robust LQR control of parallel robots on Pinocchio.

The tangent-space LQR of Bordalba, Porta and Ros stabilizes fixed points and
trajectories of robots with closed kinematic chains, forward singularities
included.  Robots are described as a URDF tree plus a YAML file of loop
closures (:func:`load_robot`).
"""

from parallel_lqr.description import LoopClosureSpec, RobotDescription, load_description
from parallel_lqr.errors import (
    AssemblyError,
    ControllerError,
    DynamicsError,
    NotStabilizableError,
    ParallelLQRError,
    RobotDescriptionError,
    SimulationDiverged,
    SingularityError,
    TrajectoryError,
    ViewerError,
)
from parallel_lqr.robot import ParallelRobot, load_robot

__version__ = "0.1.0"

__all__ = [
    "AssemblyError",
    "ControllerError",
    "DynamicsError",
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
