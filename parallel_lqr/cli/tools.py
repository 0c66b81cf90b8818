"""The other commands: ``robots``, ``export`` (C laws and MJCF), ``view``,
``bench`` and ``demo``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from parallel_lqr.cli.plans import load_reference
from parallel_lqr.cli.runs import mujoco_options
from parallel_lqr.files import (
    check_output,
    json_text,
)

TRAJECTORY_RATE = 1000.0
"""Controller rate [Hz] a trajectory law is exported for without --rate (track's default)."""


def cmd_robots(args: argparse.Namespace) -> int:
    from parallel_lqr.report import robots_report

    rows = robots_report()
    if args.json:
        print(json_text(rows))
        return 0
    table = [("name", "mobility", "actuators", "poses", "file")]
    for r in rows:
        poses = ", ".join(r["poses"]) or "-"
        table.append((r["name"], str(r["mobility"]), str(r["actuators"]), poses, r["file"]))
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from parallel_lqr.errors import ExportError
    from parallel_lqr.export.design import export_robot
    from parallel_lqr.robot import load_robot

    if not args.c and not args.mjcf:
        raise ExportError(
            "export: nothing to write; give --c DIR for the C law or --mjcf FILE for MuJoCo"
        )
    if args.sensors is not None and not args.c:
        raise ExportError("export: --sensors exports the estimator beside the C law; give --c DIR")
    robot = load_robot(args.robot)
    if args.mjcf:
        check_output(args.mjcf, "MJCF file")  # never over an input of this command
    if not args.c:
        summary = {"mjcf": _export_mjcf(robot, args)}
        if args.json:
            print(json_text(summary))
        else:
            path = summary["mjcf"]["file"]
            print(f"wrote {path} (MuJoCo loads it: python -m mujoco.viewer --mjcf {path})")
        return 0
    reference = load_reference(robot, args.trajectory) if args.trajectory else None
    rate = args.rate
    if reference is not None and rate is None:
        # a trajectory law runs sampled: export the gains track runs at its default rate, not
        # continuous ones that a fast pole (Cassie's foot) turns unstable at 1 kHz
        rate = TRAJECTORY_RATE
    _, summary = export_robot(
        robot,
        args.c,
        pose=args.pose,
        trajectory=reference,
        rate=rate,
        k_q=args.k_q,
        k_v=args.k_v,
        k_u=args.k_u,
        prefix=args.prefix,
        reference_name=args.trajectory,
        sensors=args.sensors,
        estimator=args.estimator,
    )
    if args.mjcf:
        summary["mjcf"] = _export_mjcf(robot, args)
    if args.json:
        print(json_text(summary))
    else:
        design = f"{summary['gains']} gains" + (
            "" if summary["rate"] is None else f" for {summary['rate']:g} Hz"
        )
        print(
            f"{summary['law']} law of {robot.name} ({design}): wrote {summary['header']}, "
            f"{summary['source']}"
        )
        if "estimator" in summary:
            est = summary["estimator"]
            print(
                f"linear Kalman filter on {', '.join(est['sensors'])} at {est['rate']:g} Hz: "
                f"wrote {est['header']}, {est['source']}"
            )
        if args.mjcf:
            print(f"wrote {summary['mjcf']['file']}")
    return 0


def _export_mjcf(robot: Any, args: argparse.Namespace) -> dict[str, Any]:
    from parallel_lqr.mujoco import robot_mjcf
    from parallel_lqr.viewer import load_visual_model

    mjcf = robot_mjcf(
        robot,
        mujoco_options(args),
        visual_model=load_visual_model(robot.description.urdf, robot.model),
    )
    path = mjcf.save(args.mjcf)
    return {
        "file": str(path),
        "joints": [j.name for j in mjcf.joints],
        "actuators": list(mjcf.actuators),
        "absorbed_massless_joints": list(mjcf.absorbed),
        "equalities": [c.spec.name for c in robot.closures],
    }


def cmd_view(args: argparse.Namespace) -> int:
    import time

    from parallel_lqr.robot import load_robot
    from parallel_lqr.simulation import SimulationResult
    from parallel_lqr.viewer import animate_states, robot_viewer, show_pose

    robot = load_robot(args.robot)
    if args.html:
        check_output(args.html, "page (--html)")
    res = SimulationResult.load(args.run, nx=robot.nx) if args.run else None
    ref = load_reference(robot, args.trajectory) if args.trajectory else None
    viewer = robot_viewer(robot, server=args.html is None)
    try:
        if res is not None:
            animate_states(viewer, robot, res.times, res.states, forces=res.forces)
        elif ref is not None:
            animate_states(viewer, robot, ref.times, ref.states)
        else:
            show_pose(viewer, robot, robot.pose(args.pose))
        if args.html:
            print(f"wrote {viewer.save_html(args.html)}")
            return 0
        print(f"meshcat viewer at {viewer.url()}  (Ctrl-C to stop)", flush=True)
        deadline = None if args.exit_after is None else time.monotonic() + args.exit_after
        while deadline is None or time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        viewer.close()
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from parallel_lqr.bench import format_report, run_benchmarks

    results = run_benchmarks(
        args.robot or None,
        quick=args.quick,
        log=lambda line: print(line, file=sys.stderr, flush=True),
    )
    print(json_text(results) if args.json else format_report(results))
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.demo import run_demo

    summary = run_demo(Path(args.out), progress=not args.json)
    if args.json:
        print(json_text(summary))
    return 0
