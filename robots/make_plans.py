"""Regenerate the planned references shipped beside the robots: robots/<name>/plan.npz.

Each is the output of one ``parallel-lqr plan`` command (listed in :data:`PLANS`),
single shooting on the forward dynamics from rest to rest, so ``parallel-lqr track
<name>`` has a reference by default.  Where the mechanism has a forward singularity within
its joint limits (rrr_3, two_rpr) the plan crosses it once; the comments on the others say
why they cannot.  The five-bar's reference is its throw
(``robots/five_bar/make_throw.py``).

    python robots/make_plans.py             # every robot in PLANS
    python robots/make_plans.py rrr_3       # one of them
"""

from __future__ import annotations

import sys
from pathlib import Path

from parallel_lqr.cli import main as cli

HERE = Path(__file__).resolve().parent

PLANS: dict[str, list[str]] = {
    # A crank-rocker has no forward singularity: over a full turn of the crank the
    # singularity measure (smallest singular value of Phi_r) stays at or above 0.197
    # ('parallel-lqr singularities four_bar' finds none), so this plan crosses nothing.
    "four_bar": ["--from", "home", "--to", "upright", "--duration", "1"],
    # The platform turns by -1.3 rad about its centre and crosses the locus once, at about
    # -0.665 rad, where the three distal links point at the platform centre. In 0.8 s: single
    # shooting met the goal for 4 of 5 seeds and directions at 0.8 s, 1 of 4 at 1 and 1.5 s.
    "rrr_3": ["--from", "home", "--to", "twisted", "--duration", "0.8"],
    # P falls from (0, 0.8) m through the line A1 A2 between the pivots to (0, -0.8) m: one
    # crossing, with the legs collinear.
    "two_rpr": ["--from", "home", "--to", "below", "--duration", "1"],
    # No forward singularity within the Delta's joint limits: with the motors anywhere in
    # +-pi/2 (a 9 x 9 x 9 grid, continued from home) every configuration assembles within
    # the limits and the singularity measure stays at or above 0.089 (at a corner of the
    # motor box; 0.258 at home). The singular poses 'parallel-lqr singularities delta'
    # finds have a motor beyond pi/2 or an elbow_v at pi/2 (the universal joint's gimbal
    # lock), outside the limits. So this plan crosses nothing either.
    "delta": ["--from", "home", "--end-effector", "0.05", "0.03", "-0.45", "--duration", "1"],
}
"""The ``parallel-lqr plan`` arguments of each shipped reference (after the robot's name)."""


def main(names: list[str]) -> int:
    status = 0
    for name in names or list(PLANS):
        out = HERE / name / "plan.npz"
        out.unlink(missing_ok=True)  # the command never writes over a file
        status = max(status, cli(["plan", name, *PLANS[name], "--out", str(out)]))
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
