"""Read an SDFormat model into a URDF kinematic tree plus loop closures.

The robot description of this package is a URDF tree and a YAML list of loop
closures. Many closed-chain robots (Cassie, for one) are only published as SDF,
where the joints form a graph with cycles. :func:`read_sdf` turns such a model,
or a chosen part of it, into that form:

* a spanning tree of the joint graph rooted at a fixed base link, written as a
  URDF string (revolute, prismatic and fixed joints only), and
* one loop closure, in the YAML format of the robot description, for every
  joint that is left out of the tree because it closes a loop.

The reader uses :mod:`xml.etree.ElementTree` only: it never runs code found in a
file, and it refuses documents that declare XML entities.

Supported SDF (versions 1.4 to 1.11)
-----------------------------------
* ``<pose>`` as ``x y z roll pitch yaw`` (optionally ``degrees="true"`` or
  ``rotation_format="quat_xyzw"``), relative to the default frame of its element
  (model frame for links, child link frame for joints, link frame for
  inertials, visuals and collisions), or to the frame named by ``relative_to``
  (SDF >= 1.7) or ``frame`` (SDF 1.5, 1.6). A named frame is ``__model__``,
  ``world`` (the model's own ``<pose>``), a link, a joint or a ``<frame>``.
* Joint axes in the joint frame, in the model frame when
  ``<use_parent_model_frame>`` is true (SDF <= 1.6), or in the frame named by
  ``<xyz expressed_in="...">`` (SDF >= 1.7).
* Joint types ``revolute``, ``prismatic``, ``fixed``, ``continuous`` (written as
  a revolute joint with wide limits), ``ball`` and ``universal``/``revolute2``
  (in the tree they are expanded into three or two revolute joints through
  massless links; as loop closures a ball joint gives a ``point`` closure).
  ``gearbox`` and ``screw`` joints cannot be represented: exclude them, or leave
  their links out of ``include``.
* Inertials, ``<limit>`` (lower, upper, effort, velocity), ``<dynamics>``
  (damping, friction; spring stiffness is recorded in :class:`SdfJoint` but has
  no URDF counterpart).
* Box, cylinder, sphere and mesh geometry. A mesh is kept only if its file is
  found; a visual whose mesh is missing is replaced by the box that has the
  link's principal moments of inertia, a collision whose mesh is missing is
  dropped.

Frames of the generated URDF
----------------------------
The URDF world is the frame of the root link: the root link's own SDF pose is
not kept (apply it to the gravity vector if the root link is not level). The
URDF frame of every other link is the frame of the joint that attaches it in
the spanning tree, so joint origins are simple; inertials and visuals are moved
accordingly. Joint coordinates keep the SDF sign convention (a joint traversed
from its SDF child to its SDF parent has its axis flipped), and the URDF
configuration ``q = 0`` is the configuration of the SDF file, except for frozen
joints, which sit at their frozen value.

Examples
--------
>>> model = read_sdf("cassie.sdf", root_link="pelvis", include=[...])  # doctest: +SKIP
>>> pin.buildModelFromXML(model.urdf_xml)  # doctest: +SKIP
>>> model.closures[0]  # doctest: +SKIP
{'name': 'left-pitch-rod-joint', 'type': 'point', 'frame_a': 'left-hip-pitch', ...}
"""

from __future__ import annotations

import functools
import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from parallel_lqr.errors import RobotDescriptionError

__all__ = [
    "SdfJoint",
    "SdfModel",
    "read_sdf",
]


