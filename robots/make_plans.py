"""Regenerate the planned references shipped beside the robots: robots/<name>/plan.npz.

Each is the output of one ``parallel-lqr plan`` command (listed in :data:`PLANS`),
closed-loop shooting on the forward dynamics from rest to rest (the default ``--shooting``:
the torque knots plus a discrete LQR around the guess path, with the applied torques
recorded, so each reference is an exact forward-dynamics solution), so ``parallel-lqr track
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
    # Cassie's leg crouches: hip pitch 0.5, knee -0.9, toe -1.4 rad (the foot 0.24 m up).
    # No forward singularity within its joint limits: both loops are near-parallelograms
    # (shin-tarsus = -knee, tarsus-crank = toe, to 4e-5 rad), and the singular poses
    # 'parallel-lqr singularities cassie_leg' finds all leave a limit: the plantar rod and
    # the foot crank line up at a toe angle of -0.018 rad, outside [-2.4435, -0.6109], and
    # the others have a hip roll at +-pi/2. On a 23 x 23 grid of knee and toe over their
    # ranges (the loops hang below the hip pitch), motors locked and loops closed from
    # standing, the 462 configurations within every joint limit (the knee's low end bends
    # the shin-tarsus past its own) have a singularity measure in [0.0229, 0.0389], one
    # sign throughout (0.033 standing), and 560 random assembled configurations within
    # every limit give [0.0267, 0.0388]. Open-loop shooting misses
    # this motion (in 2 s: 21 spurious crossings, then the rollout diverges): the light
    # foot crank runs away under the knots' symmetry-breaking perturbation alone, 1e-3 of
    # the bound, a standard deviation of 0.045 N m on a toe that needs 0.033 N m (without
    # it, open loop meets the goal); the law of closed-loop shooting absorbs it.
    "cassie_leg": ["--from", "standing", "--to", "crouch", "--duration", "3"],
    # The acrobot (only the elbow driven), rest to rest between two balance points through
    # its unstable dynamics: upright, and 'bent' (elbow 1 rad, shoulder -0.433 rad, the
    # centre of mass over the pivot). No loop, so no forward singularity. Open-loop shooting
    # misses it (in 2 s, worst goal residual 494); the bound is the YAML's 1 N m.
    "double_pendulum": ["--from", "upright", "--to", "bent", "--duration", "3"],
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
