"""Command line: ``parallel-lqr`` (also ``python -m parallel_lqr``).

A thin layer over the Python API.  Every error ends as one line on standard
error and exit status 2, never as a traceback: the package's own errors, and
``OSError``, ``ValueError`` (``LinAlgError`` included), ``ArithmeticError``,
``MemoryError`` and ``RecursionError`` from below.  Within a command, no input
file is ever written over (:func:`parallel_lqr.files.command_scope`), and JSON
output is strict (``null`` for non-finite values).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from typing import Any, NoReturn

import numpy as np

from parallel_lqr import arguments as types
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.files import (
    check_out_dir,
    check_output,
    command_scope,
    json_text,
    short,
    write_file,
)
from parallel_lqr.joints import format_quantity, unit_label
from parallel_lqr.version import __version__

MAX_MESSAGE = 300
"""Longest error line printed [characters]."""

_ERRORS = (
    ParallelLQRError,
    OSError,
    ValueError,
    ArithmeticError,
    MemoryError,
    RecursionError,
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a bad argument (one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    with command_scope(), warnings.catch_warnings(), _stop_signals():
        warnings.showwarning = _show_warning
        try:
            return int(args.func(args) or 0)
        except _ERRORS as exc:
            print(error_line(exc), file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:
            print(f"parallel-lqr: interrupted{_kept(exc)}", file=sys.stderr)
            return 130
        except Stopped as exc:
            print(f"parallel-lqr: stopped by {exc.name}{_kept(exc)}", file=sys.stderr)
            return 128 + exc.signum


def _kept(exc: BaseException) -> str:
    res, files = getattr(exc, "kept", (None, []))
    if not files:
        return ""
    return f"; kept the run up to t = {res.times[-1]:.4g} s in {', '.join(map(str, files))}"


class Stopped(BaseException):
    """SIGTERM or SIGHUP arrived: unwinds like Ctrl-C, so every ``finally`` runs
    (viewers stop their servers, pools their workers) before the command exits."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(self.name)


