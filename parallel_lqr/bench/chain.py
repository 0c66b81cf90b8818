"""A generated family of mechanisms for the scaling study: stacks of five-bar loops."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from parallel_lqr.bench.harness import BenchmarkError

__all__ = ["five_bar_chain"]

_L_PROXIMAL, _L_DISTAL, _BASE = 1.14, 0.9, 0.6472  # the paper's five-bar [m]
_HOME = {  # the five-bar's home pose, elbows out, E 1.5 m above the base centre [rad]
    "a": 1.9798834983170415,
    "b": -1.4510577000764302,
    "c": 1.1617091552727516,
    "d": 1.4510577000764302,
}


def _link(name: str, mass: float, length: float) -> str:
    izz = mass * length**2 / 12.0  # slender bar about its centre
    return (
        f'  <link name="{name}"><inertial><origin xyz="{length / 2} 0 0"/>'
        f'<mass value="{mass}"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="{izz:.6g}" iyz="0" '
        f'izz="{izz:.6g}"/></inertial></link>'
    )


def _revolute(name: str, parent: str, child: str, xyz: tuple[float, float], yaw: float) -> str:
    return (
        f'  <joint name="{name}" type="revolute"><parent link="{parent}"/>'
        f'<child link="{child}"/><origin xyz="{xyz[0]!r} {xyz[1]!r} 0" rpy="0 0 {yaw!r}"/>'
        '<axis xyz="0 0 1"/><limit lower="-6.2832" upper="6.2832" effort="1000" velocity="30"/>'
        "</joint>"
    )


def five_bar_chain(k: int, directory: str | Path) -> Path:
    """Write a planar stack of ``k`` five-bar loops (URDF + YAML); returns the YAML path.

    Loop 0 is the paper's five-bar on the base (without its end-effector
    load).  Loop i > 0 is the same five-bar whose two base pivots sit on the
    left distal link of loop i - 1, around its tip, in a base frame that is
    horizontal at the ``home`` pose.  Each loop brings 4 joints (2 actuated),
    one point closure (2 independent equations in the plane) and so 2 degrees
    of freedom: nq = 4 k, nu = 2 k, d_X = 4 k, DoF = nu.  At ``home`` every
    loop is in the five-bar's home pose relative to its base, away from any
    singularity.

    Parameters
    ----------
    k:
        Number of loops (at least 1).
    directory:
        Where to write ``chain_<k>.urdf`` and ``chain_<k>.yaml``.
    """
    if k < 1:
        raise BenchmarkError(f"a chain needs at least one loop, got k = {k}")
    directory = Path(directory)
    theta = _HOME["a"] + _HOME["b"]  # angle of a left distal link in its base frame at home
    cos, sin = math.cos(theta), math.sin(theta)
    lines = ['<robot name="five_bar_chain">', '  <link name="base_link"/>']
    actuated: list[str] = []
    closures: list[dict[str, Any]] = []
    home: dict[str, float] = {}
    for i in range(k):
        if i == 0:
            parent, yaw = "base_link", 0.0
            pivots = ((-_BASE / 2, 0.0), (_BASE / 2, 0.0))
        else:
            # base frame at the tip of the previous left distal link, rotated back to horizontal
            parent, yaw = f"left_distal_{i - 1}", -theta
            half = (cos * _BASE / 2, -sin * _BASE / 2)
            pivots = ((_L_DISTAL - half[0], -half[1]), (_L_DISTAL + half[0], half[1]))
        for side, (prox, dist), pivot in zip(
            ("left", "right"), ((f"a{i}", f"b{i}"), (f"c{i}", f"d{i}")), pivots, strict=True
        ):
            lines.append(_link(f"{side}_proximal_{i}", 0.5, _L_PROXIMAL))
            lines.append(_link(f"{side}_distal_{i}", 0.5, _L_DISTAL))
            lines.append(_revolute(prox, parent, f"{side}_proximal_{i}", pivot, yaw))
            lines.append(
                _revolute(dist, f"{side}_proximal_{i}", f"{side}_distal_{i}", (_L_PROXIMAL, 0), 0)
            )
        actuated += [f"a{i}", f"c{i}"]
        closures.append(
            {
                "name": f"tip{i}",
                "type": "point",
                "frame_a": f"left_distal_{i}",
                "offset_a": [_L_DISTAL, 0.0, 0.0],
                "frame_b": f"right_distal_{i}",
                "offset_b": [_L_DISTAL, 0.0, 0.0],
            }
        )
        home.update({f"{j}{i}": value for j, value in _HOME.items()})
    lines.append("</robot>")
    (directory / f"chain_{k}.urdf").write_text("\n".join(lines) + "\n", encoding="utf-8")
    description = {
        "name": f"five_bar_chain_{k}",
        "urdf": f"chain_{k}.urdf",
        "gravity": [0.0, -9.81, 0.0],
        "actuated": actuated,
        "end_effector": f"left_distal_{k - 1}",
        "loop_closures": closures,
        "poses": {"home": home},
    }
    path = directory / f"chain_{k}.yaml"
    path.write_text(yaml.safe_dump(description, sort_keys=False), encoding="utf-8")
    return path
