"""Regenerate the planned references shipped beside the robots: robots/<name>/plan.npz.

Each is the output of one ``parallel-lqr plan`` command (listed in :data:`PLANS`),
single shooting on the forward dynamics from rest to rest, so ``parallel-lqr track
<name>`` has a reference by default.  The five-bar's reference is its throw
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
    # no forward singularity to cross ('parallel-lqr singularities four_bar' finds none)
    "four_bar": ["--from", "home", "--to", "upright", "--duration", "1"],
    "rrr_3": ["--from", "home", "--end-effector", "0.03", "0.02", "0", "--duration", "1"],
    "two_rpr": ["--from", "home", "--to", "reach", "--duration", "1"],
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
