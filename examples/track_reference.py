"""Track a reference trajectory with the tangent-space trajectory LQR, from a perturbed start.

A reference for the trajectory LQR must satisfy the loop closures and the dynamics at
every instant (the paper's Eq. 7). The simplest way to get one is to integrate the forward
dynamics under an open-loop torque: here the five-bar starts at rest at ``home`` with its
holding torques, and a smooth torque pulse swings it away. The trajectory LQR (Eq. 35)
is built along that motion, then the robot starts 0.05 rad off the reference at the first
actuated joint. Replaying the reference torques open loop drifts away; the LQR converges.

    python examples/track_reference.py           # a 1.5 s reference
    python examples/track_reference.py --quick   # 1.0 s
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.planning import TorqueProfile, integrate
from parallel_lqr.plotting import plot_tracking, save_figure
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR


def tracking_error(run, reference: Trajectory, nq: int) -> np.ndarray:
    """Largest joint error to the reference at each sample [rad]."""
    ref_q = np.array([reference.at(t)[0][:nq] for t in run.times])
    return np.abs(run.states[:, :nq] - ref_q).max(axis=1)


def main(quick: bool, out: Path) -> int:
    robot = load_robot("five_bar")
    rest = holding_equilibrium(robot, "home")  # x = (q_home, 0), u = holding torques [N m]

    # A feasible reference: holding torques plus a 2 N m sine pulse on both motors,
    # piecewise linear through 5 knots, integrated with RK4 at 1 ms (+ projection).
    duration = 1.0 if quick else 1.5  # [s]
    knots = np.linspace(0.0, duration, 5)  # [s], on the 1 ms grid
    pulse = 2.0 * np.sin(2.0 * np.pi * knots / duration)  # [N m]
    profile = TorqueProfile(knots, rest.u + np.column_stack([pulse, pulse]))
    rollout = integrate(robot, rest.x, profile, duration, dt=1e-3)
    reference = Trajectory(
        rollout.times, rollout.states, rollout.actions, robot.joint_names, robot.actuated_names
    )
    swing = np.abs(reference.states[-1, : robot.nq] - rest.x[: robot.nq]).max()
    print(f"reference: {reference.times.size} knots over {duration} s, swings {swing:.2f} rad")

    # Riccati equation (14) integrated backwards along the reference, in a tangent
    # basis kept continuous by Procrustes alignment (U_dot from Eq. 33).
    lqr = TrajectoryLQR(robot, reference)  # default weights k_q = 300, k_v = 10, k_u = 2
    schedule = lqr.result
    print(f"gains K~ {schedule.K.shape}, smallest eigenvalue of S {schedule.min_eig_S:.3g}")

    start = reference.states[0].copy()
    start[0] += 0.05  # q1 off by 0.05 rad; the projection restores Phi(q) = 0
    start = robot.project_state(start)

    tracked = simulate(robot, lqr, start, duration, SimulationOptions(rate=1000.0))
    replay = simulate(
        robot,
        lambda x, t: reference.at(t)[1],
        start,
        duration,
        SimulationOptions(raise_on_divergence=False),
    )
    err_lqr = tracking_error(tracked, reference, robot.nq)
    err_open = tracking_error(replay, reference, robot.nq)
    print(f"start error {err_lqr[0]:.4f} rad")
    peak = np.abs(tracked.actions).max()  # [N m]
    print(f"LQR:       final error {err_lqr[-1]:.1e} rad, max torque {peak:.1f} N m")
    print(f"open loop: final error {err_open[-1]:.1e} rad")

    figure = plot_tracking(
        {"trajectory LQR": tracked, "open-loop replay": replay},
        reference.times,
        reference.states,
    )
    for path in save_figure(figure, out / "track_reference"):
        print(f"wrote {path}")
    reference.save(out / "track_reference.npz")  # reusable: parallel-lqr track --trajectory
    return 0 if err_lqr[-1] < 0.25 * err_lqr[0] and err_lqr[-1] < err_open[-1] else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        default=bool(os.environ.get("PARALLEL_LQR_QUICK")),
        help="short run (also: environment variable PARALLEL_LQR_QUICK=1)",
    )
    parser.add_argument("--out", type=Path, default=Path("parallel-lqr-examples"))
    args = parser.parse_args()
    raise SystemExit(main(args.quick, args.out))
