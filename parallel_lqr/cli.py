"""Command line: ``parallel-lqr`` (also ``python -m parallel_lqr``).

A thin layer over the Python API.  Every error of the package ends as one line
on standard error and exit status 2, never as a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from parallel_lqr.errors import ParallelLQRError


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ParallelLQRError as exc:
        print(f"parallel-lqr: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("parallel-lqr: interrupted", file=sys.stderr)
        return 130


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="parallel-lqr",
        description="Singularity-robust LQR control of parallel robots.",
    )
    sub = parser.add_subparsers(title="commands")
    p = sub.add_parser("check", help="load a robot description and report its kinematics")
    p.add_argument("robot", help="robot description YAML file")
    p.add_argument("--pose", help="named pose (default: the first in the file)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_check)
    return parser


def _cmd_check(args: argparse.Namespace) -> int:
    from parallel_lqr.report import check_report

    report = check_report(args.robot, args.pose)
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"robot            {report['name']}")
    print(f"nq / nv / nu     {report['nq']} / {report['nv']} / {report['nu']}")
    print(f"constraints      {report['n_constraints']} equations, rank {report['constraint_rank']}")
    print(f"state manifold   d_X = {report['state_dim']}")
    print(f"pose             {report['pose']}")
    for joint, value in report["configuration"].items():
        print(f"  {joint:<14} {value: .6f}")
    print(f"residual         {report['residual']:.3g}")
    print(
        f"singularity      {report['singularity_measure']:.3g}"
        " (smallest singular value of Phi_r; 0 at a forward singularity)"
    )
    for key in ("equilibrium", "lqr"):
        if key in report:
            print(f"{key:<16} {json.dumps(report[key], default=_jsonable)}")
    return 0


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value))
