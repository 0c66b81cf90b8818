"""Regenerate cassie_leg.urdf from Cassie's SDF in example-robot-data.

The left leg of Cassie with the pelvis fixed, read by ``parallel_lqr.sdf.read_sdf``
from ``cassie_description/robots/cassie.sdf`` (example-robot-data 6.0, installed
under ``cmeel.prefix/share/example-robot-data/``). What is kept and what is not:

* The gearbox rotors are left out: the ``left-*-reference`` links, their
  ``left-*-ip`` joints and the ``gearbox`` joints cannot be written to URDF.
  The motors act directly on the output joints ``left-*-op``; the reflected
  rotor inertia is lost.
* The springs are frozen at their rest position (``spring_reference`` = 0): the
  knee spring (``left-knee-shin-joint``, with its companion
  ``left-knee-spring-joint``) and the heel spring (``left-tarsus-spring-joint``).
  ``left-shin-spring-joint`` (a prismatic joint that closes the knee-spring
  loop) is then redundant and is excluded.
* ``left-achilles-spring-joint`` has its axis aligned with the other pitch axes
  (model -y). In the SDF it is tilted by 4.4 degrees out of the leg's plane; with
  the heel spring rigid, that tilt makes the knee four-bar rigid (the ball
  joint's point closure gets a third independent equation).
* The achilles rod and the plantar rod close their loops at their SDF ball
  joints, ``left-pitch-rod-joint`` and ``left-plantar-foot-joint``: two point
  closures, printed by ``--print-closures`` and copied into cassie_leg.yaml.
* Effort and velocity limits of the five motors (the SDF has none): output
  torque = gear ratio x motor torque limit, and velocity = no-load motor speed /
  gear ratio, from the actuators of Agility's Cassie model in MuJoCo Menagerie
  (``agility_cassie/cassie.xml``): gears 25, 25, 16, 16, 50; motor torque limits
  4.5, 4.5, 12.2, 12.2, 0.9 N m; no-load speeds 2900, 2900, 1300, 1300, 5500 rpm.

Mesh visuals are written as ``package://example-robot-data/...`` URIs: pass the
``share`` directory that holds ``example-robot-data`` as a package directory to
Pinocchio's geometry builders.

Usage::

    python robots/cassie_leg/generate.py [--sdf PATH] [--print-closures]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SDF_RELATIVE = Path("example-robot-data/robots/cassie_description/robots/cassie.sdf")

#: The links of the left leg (without the gearbox rotors ``left-*-reference``).
LINKS: tuple[str, ...] = (
    "pelvis",
    "left-hip-roll",
    "left-hip-yaw",
    "left-hip-pitch",
    "left-achilles-rod",
    "left-knee",
    "left-knee-spring",
    "left-shin",
    "left-tarsus",
    "left-heel-spring",
    "left-foot-crank",
    "left-plantar-rod",
    "left-foot",
)
#: Spring joints frozen at their rest position [rad].
FROZEN: dict[str, float] = {
    "left-knee-spring-joint": 0.0,
    "left-knee-shin-joint": 0.0,
    "left-tarsus-spring-joint": 0.0,
}
EXCLUDED: tuple[str, ...] = ("left-shin-spring-joint",)
#: Axis in the SDF model frame.
AXIS_OVERRIDES: dict[str, tuple[float, float, float]] = {
    "left-achilles-spring-joint": (0.0, -1.0, 0.0),
}
_RPM = 2.0 * math.pi / 60.0
#: Motor joint -> (gear ratio, motor torque limit [N m], no-load motor speed [rpm]).
MOTORS: dict[str, tuple[float, float, float]] = {
    "left-roll-op": (25.0, 4.5, 2900.0),  # hip abduction
    "left-yaw-op": (25.0, 4.5, 2900.0),  # hip rotation
    "left-pitch-op": (16.0, 12.2, 1300.0),  # hip flexion
    "left-knee-op": (16.0, 12.2, 1300.0),  # knee motor
    "left-foot-op": (50.0, 0.9, 5500.0),  # toe motor
}


def find_cassie_sdf() -> Path:
    """Return the path of cassie.sdf in the installed example-robot-data.

    Raises
    ------
    FileNotFoundError
        If example-robot-data is not installed where Python can see it.
    """
    candidates: list[Path] = []
    for entry in sys.path:
        base = Path(entry or ".").resolve()
        # site-packages/cmeel.prefix/share, or the share/ beside lib/pythonX.Y/site-packages
        candidates += [
            base / "cmeel.prefix" / "share",
            *(parent / "share" for parent in base.parents[:3]),
        ]
    for share in candidates:
        if (share / SDF_RELATIVE).is_file():
            return share / SDF_RELATIVE
    raise FileNotFoundError(
        f"{SDF_RELATIVE} not found under any cmeel.prefix/share on sys.path; "
        "install example-robot-data (pip install example-robot-data) or pass --sdf"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sdf", type=Path, default=None, help="path of cassie.sdf")
    parser.add_argument("--output", type=Path, default=HERE / "cassie_leg.urdf")
    parser.add_argument(
        "--print-closures", action="store_true", help="print the loop closures as YAML"
    )
    args = parser.parse_args()

    try:
        from parallel_lqr.sdf import read_sdf
    except ImportError:
        sys.path.insert(0, str(HERE.parents[1]))
        from parallel_lqr.sdf import read_sdf

    sdf = args.sdf if args.sdf is not None else find_cassie_sdf()
    model = read_sdf(
        sdf,
        root_link="pelvis",
        include=LINKS,
        exclude_joints=EXCLUDED,
        freeze=FROZEN,
        axis_overrides=AXIS_OVERRIDES,
        efforts={name: gear * torque for name, (gear, torque, _) in MOTORS.items()},
        velocities={name: rpm * _RPM / gear for name, (gear, _, rpm) in MOTORS.items()},
        robot_name="cassie_leg",
    )
    args.output.write_text(model.urdf_xml, encoding="utf-8")
    print(f"wrote {args.output} ({len(model.links)} links, {len(model.closures)} loop closures)")
    if args.print_closures:
        import yaml

        print(
            yaml.safe_dump(
                {"loop_closures": model.closures}, sort_keys=False, default_flow_style=None
            )
        )


if __name__ == "__main__":
    main()
