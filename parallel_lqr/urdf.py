"""URDF files: read safely, check the physics, build the Pinocchio tree quietly.

Pinocchio's URDF parser (urdfdom) accepts physically wrong models and reports
some problems only as lines on the C-level standard error, sometimes while
going on without the element at fault (``mass value="nan"`` drops the whole
``<inertial>``).  So before Pinocchio sees a URDF, :func:`check_urdf` checks it
with Python's XML parser:

* names: every link and joint named, names unique;
* one tree: each joint's parent and child exist, each link is the child of at
  most one joint, exactly one root link, every link reachable from it (no
  kinematic cycle: loops belong in the YAML's ``loop_closures``);
* numbers: every origin, axis and limit finite; lower <= upper; effort and
  velocity limits non-negative;
* inertials: mass non-negative and finite [kg]; the rotational inertia [kg m^2]
  positive semi-definite (0 for a point mass) and satisfying the triangle inequality
  (I1 + I2 >= I3 for its principal moments), as any physical body does;
* axes: non-zero, so they can be normalised.

:func:`build_model` then runs Pinocchio's parser with file descriptor 2
redirected, so its noise never reaches the terminal; anything it still
complains about becomes one :class:`~parallel_lqr.errors.RobotDescriptionError`
naming the URDF.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin

from parallel_lqr.errors import FileError, RobotDescriptionError
from parallel_lqr.files import MAX_TEXT_BYTES, read_text, short

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical")

TRIANGLE_TOL = 1e-9
"""Relative slack on the triangle inequality of principal moments (thin rods meet it exactly)."""


def read_urdf(path: Path) -> str:
    """The text of a URDF file (regular file, size-capped, UTF-8)."""
    try:
        return read_text(path, "URDF", MAX_TEXT_BYTES)
    except FileError as exc:
        raise RobotDescriptionError(path, None, exc.reason) from None


def check_urdf(path: Path, xml: str) -> None:
    """Check a URDF's names, tree and physics before Pinocchio reads it.

    Raises
    ------
    RobotDescriptionError
        Naming the URDF file and the element (``link NAME``, ``joint NAME``).
    """
    if "<!ENTITY" in xml:
        raise RobotDescriptionError(path, None, "XML entity declarations are not accepted")
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        line, column = getattr(exc, "position", (0, 0))
        raise RobotDescriptionError(
            path, None, f"the URDF does not parse: XML error at line {line}, column {column + 1}"
        ) from None
    if root.tag != "robot":
        raise RobotDescriptionError(
            path,
            None,
            f"the URDF does not parse: root element is <{short(root.tag)[1:-1]}>, expected <robot>",
        )
    links = _named(path, root.findall("link"), "link")
    joints = _named(path, root.findall("joint"), "joint")
    for name, link in links.items():
        _check_link(path, name, link)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {name: [] for name in links}
    for name, joint in joints.items():
        where = f"joint {name}"
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            raise RobotDescriptionError(
                path,
                where,
                f"type {short(kind)} is not a URDF joint type ({', '.join(JOINT_TYPES)})",
            )
        ends = {}
        for end in ("parent", "child"):
            element = joint.find(end)
            link = None if element is None else element.get("link")
            if link not in links:
                raise RobotDescriptionError(
                    path, where, f"{end} link {short(link)} is not a link of this URDF"
                )
            ends[end] = link
        if ends["child"] in parent_of:
            raise RobotDescriptionError(
                path,
                where,
                f"link {ends['child']!r} is already the child of joint "
                f"{parent_of[ends['child']]!r}: a URDF is a tree, close loops in the YAML",
            )
        parent_of[ends["child"]] = name
        children[ends["parent"]].append(ends["child"])
        _check_origin(path, where, joint)
        if kind not in ("fixed", "floating", "planar", "spherical"):
            axis = joint.find("axis")
            if axis is not None:
                xyz = _floats(path, where, axis, "xyz", 3)
                if np.linalg.norm(xyz) < 1e-9:
                    raise RobotDescriptionError(
                        path, where, "axis xyz is zero; expected a direction to normalise"
                    )
        limit = joint.find("limit")
        if limit is not None:
            _check_limit(path, where, limit)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise RobotDescriptionError(
            path,
            None,
            "expected one tree with one root link, got "
            + (f"{len(roots)} roots ({short(roots)})" if roots else "a kinematic cycle"),
        )
    reached, todo = set(), [roots[0]]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo.extend(c for c in children[link] if c not in reached)
    if len(reached) != len(links):
        cut = sorted(set(links) - reached)
        raise RobotDescriptionError(
            path,
            None,
            f"links {short(cut)} are not connected to the root {roots[0]!r} "
            "(a kinematic cycle among joints; close loops in the YAML)",
        )


def build_model(path: Path, xml: str) -> pin.Model:
    """Pinocchio's tree from URDF text, with the parser's stderr captured.

    Raises
    ------
    RobotDescriptionError
        When Pinocchio refuses the URDF or its parser complains on stderr.
    """
    error: Exception | None = None
    model = None
    with _captured_stderr() as captured:
        try:
            model = pin.buildModelFromXML(xml)
        except (RuntimeError, ValueError) as exc:
            error = exc
    complaints = [
        line.strip().removeprefix("Error:").strip()
        for line in captured()
        if line.strip() and not line.strip().startswith("at line ")
    ]
    said = "; ".join(complaints[:2])
    if len(said) > 200:
        said = said[:197] + "..."
    if error is not None or model is None:
        detail = said or " ".join(str(error).split()) or type(error).__name__
        raise RobotDescriptionError(path, None, f"the URDF does not parse: {detail}")
    if said:
        raise RobotDescriptionError(path, None, f"the URDF parser complained: {said}")
    return model


@contextlib.contextmanager
def _captured_stderr() -> Iterator[Callable[[], list[str]]]:
    """Redirect file descriptor 2 (where urdfdom's C++ code writes) to a temporary file."""
    lines: list[str] = []
    sys.stderr.flush()
    with tempfile.TemporaryFile() as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            try:
                yield lambda: lines
            finally:
                sys.stderr.flush()
                os.dup2(saved, 2)
        finally:
            os.close(saved)
        sink.seek(0)
        lines.extend(sink.read(64 * 1024).decode("utf-8", "replace").splitlines())


def _named(path: Path, elements: list[ET.Element], what: str) -> dict[str, ET.Element]:
    out: dict[str, ET.Element] = {}
    for i, element in enumerate(elements):
        name = element.get("name")
        if not name:
            raise RobotDescriptionError(path, f"{what}[{i}]", f"the {what} has no name")
        if name in out:
            raise RobotDescriptionError(path, f"{what} {name}", f"duplicate {what} name {name!r}")
        out[name] = element
    return out


def _check_link(path: Path, name: str, link: ET.Element) -> None:
    where = f"link {name}"
    inertial = link.find("inertial")
    if inertial is None:
        return  # a massless link
    _check_origin(path, where, inertial)
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise RobotDescriptionError(path, where, "<inertial> without <mass>")
    mass = _float(path, where, mass_el, "value", "mass")
    # zero is a massless link written out, as CAD exporters (onshape-to-robot) do
    if not mass >= 0:
        raise RobotDescriptionError(
            path,
            where,
            f"mass must be non-negative [kg], got {mass:g}",
        )
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise RobotDescriptionError(path, where, "<inertial> without <inertia>")
    i = {
        k: _float(path, where, inertia_el, k, f"inertia {k}", 0.0)
        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    }
    matrix = np.array(
        [
            [i["ixx"], i["ixy"], i["ixz"]],
            [i["ixy"], i["iyy"], i["iyz"]],
            [i["ixz"], i["iyz"], i["izz"]],
        ]
    )
    moments = np.linalg.eigvalsh(matrix)
    # semi-definite: a point mass (zero inertia) or a thin rod (one zero moment) is a
    # physical body, and models written elsewhere use them (Gepetto's closure links)
    if not moments[0] >= -1e-12 * max(1.0, float(abs(moments[2]))):
        raise RobotDescriptionError(
            path,
            where,
            "inertia must be positive semi-definite [kg m^2], got principal moments "
            f"{', '.join(f'{m:.3g}' for m in moments)}",
        )
    if moments[0] + moments[1] < moments[2] * (1 - TRIANGLE_TOL):
        raise RobotDescriptionError(
            path,
            where,
            "inertia breaks the triangle inequality (I1 + I2 >= I3) of a physical body: "
            f"principal moments {', '.join(f'{m:.3g}' for m in moments)} kg m^2",
        )


def _check_origin(path: Path, where: str, element: ET.Element) -> None:
    origin = element.find("origin")
    if origin is not None:
        _floats(path, where, origin, "xyz", 3)
        _floats(path, where, origin, "rpy", 3)


def _check_limit(path: Path, where: str, limit: ET.Element) -> None:
    values = {
        k: _float(path, where, limit, k, f"limit {k}", None)
        for k in ("lower", "upper", "effort", "velocity")
    }
    for key in ("effort", "velocity"):
        if values[key] is not None and values[key] < 0:
            raise RobotDescriptionError(
                path, where, f"limit {key} must be non-negative, got {values[key]:g}"
            )
    lower, upper = values["lower"], values["upper"]
    if lower is not None and upper is not None and lower > upper:
        raise RobotDescriptionError(path, where, f"limit lower {lower:g} is above upper {upper:g}")


def _float(
    path: Path,
    where: str,
    element: ET.Element,
    attribute: str,
    label: str,
    default: float | None | str = "required",
) -> float:
    raw = element.get(attribute)
    if raw is None:
        if default == "required":
            raise RobotDescriptionError(path, where, f"{label}: missing attribute {attribute!r}")
        return default  # type: ignore[return-value]
    try:
        value = float(raw)
    except ValueError:
        raise RobotDescriptionError(
            path, where, f"{label}: expected a number, got {short(raw)}"
        ) from None
    if not math.isfinite(value):
        raise RobotDescriptionError(
            path, where, f"{label}: expected a finite number, got {short(raw)}"
        )
    return value


def _floats(path: Path, where: str, element: ET.Element, attribute: str, size: int) -> np.ndarray:
    raw = element.get(attribute)
    if raw is None:
        return np.zeros(size)
    label = f"<{element.tag}> {attribute}"
    parts = raw.split()
    if len(parts) != size:
        raise RobotDescriptionError(
            path, where, f"{label}: expected {size} numbers, got {short(raw)}"
        )
    out = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise RobotDescriptionError(
                path, where, f"{label}: expected numbers, got {short(raw)}"
            ) from None
        if not math.isfinite(value):
            raise RobotDescriptionError(
                path, where, f"{label}: expected finite numbers, got {short(raw)}"
            )
        out.append(value)
    return np.array(out)