class _Problem(Exception):
    """Raised inside the reader; :func:`read_sdf` re-raises it with the file's path."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.key = key


Transform = NDArray[np.float64]
"""A 4x4 homogeneous transform."""

JointRole = Literal["tree", "expanded", "fixed", "frozen", "closure", "excluded", "outside"]

#: Limits written for revolute joints that have none in the SDF [rad].
WIDE_REVOLUTE_LIMIT: float = 2.0 * math.pi
#: Limits written for prismatic joints that have none in the SDF [m].
WIDE_PRISMATIC_LIMIT: float = 1.0
#: SDF writes "no limit" as +-1e16; any bound beyond this counts as none.
_UNLIMITED: float = 1e15

_ONE_DOF = {"revolute", "prismatic", "continuous"}
_TREE_SIMPLE = _ONE_DOF | {"fixed"}
_TREE_EXPANDABLE = {"ball", "universal", "revolute2"}
_CLOSABLE = _TREE_SIMPLE | {"ball"}


@dataclass(frozen=True)
class SdfJoint:
    """One SDF joint and what became of it in the URDF tree.

    Attributes
    ----------
    name : str
        SDF joint name.
    type : str
        SDF joint type (``revolute``, ``ball``, ...).
    parent, child : str
        SDF parent and child link names.
    role : str
        ``"tree"`` (a URDF revolute or prismatic joint of the same name),
        ``"expanded"`` (a ball or universal joint written as several URDF
        revolute joints, see ``urdf_joints``), ``"fixed"`` (an SDF fixed joint),
        ``"frozen"`` (a 1-DoF joint written as a URDF fixed joint at
        ``frozen_value``), ``"closure"`` (closes a loop, see
        :attr:`SdfModel.closures`), ``"excluded"`` (named in ``exclude_joints``)
        or ``"outside"`` (touches a link that is not included).
    reversed : bool
        True if the tree runs from the SDF child to the SDF parent; the URDF
        axis is then flipped so that the coordinate keeps the SDF sign.
    urdf_joints : tuple of str
        Names of the URDF joints that represent this joint (empty unless role
        is ``"tree"``, ``"expanded"``, ``"fixed"`` or ``"frozen"``).
    axis : ndarray, shape (3,) or None
        Unit joint axis in the model frame at the SDF configuration.
    lower, upper : float or None
        Position limits [rad or m], None if the SDF gives none.
    effort : float or None
        Effort limit [N m or N] written to the URDF, None if unknown.
    velocity : float or None
        Velocity limit [rad/s or m/s] given by the SDF, None if none.
    damping, friction : float
        Viscous damping [N m s/rad] and Coulomb friction [N m] from the SDF.
    spring_stiffness, spring_reference : float
        Joint spring from the SDF [N m/rad] and its rest position [rad]; they
        have no URDF counterpart (freeze spring joints or model them yourself).
    frozen_value : float or None
        Value at which a frozen joint is fixed [rad or m].
    """

    name: str
    type: str
    parent: str
    child: str
    role: JointRole
    reversed: bool = False
    urdf_joints: tuple[str, ...] = ()
    axis: NDArray[np.float64] | None = None
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None
    damping: float = 0.0
    friction: float = 0.0
    spring_stiffness: float = 0.0
    spring_reference: float = 0.0
    frozen_value: float | None = None


@dataclass(frozen=True)
class SdfModel:
    """The result of :func:`read_sdf`.

    Attributes
    ----------
    name : str
        Robot name written to the URDF.
    root_link : str
        The fixed base link (the URDF world frame).
    urdf_xml : str
        URDF document of the spanning tree.
    closures : list of dict
        Loop closures in the robot-description format: ``name``, ``type``
        (``"point"`` or ``"frame"``), ``frame_a``, ``offset_a`` [m],
        ``frame_b``, ``offset_b`` [m]. ``frame`` closures refer to massless
        site links ``<joint>__a`` / ``<joint>__b`` added to the URDF at the
        joint frame, so their offsets are zero.
    joints : tuple of SdfJoint
        Every joint of the SDF model, in document order, with its role.
    links : tuple of str
        The SDF links written to the URDF.
    root_pose : ndarray, shape (4, 4)
        Pose of the root link in the SDF model frame (rotate gravity by its
        rotation if the root link is not level).
    package_dirs : tuple of str
        Directories that resolve the ``package://`` mesh URIs of the URDF; pass
        them to Pinocchio's geometry builders.
    """

    name: str
    root_link: str
    urdf_xml: str
    closures: list[dict[str, Any]]
    joints: tuple[SdfJoint, ...]
    links: tuple[str, ...]
    root_pose: NDArray[np.float64] = field(repr=False)
    package_dirs: tuple[str, ...] = ()

    def joint(self, name: str) -> SdfJoint:
        """Return the joint called ``name``.

        Raises
        ------
        RobotDescriptionError
            If there is no such joint.
        """
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise RobotDescriptionError(
            None,
            "joints",
            f"no joint {name!r} in SDF model {self.name!r}; joints: "
            + ", ".join(j.name for j in self.joints),
        )


# --------------------------------------------------------------------------- maths


def _rpy_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """Rotation matrix of fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _matrix_to_rpy(rot: NDArray[np.float64]) -> tuple[float, float, float]:
    """Inverse of :func:`_rpy_to_matrix`, with pitch in [-pi/2, pi/2]."""
    cos_pitch = math.hypot(rot[0, 0], rot[1, 0])
    pitch = math.atan2(-rot[2, 0], cos_pitch)
    if cos_pitch < 1e-12:
        # Gimbal lock: only roll - yaw (or roll + yaw) is defined; put it in roll.
        yaw = 0.0
        roll = math.atan2(rot[0, 1], rot[1, 1]) * (1.0 if pitch > 0 else -1.0)
    else:
        roll = math.atan2(rot[2, 1], rot[2, 2])
        yaw = math.atan2(rot[1, 0], rot[0, 0])
    return roll, pitch, yaw


def _quat_xyzw_to_matrix(x: float, y: float, z: float, w: float) -> NDArray[np.float64]:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise _Problem("zero quaternion in <pose>")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _transform(rot: NDArray[np.float64], xyz: Sequence[float] | NDArray[np.float64]) -> Transform:
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = xyz
    return out


def _inv(t: Transform) -> Transform:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def _joint_motion(kind: str, axis: NDArray[np.float64], value: float) -> Transform:
    """Motion of a 1-DoF joint of ``kind`` about/along unit ``axis`` by ``value``."""
    if kind == "prismatic":
        return _transform(np.eye(3), axis * value)
    # Rodrigues' formula.
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    rot = np.eye(3) + math.sin(value) * k + (1.0 - math.cos(value)) * (k @ k)
    return _transform(rot, np.zeros(3))


def _fmt(x: float) -> str:
    if abs(x) < 1e-14:
        return "0"
    return f"{x:.12g}"


def _fmt_vec(v: Iterable[float]) -> str:
    return " ".join(_fmt(float(x)) for x in v)


# --------------------------------------------------------------------------- parsing


@dataclass
class _Pose:
    local: Transform
    relative_to: str | None


@dataclass
class _Geometry:
    kind: str  # box, cylinder, sphere, mesh
    params: dict[str, Any]


@dataclass
class _Shape:
    name: str
    pose: _Pose
    geometry: _Geometry | None
    rgba: tuple[float, float, float, float] | None


@dataclass
class _Link:
    name: str
    pose: _Pose
    mass: float = 0.0
    inertial_pose: _Pose | None = None
    inertia: NDArray[np.float64] | None = None
    visuals: list[_Shape] = field(default_factory=list)
    collisions: list[_Shape] = field(default_factory=list)


