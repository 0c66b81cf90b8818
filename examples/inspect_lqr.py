"""Look inside the fixed-point LQR of the five-bar: gains, poles, stabilizability.

:class:`parallel_lqr.lqr.FixedPointLQR` keeps everything it computed in an
:class:`~parallel_lqr.lqr.LQRResult`. This script prints it at two poses:

* ``home``, a regular pose, where the holding torques are unique;
* ``upright``, a forward singularity, where the holding torques form a one-parameter
  family. With the YAML's preload the LQR is stabilizable; with the minimum-norm member
  of the family (preload 0) an unstable mode is out of the actuators' reach and the
  controller refuses to be built, saying which mode and why.

It ends with the classical LQR on the full dependent state x = (q, v) (paper Section
III), which fails for any robot with loops: the constraint directions are marginal modes
no actuator can move.

    python examples/inspect_lqr.py           # continuous- and discrete-time designs
    python examples/inspect_lqr.py --quick   # continuous-time only
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from parallel_lqr import NotStabilizableError, load_robot
from parallel_lqr.fixed_point import tangent_linearization
from parallel_lqr.lqr import FixedPointLQR, lqr_full_state
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.stabilizability import stabilizability
from parallel_lqr.weights import weights


def show(label: str, lqr: FixedPointLQR, robot) -> None:
    """Print the parts of an LQRResult a user looks at first."""
    res = lqr.result
    np.set_printoptions(precision=3, suppress=True, linewidth=100)
    print(f"--- {label}")
    print(f"x0: q = {res.x0[: robot.nq]} rad, u0 = {res.u0} N m")
    orthonormality = np.abs(res.U.T @ res.U - np.eye(res.U.shape[1])).max()
    print(f"tangent basis U {res.U.shape}: |U^T U - I| = {orthonormality:.1e}")
    fx = robot.state_constraint_jacobian(res.x0)
    print(f"|F_x U| = {np.abs(fx @ res.U).max():.1e}  (U spans the tangent space, Eq. 15)")
    print(f"K~ (nu x d_X) =\n{res.K}")
    print(f"G = K~ U^T (nu x 2 nv), the gain applied to x - x0 =\n{res.G}")
    print(f"eigenvalues of S: {np.linalg.eigvalsh(res.S)}")
    print(f"open-loop poles  [1/s]: {np.sort_complex(res.open_loop_poles)}")
    kind = f"discrete, dt = {res.dt} s" if res.dt else "1/s"
    print(f"closed-loop poles [{kind}]: {np.sort_complex(res.poles)}")
    report = res.stabilizability
    print(
        f"stabilizable={report.stabilizable}, PBH margin {report.margin:.2e} over the modes "
        f"{np.round(report.modes, 3)}"
    )


def main(quick: bool) -> int:
    robot = load_robot("five_bar")
    q_weight, r_weight = weights(robot)  # diag(k_q I4, k_v I4) on (q1, q2, q5, q4), k_u I2
    print(f"Q = diag({np.diag(q_weight).tolist()}), R = diag({np.diag(r_weight).tolist()})")

    home = holding_equilibrium(robot, "home")
    show("home (regular pose, unique holding torques)", FixedPointLQR(robot, home), robot)
    if not quick:
        show("home, discrete-time design at 1 kHz", FixedPointLQR(robot, home, rate=1000.0), robot)

    upright = holding_equilibrium(robot, "upright")  # the YAML's preload
    print(f"\nupright: singularity measure {robot.singularity_measure(upright.x[: robot.nq]):.1e}")
    print(
        f"holding torques u = u_min + family * s: u_min = {upright.u_min} N m, "
        f"family = {upright.family.ravel()}, s = {upright.preload} N m"
    )
    show("upright with the preload", FixedPointLQR(robot, upright), robot)

    minimum = holding_equilibrium(robot, "upright", preload=0.0)  # the minimum-norm holding torques
    a, b, _ = tangent_linearization(robot, minimum.x, minimum.u)
    report = stabilizability(a, b)
    print(f"\n--- upright with the minimum-norm action u = {minimum.u} N m")
    print(f"PBH: stabilizable={report.stabilizable}, uncontrollable {report.uncontrollable}")
    try:
        FixedPointLQR(robot, minimum)
    except NotStabilizableError as exc:
        print(f"FixedPointLQR refuses: {exc}")
        refused = True
    else:
        refused = False

    print("\n--- classical LQR on the full state x = (q, v), at home")
    try:
        lqr_full_state(robot, home.x, home.u, q_weight, r_weight)
    except NotStabilizableError as exc:
        print(f"refused: {exc}")
        full_failed = True
    else:
        full_failed = False
    return 0 if refused and full_failed else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        default=bool(os.environ.get("PARALLEL_LQR_QUICK")),
        help="skip the discrete-time design (also: environment variable PARALLEL_LQR_QUICK=1)",
    )
    parser.add_argument("--out", type=Path, default=None, help="unused; accepted for uniformity")
    args = parser.parse_args()
    raise SystemExit(main(args.quick))
