"""The commands about references: ``plan`` (a dynamically feasible reference for
any robot, or a named task) and ``singularities``; the reference a command uses
when none is given."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from parallel_lqr.cli.output import format_by_unit, format_crossings, format_position
from parallel_lqr.files import (
    check_output,
    json_text,
    short,
)

TASKS = {"throw": "throw_task"}


def cmd_plan(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr import planning
    from parallel_lqr.errors import PlanningError, TrajectoryError
    from parallel_lqr.robot import load_robot

    robot = load_robot(args.robot)
    if Path(args.out).suffix not in (".npz", ".csv"):
        raise TrajectoryError(f"--out {short(args.out)}: expected a .npz or .csv file name")
    check_output(args.out, "trajectory (--out)")
    if args.task or not (args.to or args.end_effector):
        if args.to or args.end_effector:
            raise TrajectoryError(f"--task {args.task} takes no --to or --end-effector")
        if args.start or args.cross is not None:
            raise TrajectoryError("plan: --from and --cross need --to POSE or --end-effector X Y Z")
        task = args.task or "throw"  # the default task, as before --to existed
        try:
            problem = getattr(planning, TASKS[task])(robot, seed=args.seed)
        except TrajectoryError as exc:
            if args.task:
                raise
            raise TrajectoryError(
                f"{exc}; for a motion of this robot give --to POSE or --end-effector X Y Z"
            ) from None
        if args.effort_limit is not None:
            problem = dataclasses.replace(
                problem, bound=planning.actuator_bound(robot, args.effort_limit)
            )
    else:
        problem = planning.point_to_point_task(
            robot,
            robot.pose(args.start),
            None if args.to is None else robot.pose(args.to),
            end_effector=args.end_effector,
            duration=args.duration,
            crossings=args.cross,
            bound=args.effort_limit,
            seed=args.seed,
            max_iterations=args.iterations,
            shooting=args.shooting,
        )
        task = "point_to_point"
    plan = problem.solve(robot, progress=not args.json)
    summary = planning.plan_summary(robot, plan, problem)
    summary["task"] = task
    failure = planning.plan_failure(plan, problem, robot.actuator_units)
    path = plan.trajectory.save(args.out) if plan.trajectory.states.size else None
    summary["file"] = None if path is None else str(path)
    if args.json:
        print(json_text(summary))
    else:
        print(
            f"{task}: {'goal met' if plan.success else 'goal missed'} in "
            f"{summary['duration']:g} s, {format_crossings(summary['singularity_crossings'])}, "
            "max |u| "
            f"{format_by_unit(summary['max_action_by_unit'], 4)}, worst goal residual "
            f"{summary['worst_goal_residual']:.3g} (<= 1 meets it); wrote {path}"
        )
    if failure is not None:
        raise PlanningError(f"{failure}; the best plan found is in {path}", "goal missed", plan)
    return 0


def default_reference(robot: Any) -> Any:
    """The reference shipped beside a robot's YAML for it: ``throw.npz``, else ``plan.npz``.

    A variant beside a robot (``five_bar_ball`` beside ``five_bar``) shares its
    folder, so a file counts only when its metadata names this robot.
    """
    from parallel_lqr.errors import TrajectoryError
    from parallel_lqr.trajectory import Trajectory

    folder = robot.description.path.parent
    others = []
    for name in ("throw.npz", "plan.npz"):
        if (folder / name).is_file():
            made_for = Trajectory.load(folder / name).meta.get("robot")
            if made_for in (None, robot.name):
                return folder / name
            others.append(f"{name} is {made_for}'s")
    found = f" ({', '.join(others)})" if others else ""
    raise TrajectoryError(
        f"no --trajectory given and {folder} has no throw.npz or plan.npz for "
        f"{robot.name}{found}; make one with "
        f"'parallel-lqr plan {robot.name} --to POSE --out plan.npz' and pass --trajectory plan.npz"
    )


def load_reference(robot: Any, path: str | None) -> Any:
    from pathlib import Path

    from parallel_lqr.trajectory import Trajectory

    if path is None:
        path = str(default_reference(robot))
    return Trajectory.load(Path(path), robot=robot)


def cmd_singularities(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.errors import RobotDescriptionError
    from parallel_lqr.robot import load_robot
    from parallel_lqr.singularities import find_singular_poses, write_poses

    if args.write_poses and not Path(args.robot).is_file():
        raise RobotDescriptionError(
            args.robot,
            None,
            "--write-poses edits the description file, and a shipped robot given by name is "
            "the package's own: copy its folder and pass the path of your YAML",
        )
    robot = load_robot(args.robot)
    search = find_singular_poses(
        robot, samples=args.samples, seed=args.seed, max_poses=args.max_poses
    )
    written = write_poses(robot, search.poses) if args.write_poses else []
    if args.json:
        out = search.as_dict()
        out["written"] = written
        print(json_text(out))
        return 0
    print(
        f"{robot.name}: {len(search.poses)} forward-singular pose(s) from {search.seeds} seeds "
        f"({search.assembled} assembled, {search.converged} reached the singular set)"
    )
    if not search.poses:
        print(f"smallest singularity measure reached: {search.smallest_measure:.3g}")
    for pose in search.poses:
        ee = "-" if pose.end_effector is None else format_position(pose.end_effector)
        held = "held at rest" if pose.holds else "no action holds it"
        tag = ", named pose" if pose.named else ""
        print(
            f"  {pose.name:<14} measure {pose.singularity_measure:.2g}  end effector {ee}"
            f"  ({held}{tag})"
        )
    if written:
        where = args.robot  # as given: the user's own file (a shipped robot is refused above)
        print(f"wrote {len(written)} pose(s) into {where}: {', '.join(written)}")
    return 0
