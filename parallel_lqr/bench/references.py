"""Reference trajectories and random states the benchmarks evaluate on."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.bench.harness import RATE
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import ParallelRobot
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.trajectory import Trajectory

if TYPE_CHECKING:
    from parallel_lqr.dynamics import Equilibrium

__all__ = ["law_samples", "random_states", "swing_reference"]


def swing_reference(
    robot: ParallelRobot,
    duration: float,
    *,
    pose: str | None = None,
    amplitude: float | None = None,
    frequency: float = 0.5,
) -> Trajectory:
    """A dynamically consistent reference: the held pose swung by a sinusoidal torque.

    The closed loop of a discrete (1 kHz) :class:`FixedPointLQR` at ``pose``
    is simulated at 1 kHz with ``amplitude * sin(2 pi f t)`` added to the action (alternating
    signs over the actuators), and the recorded states and actions are the
    reference.  Every knot satisfies the loop closures and the dynamics with
    the action held over the step.

    Parameters
    ----------
    robot:
        The robot.
    duration:
        Length [s].
    pose:
        Pose to swing about (default: the first pose).
    amplitude:
        Torque amplitude [N m]; default a quarter of the largest holding
        torque, at least 0.25 N m.
    frequency:
        Swing frequency [Hz].
    """
    eq = holding_equilibrium(robot, pose)
    hold = FixedPointLQR(robot, eq.x, eq.u, rate=RATE)
    if amplitude is None:
        amplitude = 0.25 * max(1.0, float(np.abs(eq.u).max()))
    signs = np.where(np.arange(robot.nu) % 2 == 0, 1.0, -1.0)
    offset = amplitude * signs
    omega = 2.0 * np.pi * frequency

    def controller(x: np.ndarray, t: float) -> np.ndarray:
        return hold(x, t) + offset * np.sin(omega * t)

    run = simulate(robot, controller, eq.x, duration, SimulationOptions(rate=RATE))
    meta = {"kind": "swing", "amplitude": amplitude, "frequency": frequency}
    return Trajectory(
        run.times, run.states, run.actions, robot.joint_names, robot.actuated_names, meta
    )


def law_samples(
    robot: ParallelRobot,
    reference: Trajectory,
    n: int,
    *,
    seed: int = 0,
    spread: float = 0.02,
) -> list[tuple[np.ndarray, float]]:
    """``n`` random (x, t): t uniform over the reference, x near x0(t), on the manifold.

    The configuration is perturbed by ``spread`` [rad] and the velocity by
    ``5 spread`` [rad/s] (Gaussian), then projected onto the manifold.
    """
    rng = np.random.default_rng(seed)
    out = []
    for t in rng.uniform(reference.times[0], reference.times[-1], n):
        x0, _ = reference.at(float(t))
        dx = np.concatenate(
            [spread * rng.standard_normal(robot.nq), 5 * spread * rng.standard_normal(robot.nv)]
        )
        out.append((robot.project_state(x0 + dx), float(t)))
    return out


def random_states(
    robot: ParallelRobot, eq: Equilibrium, n: int, seed: int = 1
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` random (x, u) on the manifold around an equilibrium (configuration spread
    0.1 rad, velocity 0.5 rad/s, action 1 N m, Gaussian)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = robot.project_configuration(eq.x[: robot.nq] + 0.1 * rng.standard_normal(robot.nq))
        x = robot.project_state(np.concatenate([q, 0.5 * rng.standard_normal(robot.nv)]))
        out.append((x, eq.u + rng.standard_normal(robot.nu)))
    return out
