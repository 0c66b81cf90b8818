"""Test case A on MuJoCo over many seeds, seed by seed against the package's plant.

    python benchmarks/mujoco_campaigns.py [--seeds 100] [--compare-seeds 30] [--quick]

1. Case A (five-bar, singular ``upright``, paper protocol) over ``--seeds``
   seeds on MuJoCo, and the first ``--compare-seeds`` of them on the
   package's own plant too: recovery rates and, seed by seed, the relative
   difference of the peak joint error.

Writes docs/results_mujoco.json and docs/img/mujoco_case_a_peaks.png.
Trials run in processes over the machine's cores.  Case A's robustness map
against joint friction and armature, and case B, are commands:

    parallel-lqr stabilize five_bar --plant mujoco --trials 10 \
        --sweep joint-friction=0:0.5:3 --sweep armature=0:0.05:3 --out mujoco-map
    parallel-lqr track five_bar --plant mujoco --out mujoco-track
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from parallel_lqr import load_robot
from parallel_lqr.hold import HoldOptions, hold_run

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "five_bar" / "five_bar.yaml"

_ROBOT = None


def _trial(options: HoldOptions) -> dict:
    global _ROBOT
    if _ROBOT is None:  # one robot (and its preload) per worker process
        _ROBOT = load_robot(ROBOT)
    report = hold_run(_ROBOT, options).to_dict()
    return {k: report[k] for k in ("recovered", "max_error", "final_error", "max_action", "seed")}


def _run(jobs: list[HoldOptions], workers: int) -> list[dict]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_trial, jobs, chunksize=4))


def case_a(seeds: int, compare: int, workers: int, duration: float) -> dict:
    """MuJoCo over ``seeds`` seeds; the package's plant over the first ``compare`` of them."""
    out = {}
    for plant, n in (("mujoco", seeds), ("pinocchio", compare)):
        jobs = [HoldOptions(seed=s, plant=plant, duration=duration) for s in range(n)]
        out[plant] = _run(jobs, workers)
    peaks = {p: np.array([r["max_error"] for r in rows]) for p, rows in out.items()}
    rel = np.abs(peaks["mujoco"][:compare] - peaks["pinocchio"]) / peaks["pinocchio"]
    return {
        "seeds": seeds,
        "compared_seeds": compare,
        "duration": duration,
        **{
            plant: {
                "recovered": int(sum(r["recovered"] for r in rows)),
                "peak_error": {
                    "median": float(np.median(peaks[plant])),
                    "p95": float(np.percentile(peaks[plant], 95)),
                    "max": float(peaks[plant].max()),
                },
                "max_action": float(max(r["max_action"] for r in rows)),
                "failed_seeds": [r["seed"] for r in rows if not r["recovered"]],
            }
            for plant, rows in out.items()
        },
        "peak_relative_difference": {"median": float(np.median(rel)), "max": float(rel.max())},
        "per_seed_peaks": {p: peaks[p].tolist() for p in peaks},
    }


def plot_case_a(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 4.2))
    p = np.array(result["per_seed_peaks"]["pinocchio"])
    m = np.array(result["per_seed_peaks"]["mujoco"])[: p.size]
    ax.plot(p, m, "o", ms=3)
    lo, hi = min(p.min(), m.min()), max(p.max(), m.max())
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="equal")
    ax.set_xlabel("peak joint error, package's plant [rad]")
    ax.set_ylabel("peak joint error, MuJoCo [rad]")
    ax.set_title(f"Case A, seeds 0 to {p.size - 1}: peak joint error")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument(
        "--compare-seeds", type=int, default=30, help="seeds also run on the package's plant"
    )
    parser.add_argument("--quick", action="store_true", help="a few seeds, 6 s runs")
    parser.add_argument("--out", default=str(ROOT / "docs" / "results_mujoco.json"))
    args = parser.parse_args()
    workers = os.cpu_count() or 1
    duration = 6.0 if args.quick else 30.0
    seeds, compare = (4, 2) if args.quick else (args.seeds, args.compare_seeds)
    img = ROOT / "docs" / "img"
    start = time.perf_counter()
    results: dict = {
        "machine": {"cores": os.cpu_count(), "python": platform.python_version()},
    }
    out = Path(args.out)

    def save() -> None:  # after every phase, so a long campaign keeps what it has
        results["wall_time"] = time.perf_counter() - start
        out.write_text(json.dumps(results, indent=2))

    results["case_a"] = case_a(seeds, compare, workers, duration)
    save()
    results["wall_time"] = time.perf_counter() - start
    if not args.quick:
        plot_case_a(results["case_a"], img / "mujoco_case_a_peaks.png")
    save()
    print(json.dumps({k: v for k, v in results.items() if k != "case_a"}, indent=2))
    print(json.dumps({k: v for k, v in results["case_a"].items() if k != "per_seed_peaks"}))


if __name__ == "__main__":
    main()
