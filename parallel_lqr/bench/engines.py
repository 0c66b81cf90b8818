"""Section 6 of the benchmarks: one step of the MuJoCo plant against one of the package's.

One control period (1 ms) of each plant from the same state under the same
held action, the way :func:`parallel_lqr.simulation.simulate` runs it: for the
package's plant an RK4 step (four evaluations of g), the drift check and the
projection; for MuJoCo one ``mj_step`` (RK4) with the state mapped in and out.
Interleaved rounds, reported as the ratio package / MuJoCo.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from parallel_lqr.bench.harness import RATE, Settings, measure, ratio, stats
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import MujocoError
from parallel_lqr.integration import rk4_step
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.mujoco import MujocoPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import ParallelRobot

__all__ = ["bench_mujoco"]


def bench_mujoco(robot: ParallelRobot, settings: Settings) -> dict[str, Any]:
    """Per-step time of the MuJoCo plant and of the package's plant, and their ratio."""
    try:
        plant = MujocoPlant(robot, rate=RATE)
    except MujocoError as exc:  # MuJoCo not installed, or a model it cannot take
        return {"error": str(exc), "targets": []}
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    eq = holding_equilibrium(robot, pose)
    controller = FixedPointLQR(robot, eq.x, eq.u, rate=RATE)
    rng = np.random.default_rng(2)
    x0 = robot.project_state(
        eq.x + np.concatenate([0.01 * rng.standard_normal(robot.nq), np.zeros(robot.nv)])
    )
    u = controller(x0, 0.0)
    h = 1.0 / RATE
    dyn = dynamics_of(robot)
    engine = plant.engine
    push = {robot.end_effector: np.array([-10.0, 0.0, 0.0])}

    def field(_t: float, x: np.ndarray) -> np.ndarray:
        return dyn.g(x, u)

    def package_step() -> np.ndarray:
        x = rk4_step(field, 0.0, x0, h)
        np.linalg.norm(robot.state_constraint(x))
        return robot.project_state(x)

    def mujoco_step(external: dict | None = None) -> np.ndarray:
        engine.set_state(x0)
        return plant.step(u, external, h)

    def mujoco_forward() -> None:
        engine.set_state(x0, u)
        engine.mujoco.mj_forward(engine.model, engine.data)

    plant.reset(x0)
    times = measure(
        {
            "package_step": package_step,
            "mujoco_step": mujoco_step,
            "mujoco_step_with_push": lambda: mujoco_step(push),
            "g": lambda: dyn.g(x0, u),
            "mj_forward": mujoco_forward,
        },
        settings,
    )
    # the two plants' next states differ by MuJoCo's constraint softness
    gap = float(np.abs(package_step()[: robot.nq] - mujoco_step()[: robot.nq]).max())
    return {
        "pose": pose,
        "rate_hz": RATE,
        "mujoco": plant.settings,
        "package_step": stats(times["package_step"]),
        "mujoco_step": stats(times["mujoco_step"]),
        "mujoco_step_with_push": stats(times["mujoco_step_with_push"]),
        "g": stats(times["g"]),
        "mj_forward": stats(times["mj_forward"]),
        "package_step/mujoco_step": ratio(times["package_step"], times["mujoco_step"]),
        "g/mj_forward": ratio(times["g"], times["mj_forward"]),
        "one_step_max_q_difference": gap,
        "targets": [],
    }