@contextlib.contextmanager
def _stop_signals() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into :class:`Stopped` while a command runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, _frame: Any) -> None:
        for sig in previous:  # a second signal ends the process at once
            signal.signal(sig, signal.SIG_DFL)
        raise Stopped(signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def error_line(exc: BaseException) -> str:
    """One line of at most :data:`MAX_MESSAGE` characters for an error."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, ParallelLQRError):
        text = f"{type(exc).__name__}: {text}"
    line = f"parallel-lqr: error: {text}"
    return line if len(line) <= MAX_MESSAGE else line[: MAX_MESSAGE - 3] + "..."


def _show_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
    text = " ".join(str(message).split())
    print(f"parallel-lqr: warning: {text}"[:MAX_MESSAGE], file=sys.stderr)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage is one --help away)."""

    def error(self, message: str) -> NoReturn:
        line = f"{self.prog}: error: {' '.join(message.split())} (see --help)"
        print(
            line if len(line) <= MAX_MESSAGE else line[: MAX_MESSAGE - 3] + "...", file=sys.stderr
        )
        raise SystemExit(2)


_ROBOT_HELP = "a shipped robot's name (see 'parallel-lqr robots') or a description YAML file"


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="parallel-lqr",
        description="Singularity-robust LQR control of parallel robots.",
        epilog="example: parallel-lqr check five_bar (and 'parallel-lqr COMMAND --help')",
    )
    parser.add_argument("--version", action="version", version=f"parallel-lqr {__version__}")
    sub = parser.add_subparsers(title="commands")
    p = sub.add_parser("robots", help="list the shipped robots (usable by name in every command)")
    p.add_argument("--json", action="store_true", help="print one JSON list")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser("check", help="load a robot description and report its kinematics")
    p.add_argument("robot", help=_ROBOT_HELP)
    p.add_argument("--pose", help="named pose (default: the first in the file)")
    _sensor_arguments(p, estimator=False)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser(
        "stabilize",
        help="test case A: hold a pose under pushes at the end effector",
        description="Hold a pose with the tangent-space LQR (or computed torque) while "
        "horizontal pushes act at the end effector; defaults reproduce the paper's case A.",
    )
    p.add_argument("robot", help=_ROBOT_HELP)
    p.add_argument("--pose", help="pose to hold (default: upright, else the first pose)")
    p.add_argument(
        "--duration", type=types.duration, default=30.0, metavar="S", help="run length [s] (30)"
    )
    p.add_argument("--seed", type=types.seed, default=0, help="seed of the push magnitudes (0)")
    p.add_argument(
        "--disturbance-max",
        type=types.force,
        default=None,
        metavar="N",
        help="pushes ~ U(-N, 0) [N] (default: the YAML's push.max_force, else a tenth of the "
        "robot's weight)",
    )
    p.add_argument("--push-frame", help="frame the pushes act at (default: the end effector)")
    p.add_argument(
        "--push-direction",
        type=types.bounded(-1e6, 1e6),
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="direction of the pushes (default: horizontal, where the push frame moves most)",
    )
    p.add_argument(
        "--rate", type=types.rate, default=1000.0, metavar="HZ", help="controller rate [Hz] (1000)"
    )
    p.add_argument(
        "--controller", choices=["lqr", "ct", "both"], default="lqr", help="controller (lqr)"
    )
    p.add_argument(
        "--trials",
        type=types.trials,
        metavar="N",
        help="robustness campaign over N >= 1 seeds (default: one run)",
    )
    _campaign_arguments(p)
    p.add_argument("--mass-scale", type=types.scale, default=1.0, help="plant mass error factor")
    p.add_argument(
        "--length-scale", type=types.scale, default=1.0, help="plant length error factor"
    )
    p.add_argument(
        "--noise", type=types.noise, default=0.0, metavar="RAD", help="noise on q [rad] (0)"
    )
    p.add_argument(
        "--delay", type=types.delay, default=0, metavar="K", help="control delay [periods] (0)"
    )
    p.add_argument(
        "--no-effort-limit",
        action="store_true",
        help="do not saturate (nor refuse a holding action above the URDF effort limits)",
    )
    _joint_limit_option(p)
    _plant_arguments(p)
    _sensor_arguments(p)
    p.add_argument(
        "--out",
        default="parallel-lqr-stabilize",
        metavar="DIR",
        help="output folder (parallel-lqr-stabilize)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--html", help="also write a standalone HTML animation of the run")
    p.set_defaults(func=_cmd_stabilize)

    p = sub.add_parser(
        "track",
        help="test case B: track a reference trajectory under pushes",
        description="Track a reference with the trajectory LQR and/or computed torque under "
        "pushes at the end effector; defaults reproduce the paper's case B on the five-bar.",
    )
    p.add_argument("robot", help=_ROBOT_HELP)
    p.add_argument(
        "--trajectory",
        metavar="FILE",
        help="reference (.npz or .csv); default: throw.npz or plan.npz beside the robot's YAML",
    )
    p.add_argument(
        "--controller", choices=["lqr", "ct", "both"], default="both", help="controller (both)"
    )
    p.add_argument("--seed", type=types.seed, default=0, help="seed of the push magnitudes (0)")
    p.add_argument(
        "--disturbance-max",
        type=types.force,
        default=None,
        metavar="N",
        help="|push| <= N [N] (default: two thirds of stabilize's default push, so the "
        "paper's 10 N on the five-bar)",
    )
    p.add_argument(
        "--rate", type=types.rate, default=1000.0, metavar="HZ", help="controller rate [Hz] (1000)"
    )
    p.add_argument(
        "--trials",
        type=types.trials,
        metavar="N",
        help="campaign over N >= 1 seeds (default: one run)",
    )
    _campaign_arguments(p)
    p.add_argument(
        "--effort-limit",
        action="store_true",
        help="saturate at the URDF effort limits (refuses a reference that needs more)",
    )
    _joint_limit_option(p)
    _plant_arguments(p)
    _sensor_arguments(p)
    p.add_argument(
        "--out",
        default="parallel-lqr-track",
        metavar="DIR",
        help="output folder (parallel-lqr-track)",
    )
    p.add_argument(
        "--html",
        help="also write a standalone HTML animation of the first controller's run "
        "(the others go to OUT/track_<controller>.html)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_track)

    p = sub.add_parser(
        "plan",
        help="plan a dynamically feasible reference (single shooting on the forward dynamics)",
        description="Plan a motion from rest at one pose to rest at another (--to) or with the "
        "end effector at a point (--end-effector), crossing the forward-singularity locus "
        "--cross times; or a named task (--task throw, the five-bar's Fig. 6 throw). The "
        "reference is integrated forward, so it is feasible across singularities. Exit 2, "
        "with the reason, when no plan meets the goal (the best one found is still written).",
        epilog="example: parallel-lqr plan four_bar --from home --to upright --duration 1 "
        "--out four_bar_plan.npz",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("robot", help=_ROBOT_HELP)
    p.add_argument(
        "--task",
        choices=sorted(_TASKS),
        help="a named task instead of --to/--end-effector (the default without them: throw)",
    )
    p.add_argument("--from", dest="start", metavar="POSE", help="start pose (default: the first)")
    target = p.add_mutually_exclusive_group()
    target.add_argument("--to", metavar="POSE", help="target pose, reached at rest")
    target.add_argument(
        "--end-effector",
        type=types.bounded(-1e3, 1e3, unit="m"),
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="target end-effector position [m], reached at rest",
    )
    p.add_argument(
        "--duration", type=types.duration, default=1.0, metavar="S", help="motion length [s]"
    )
    p.add_argument(
        "--cross",
        type=types.count(0, 8),
        metavar="N",
        help="forward-singularity crossings (default: the fewest the two modes allow)",
    )
    p.add_argument(
        "--effort-limit",
        type=types.bounded(0.0, 1e9, open_low=True, unit="N m or N"),
        metavar="U",
        help="actuator bound |u| <= U [N m or N] (default: the URDF effort limits)",
    )
    p.add_argument(
        "--iterations",
        type=types.count(1, 1000),
        default=30,
        metavar="N",
        help="optimiser iterations per stage",
    )
    p.add_argument("--seed", type=types.seed, default=0, help="seed of the initial perturbation")
    p.add_argument(
        "--out", required=True, metavar="FILE", help="trajectory to write (.npz or .csv)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser(
        "singularities",
        help="find forward-singular poses of a robot",
        description="Search the configuration manifold for forward singularities (Phi_r "
        "loses rank): descend the singularity measure from the named poses and random "
        "assembled samples, then keep a spread of distinct poses.",
        epilog="example: parallel-lqr singularities robots/five_bar/five_bar.yaml --write-poses",
    )
    p.add_argument("robot", help="robot description YAML file")
    p.add_argument(
        "--samples", type=types.count(1), default=48, metavar="N", help="random seeds (48)"
    )
    p.add_argument("--seed", type=types.seed, default=0, help="seed of the random samples (0)")
    p.add_argument(
        "--max-poses", type=types.count(1), default=8, metavar="N", help="at most N poses (8)"
    )
    p.add_argument(
        "--write-poses",
        action="store_true",
        help="add the new poses to the YAML file (the rest of it, comments included, is kept)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_singularities)

    p = sub.add_parser(
        "export",
        help="export a control law to dependency-free C99 (--c DIR), the robot to MuJoCo "
        "(--mjcf FILE)",
        description="Write the fixed-point law at a pose (--pose) or the trajectory law along "
        "a reference (--trajectory) as a C99 header and source needing only <math.h>, with "
        "--sensors also the linear Kalman filter of the LQG loop (plqr_estimator.h/.c); and/or "
        "the robot as an MJCF file that MuJoCo loads and simulates, at full precision, with "
        "the shapes and meshes the viewer draws, the closures as equality constraints and "
        "motors on the actuated joints.",
    )
    p.add_argument("robot", help="robot description YAML file")
    p.add_argument("--c", metavar="DIR", help="folder for plqr_law.h and plqr_law.c")
    p.add_argument("--mjcf", metavar="FILE", help="MJCF file to write for MuJoCo (.xml)")
    _mujoco_arguments(p)
    law = p.add_mutually_exclusive_group()
    law.add_argument("--pose", help="fixed-point law at this pose (default: upright, else first)")
    law.add_argument("--trajectory", metavar="FILE", help="trajectory law along this reference")
    p.add_argument(
        "--rate", type=types.rate, help="discrete-time design at this rate [Hz] (--pose)"
    )
    _weight_options(p)
    _sensor_arguments(p)  # with --c: also the estimator, plqr_estimator.h and .c
    p.add_argument("--prefix", default="plqr", help="prefix of the C names and files (plqr)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("view", help="show a robot, a run or a trajectory in the browser")
    p.add_argument("robot", help=_ROBOT_HELP)
    group = p.add_mutually_exclusive_group()
    group.add_argument("--pose", help="named pose to show")
    group.add_argument("--run", help="simulation record (.npz) to play")
    group.add_argument("--trajectory", help="trajectory (.npz/.csv) to play")
    p.add_argument("--html", help="write a standalone HTML file instead of serving")
    p.add_argument(
        "--exit-after", type=types.seconds, default=None, help="stop serving after S seconds"
    )
    p.set_defaults(func=_cmd_view)

    p = sub.add_parser(
        "bench",
        help="performance figures: control law, derivatives, synthesis, simulation, scaling",
    )
    p.add_argument(
        "--robot", action="append", help="robot name or YAML (repeatable; default five_bar)"
    )
    p.add_argument("--quick", action="store_true", help="fewer repeats, smaller problems")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser(
        "demo", help="the paper's two test cases on the five-bar, figures and animations"
    )
    p.add_argument(
        "--out",
        default="parallel-lqr-demo",
        metavar="DIR",
        help="output folder (parallel-lqr-demo)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_demo)
    for name, command in sub.choices.items():
        if not command.epilog and name in _EXAMPLES:
            command.epilog = f"example: {_EXAMPLES[name]}"
        command.description = command.description or _help_of(sub, name)
    return parser


def _joint_limit_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--stop-at-joint-limits",
        action="store_true",
        help="end a run, as failed, when a joint leaves its URDF position limits "
        "(default: report the first time each joint does)",
    )


def _by_unit(values: dict[str, float], digits: int) -> str:
    return ", ".join(f"{v:.{digits}g} {unit}" for unit, v in values.items())


def _limit_lines(name: str, events: list[dict[str, Any]], units: dict[str, Any]) -> None:
    for e in events:
        unit = units["joints"][e["joint"]]["position"]
        print(
            f"{name}: joint {e['joint']} left its limits [{e['lower']:g}, {e['upper']:g}] {unit} "
            f"at t = {e['time']:.4g} s ({e['value']:.4g} {unit})"
        )


_EXAMPLES = {
    "robots": "parallel-lqr robots --json",
    "check": "parallel-lqr check five_bar --pose upright",
    "stabilize": "parallel-lqr stabilize five_bar --pose upright --duration 5 --controller both",
    "track": "parallel-lqr track five_bar --controller both --out case_b",
    "plan": "parallel-lqr plan four_bar --to upright --out plan.npz",
    "singularities": "parallel-lqr singularities rrr_3 --json",
    "export": "parallel-lqr export five_bar --pose upright --c law/",
    "view": "parallel-lqr view five_bar --pose upright --html five_bar.html",
    "bench": "parallel-lqr bench --quick",
    "demo": "parallel-lqr demo --out demo",
}
"""One example per command, shown at the end of its --help."""


def _help_of(sub: Any, name: str) -> str | None:
    for action in sub._choices_actions:
        if action.dest == name:
            return action.help[0].upper() + action.help[1:] + "."
    return None


def _cmd_robots(args: argparse.Namespace) -> int:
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


def _campaign_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="NAME=LO:HI:N",
        help="with --trials: sweep an option over N values (repeatable): a robustness map",
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="with --trials: run on this Dask scheduler"
    )
    p.add_argument(
        "--workers", type=types.count(1), help="with --trials: local processes (all cores)"
    )
    p.add_argument(
        "--resume", action="store_true", help="with --trials: complete the campaign in --out"
    )


def _plant_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--plant",
        choices=["pinocchio", "mujoco"],
        default="pinocchio",
        help="simulate with the package's plant (pinocchio) or with MuJoCo",
    )
    _mujoco_arguments(p)


def _mujoco_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("MuJoCo model (with --plant mujoco or --mjcf)")
    g.add_argument(
        "--joint-friction", type=types.physical, default=0.0, help="dry friction [N m] (0)"
    )
    g.add_argument(
        "--joint-damping", type=types.physical, default=0.0, help="damping [N m s/rad] (0)"
    )
    g.add_argument(
        "--armature", type=types.physical, default=0.0, help="rotor inertia [kg m^2] (0)"
    )
    g.add_argument(
        "--actuator-delay", type=types.seconds, default=0.0, help="actuator delay [s] (0)"
    )
    g.add_argument(
        "--solimp-d", type=types.impedance, default=0.9999, help="closure impedance d, < 1 (0.9999)"
    )
    g.add_argument(
        "--integrator", choices=["RK4", "Euler", "implicit", "implicitfast"], default="RK4"
    )


def _mujoco_options(args: argparse.Namespace) -> Any:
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


def _sensor_arguments(p: argparse.ArgumentParser, *, estimator: bool = True) -> None:
    p.add_argument(
        "--sensors",
        metavar="actuated|all|FILE",
        help="output feedback (LQG) on these sensors: encoders on the actuated joints, "
        "angle and velocity of every joint, or a YAML file with a 'sensors' list"
        + ("" if estimator else " (default: the description's, else actuated)"),
    )
    if estimator:
        p.add_argument(
            "--estimator",
            choices=["kalman", "naive"],
            default="kalman",
            help="with --sensors: the tangent-space Kalman filter, or forward kinematics (kalman)",
        )


def _print_estimation(rep: dict[str, Any]) -> None:
    if rep.get("estimator"):
        print(
            f"  {rep['estimator']} estimator on {', '.join(rep['sensors'])}: max estimation "
            f"error {rep['max_estimation_error']:.3g} rad, "
            f"final {rep['final_estimation_error']:.2g} rad"
        )


def _cmd_check(args: argparse.Namespace) -> int:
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
        _print_effort(report["effort"], u_units)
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
            f"preload {_vector(lqr['preload'])} {preload_unit}"
        )
    print(f"controllability  margin {lqr['controllability_margin']:.3g} (PBH, relative)")
    print(f"open-loop poles  {_poles(lqr['open_loop_poles'])}")
    if idle["dim"]:
        print(f"idle poles       {_poles(lqr['idle_poles'])}")
    if lqr["closed_loop_poles"] is None:
        print(f"closed loop      {lqr['error']}")
    else:
        w = lqr["weights"]
        print(
            f"closed-loop      {_poles(lqr['closed_loop_poles'])}"
            f"  (k_q {w['k_q']:g}, k_v {w['k_v']:g}, k_u {w['k_u']:g})"
        )
    _print_effort(report["effort"], u_units)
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


def _print_effort(effort: dict[str, Any], units: list[str]) -> None:
    limits = [np.nan if v is None else v for v in effort["limits"].values()]
    line = f"effort limits    {format_quantity(limits, units)}"
    if effort["margin"] is not None:
        margin = [np.nan if v is None else v for v in effort["margin"].values()]
        line += f", margin {format_quantity(margin, units)} at the holding action"
    print(line)
    for warning in effort["warnings"]:
        print(f"warning          {warning}")


def _vector(values: Any) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def _position(values: Any) -> str:
    return "(" + ", ".join(f"{v + 0.0:.3f}" for v in np.round(values, 3)) + ") m"


def _poles(pairs: Any) -> str:
    """``-6.6, 0+15.5j``: parts below 1e-9 of the pole's size are rounding, shown as 0."""

    def part(value: float, size: float) -> float:
        return 0.0 if abs(value) <= 1e-9 * size else value

    out = []
    for re_, im_ in pairs:
        size = float(np.hypot(re_, im_))
        re_, im_ = part(re_, size), part(im_, size)
        out.append(f"{re_:.3g}{im_:+.3g}j" if im_ else f"{re_:.3g}")
    return ", ".join(out)


def _cmd_stabilize(args: argparse.Namespace) -> int:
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
    if args.trials:
        options = HoldOptions(
            pose=args.pose,
            duration=args.duration,
            seed=args.seed,
            max_force=args.disturbance_max,
            push_frame=args.push_frame,
            push_direction=None if args.push_direction is None else tuple(args.push_direction),
            rate=args.rate,
            effort_limit=not args.no_effort_limit,
            mass_scale=args.mass_scale,
            length_scale=args.length_scale,
            noise=args.noise,
            delay=args.delay,
            plant=args.plant,
            mujoco=_mujoco_options(args),
            sensors=args.sensors,
            estimator=args.estimator,
        )
        return _campaign(args, "hold", options, controllers, out, None, "stabilize.json")
    for name in controllers:
        options = HoldOptions(
            pose=args.pose,
            duration=args.duration,
            seed=args.seed,
            max_force=args.disturbance_max,
            push_frame=args.push_frame,
            push_direction=None if args.push_direction is None else tuple(args.push_direction),
            rate=args.rate,
            controller=name,
            effort_limit=not args.no_effort_limit,
            mass_scale=args.mass_scale,
            length_scale=args.length_scale,
            noise=args.noise,
            delay=args.delay,
            plant=args.plant,
            mujoco=_mujoco_options(args),
            joint_limits="stop" if args.stop_at_joint_limits else "report",
            sensors=args.sensors,
            estimator=args.estimator,
        )
        html = args.html if name == controllers[0] else None
        report = hold_run(robot, options, out, html=html, progress=not args.json)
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
                f"{_by_unit(rep['max_error_by_unit'], 3)}, final "
                f"{_by_unit(rep['final_error_by_unit'], 2)}, max action "
                f"{_by_unit(rep['max_action_by_unit'], 4)}"
            )
            if rep["shortfall"] and not rep["recovered"]:
                print(f"{name}: not recovered: {rep['shortfall']}")
            _limit_lines(name, rep["joint_limits"], rep["units"])
            _print_estimation(rep)
        idle = find_idle_motions(robot).dim
        if idle:
            print(f"errors over the joints that take no part in the {idle} idle motion(s)")
        print(f"wrote {out}/")
    return 0