@dataclass
class _Axis:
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
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    pose: _Pose
    axes: list[_Axis]


def _floats(text: str | None, count: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in (text or "").split()]
    except ValueError as exc:
        raise _Problem(f"{what}: expected {count} numbers, got {text!r}") from exc
    if len(values) != count:
        raise _Problem(f"{what}: expected {count} numbers, got {text!r}")
    return values


def _float(elem: ET.Element, path: str, default: float | None, what: str) -> float | None:
    text = elem.findtext(path)
    if text is None or not text.strip():
        return default
    try:
        return float(text)
    except ValueError as exc:
        raise _Problem(f"{what}: <{path}> is not a number: {text!r}") from exc


def _parse_pose(parent: ET.Element, what: str) -> _Pose:
    elem = parent.find("pose")
    if elem is None:
        return _Pose(np.eye(4), None)
    relative_to = elem.get("relative_to") or elem.get("frame") or None
    text = (elem.text or "").strip()
    if not text:
        return _Pose(np.eye(4), relative_to)
    fmt = elem.get("rotation_format", "euler_rpy")
    if fmt == "quat_xyzw":
        x, y, z, qx, qy, qz, qw = _floats(text, 7, f"{what} <pose>")
        rot = _quat_xyzw_to_matrix(qx, qy, qz, qw)
    elif fmt == "euler_rpy":
        x, y, z, r, p, yaw = _floats(text, 6, f"{what} <pose>")
        if elem.get("degrees", "false").strip().lower() in {"true", "1"}:
            r, p, yaw = (math.radians(a) for a in (r, p, yaw))
        rot = _rpy_to_matrix(r, p, yaw)
    else:
        raise _Problem(
            f"{what} <pose>: rotation_format {fmt!r} is not supported; "
            "valid choices: 'euler_rpy', 'quat_xyzw'"
        )
    return _Pose(_transform(rot, [x, y, z]), relative_to)


def _parse_geometry(elem: ET.Element | None, what: str) -> _Geometry | None:
    if elem is None:
        return None
    box = elem.find("box")
    if box is not None:
        return _Geometry("box", {"size": _floats(box.findtext("size"), 3, f"{what} box size")})
    cyl = elem.find("cylinder")
    if cyl is not None:
        return _Geometry(
            "cylinder",
            {
                "radius": _float(cyl, "radius", 0.0, what),
                "length": _float(cyl, "length", 0.0, what),
            },
        )
    sph = elem.find("sphere")
    if sph is not None:
        return _Geometry("sphere", {"radius": _float(sph, "radius", 0.0, what)})
    mesh = elem.find("mesh")
    if mesh is not None:
        scale_text = mesh.findtext("scale")
        scale = _floats(scale_text, 3, f"{what} mesh scale") if scale_text else [1.0, 1.0, 1.0]
        return _Geometry("mesh", {"uri": (mesh.findtext("uri") or "").strip(), "scale": scale})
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
                raise _Problem(f"{what} <material><{tag}>: expected rgba, got {text!r}")
            return (values[0], values[1], values[2], values[3])
    return None


def _parse_link(elem: ET.Element) -> _Link:
    name = elem.get("name") or ""
    what = f"link {name!r}"
    link = _Link(name=name, pose=_parse_pose(elem, what))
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
                _Shape(
                    name=shape_name,
                    pose=_parse_pose(shape, f"{what} {tag} {shape_name!r}"),
                    geometry=_parse_geometry(shape.find("geometry"), f"{what} {tag}"),
                    rgba=_parse_rgba(shape.find("material"), f"{what} {tag}"),
                )
            )
    return link


