"""parallel_lqr: singularity-robust LQR control of parallel robots on Pinocchio.

The tangent-space LQR of Bordalba, Porta and Ros stabilizes fixed points and
trajectories of robots with closed kinematic chains, forward singularities
included.  Robots are described as a URDF tree plus a YAML file of loop
closures (:func:`load_robot`, which also takes a shipped robot's name)::

    import parallel_lqr as pl

    robot = pl.load_robot("five_bar")
    eq = pl.holding_equilibrium(robot, "upright")  # state at rest + holding action
    run = pl.simulate(robot, pl.FixedPointLQR(robot, eq), eq.x, 3.0)

Layers
------
Imports flow one way, from the top of this table down.  A module imports only
from lower layers and from its own layer; groups side by side on one line
(``|``) do not import each other.  ``tests/test_architecture.py`` parses every
module's imports (function-local ones included) against this table, so it is
the reference; modules named here that do not exist yet are placed already.

1. base: errors, version, files, arguments
2. numerics: linalg, integration, records, assembly
3. description: description, urdf, joints, sdf, registry, trajectory
4. robot: robot, tangent, scale, idle
5. dynamics: native, dynamics, settle
6. LQR problem: weights, stabilizability, fixed_point
7. controllers: lqr, trajectory_lqr, ct | simulation: plant, simulation, mujoco
8. estimators: sensors, observability, manifold_filter, kalman, ekf, naive, estimation
9. policies: preload | analysis: singularities
10. applications: planning, report, plotting, viewer, bench, export
11. test cases: pushes, runs, hold, track, campaigns, demo
12. interface: cli, __main__

The package itself (this file) re-exports the main entry points and is not a
layer: no module imports from ``parallel_lqr`` directly.
"""

import os

# The package works on small matrices in tight loops, where BLAS threads cost far
# more than they give (measured: up to 25x slower on a loaded 2-core machine).
# Applies only if numpy is not imported yet; an explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from parallel_lqr.ct import ComputedTorque  # noqa: E402
from parallel_lqr.description import LoopClosureSpec, RobotDescription, load_description  # noqa: E402
from parallel_lqr.dynamics import (  # noqa: E402
    ConstrainedDynamics,
    Equilibrium,
    Linearization,
    dynamics_of,
)
from parallel_lqr.errors import (  # noqa: E402
    AssemblyError,
    ControllerError,
    DynamicsError,
    EffortLimitError,
    EquilibriumError,
    ExportError,
    FileError,
    NotStabilizableError,
    ParallelLQRError,
    RobotDescriptionError,
    SimulationDiverged,
    SingularityError,
    TrajectoryError,
    ViewerError,
)
from parallel_lqr.lqr import FixedPointLQR, LQRResult  # noqa: E402
from parallel_lqr.plant import PinocchioPlant, Plant  # noqa: E402
from parallel_lqr.preload import holding_equilibrium  # noqa: E402
from parallel_lqr.registry import robot_path, shipped_robots  # noqa: E402
from parallel_lqr.robot import ParallelRobot, load_robot  # noqa: E402
from parallel_lqr.simulation import (  # noqa: E402
    Disturbance,
    SimulationOptions,
    SimulationResult,
    simulate,
)
from parallel_lqr.tangent import tangent_basis  # noqa: E402
from parallel_lqr.trajectory import Trajectory  # noqa: E402
from parallel_lqr.trajectory_lqr import TrajectoryLQR, TrajectoryLQRResult  # noqa: E402
from parallel_lqr.version import __version__ as __version__  # noqa: E402
from parallel_lqr.weights import weights  # noqa: E402

__all__ = [
    "AssemblyError",
    "ComputedTorque",
    "ConstrainedDynamics",
    "ControllerError",
    "Disturbance",
    "DynamicsError",
    "EffortLimitError",
    "Equilibrium",
    "EquilibriumError",
    "ExportError",
    "FixedPointLQR",
    "LQRResult",
    "Linearization",
    "FileError",
    "LoopClosureSpec",
    "NotStabilizableError",
    "ParallelLQRError",
    "ParallelRobot",
    "PinocchioPlant",
    "Plant",
    "RobotDescription",
    "RobotDescriptionError",
    "SimulationDiverged",
    "SimulationOptions",
    "SimulationResult",
    "SingularityError",
    "Trajectory",
    "TrajectoryError",
    "TrajectoryLQR",
    "TrajectoryLQRResult",
    "ViewerError",
    "dynamics_of",
    "holding_equilibrium",
    "load_description",
    "load_robot",
    "robot_path",
    "shipped_robots",
    "simulate",
    "tangent_basis",
    "weights",
]