def _cmd_track(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.robot import load_robot
    from parallel_lqr.track import TrackOptions, track_comparison

    robot = load_robot(args.robot)
    reference = _reference(robot, args.trajectory)
    if not args.trials:
        check_out_dir(Path(args.out))
        if args.html:
            check_output(args.html, "animation (--html)")
    options = TrackOptions(
        seed=args.seed,
        max_force=args.disturbance_max,
        rate=args.rate,
        effort_limit=args.effort_limit,
        plant=args.plant,
        mujoco=_mujoco_options(args),
        joint_limits="stop" if args.stop_at_joint_limits else "report",
        sensors=args.sensors,
        estimator=args.estimator,
    )
    controllers = ["lqr", "ct"] if args.controller == "both" else [args.controller]
    if args.trials:
        path = args.trajectory or str(_default_reference(robot))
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
                f"{_by_unit(rep['max_error_by_unit'], 3)}, final "
                f"{_by_unit(rep['final_error_by_unit'], 2)}, "
                f"max action {_by_unit(rep['max_action_by_unit'], 4)}"
                + (
                    ""
                    if rep["diverged_at"] is None
                    else f", diverged at {rep['diverged_at']:.3f} s"
                )
            )
            _limit_lines(name, rep["joint_limits"], rep["units"])
            _print_estimation(rep)
        print(_crossings(summary[controllers[0]]["singularity_crossings"]))
        print(f"wrote {args.out}/")
    return 0


