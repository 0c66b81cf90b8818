"""The commands that run the robot: ``check``, ``stabilize`` (case A) and
``track`` (case B), with their robustness campaigns and the MuJoCo plant options."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from typing import Any

from parallel_lqr.cli.output import (
    format_by_unit,
    format_crossings,
    format_poles,
    format_vector,
    limit_lines,
    print_effort,
    print_estimation,
)
from parallel_lqr.cli.plans import default_reference, load_reference
from parallel_lqr.files import (
    check_out_dir,
    check_output,
    json_text,
    write_file,
)
from parallel_lqr.joints import format_quantity, unit_label


def mujoco_options(args: argparse.Namespace) -> Any:
    from parallel_lqr.mujoco import MujocoOptions

    d = args.solimp_d
    return MujocoOptions(
        frictionloss=args.joint_friction,
        damping=args.joint_damping,
        armature=args.armature,
        actuator_delay=args.actuator_delay,
        solimp=(d, d, 0.001, 0.5, 2.0),
        integrator=args.integrator,
    )


def cmd_check(args: argparse.Namespace) -> int:
    from parallel_lqr.report import check_report

    report = check_report(args.robot, args.pose, args.sensors)
    if args.json:
        print(json_text(report))
        return 0
    print(f"robot            {report['name']}")
    print(f"nq / nv / nu     {report['nq']} / {report['nv']} / {report['nu']}")
    print(f"constraints      {report['n_constraints']} equations, rank {report['constraint_rank']}")
    print(f"state manifold   d_X = {report['state_dim']}")
    print(f"pose             {report['pose']}")
    units = report["units"]
    for joint, value in report["configuration"].items():
        unit = units["joints"].get(joint.split(":")[0], {}).get("position", "")
        print(f"  {joint:<14} {value: .6f} {unit}".rstrip())
    print(f"residual         {report['residual']:.3g}")
    print(
        f"singularity      {report['singularity_measure']:.3g}"
        " (smallest singular value of Phi_r; 0 at a forward singularity)"
    )
    idle = report["idle"]
    if idle["dim"]:
        print(
            f"idle motions     {idle['dim']} (left out of the controller; coupling "
            f"{idle['coupling']:.2g})\n  joints         {', '.join(idle['joints'])}\n"
            f"  bodies         {', '.join(idle['bodies'])}"
        )
    else:
        print("idle motions     none")
    u_units = list(units["actuators"].values())
    eq = report["equilibrium"]
    if not eq["holds"]:
        print(f"holding action   none: {eq['diagnosis']}")
        print("LQR              none (no action holds this pose)")
        print_effort(report["effort"], u_units)
        return 0
    kind = (
        "unique" if eq["unique"] else f"a {eq['family_dim']}-parameter family (minimum norm shown)"
    )
    print(f"holding action   {format_quantity(eq['u0'], u_units)}, {kind}")
    lqr = report["lqr"]
    if not eq["unique"]:
        preload_unit = unit_label(u_units)
        print(
            f"LQR action       {format_quantity(lqr['u0'], u_units)}, "
            f"preload {format_vector(lqr['preload'])} {preload_unit}"
        )
    print(f"controllability  margin {lqr['controllability_margin']:.3g} (PBH, relative)")
    print(f"open-loop poles  {format_poles(lqr['open_loop_poles'])}")
    if idle["dim"]:
        print(f"idle poles       {format_poles(lqr['idle_poles'])}")
    if lqr["closed_loop_poles"] is None:
        print(f"closed loop      {lqr['error']}")
    else:
        w = lqr["weights"]
        print(
            f"closed-loop      {format_poles(lqr['closed_loop_poles'])}"
            f"  (k_q {w['k_q']:g}, k_v {w['k_v']:g}, k_u {w['k_u']:g})"
        )
    print_effort(report["effort"], u_units)
    obs = report["observability"]
    if obs is None:
        pass
    elif obs.get("error"):
        print(f"observability    {obs['error']}")
    else:
        hidden = obs["unobservable_modes"]
        seen = "all modes seen" if not hidden else f"{len(hidden)} mode(s) unseen"
        print(
            f"observability    margin {obs['margin']:.3g} (dual PBH) with "
            f"{', '.join(obs['sensors'])}: {seen}"
        )
    return 0


def run_options(args: argparse.Namespace) -> dict[str, Any]:
    """The :class:`~parallel_lqr.runs.RunOptions` fields that stabilize and track both
    take from their options (the effort limit's option differs: on or off by default)."""
    return {
        "seed": args.seed,
        "max_force": args.disturbance_max,
        "rate": args.rate,
        "plant": args.plant,
        "mujoco": mujoco_options(args),
        "joint_limits": "stop" if args.stop_at_joint_limits else "report",
        "sensors": args.sensors,
        "estimator": args.estimator,
    }


def cmd_stabilize(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.hold import HoldOptions, hold_run
    from parallel_lqr.idle import find_idle_motions
    from parallel_lqr.robot import load_robot

    robot = load_robot(args.robot)
    out = check_out_dir(Path(args.out))
    if args.html:
        check_output(args.html, "animation (--html)")
    controllers = ["lqr", "ct"] if args.controller == "both" else [args.controller]
    reports: dict[str, Any] = {}
    options = HoldOptions(
        pose=args.pose,
        duration=args.duration,
        push_frame=args.push_frame,
        push_direction=None if args.push_direction is None else tuple(args.push_direction),
        effort_limit=not args.no_effort_limit,
        mass_scale=args.mass_scale,
        length_scale=args.length_scale,
        noise=args.noise,
        delay=args.delay,
        **run_options(args),
    )
    if args.trials:
        return _campaign(args, "hold", options, controllers, out, None, "stabilize.json")
    for name in controllers:
        html = args.html if name == controllers[0] else None
        run = replace(options, controller=name)
        report = hold_run(robot, run, out, html=html, progress=not args.json)
        reports[name] = report.to_dict()
    summary = dict(reports[controllers[0]])
    if len(controllers) > 1:
        summary["ct"] = reports["ct"]
    write_file(out / "stabilize.json", json_text(summary, indent=2), "summary")
    if args.json:
        print(json_text(summary))
    else:
        for name, rep in reports.items():
            print(
                f"{name}: recovered={rep['recovered']} max error "
                f"{format_by_unit(rep['max_error_by_unit'], 3)}, final "
                f"{format_by_unit(rep['final_error_by_unit'], 2)}, max action "
                f"{format_by_unit(rep['max_action_by_unit'], 4)}"
            )
            if rep["shortfall"] and not rep["recovered"]:
                print(f"{name}: not recovered: {rep['shortfall']}")
            limit_lines(name, rep["joint_limits"], rep["units"])
            print_estimation(rep)
        idle = find_idle_motions(robot).dim
        if idle:
            print(f"errors over the joints that take no part in the {idle} idle motion(s)")
        print(f"wrote {out}/")
    return 0


def cmd_track(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.robot import load_robot
    from parallel_lqr.track import TrackOptions, track_comparison

    robot = load_robot(args.robot)
    reference = load_reference(robot, args.trajectory)
    if not args.trials:
        check_out_dir(Path(args.out))
        if args.html:
            check_output(args.html, "animation (--html)")
    options = TrackOptions(effort_limit=args.effort_limit, **run_options(args))
    controllers = ["lqr", "ct"] if args.controller == "both" else [args.controller]
    if args.trials:
        path = args.trajectory or str(default_reference(robot))
        return _campaign(args, "track", options, controllers, Path(args.out), path, "track.json")
    summary = track_comparison(
        robot,
        reference,
        controllers,
        options,
        Path(args.out),
        html=args.html,
        progress=not args.json,
    )
    if args.json:
        print(json_text(summary))
    else:
        for name in controllers:
            rep = summary[name]
            print(
                f"{name}: tracked={rep['tracked']} max error "
                f"{format_by_unit(rep['max_error_by_unit'], 3)}, final "
                f"{format_by_unit(rep['final_error_by_unit'], 2)}, "
                f"max action {format_by_unit(rep['max_action_by_unit'], 4)}"
                + (
                    ""
                    if rep["diverged_at"] is None
                    else f", diverged at {rep['diverged_at']:.3f} s"
                )
            )
            limit_lines(name, rep["joint_limits"], rep["units"])
            print_estimation(rep)
        print(format_crossings(summary[controllers[0]]["singularity_crossings"]))
        print(f"wrote {args.out}/")
    return 0


def _campaign(
    args: argparse.Namespace,
    case: str,
    options: Any,
    controllers: list[str],
    out: Any,
    reference: str | None,
    summary_name: str,
) -> int:
    """``--trials``: the campaign's CSV (row by row), its map with ``--sweep``, a summary."""
    from parallel_lqr import campaigns
    from parallel_lqr.plotting import plot_recovery_map, save_figure
    from parallel_lqr.robot import load_robot

    sweeps = [campaigns.Sweep.parse(text) for text in args.sweep]
    trials = campaigns.campaign_trials(
        case, args.robot, options, args.trials, sweeps, controllers, reference
    )
    out.mkdir(parents=True, exist_ok=True)
    table = out / f"{case}_campaign.csv"
    try:
        result = campaigns.run_campaign(
            trials,
            table,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            progress=not args.json,
        )
    except campaigns.CampaignInterrupted as exc:
        print(f"parallel-lqr: {exc}", file=sys.stderr)
        return 128 + exc.signal_number
    reports: dict[str, Any] = {}
    units = campaigns.summary_units(load_robot(args.robot))
    for name in controllers:
        rep = campaigns.summary(result.rows, name, units)
        rep["csv"] = str(table)
        if sweeps:
            axes, rates = campaigns.recovery_map(result.rows, sweeps, name)
            names = [s.name for s in sweeps]
            fig = plot_recovery_map(
                axes, rates, names, title=f"{name.upper()}, {case} campaign", trials=args.trials
            )
            rep["map"] = {
                "sweeps": {s.name: list(s.values) for s in sweeps},
                "rate": rates.tolist(),
                "files": [str(f) for f in save_figure(fig, out / f"robustness_{name}")],
            }
        reports[name] = rep
    summary = dict(reports[controllers[0]]) if case == "hold" else reports
    if case == "hold" and len(controllers) > 1:
        summary["ct"] = reports["ct"]
    write_file(out / summary_name, json_text(summary, indent=2), "summary")
    if args.json:
        print(json_text(summary))
        return 0
    key = "recovery_rate" if case == "hold" else "success_rate"
    for name, rep in reports.items():
        peak = rep["max_error"]
        print(
            f"{name}: {key.replace('_', ' ')} {rep[key]:.1%} over {rep['trials']} trials, peak "
            f"error median {peak['median']:.3g} {units['error']} (p95 {peak['p95']:.3g}), max "
            f"action {rep['max_action']:.4g} {units['action']}"
        )
    print(f"wrote {table} ({result.ran} trials run now, {len(result.rows)} in the table)")
    return 0
