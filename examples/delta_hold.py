"""Hold a Delta robot's platform, carrying a 0.5 kg load, against pushes.

The Delta of ``robots/delta`` (three motors at the base, parallelogram forearms modelled
as rods with ball joints at the platform, three point closures) holds its ``home`` pose,
the platform 0.5 m below the base, with the tangent-space fixed-point LQR. Pushes act at
the load: 20 N along x, then 20 N along y, then 30 N downward, 0.2 s each. The script
prints how far the load is pushed and how well it comes back, and saves the joint errors.

    python examples/delta_hold.py           # 4 s of simulated time, three pushes
    python examples/delta_hold.py --quick   # 1.5 s, the first push only
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plotting import plot_errors, save_figure
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import Disturbance, SimulationOptions, simulate


def main(quick: bool, out: Path) -> int:
    robot = load_robot("delta")
    print(robot)  # 12 tree joints, 9 independent closure equations: d_X = 6
    eq = holding_equilibrium(robot, "home")  # unique holding torques away from singularities
    print(f"holding torques u0 = {np.round(eq.u, 3)} N m")
    lqr = FixedPointLQR(robot, eq)  # default weights k_q = 300, k_v = 10, k_u = 2
    open_loop = np.round(np.sort_complex(lqr.result.open_loop_poles), 3) + 0.0  # no "-0."
    print(f"open-loop poles  [1/s]: {open_loop}")
    print(f"closed-loop poles [1/s]: {np.round(np.sort_complex(lqr.result.poles), 2)}")

    pushes = [
        Disturbance(0.3, 0.2, (20.0, 0.0, 0.0), frame="load"),  # [s], [s], [N]
        Disturbance(1.3, 0.2, (0.0, 20.0, 0.0), frame="load"),
        Disturbance(2.3, 0.2, (0.0, 0.0, -30.0), frame="load"),
    ]
    duration = 1.5 if quick else 4.0  # [s]
    pushes = [p for p in pushes if p.start + p.duration < duration]
    options = SimulationOptions(
        rate=1000.0,  # [Hz]
        disturbances=pushes,
        effort_limit=True,  # the motors' URDF limits, 20 N m
    )
    run = simulate(robot, lqr, eq.x, duration, options)

    home = robot.frame_position("load", eq.x[: robot.nq])  # [m]
    offsets = np.array([robot.frame_position("load", x[: robot.nq]) - home for x in run.states])
    error = np.abs(run.states[:, : robot.nq] - eq.x[: robot.nq]).max(axis=1)  # [rad or m]
    print(f"largest load displacement {1e3 * np.linalg.norm(offsets, axis=1).max():.1f} mm")
    print(f"final load offset {1e3 * np.linalg.norm(offsets[-1]):.3f} mm")
    print(f"final joint error {error[-1]:.1e}, max torque {np.abs(run.actions).max():.2f} N m")
    print(f"largest constraint drift in one step {run.residuals.max():.1e}")

    figure = plot_errors(run, eq.x, title="Delta: LQR holding 'home' under pushes at the load")
    for path in save_figure(figure, out / "delta_hold"):
        print(f"wrote {path}")
    return 0 if error[-1] < 1e-3 else 1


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