def _crossings(times: list[float]) -> str:
    """``singularity crossings at 0.412, 0.871 s``, or ``no singularity crossing``."""
    if not times:
        return "no singularity crossing"
    return f"singularity crossings at {', '.join(f'{t:.3f}' for t in times)} s"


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


_TASKS = {"throw": "throw_task"}


def _cmd_plan(args: argparse.Namespace) -> int:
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
            problem = getattr(planning, _TASKS[task])(robot, seed=args.seed)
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
            f"{summary['duration']:g} s, {_crossings(summary['singularity_crossings'])}, max |u| "
            f"{_by_unit(summary['max_action_by_unit'], 4)}, worst goal residual "
            f"{summary['worst_goal_residual']:.3g} (<= 1 meets it); wrote {path}"
        )
    if failure is not None:
        raise PlanningError(f"{failure}; the best plan found is in {path}", "goal missed", plan)
    return 0


def _default_reference(robot: Any) -> Any:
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


def _reference(robot: Any, path: str | None) -> Any:
    from pathlib import Path

    from parallel_lqr.trajectory import Trajectory

    if path is None:
        path = str(_default_reference(robot))
    return Trajectory.load(Path(path), robot=robot)


def _cmd_singularities(args: argparse.Namespace) -> int:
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
        ee = "-" if pose.end_effector is None else _position(pose.end_effector)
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


