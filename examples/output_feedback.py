"""Output feedback on the five-bar: hold the singular pose from two encoders alone.

The five-bar measures only its actuated joints q1 and q5 (encoders, 1e-4 rad noise,
1 kHz). At the ``upright`` pose (a forward singularity) forward kinematics cannot tell
where the passive joints are; the tangent-space Kalman filter can, because the
linearisation is observable there (dual PBH margin 0.0175). The tangent-space LQR acts
on the filter's estimate while the paper's pushes (U(-15, 0) N, 0.2 s every 3 s) act
at the load. The naive estimator (forward kinematics plus differences) is run on the
same pushes and loses the pose. The script saves a Fig. 5-style plot with the estimate
drawn over the truth.

    python examples/output_feedback.py           # 9 s, three pushes (about a minute)
    python examples/output_feedback.py --quick   # 2.5 s, one push
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.hold import RECOVERY_TOL, score_hold
from parallel_lqr.kalman import SteadyStateKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.naive import NaiveEstimator
from parallel_lqr.observability import observability
from parallel_lqr.plotting import plot_estimates, save_figure
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import SimulationOptions, paper_disturbances, simulate


def main(quick: bool, out: Path) -> int:
    robot = load_robot("five_bar")
    eq = holding_equilibrium(robot, "upright")
    report = observability(robot, eq, sensors="actuated")  # encoders on q1, q5
    print(f"sensors {report.sensors}: observable={report.observable}, margin {report.margin:.3g}")

    controller = FixedPointLQR(robot, eq)
    duration = 2.5 if quick else 9.0  # [s]
    pushes = paper_disturbances(duration, seed=0)
    options = SimulationOptions(disturbances=pushes, effort_limit=True, raise_on_divergence=False)
    runs = {}
    for name, estimator in (
        ("Kalman filter", SteadyStateKalman(robot, eq, sensors="actuated")),
        ("naive (forward kinematics)", NaiveEstimator(robot, "actuated")),
    ):
        res = simulate(robot, controller, eq.x, duration, options, estimator=estimator)
        rep = score_hold(robot, res, eq.x, pushes, final_tol=RECOVERY_TOL)
        est = np.nanmax(res.estimation_error(robot.nq))
        print(
            f"{name}: recovered={rep['recovered']}, max joint error {rep['max_error']:.3f} rad, "
            f"max estimation error {est:.3g} rad, diverged at {res.diverged_at}"
        )
        runs[f"{name}: {'recovered' if rep['recovered'] else 'lost'}"] = res
    figure = plot_estimates(runs, eq.x, limit=0.6)
    for path in save_figure(figure, out / "output_feedback"):
        print(f"wrote {path}")
    recovered = [label.endswith("recovered") for label in runs]
    return 0 if recovered == [True, False] else 1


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
