"""The command line's argument parser: every subcommand, its options, units and
defaults, examples in every ``--help``, and one-line errors for bad arguments."""

from __future__ import annotations

import argparse
import sys
from typing import Any, NoReturn

import numpy as np

from parallel_lqr import arguments as types
from parallel_lqr.cli.plans import TASKS, cmd_plan, cmd_singularities
from parallel_lqr.cli.runs import cmd_check, cmd_stabilize, cmd_track
from parallel_lqr.cli.tools import cmd_bench, cmd_demo, cmd_export, cmd_robots, cmd_view
from parallel_lqr.version import __version__

MAX_MESSAGE = 300
"""Longest error line printed [characters]."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage is one --help away)."""

    def error(self, message: str) -> NoReturn:
        line = f"{self.prog}: error: {' '.join(message.split())} (see --help)"
        print(
            line if len(line) <= MAX_MESSAGE else line[: MAX_MESSAGE - 3] + "...", file=sys.stderr
        )
        raise SystemExit(2)


_ROBOT_HELP = "a shipped robot's name (see 'parallel-lqr robots') or a description YAML file"


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="parallel-lqr",
        description="Singularity-robust LQR control of parallel robots.",
        epilog="example: parallel-lqr check five_bar (and 'parallel-lqr COMMAND --help')",
    )
    parser.add_argument("--version", action="version", version=f"parallel-lqr {__version__}")
    sub = parser.add_subparsers(title="commands")
    p = sub.add_parser("robots", help="list the shipped robots (usable by name in every command)")
    p.add_argument("--json", action="store_true", help="print one JSON list")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("check", help="load a robot description and report its kinematics")
    p.add_argument("robot", help=_ROBOT_HELP)
    p.add_argument("--pose", help="named pose (default: the first in the file)")
    _sensor_arguments(p, estimator=False)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_check)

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
    p.set_defaults(func=cmd_stabilize)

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
    p.set_defaults(func=cmd_track)

    p = sub.add_parser(
        "plan",
        help="plan a dynamically feasible reference (shooting on the forward dynamics)",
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
        choices=sorted(TASKS),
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
        help="actuator bound |u| <= U [N m or N] (default: the robot's effort limits, the "
        "URDF's or the YAML's effort_limits)",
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
        "--shooting",
        choices=("closed-loop", "open-loop"),
        default="closed-loop",
        help="roll motions out under the torque knots plus a discrete LQR around the guess "
        "path, which steadies light or unstable parts (the reference records the applied "
        "torques, so it still solves the dynamics), or under the knots alone",
    )
    p.add_argument(
        "--out", required=True, metavar="FILE", help="trajectory to write (.npz or .csv)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_plan)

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
    p.set_defaults(func=cmd_singularities)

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
        "--rate",
        type=types.rate,
        metavar="HZ",
        help="controller rate [Hz]: with --pose the discrete-time design at this rate "
        "(default: continuous); with --trajectory the gains the trajectory LQR uses at this "
        "rate, discrete where the continuous ones would be too fast (default 1000, as track)",
    )
    _weight_options(p)
    _sensor_arguments(p)  # with --c: also the estimator, plqr_estimator.h and .c
    p.add_argument("--prefix", default="plqr", help="prefix of the C names and files (plqr)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_export)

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
    p.set_defaults(func=cmd_view)

    p = sub.add_parser(
        "bench",
        help="performance figures: control law, derivatives, synthesis, simulation, scaling",
    )
    p.add_argument(
        "--robot", action="append", help="robot name or YAML (repeatable; default five_bar)"
    )
    p.add_argument("--quick", action="store_true", help="fewer repeats, smaller problems")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_bench)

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
    p.set_defaults(func=cmd_demo)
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