def _weight_options(p: argparse.ArgumentParser) -> None:
    for name, what in (("k-q", "angles"), ("k-v", "velocities"), ("k-u", "actions")):
        p.add_argument(
            f"--{name}",
            type=_weight,
            metavar="W",
            help=f"LQR weight on {what}: a number, or JOINT=W,... (default: the robot's)",
        )


def _weight(text: str) -> float | dict[str, float]:
    def number(value: str) -> float:
        w = float(value)
        if not np.isfinite(w) or w < 0:
            raise ValueError(value)
        return w

    try:
        if "=" not in text:
            return number(text)
        pairs = [item.split("=", 1) for item in text.split(",") if item.strip()]
        return {k.strip(): number(v) for k, v in pairs}
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a finite weight >= 0 or JOINT=W,... pairs, got {text!r}"
        ) from None


def _cmd_export(args: argparse.Namespace) -> int:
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
    reference = _reference(robot, args.trajectory) if args.trajectory else None
    _, summary = export_robot(
        robot,
        args.c,
        pose=args.pose,
        trajectory=reference,
        rate=args.rate,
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
        print(
            f"{summary['law']} law of {robot.name}: wrote {summary['header']}, {summary['source']}"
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
        _mujoco_options(args),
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


def _cmd_view(args: argparse.Namespace) -> int:
    import time

    from parallel_lqr.robot import load_robot
    from parallel_lqr.simulation import SimulationResult
    from parallel_lqr.viewer import animate_states, robot_viewer, show_pose

    robot = load_robot(args.robot)
    if args.html:
        check_output(args.html, "page (--html)")
    res = SimulationResult.load(args.run, nx=robot.nx) if args.run else None
    ref = _reference(robot, args.trajectory) if args.trajectory else None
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


def _cmd_bench(args: argparse.Namespace) -> int:
    from parallel_lqr.bench import format_report, run_benchmarks

    results = run_benchmarks(
        args.robot or None,
        quick=args.quick,
        log=lambda line: print(line, file=sys.stderr, flush=True),
    )
    print(json_text(results) if args.json else format_report(results))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from pathlib import Path

    from parallel_lqr.demo import run_demo

    summary = run_demo(Path(args.out), progress=not args.json)
    if args.json:
        print(json_text(summary))
    return 0
