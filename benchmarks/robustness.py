"""Robustness campaigns of test case A (and the preload study), written to docs/results.md.

    python benchmarks/robustness.py [--seeds 200] [--quick]

Runs, on the five-bar holding its load at the singular ``upright`` pose with
the paper's protocol (ten pushes, 3 s apart, 0.2 s each, U(-F, 0) N at E):

1. the recovery rate over ``--seeds`` seeds at the paper's F = 15 N;
2. the largest F still recovered for every one of a set of seeds (bisection);
3. recovery with a +-20 % mass error in the plant, with 1e-3 rad measurement
   noise, with the actuators limited to 2x the holding torque, and with a
   one-period delay;
4. the largest recoverable single push as a function of the preload, next to
   the LQR gain norm (plot docs/preload.png);
5. computed torque on the same protocol.

Trials run in parallel processes over the machine's cores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot, robot_path
from parallel_lqr.campaigns import hold_campaign
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.hold import HoldOptions
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.preload import recoverable_push

ROOT = Path(__file__).resolve().parents[1]
ROBOT = robot_path("five_bar")


def largest_recovered_force(options: HoldOptions, seeds: int, high: float = 60.0) -> float:
    """Largest max_force [N] with every one of ``seeds`` seeds recovered (bisection, 0.5 N)."""
    low = 0.0
    while high - low > 0.5:
        mid = 0.5 * (low + high)
        rate = hold_campaign(ROBOT, replace(options, max_force=mid), seeds)["recovery_rate"]
        low, high = (mid, high) if rate == 1.0 else (low, mid)
    return low


def preload_study(preloads: list[float]) -> list[dict]:
    robot = load_robot(ROBOT)
    q = robot.pose("upright")
    rows = []
    for s in preloads:
        eq = dynamics_of(robot).equilibrium(q, preload=s)
        try:
            gain = float(np.linalg.norm(FixedPointLQR(robot, eq).result.K, 2))
        except Exception:  # noqa: BLE001 - the minimum-norm action is not stabilizable
            gain = float("inf")
        push = recoverable_push(robot, eq)
        rows.append(
            {"preload": s, "recoverable_push": push, "gain_norm": gain, "u0": eq.u.tolist()}
        )
        print(f"  preload {s:+7.1f} N m: push {push:5.1f} N, |K| {gain:8.1f}", flush=True)
    return rows


def plot_preload(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["preload"])
    s = np.array([r["preload"] for r in rows])
    push = np.array([r["recoverable_push"] for r in rows])
    gain = np.array([r["gain_norm"] for r in rows])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(s, push, "o-", label="largest recovered push [N]")
    ax.set_xlabel("preload s along the holding-action family [N m]")
    ax.set_ylabel("push (0.2 s at E) [N]")
    ax2 = ax.twinx()
    ax2.semilogy(
        s[np.isfinite(gain)], gain[np.isfinite(gain)], "s--", color="C1", label="|K| (LQR gain)"
    )
    ax2.set_ylabel("LQR gain norm")
    ax.axvline(100.45, color="k", lw=0.8, ls=":")
    ax.grid(alpha=0.3)
    fig.legend(loc="upper center", ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=200)
    parser.add_argument("--quick", action="store_true", help="few seeds, for a smoke test")
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    args = parser.parse_args()
    seeds = 4 if args.quick else args.seeds
    small = 2 if args.quick else 20
    base = HoldOptions()
    start = time.perf_counter()
    results: dict = {"seeds": seeds}
    dump = args.out / "results.json"

    def save() -> None:  # after every section, so a long run leaves what it measured
        dump.write_text(json.dumps(results, indent=2))

    print("1. paper protocol", flush=True)
    results["paper"] = hold_campaign(ROBOT, base, seeds, progress=True)
    save()
    print("2. largest force recovered by every seed", flush=True)
    results["largest_force"] = largest_recovered_force(base, small)
    save()
    print("3. model errors, noise, saturation, delay", flush=True)
    variants = {
        "mass +20%": replace(base, mass_scale=1.2),
        "mass -20%": replace(base, mass_scale=0.8),
        "noise 1e-3 rad": replace(base, noise=1e-3),
        "actuators at 2x holding torque": replace(base, limit_factor=2.0),
        "one-period delay": replace(base, delay=1),
    }
    results["variants"] = {
        name: hold_campaign(ROBOT, o, max(small, seeds // 4)) for name, o in variants.items()
    }
    save()
    print("4. preload study", flush=True)
    preloads = [0.0, 5.0, 10.0, 25.0, 50.0, 75.0, 100.45, 125.0, -50.0, -100.45]
    if args.quick:
        preloads = [0.0, 100.45]
    results["preload"] = preload_study(preloads)
    plot_preload(results["preload"], args.out / "preload.png")
    save()
    print("5. computed torque", flush=True)
    results["ct"] = hold_campaign(ROBOT, replace(base, controller="ct"), max(small, seeds // 10))
    results["seconds"] = time.perf_counter() - start
    cpu = platform.processor() or platform.machine()
    results["machine"] = f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"
    save()
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