def _parse_axis(elem: ET.Element, what: str) -> _Axis:
    xyz_elem = elem.find("xyz")
    xyz = np.array(_floats(xyz_elem.text if xyz_elem is not None else "0 0 1", 3, f"{what} xyz"))
    norm = float(np.linalg.norm(xyz))
    if norm < 1e-12:
        raise _Problem(f"{what}: zero joint axis")
    upm = (elem.findtext("use_parent_model_frame") or "0").strip().lower() in {"1", "true"}
    limit = elem.find("limit")
    dyn = elem.find("dynamics")

    def _opt(e: ET.Element | None, tag: str) -> float | None:
        return None if e is None else _float(e, tag, None, what)

    lower, upper = _opt(limit, "lower"), _opt(limit, "upper")
    if lower is not None and lower <= -_UNLIMITED:
        lower = None
    if upper is not None and upper >= _UNLIMITED:
        upper = None
    effort, velocity = _opt(limit, "effort"), _opt(limit, "velocity")
    return _Axis(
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


def _parse_joint(elem: ET.Element) -> _Joint:
    name = elem.get("name") or ""
    what = f"joint {name!r}"
    parent = (elem.findtext("parent") or "").strip()
    child = (elem.findtext("child") or "").strip()
    if not parent or not child:
        raise _Problem(f"{what}: needs a <parent> and a <child>")
    axes = [
        _parse_axis(a, f"{what} <{a.tag}>") for tag in ("axis", "axis2") for a in elem.findall(tag)
    ]
    return _Joint(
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
        raise _Problem(f"cannot read SDF file {str(path)!r}: {exc}") from exc
    if "<!ENTITY" in text or "<!DOCTYPE" in text:
        raise _Problem("XML entity and DOCTYPE declarations are not accepted")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise _Problem(f"not well-formed XML: {exc}") from exc
    if root.tag != "sdf":
        raise _Problem(f"root element is <{root.tag}>, expected <sdf>")
    try:
        version = tuple(int(v) for v in (root.get("version") or "1.6").split("."))
    except ValueError as exc:
        raise _Problem(f"bad SDF version {root.get('version')!r}") from exc
    models = root.findall("model") + root.findall("world/model")
    if not models:
        raise _Problem("no <model> element")
    if model_name is None:
        if len(models) > 1:
            raise _Problem(
                "several models, pass model_name; models: "
                + ", ".join(m.get("name", "?") for m in models)
            )
        return models[0], version
    for model in models:
        if model.get("name") == model_name:
            return model, version
    raise _Problem(
        f"no model {model_name!r}; models: " + ", ".join(m.get("name", "?") for m in models)
    )


# --------------------------------------------------------------------------- frames


class _Frames:
    """Resolves poses of links, joints and <frame> elements in the model frame."""

    def __init__(
        self,
        model_pose: Transform,
        links: Mapping[str, _Link],
        joints: Mapping[str, _Joint],
        frames: Mapping[str, tuple[_Pose, str | None]],
    ) -> None:
        self._model_pose = model_pose
        self._links = links
        self._joints = joints
        self._frames = frames
        self._cache: dict[str, Transform] = {}
        self._active: set[str] = set()

    def resolve(self, pose: _Pose, default: str, what: str) -> Transform:
        """Pose in the model frame of ``pose``, read relative to its frame or ``default``."""
        base = pose.relative_to if pose.relative_to else default
        return self.frame(base, what) @ pose.local

    def frame(self, name: str, what: str) -> Transform:
        if name == "__model__":
            return np.eye(4)
        if name == "world":
            return _inv(self._model_pose)
        if name in self._cache:
            return self._cache[name]
        if name in self._active:
            raise _Problem(f"{what}: the poses around frame {name!r} form a cycle")
        self._active.add(name)
        try:
            if name in self._links:
                out = self.resolve(self._links[name].pose, "__model__", f"link {name!r}")
            elif name in self._joints:
                joint = self._joints[name]
                out = self.resolve(joint.pose, joint.child, f"joint {name!r}")
            elif name in self._frames:
                pose, attached_to = self._frames[name]
                out = self.resolve(pose, attached_to or "__model__", f"frame {name!r}")
            else:
                raise _Problem(
                    f"{what}: unknown frame {name!r}; frames are '__model__', 'world', "
                    "the links, the joints and the <frame> elements of the model"
                )
        finally:
            self._active.discard(name)
        self._cache[name] = out
        return out


# --------------------------------------------------------------------------- meshes


def _search_dirs(sdf_path: Path, mesh_paths: Sequence[str | os.PathLike[str]]) -> list[Path]:
    dirs = [Path(p) for p in mesh_paths]
    for var in (
        "GZ_SIM_RESOURCE_PATH",
        "IGN_GAZEBO_RESOURCE_PATH",
        "GAZEBO_MODEL_PATH",
        "SDF_PATH",
    ):
        dirs += [Path(p) for p in os.environ.get(var, "").split(os.pathsep) if p]
    dirs += list(sdf_path.resolve().parents)
    return dirs


def _resolve_mesh(
    uri: str, sdf_path: Path, search: Sequence[Path]
) -> tuple[str, str | None] | None:
    """Return (URDF filename, package dir) for a mesh URI, or None if no file is found."""
    for scheme in ("model://", "package://"):
        if uri.startswith(scheme):
            rel = uri[len(scheme) :]
            for base in search:
                if (base / rel).is_file():
                    return "package://" + rel, str(base)
            return None
    if uri.startswith("file://"):
        uri = uri[len("file://") :]
    candidate = Path(uri)
    if not candidate.is_absolute():
        candidate = sdf_path.resolve().parent / candidate
    if candidate.is_file():
        return str(candidate), None
    return None


def _inertia_box(link: _Link, frames: _Frames) -> tuple[Transform, list[float]] | None:
    """Pose and size of the uniform box with the link's mass and principal moments."""
    if link.inertia is None or link.inertial_pose is None or link.mass <= 0:
        return None
    moments, axes = np.linalg.eigh(np.asarray(link.inertia, dtype=np.float64))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    i1, i2, i3 = moments
    size = [
        math.sqrt(max(6.0 * (i2 + i3 - i1) / link.mass, 0.0)),
        math.sqrt(max(6.0 * (i1 + i3 - i2) / link.mass, 0.0)),
        math.sqrt(max(6.0 * (i1 + i2 - i3) / link.mass, 0.0)),
    ]
    size = [max(s, 0.01) for s in size]
    pose = frames.resolve(link.inertial_pose, link.name, f"link {link.name!r} inertial")
    principal: Transform = _transform(axes, np.zeros(3))
    return pose @ principal, size


# --------------------------------------------------------------------------- URDF writer


def _origin(parent: ET.Element, t: Transform) -> None:
    rpy = _matrix_to_rpy(t[:3, :3])
    ET.SubElement(parent, "origin", xyz=_fmt_vec(t[:3, 3]), rpy=_fmt_vec(rpy))


def _geometry(parent: ET.Element, kind: str, params: Mapping[str, Any]) -> None:
    geom = ET.SubElement(parent, "geometry")
    if kind == "box":
        ET.SubElement(geom, "box", size=_fmt_vec(params["size"]))
    elif kind == "cylinder":
        ET.SubElement(
            geom, "cylinder", radius=_fmt(params["radius"]), length=_fmt(params["length"])
        )
    elif kind == "sphere":
        ET.SubElement(geom, "sphere", radius=_fmt(params["radius"]))
    else:
        ET.SubElement(geom, "mesh", filename=params["filename"], scale=_fmt_vec(params["scale"]))


@dataclass
class _UrdfWriter:
    robot: ET.Element
    materials: dict[tuple[float, ...], str] = field(default_factory=dict)

    def material(self, parent: ET.Element, rgba: tuple[float, float, float, float] | None) -> None:
        if rgba is None:
            rgba = (0.6, 0.6, 0.6, 1.0)
        key = tuple(round(c, 4) for c in rgba)
        name = self.materials.setdefault(key, f"sdf_material_{len(self.materials)}")
        mat = ET.SubElement(parent, "material", name=name)
        ET.SubElement(mat, "color", rgba=_fmt_vec(key))

    def link(self, name: str) -> ET.Element:
        return ET.SubElement(self.robot, "link", name=name)

    def joint(self, name: str, kind: str, parent: str, child: str, origin: Transform) -> ET.Element:
        elem = ET.SubElement(self.robot, "joint", name=name, type=kind)
        _origin(elem, origin)
        ET.SubElement(elem, "parent", link=parent)
        ET.SubElement(elem, "child", link=child)
        return elem


# --------------------------------------------------------------------------- main entry


def _as_description_error(function: Callable[..., SdfModel]) -> Callable[..., SdfModel]:
    """Report the reader's internal problems as RobotDescriptionError naming the file."""

    @functools.wraps(function)
    def wrapper(path: str | os.PathLike[str], *args: Any, **kwargs: Any) -> SdfModel:
        try:
            return function(path, *args, **kwargs)
        except _Problem as problem:
            raise RobotDescriptionError(Path(path), problem.key, problem.message) from None

    return wrapper


@_as_description_error
def read_sdf(
    path: str | os.PathLike[str],
    *,
    root_link: str,
    include: Iterable[str] | None = None,
    exclude_joints: Iterable[str] = (),
    freeze: Mapping[str, float] | None = None,
    efforts: Mapping[str, float] | None = None,
    velocities: Mapping[str, float] | None = None,
    axis_overrides: Mapping[str, Sequence[float]] | None = None,
    default_velocity: float = 100.0,
    model_name: str | None = None,
    robot_name: str | None = None,
    mesh_paths: Sequence[str | os.PathLike[str]] = (),
) -> SdfModel:
    """Read an SDF model into a URDF spanning tree and a list of loop closures.

    Parameters
    ----------
    path : str or PathLike
        The ``.sdf`` file.
    root_link : str
        The link fixed to the world; the spanning tree is rooted there.
    include : iterable of str, optional
        The links to keep (default: all). Joints with an end outside this set
        are dropped (role ``"outside"``), which is how a sub-tree such as one
        leg, or a model without its gearbox rotors, is chosen.
    exclude_joints : iterable of str
        Joints to drop although both their links are included.
    freeze : mapping of str to float, optional
        1-DoF joints to write as URDF fixed joints at the given value [rad or
        m], e.g. stiff spring joints at their rest position.
    efforts : mapping of str to float, optional
        Effort limits [N m or N] that replace or supply the SDF ``<effort>``.
        Joints with neither get ``effort="0"`` (passive).
    velocities : mapping of str to float, optional
        Velocity limits [rad/s or m/s] that replace or supply the SDF ones.
    axis_overrides : mapping of str to sequence of float, optional
        Replacement axes of 1-DoF joints, in the model frame (normalised here).
        For models whose axes are slightly off: an axis tilted out of the plane
        of a planar loop makes that loop rigid.
    default_velocity : float
        Velocity limit written where neither the SDF nor ``velocities`` gives
        one [rad/s or m/s].
    model_name : str, optional
        Which ``<model>`` to read if the file has several.
    robot_name : str, optional
        Name of the URDF robot (default: the SDF model name).
    mesh_paths : sequence of path-like
        Extra directories searched for ``model://`` and ``package://`` meshes,
        before the Gazebo environment variables and the SDF file's ancestors.

    Returns
    -------
    SdfModel
        The URDF string, the loop closures and the role of every joint.

    Raises
    ------
    RobotDescriptionError
        If the file cannot be read or parsed, a name is unknown, an included
        link cannot be reached from ``root_link``, or an included joint cannot
        be represented (gearbox, screw, a universal joint closing a loop).

    Warns
    -----
    UserWarning
        When a revolute or prismatic joint closes a loop: its ``frame`` closure
        welds the two links, so that joint's motion is lost. Pick ``root_link``,
        ``include`` or ``exclude_joints`` so that loops close at ball joints.
    """
    sdf_path = Path(path)
    model_elem, version = _load_model_element(sdf_path, model_name)
    legacy_axes = version < (1, 7)
    model = model_elem.get("name") or sdf_path.stem
    for tag in ("model", "include"):
        if model_elem.find(tag) is not None:
            raise _Problem(
                f"model {model!r} has a nested <{tag}>, which is not supported; "
                "merge it into one model"
            )

    links: dict[str, _Link] = {}
    for elem in model_elem.findall("link"):
        link = _parse_link(elem)
        if link.name in links:
            raise _Problem(f"duplicate link name {link.name!r}")
        links[link.name] = link
    joints: dict[str, _Joint] = {}
    for elem in model_elem.findall("joint"):
        joint = _parse_joint(elem)
        if joint.name in joints:
            raise _Problem(f"duplicate joint name {joint.name!r}")
        joints[joint.name] = joint
    frame_elems: dict[str, tuple[_Pose, str | None]] = {}
    for elem in model_elem.findall("frame"):
        frame_elems[elem.get("name") or ""] = (
            _parse_pose(elem, f"frame {elem.get('name')!r}"),
            elem.get("attached_to") or None,
        )
    model_pose = _parse_pose(model_elem, f"model {model!r}").local
    frames = _Frames(model_pose, links, joints, frame_elems)

    # ---- the selected sub-graph
    def _check_names(names: Iterable[str], known: Mapping[str, Any], what: str, key: str) -> None:
        unknown = sorted(set(names) - set(known))
        if unknown:
            raise _Problem(
                f"unknown {what} {', '.join(map(repr, unknown))} in {sdf_path.name}; "
                f"available: {', '.join(known)}",
                key,
            )

    _check_names([root_link], links, "root link", "root_link")
    selected = set(links) if include is None else set(include)
    _check_names(selected, links, "link(s) in include", "include")
    if root_link not in selected:
        raise _Problem(f"root link {root_link!r} is not in include", "include")
    excluded = set(exclude_joints)
    _check_names(excluded, joints, "joint(s) in exclude_joints", "exclude_joints")
    frozen = dict(freeze or {})
    _check_names(frozen, joints, "joint(s) in freeze", "freeze")
    for name in frozen:
        if joints[name].type not in _ONE_DOF:
            raise _Problem(
                f"cannot freeze joint {name!r} of type {joints[name].type!r}; "
                "only revolute, continuous and prismatic joints can be frozen"
            )
    _check_names(efforts or {}, joints, "joint(s) in efforts", "efforts")
    _check_names(velocities or {}, joints, "joint(s) in velocities", "velocities")
    overrides: dict[str, NDArray[np.float64]] = {}
    for name, vec in (axis_overrides or {}).items():
        _check_names([name], joints, "joint in axis_overrides", "axis_overrides")
        if joints[name].type not in _ONE_DOF:
            raise _Problem(
                f"axis_overrides: joint {name!r} has type {joints[name].type!r}; only revolute, "
                "continuous and prismatic axes can be replaced"
            )
        arr = np.asarray(vec, dtype=float).reshape(-1)
        if arr.shape != (3,) or np.linalg.norm(arr) < 1e-12:
            raise _Problem(f"axis_overrides[{name!r}] must be a non-zero 3-vector, got {vec!r}")
        overrides[name] = arr / np.linalg.norm(arr)

    roles: dict[str, JointRole] = {}
    active: list[_Joint] = []
    for joint in joints.values():
        if joint.parent == "world" or joint.child == "world":
            roles[joint.name] = "outside"
        elif joint.parent not in links or joint.child not in links:
            raise _Problem(
                f"joint {joint.name!r} connects unknown link(s) {joint.parent!r} -> {joint.child!r}"
            )
        elif joint.parent not in selected or joint.child not in selected:
            roles[joint.name] = "outside"
        elif joint.name in excluded:
            roles[joint.name] = "excluded"
        else:
            if joint.type not in _TREE_SIMPLE | _TREE_EXPANDABLE:
                raise _Problem(
                    f"joint {joint.name!r} has type {joint.type!r}, which cannot be written to "
                    "URDF; exclude it (exclude_joints) or leave one of its links out of include. "
                    "Supported types: " + ", ".join(sorted(_TREE_SIMPLE | _TREE_EXPANDABLE))
                )
            needed = (
                0
                if joint.type == "fixed"
                else (1 if joint.type in _ONE_DOF or joint.type == "ball" else 2)
            )
            if joint.type != "ball" and len(joint.axes) < needed:
                raise _Problem(f"joint {joint.name!r} ({joint.type}) needs {needed} <axis>")
            active.append(joint)

    # ---- spanning tree: breadth first over 1-DoF and fixed joints, so that loops
    # close at ball joints when they can; ball/universal joints enter the tree only
    # to reach links that nothing else reaches.
    adjacency: dict[str, list[_Joint]] = {name: [] for name in selected}
    for joint in active:
        adjacency[joint.parent].append(joint)
        adjacency[joint.child].append(joint)
    tree_parent: dict[str, tuple[_Joint, bool]] = {}  # link -> (joint, reversed)
    order: list[str] = [root_link]
    visited = {root_link}
    in_tree: set[str] = set()

    def _grow(frontier: deque[str]) -> None:
        while frontier:
            here = frontier.popleft()
            for joint in adjacency[here]:
                if joint.name in in_tree or joint.type not in _TREE_SIMPLE:
                    continue
                other = joint.child if joint.parent == here else joint.parent
                if other in visited:
                    continue
                visited.add(other)
                in_tree.add(joint.name)
                tree_parent[other] = (joint, joint.child == here)
                order.append(other)
                frontier.append(other)

    _grow(deque([root_link]))
    while True:
        bridge = next(
            (
                j
                for j in active
                if j.type in _TREE_EXPANDABLE
                and j.name not in in_tree
                and ((j.parent in visited) != (j.child in visited))
            ),
            None,
        )
        if bridge is None:
            break
        here = bridge.parent if bridge.parent in visited else bridge.child
        other = bridge.child if here == bridge.parent else bridge.parent
        visited.add(other)
        in_tree.add(bridge.name)
        tree_parent[other] = (bridge, bridge.child == here)
        order.append(other)
        _grow(deque([other]))
    unreached = sorted(selected - visited)
    if unreached:
        raise _Problem(
            f"link(s) {', '.join(map(repr, unreached))} cannot be reached from {root_link!r} "
            "through the included joints; add the joints' links to include or remove these links"
        )

    # ---- URDF
    robot = ET.Element("robot", name=robot_name or model)
    robot.append(
        ET.Comment(
            f" Generated by parallel_lqr.sdf.read_sdf from {sdf_path.name} (model {model!r}, "
            f"root link {root_link!r}); regenerate rather than edit. The URDF world frame is the "
            "frame of the root link. "
        )
    )
    writer = _UrdfWriter(robot)
    search = _search_dirs(sdf_path, mesh_paths)
    package_dirs: list[str] = []
    urdf_frame: dict[str, Transform] = {root_link: frames.frame(root_link, "root link")}
    link_elems: dict[str, ET.Element] = {}
    records: dict[str, SdfJoint] = {}

    def _axis_model(joint: _Joint, k: int, joint_frame: Transform) -> NDArray[np.float64]:
        if k == 0 and joint.name in overrides:
            return overrides[joint.name]
        ax = joint.axes[k]
        if ax.expressed_in and not legacy_axes:
            rot = frames.frame(ax.expressed_in, f"joint {joint.name!r} axis")[:3, :3]
        elif ax.in_model_frame and legacy_axes:
            rot = np.eye(3)
        else:
            rot = joint_frame[:3, :3]
        return rot @ ax.xyz

    def _limits(joint: _Joint, kind: str) -> tuple[float, float]:
        ax = joint.axes[0]
        wide = WIDE_PRISMATIC_LIMIT if kind == "prismatic" else WIDE_REVOLUTE_LIMIT
        lower = -wide if ax.lower is None or joint.type == "continuous" else ax.lower
        upper = wide if ax.upper is None or joint.type == "continuous" else ax.upper
        if lower > upper:
            raise _Problem(f"joint {joint.name!r}: lower limit {lower} > upper {upper}")
        return lower, upper

    def _effort(joint: _Joint) -> float | None:
        if efforts and joint.name in efforts:
            return float(efforts[joint.name])
        return joint.axes[0].effort if joint.axes else None

    def _velocity(joint: _Joint) -> float:
        if velocities and joint.name in velocities:
            return float(velocities[joint.name])
        given = joint.axes[0].velocity if joint.axes else None
        return default_velocity if given is None else given

    def _record(joint: _Joint, role: JointRole, **extra: Any) -> None:
        ax = joint.axes[0] if joint.axes else None
        axis = None
        if ax is not None:
            axis = _axis_model(joint, 0, frames.frame(joint.name, f"joint {joint.name!r}"))
        records[joint.name] = SdfJoint(
            name=joint.name,
            type=joint.type,
            parent=joint.parent,
            child=joint.child,
            role=role,
            axis=axis,
            lower=ax.lower if ax else None,
            upper=ax.upper if ax else None,
            effort=_effort(joint),
            velocity=ax.velocity if ax else None,
            damping=ax.damping if ax else 0.0,
            friction=ax.friction if ax else 0.0,
            spring_stiffness=ax.spring_stiffness if ax else 0.0,
            spring_reference=ax.spring_reference if ax else 0.0,
            frozen_value=frozen.get(joint.name),
            **extra,
        )

    for name in order:
        link_elems[name] = writer.link(name)
        if name == root_link:
            continue
        joint, rev = tree_parent[name]
        parent = joint.child if rev else joint.parent
        f_joint = frames.frame(joint.name, f"joint {joint.name!r}")
        urdf_frame[name] = f_joint
        origin = _inv(urdf_frame[parent]) @ f_joint
        sign = -1.0 if rev else 1.0
        if joint.type == "fixed":
            writer.joint(joint.name, "fixed", parent, name, origin)
            _record(joint, "fixed", reversed=rev, urdf_joints=(joint.name,))
        elif joint.name in frozen:
            axis_j = f_joint[:3, :3].T @ _axis_model(joint, 0, f_joint)
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            motion = _joint_motion(kind, axis_j, frozen[joint.name])
            if rev:
                motion = _inv(motion)
            # The URDF frame of the child stays the joint frame of the SDF
            # configuration, carried by the child, so its contents need no change.
            writer.joint(joint.name, "fixed", parent, name, origin @ motion)
            _record(joint, "frozen", reversed=rev, urdf_joints=(joint.name,))
        elif joint.type in _ONE_DOF:
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            axis_j = sign * (f_joint[:3, :3].T @ _axis_model(joint, 0, f_joint))
            elem = writer.joint(joint.name, kind, parent, name, origin)
            ET.SubElement(elem, "axis", xyz=_fmt_vec(axis_j))
            lower, upper = _limits(joint, kind)
            effort = _effort(joint)
            ET.SubElement(
                elem,
                "limit",
                lower=_fmt(lower),
                upper=_fmt(upper),
                effort=_fmt(effort if effort is not None else 0.0),
                velocity=_fmt(_velocity(joint)),
            )
            ax = joint.axes[0]
            if ax.damping or ax.friction:
                ET.SubElement(
                    elem, "dynamics", damping=_fmt(ax.damping), friction=_fmt(ax.friction)
                )
            _record(joint, "tree", reversed=rev, urdf_joints=(joint.name,))
        else:
            # Ball: x, y, z of the joint frame; universal/revolute2: axis then axis2
            # (axis on the parent side). Traversed in reverse, the order is reversed.
            if joint.type == "ball":
                axes = [np.eye(3)[k] for k in range(3)]
            else:
                axes = [f_joint[:3, :3].T @ _axis_model(joint, k, f_joint) for k in range(2)]
            if rev:
                axes = [-a for a in reversed(axes)]
            names = [f"{joint.name}_{k + 1}" for k in range(len(axes))]
            chain = [parent] + [f"{joint.name}__link{k + 1}" for k in range(len(axes) - 1)] + [name]
            for k, (jname, axis_j) in enumerate(zip(names, axes, strict=True)):
                if k > 0:
                    writer.link(chain[k])  # massless link between the revolute joints
                elem = writer.joint(
                    jname, "revolute", chain[k], chain[k + 1], origin if k == 0 else np.eye(4)
                )
                ET.SubElement(elem, "axis", xyz=_fmt_vec(axis_j))
                ET.SubElement(
                    elem,
                    "limit",
                    lower=_fmt(-WIDE_REVOLUTE_LIMIT),
                    upper=_fmt(WIDE_REVOLUTE_LIMIT),
                    effort="0",
                    velocity=_fmt(default_velocity),
                )
            _record(joint, "expanded", reversed=rev, urdf_joints=tuple(names))

    # ---- link contents, in the URDF frame of each link
    for name in order:
        link = links[name]
        elem = link_elems[name]
        to_urdf = _inv(urdf_frame[name])
        if link.inertia is not None and link.inertial_pose is not None and link.mass > 0:
            inertial = ET.SubElement(elem, "inertial")
            _origin(
                inertial,
                to_urdf @ frames.resolve(link.inertial_pose, name, f"link {name!r} inertial"),
            )
            ET.SubElement(inertial, "mass", value=_fmt(link.mass))
            it = link.inertia
            ET.SubElement(
                inertial,
                "inertia",
                ixx=_fmt(it[0, 0]),
                ixy=_fmt(it[0, 1]),
                ixz=_fmt(it[0, 2]),
                iyy=_fmt(it[1, 1]),
                iyz=_fmt(it[1, 2]),
                izz=_fmt(it[2, 2]),
            )
        for tag, shapes in (("visual", link.visuals), ("collision", link.collisions)):
            for shape in shapes:
                geom = shape.geometry
                pose = frames.resolve(shape.pose, name, f"link {name!r} {tag}")
                params: dict[str, Any] = dict(geom.params) if geom else {}
                shape_kind: str | None = geom.kind if geom else None
                if shape_kind == "mesh":
                    found = _resolve_mesh(params["uri"], sdf_path, search)
                    if found is not None:
                        params["filename"] = found[0]
                        if found[1] is not None and found[1] not in package_dirs:
                            package_dirs.append(found[1])
                    elif tag == "visual":
                        box = _inertia_box(link, frames)
                        if box is None:
                            continue
                        pose, size = box
                        shape_kind, params = "box", {"size": size}
                    else:
                        continue
                if shape_kind is None:
                    continue
                out = ET.SubElement(elem, tag, name=shape.name)
                _origin(out, to_urdf @ pose)
                _geometry(out, shape_kind, params)
                if tag == "visual":
                    writer.material(out, shape.rgba)

    # ---- loop closures
    closures: list[dict[str, Any]] = []
    for joint in active:
        if joint.name in in_tree:
            continue
        if joint.type not in _CLOSABLE:
            raise _Problem(
                f"joint {joint.name!r} of type {joint.type!r} closes a loop, which the robot "
                "description cannot express (only point and frame closures); choose another "
                "root link or exclude a joint of this loop"
            )
        f_joint = frames.frame(joint.name, f"joint {joint.name!r}")
        on_parent = _inv(urdf_frame[joint.parent]) @ f_joint
        on_child = _inv(urdf_frame[joint.child]) @ f_joint
        if joint.name in frozen:
            axis_j = f_joint[:3, :3].T @ _axis_model(joint, 0, f_joint)
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            on_parent = on_parent @ _joint_motion(kind, axis_j, frozen[joint.name])
        if joint.type == "ball":
            closures.append(
                {
                    "name": joint.name,
                    "type": "point",
                    "frame_a": joint.parent,
                    "offset_a": [float(x) for x in np.round(on_parent[:3, 3], 12)],
                    "frame_b": joint.child,
                    "offset_b": [float(x) for x in np.round(on_child[:3, 3], 12)],
                }
            )
        else:
            if joint.type in _ONE_DOF and joint.name not in frozen:
                warnings.warn(
                    f"{joint.type} joint {joint.name!r} closes a loop and becomes a 'frame' "
                    "closure, which welds its two links: its motion is lost",
                    stacklevel=3,
                )
            sites = (f"{joint.name}__a", f"{joint.name}__b")
            for site, owner, placement in (
                (sites[0], joint.parent, on_parent),
                (sites[1], joint.child, on_child),
            ):
                writer.link(site)
                writer.joint(f"{site}_joint", "fixed", owner, site, placement)
            closures.append(
                {
                    "name": joint.name,
                    "type": "frame",
                    "frame_a": sites[0],
                    "offset_a": [0.0, 0.0, 0.0],
                    "frame_b": sites[1],
                    "offset_b": [0.0, 0.0, 0.0],
                }
            )
        _record(joint, "closure")

    for joint in joints.values():
        if joint.name not in records:
            _record(joint, roles.get(joint.name, "outside"))

    ET.indent(robot, space="  ")
    urdf_xml = '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
    return SdfModel(
        name=robot_name or model,
        root_link=root_link,
        urdf_xml=urdf_xml,
        closures=closures,
        joints=tuple(records[name] for name in joints),
        links=tuple(order),
        root_pose=urdf_frame[root_link],
        package_dirs=tuple(package_dirs),
    )
