"""The table of Gepetto's example-parallel-robots in docs/results.md, regenerated.

Usage::

    python benchmarks/gepetto_table.py PATH/TO/example-parallel-robots [--json OUT] [--duration 5]

PATH is a checkout of https://github.com/Gepetto/example-parallel-robots (its
``robots/`` folder, or the repository root).  Nothing is copied from it.  For
each of the twelve models this runs what a user would: ``check`` (timed, load
included), then ``stabilize --no-effort-limit --duration 5`` with the robot's
default pushes, and prints one markdown row per robot: mobility, idle
dimension, slowest controlled closed-loop pole, the largest real part over the
full mechanism, recovery, peak error and peak torque.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.pushes import default_push
from parallel_lqr.report import check_report
from parallel_lqr.robot import load_robot

ROBOTS = (
    "5bar_linkage",
    "5bar_linkage_iso3d",
    "5bar_linkage_iso6d",
    "battobot_6d",
    "cassie_like",
    "digit_like",
    "digit_like_2legs",
    "disney_like",
    "kangaroo_like_2legs",
    "robot_delta",
    "talos_like",
    "wl16_like",
)


def robot_row(yaml_path: Path, duration: float) -> dict[str, Any]:
    """check and stabilize on one model; the figures of its row."""
    row: dict[str, Any] = {"robot": yaml_path.parent.name}
    try:
        start = time.perf_counter()
        robot = load_robot(yaml_path)
        report = check_report(robot)
        row["check_time"] = time.perf_counter() - start
    except ParallelLQRError as exc:
        row["error"] = str(exc)
        row["check_time"] = time.perf_counter() - start  # until it gave up
        return row
    lqr = report["lqr"]
    poles = lqr["closed_loop_poles"]
    row.update(
        nq=report["nq"],
        nv=report["nv"],
        nu=report["nu"],
        closures=len(robot.closures),
        mobility=report["state_dim"] // 2,
        residual=report["residual"],
        idle=report["idle"]["dim"],
        idle_joints=report["idle"]["joints"],
        coupled_idle=lqr["coupled_idle_coordinates"],
        slowest_pole=None if poles is None else max(p[0] for p in poles),
        full_max_real=lqr.get("full_closed_loop_max_real"),
        weights=lqr["weights"],
        lqr_error=lqr.get("error"),
    )
    if poles is None:
        return row
    max_force, frame, _ = default_push(robot)
    row["push"] = max_force
    row["push_frame"] = frame or robot.model.frames[robot.end_effector].name
    try:
        hold = hold_run(robot, HoldOptions(duration=duration, effort_limit=False)).to_dict()
    except ParallelLQRError as exc:
        row["error"] = str(exc)
        return row
    row.update(
        recovered=hold["recovered"],
        peak_error=hold["max_error"],
        final_error=hold["final_error"],
        peak_torque=hold["max_action"],
        pushes=hold["push_forces"],
    )
    return row


def markdown(rows: list[dict[str, Any]]) -> str:
    """The table as markdown."""
    head = (
        "| robot | nq / nv / nu | closures | mobility | idle | residual | slowest pole [1/s] "
        "| push [N] at | recovered | peak error [rad] | peak torque [N m] | check [s] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        if "nq" not in r:
            took = f"{r['check_time']:.2f}" if "check_time" in r else ""
            lines.append(f"| {r['robot']} | {r.get('error', '')} |" + " |" * 9 + f" {took} |")
            continue
        slow = "-" if r["slowest_pole"] is None else f"{r['slowest_pole']:.3g}"
        push = f"{r['push']:.3g} at {r['push_frame']}" if "push" in r else "-"
        lines.append(
            f"| {r['robot']} | {r['nq']} / {r['nv']} / {r['nu']} | {r['closures']} "
            f"| {r['mobility']} | {r['idle']} | {r['residual']:.1e} | {slow} | {push} "
            f"| {r.get('recovered', '-')} | {_g(r.get('peak_error'))} "
            f"| {_g(r.get('peak_torque'))} | {r['check_time']:.2f} |"
        )
    return head + "\n".join(lines)


def _g(value: Any) -> str:
    return "-" if value is None else f"{value:.3g}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("collection", help="checkout of Gepetto/example-parallel-robots")
    parser.add_argument("--json", help="also write the rows as JSON")
    parser.add_argument("--duration", type=float, default=5.0, help="stabilize run [s] (5)")
    parser.add_argument("--robot", action="append", help="only these models (repeatable)")
    args = parser.parse_args(argv)
    base = Path(args.collection)
    if (base / "robots").is_dir():
        base = base / "robots"
    rows = []
    load = [os.getloadavg()[0]]
    for name in args.robot or ROBOTS:
        row = robot_row(base / name / "robot.yaml", args.duration)
        print(json.dumps(row, default=_json), file=sys.stderr, flush=True)
        rows.append(row)
    load.append(os.getloadavg()[0])
    print(markdown(rows))
    # the check times depend on what else runs on the machine: say how busy it was
    print(f"\nload average (1 min) {load[0]:.1f} at the start, {load[1]:.1f} at the end")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2, default=_json))
    return 0


def _json(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value).__name__)


if __name__ == "__main__":
    raise SystemExit(main())
