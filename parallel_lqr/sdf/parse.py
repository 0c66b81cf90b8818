"""Parse step of the SDF reader: the XML of one ``<model>`` into plain records.

Only :mod:`xml.etree.ElementTree` is used: no code found in a file is ever run, and
documents that declare XML entities or a DOCTYPE are refused.  Poses become
:class:`pinocchio.SE3` placements (``x y z roll pitch yaw`` through
``pinocchio.rpy.rpyToMatrix``, ``quat_xyzw`` through :class:`pinocchio.Quaternion`),
still relative to the frame they name; :mod:`parallel_lqr.sdf.frames` resolves them.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

#: SDF writes "no limit" as +-1e16; any bound beyond this counts as none.
UNLIMITED: float = 1e15


class SdfProblem(Exception):
    """A problem in the SDF file; :func:`~parallel_lqr.sdf.read_sdf` re-raises it as
    :class:`~parallel_lqr.errors.RobotDescriptionError` with the file's path.

    Attributes
    ----------
    message:
        What is wrong.
    key:
        The argument of ``read_sdf`` at fault, if any (e.g. ``"include"``).
    """

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.key = key


@dataclass
class Pose:
    """A ``<pose>``: the placement ``local`` relative to the frame ``relative_to``
    (``None``: the default frame of the element it belongs to)."""

    local: pin.SE3
    relative_to: str | None


@dataclass
class Geometry:
    kind: str  # box, cylinder, sphere, mesh
    params: dict[str, Any]


@dataclass
class Shape:
    name: str
    pose: Pose
    geometry: Geometry | None
    rgba: tuple[float, float, float, float] | None


@dataclass
class Link:
    name: str
    pose: Pose
    mass: float = 0.0
    inertial_pose: Pose | None = None
    inertia: NDArray[np.float64] | None = None
    visuals: list[Shape] = field(default_factory=list)
    collisions: list[Shape] = field(default_factory=list)


@dataclass
class Axis:
    xyz: NDArray[np.float64]
    in_model_frame: bool
    expressed_in: str | None
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None
    damping: float
    friction: float
    spring_stiffness: float
    spring_reference: float


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    pose: Pose
    axes: list[Axis]


def _floats(text: str | None, count: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError as exc:
        raise SdfProblem(f"{what}: expected {count} numbers, got {text!r}") from exc
    if len(values) != count:
        raise SdfProblem(f"{what}: expected {count} numbers, got {text!r}")
    return values


def _float(elem: ET.Element, path: str, default: float | None, what: str) -> float | None:
    text = elem.findtext(path)
    if text is None or not text.strip():
        return default
    try:
        return float(text)
    except ValueError as exc:
        raise SdfProblem(f"{what}: <{path}> is not a number: {text!r}") from exc


def _parse_pose(parent: ET.Element, what: str) -> Pose:
    elem = parent.find("pose")
    if elem is None:
        return Pose(pin.SE3.Identity(), None)
    relative_to = elem.get("relative_to") or elem.get("frame") or None
    text = (elem.text or "").strip()
    if not text:
        return Pose(pin.SE3.Identity(), relative_to)
    fmt = elem.get("rotation_format", "euler_rpy")
    if fmt == "quat_xyzw":
        x, y, z, qx, qy, qz, qw = _floats(text, 7, f"{what} <pose>")
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        if norm == 0.0:
            raise SdfProblem(f"{what} <pose>: zero quaternion")
        rot = pin.Quaternion(qw / norm, qx / norm, qy / norm, qz / norm).matrix()
    elif fmt == "euler_rpy":
        x, y, z, r, p, yaw = _floats(text, 6, f"{what} <pose>")
        if elem.get("degrees", "false").strip().lower() in {"true", "1"}:
            r, p, yaw = (math.radians(a) for a in (r, p, yaw))
        rot = pin.rpy.rpyToMatrix(r, p, yaw)
    else:
        raise SdfProblem(
            f"{what} <pose>: rotation_format {fmt!r} is not supported; "
            "valid choices: 'euler_rpy', 'quat_xyzw'"
        )
    return Pose(pin.SE3(rot, np.array([x, y, z])), relative_to)


def _parse_geometry(elem: ET.Element | None, what: str) -> Geometry | None:
    if elem is None:
        return None
    box = elem.find("box")
    if box is not None:
        return Geometry("box", {"size": _floats(box.findtext("size"), 3, f"{what} box size")})
    cyl = elem.find("cylinder")
    if cyl is not None:
        return Geometry(
            "cylinder",
            {
                "radius": _float(cyl, "radius", 0.0, what),
                "length": _float(cyl, "length", 0.0, what),
            },
        )
    sph = elem.find("sphere")
    if sph is not None:
        return Geometry("sphere", {"radius": _float(sph, "radius", 0.0, what)})
    mesh = elem.find("mesh")
    if mesh is not None:
        scale_text = mesh.findtext("scale")
        scale = _floats(scale_text, 3, f"{what} mesh scale") if scale_text else [1.0, 1.0, 1.0]
        return Geometry("mesh", {"uri": (mesh.findtext("uri") or "").strip(), "scale": scale})
    return None  # plane, heightmap, capsule, ...: nothing URDF can show


def _parse_rgba(elem: ET.Element | None, what: str) -> tuple[float, float, float, float] | None:
    if elem is None:
        return None
    for tag in ("diffuse", "ambient"):
        text = elem.findtext(tag)
        if text and text.strip():
            values = [float(v) for v in text.split()]
            if len(values) == 3:
                values.append(1.0)
            if len(values) != 4:
                raise SdfProblem(f"{what} <material><{tag}>: expected rgba, got {text!r}")
            return (values[0], values[1], values[2], values[3])
    return None


def _parse_link(elem: ET.Element) -> Link:
    name = elem.get("name") or ""
    what = f"link {name!r}"
    link = Link(name=name, pose=_parse_pose(elem, what))
    inertial = elem.find("inertial")
    if inertial is not None:
        link.mass = _float(inertial, "mass", 1.0, what) or 0.0
        link.inertial_pose = _parse_pose(inertial, f"{what} inertial")
        it = inertial.find("inertia")
        vals = {k: 0.0 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        if it is not None:
            for k in vals:
                vals[k] = _float(it, k, 0.0, f"{what} inertia") or 0.0
        link.inertia = np.array(
            [
                [vals["ixx"], vals["ixy"], vals["ixz"]],
                [vals["ixy"], vals["iyy"], vals["iyz"]],
                [vals["ixz"], vals["iyz"], vals["izz"]],
            ]
        )
    for tag, target in (("visual", link.visuals), ("collision", link.collisions)):
        for i, shape in enumerate(elem.findall(tag)):
            shape_name = shape.get("name") or f"{name}_{tag}_{i}"
            target.append(
                Shape(
                    name=shape_name,
                    pose=_parse_pose(shape, f"{what} {tag} {shape_name!r}"),
                    geometry=_parse_geometry(shape.find("geometry"), f"{what} {tag}"),
                    rgba=_parse_rgba(shape.find("material"), f"{what} {tag}"),
                )
            )
    return link


def _parse_axis(elem: ET.Element, what: str) -> Axis:
    xyz_elem = elem.find("xyz")
    xyz = np.array(_floats(xyz_elem.text if xyz_elem is not None else "0 0 1", 3, f"{what} xyz"))
    norm = float(np.linalg.norm(xyz))
    if norm < 1e-12:
        raise SdfProblem(f"{what}: zero joint axis")
    upm = (elem.findtext("use_parent_model_frame") or "0").strip().lower() in {"1", "true"}
    limit = elem.find("limit")
    dyn = elem.find("dynamics")

    def _opt(e: ET.Element | None, tag: str) -> float | None:
        return None if e is None else _float(e, tag, None, what)

    lower, upper = _opt(limit, "lower"), _opt(limit, "upper")
    if lower is not None and lower <= -UNLIMITED:
        lower = None
    if upper is not None and upper >= UNLIMITED:
        upper = None
    effort, velocity = _opt(limit, "effort"), _opt(limit, "velocity")
    return Axis(
        xyz=xyz / norm,
        in_model_frame=upm,
        expressed_in=(xyz_elem.get("expressed_in") or None) if xyz_elem is not None else None,
        lower=lower,
        upper=upper,
        effort=effort if effort is not None and effort >= 0 else None,
        velocity=velocity if velocity is not None and velocity >= 0 else None,
        damping=_opt(dyn, "damping") or 0.0,
        friction=_opt(dyn, "friction") or 0.0,
        spring_stiffness=_opt(dyn, "spring_stiffness") or 0.0,
        spring_reference=_opt(dyn, "spring_reference") or 0.0,
    )


def _parse_joint(elem: ET.Element) -> Joint:
    name = elem.get("name") or ""
    what = f"joint {name!r}"
    parent = (elem.findtext("parent") or "").strip()
    child = (elem.findtext("child") or "").strip()
    if not parent or not child:
        raise SdfProblem(f"{what}: needs a <parent> and a <child>")
    axes = [
        _parse_axis(a, f"{what} <{a.tag}>") for tag in ("axis", "axis2") for a in elem.findall(tag)
    ]
    return Joint(
        name=name,
        type=(elem.get("type") or "").strip(),
        parent=parent,
        child=child,
        pose=_parse_pose(elem, what),
        axes=axes,
    )


def _load_model_element(path: Path, model_name: str | None) -> tuple[ET.Element, tuple[int, ...]]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SdfProblem(f"cannot read SDF file {str(path)!r}: {exc}") from exc
    if "<!ENTITY" in text or "<!DOCTYPE" in text:
        raise SdfProblem("XML entity and DOCTYPE declarations are not accepted")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SdfProblem(f"not well-formed XML: {exc}") from exc
    if root.tag != "sdf":
        raise SdfProblem(f"root element is <{root.tag}>, expected <sdf>")
    try:
        version = tuple(int(v) for v in (root.get("version") or "1.6").split("."))
    except ValueError as exc:
        raise SdfProblem(f"bad SDF version {root.get('version')!r}") from exc
    models = root.findall("model") + root.findall("world/model")
    if not models:
        raise SdfProblem("no <model> element")
    if model_name is None:
        if len(models) > 1:
            raise SdfProblem(
                "several models, pass model_name; models: "
                + ", ".join(m.get("name", "?") for m in models)
            )
        return models[0], version
    for model in models:
        if model.get("name") == model_name:
            return model, version
    raise SdfProblem(
        f"no model {model_name!r}; models: " + ", ".join(m.get("name", "?") for m in models)
    )


@dataclass
class ParsedModel:
    """One SDF ``<model>``, parsed.

    Attributes
    ----------
    name:
        Model name (the file's stem if it has none).
    version:
        SDF version, e.g. ``(1, 7)``.
    pose:
        The model's own ``<pose>`` (its placement in the world).
    links, joints:
        By name, in document order.
    frames:
        ``<frame>`` elements by name: their pose and the frame they are attached to.
    """

    name: str
    version: tuple[int, ...]
    pose: pin.SE3
    links: dict[str, Link] = field(default_factory=dict)
    joints: dict[str, Joint] = field(default_factory=dict)
    frames: dict[str, tuple[Pose, str | None]] = field(default_factory=dict)

    @property
    def legacy_axes(self) -> bool:
        """SDF < 1.7: axes may be in the model frame (``<use_parent_model_frame>``)."""
        return self.version < (1, 7)


def parse_model(path: Path, model_name: str | None = None) -> ParsedModel:
    """Parse the ``<model>`` of an SDF file (the one named ``model_name`` if several).

    Raises
    ------
    SdfProblem
        If the file cannot be read, is not well-formed, declares entities, has no or
        several models (and no ``model_name``), nests models, or holds malformed
        values or duplicate names.
    """
    model_elem, version = _load_model_element(path, model_name)
    name = model_elem.get("name") or path.stem
    for tag in ("model", "include"):
        if model_elem.find(tag) is not None:
            raise SdfProblem(
                f"model {name!r} has a nested <{tag}>, which is not supported; "
                "merge it into one model"
            )
    parsed = ParsedModel(name, version, _parse_pose(model_elem, f"model {name!r}").local)
    for elem in model_elem.findall("link"):
        link = _parse_link(elem)
        if link.name in parsed.links:
            raise SdfProblem(f"duplicate link name {link.name!r}")
        parsed.links[link.name] = link
    for elem in model_elem.findall("joint"):
        joint = _parse_joint(elem)
        if joint.name in parsed.joints:
            raise SdfProblem(f"duplicate joint name {joint.name!r}")
        parsed.joints[joint.name] = joint
    for elem in model_elem.findall("frame"):
        parsed.frames[elem.get("name") or ""] = (
            _parse_pose(elem, f"frame {elem.get('name')!r}"),
            elem.get("attached_to") or None,
        )
    return parsed
