"""Test case A of the paper, in Python: hold the five-bar's load at the singular upright pose.

The five-bar of Bordalba, Porta and Ros (Section VI-A) keeps its 1 kg load at the
``upright`` pose, where the two distal links coincide (a forward singularity), while a
horizontal push drawn from U(-15, 0) N acts at the load for 0.2 s every 3 s. The
tangent-space fixed-point LQR (Eq. 25, Q = diag(300 I, 10 I), R = 2 I) brings the robot
back after each push. The script saves a Fig. 5-style plot of the joint errors.

    python examples/hold_five_bar_upright.py           # the paper's 30 s run (about 6 s)
    python examples/hold_five_bar_upright.py --quick   # 6 s of simulated time, two pushes

``parallel_lqr.hold.hold_run`` does all of this in one call (it is what
``parallel-lqr stabilize`` runs); the steps are spelled out here.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.hold import score_hold
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plotting import plot_errors, save_figure
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, paper_disturbances, simulate


def main(quick: bool, out: Path) -> int:
    robot = load_robot("five_bar")
    q = robot.pose("upright")  # assembled: Phi(q) = 0
    print(f"singularity measure at upright: {robot.singularity_measure(q):.2e}")  # ~0

    # At the singularity the holding torques form a one-parameter family; the YAML's
    # preload (100.45 N m along it) picks the member that makes the LQR stabilizable.
    eq = holding_equilibrium(robot, "upright")
    print(f"holding torques u0 = {np.round(eq.u, 3)} N m (preload {eq.preload} N m)")

    controller = FixedPointLQR(robot, eq, k_q=300.0, k_v=10.0, k_u=2.0)  # Eqs. (36)-(37)
    print(f"closed-loop poles [1/s]: {np.round(np.sort_complex(controller.result.poles), 2)}")

    duration = 6.0 if quick else 30.0  # [s]
    pushes = paper_disturbances(duration, seed=0)  # 0.2 s every 3 s, U(-15, 0) N along x
    options = SimulationOptions(
        rate=1000.0,  # controller rate [Hz]
        disturbances=pushes,
        effort_limit=True,  # saturate at the URDF effort limits (150 N m)
        raise_on_divergence=False,
    )
    result = simulate(robot, controller, eq.x, duration, options)
    report = score_hold(robot, result, eq.x, pushes)
    print(
        f"{len(pushes)} pushes, recovered={report['recovered']}, "
        f"max error {report['max_error']:.3f} rad, final error {report['final_error']:.1e} rad, "
        f"max torque {report['max_action']:.1f} N m"
    )

    figure = plot_errors(result, eq.x, title="five-bar: LQR holding the load at 'upright'")
    for path in save_figure(figure, out / "hold_five_bar_upright"):
        print(f"wrote {path}")
    return 0 if report["recovered"] else 1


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
