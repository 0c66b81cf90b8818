"""Write step of the SDF reader: the spanning tree as URDF, the other joints as closures.

The URDF world is the frame of the root link.  The URDF frame of every other link is
the frame of the joint that attaches it in the spanning tree, so joint origins are
simple; inertials and visuals are moved accordingly.  Joint coordinates keep the SDF
sign convention (a joint traversed from its SDF child to its SDF parent has its axis
flipped), and the URDF configuration q = 0 is the configuration of the SDF file,
except for frozen joints, which sit at their frozen value.  Placements are
:class:`pinocchio.SE3`; origins are written with ``pinocchio.rpy.matrixToRpy``.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from parallel_lqr.sdf.frames import FrameGraph
from parallel_lqr.sdf.meshes import inertia_box, resolve_mesh, search_dirs
from parallel_lqr.sdf.parse import Joint, ParsedModel, SdfProblem
from parallel_lqr.sdf.records import (
    WIDE_PRISMATIC_LIMIT,
    WIDE_REVOLUTE_LIMIT,
    JointRole,
    SdfJoint,
    SdfModel,
)
from parallel_lqr.sdf.tree import CLOSABLE, ONE_DOF, Selection, SpanningTree


def _fmt(x: float) -> str:
    if abs(x) < 1e-14:
        return "0"
    return f"{x:.12g}"


def _fmt_vec(v: Iterable[float]) -> str:
    return " ".join(_fmt(float(x)) for x in v)


def joint_motion(kind: str, axis: NDArray[np.float64], value: float) -> pin.SE3:
    """Motion of a 1-DoF joint of ``kind`` about / along the unit ``axis`` by ``value``
    [rad or m]: Pinocchio's exponential map for a rotation."""
    if kind == "prismatic":
        return pin.SE3(np.eye(3), axis * value)
    return pin.SE3(pin.exp3(axis * value), np.zeros(3))


def _origin(parent: ET.Element, placement: pin.SE3) -> None:
    rpy = pin.rpy.matrixToRpy(placement.rotation)
    ET.SubElement(parent, "origin", xyz=_fmt_vec(placement.translation), rpy=_fmt_vec(rpy))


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
class _UrdfDocument:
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

    def joint(self, name: str, kind: str, parent: str, child: str, origin: pin.SE3) -> ET.Element:
        elem = ET.SubElement(self.robot, "joint", name=name, type=kind)
        _origin(elem, origin)
        ET.SubElement(elem, "parent", link=parent)
        ET.SubElement(elem, "child", link=child)
        return elem

    def limit(self, joint: ET.Element, lower: float, upper: float, effort: float, velocity: float):
        ET.SubElement(
            joint,
            "limit",
            lower=_fmt(lower),
            upper=_fmt(upper),
            effort=_fmt(effort),
            velocity=_fmt(velocity),
        )


class UrdfWriter:
    """Writes a parsed, selected SDF model and its spanning tree as URDF and closures.

    Parameters
    ----------
    model, frames, selection, tree:
        The outcome of the parse and tree steps.
    sdf_path:
        The SDF file (for meshes and the URDF's comment).
    root_link, efforts, velocities, default_velocity, robot_name, mesh_paths:
        As for :func:`~parallel_lqr.sdf.read_sdf`.
    """

    def __init__(
        self,
        model: ParsedModel,
        frames: FrameGraph,
        selection: Selection,
        tree: SpanningTree,
        *,
        sdf_path: Path,
        root_link: str,
        efforts: Mapping[str, float] | None,
        velocities: Mapping[str, float] | None,
        default_velocity: float,
        robot_name: str | None,
        mesh_paths: Sequence[str | os.PathLike[str]],
    ) -> None:
        self.model = model
        self.frames = frames
        self.selection = selection
        self.tree = tree
        self.sdf_path = sdf_path
        self.root_link = root_link
        self.efforts = dict(efforts or {})
        self.velocities = dict(velocities or {})
        self.default_velocity = default_velocity
        self.robot_name = robot_name or model.name
        self.search = search_dirs(sdf_path, mesh_paths)
        self.package_dirs: list[str] = []
        self.records: dict[str, SdfJoint] = {}
        self.urdf_frame: dict[str, pin.SE3] = {root_link: frames.frame(root_link, "root link")}
        robot = ET.Element("robot", name=self.robot_name)
        robot.append(
            ET.Comment(
                f" Generated by parallel_lqr.sdf.read_sdf from {sdf_path.name} (model "
                f"{model.name!r}, root link {root_link!r}); regenerate rather than edit. The "
                "URDF world frame is the frame of the root link. "
            )
        )
        self.doc = _UrdfDocument(robot)

    # ----------------------------------------------------------------- joint data
    def _joint_frame(self, joint: Joint) -> pin.SE3:
        return self.frames.frame(joint.name, f"joint {joint.name!r}")

    def _axis_model(self, joint: Joint, k: int, joint_frame: pin.SE3) -> NDArray[np.float64]:
        """Unit axis ``k`` of ``joint`` in the model frame."""
        if k == 0 and joint.name in self.selection.axis_overrides:
            return self.selection.axis_overrides[joint.name]
        ax = joint.axes[k]
        if ax.expressed_in and not self.model.legacy_axes:
            rot = self.frames.frame(ax.expressed_in, f"joint {joint.name!r} axis").rotation
        elif ax.in_model_frame and self.model.legacy_axes:
            rot = np.eye(3)
        else:
            rot = joint_frame.rotation
        return rot @ ax.xyz

    def _axis_local(self, joint: Joint, k: int, joint_frame: pin.SE3) -> NDArray[np.float64]:
        """Unit axis ``k`` of ``joint`` in its own joint frame."""
        return joint_frame.rotation.T @ self._axis_model(joint, k, joint_frame)

    def _limits(self, joint: Joint, kind: str) -> tuple[float, float]:
        ax = joint.axes[0]
        wide = WIDE_PRISMATIC_LIMIT if kind == "prismatic" else WIDE_REVOLUTE_LIMIT
        lower = -wide if ax.lower is None or joint.type == "continuous" else ax.lower
        upper = wide if ax.upper is None or joint.type == "continuous" else ax.upper
        if lower > upper:
            raise SdfProblem(f"joint {joint.name!r}: lower limit {lower} > upper {upper}")
        return lower, upper

    def _effort(self, joint: Joint) -> float | None:
        if joint.name in self.efforts:
            return float(self.efforts[joint.name])
        return joint.axes[0].effort if joint.axes else None

    def _velocity(self, joint: Joint) -> float:
        if joint.name in self.velocities:
            return float(self.velocities[joint.name])
        given = joint.axes[0].velocity if joint.axes else None
        return self.default_velocity if given is None else given

    def _record(self, joint: Joint, role: JointRole, **extra: Any) -> None:
        ax = joint.axes[0] if joint.axes else None
        axis = None if ax is None else self._axis_model(joint, 0, self._joint_frame(joint))
        self.records[joint.name] = SdfJoint(
            name=joint.name,
            type=joint.type,
            parent=joint.parent,
            child=joint.child,
            role=role,
            axis=axis,
            lower=ax.lower if ax else None,
            upper=ax.upper if ax else None,
            effort=self._effort(joint),
            velocity=ax.velocity if ax else None,
            damping=ax.damping if ax else 0.0,
            friction=ax.friction if ax else 0.0,
            spring_stiffness=ax.spring_stiffness if ax else 0.0,
            spring_reference=ax.spring_reference if ax else 0.0,
            frozen_value=self.selection.frozen.get(joint.name),
            **extra,
        )

    # ----------------------------------------------------------------- the tree
    def _tree_joint(self, name: str, joint: Joint, rev: bool) -> None:
        """Write the URDF joint(s) that attach link ``name`` through SDF ``joint``."""
        doc, frozen = self.doc, self.selection.frozen
        parent = joint.child if rev else joint.parent
        f_joint = self._joint_frame(joint)
        self.urdf_frame[name] = f_joint
        origin = self.urdf_frame[parent].inverse() * f_joint
        kind = "prismatic" if joint.type == "prismatic" else "revolute"
        if joint.type == "fixed":
            doc.joint(joint.name, "fixed", parent, name, origin)
            self._record(joint, "fixed", reversed=rev, urdf_joints=(joint.name,))
        elif joint.name in frozen:
            motion = joint_motion(kind, self._axis_local(joint, 0, f_joint), frozen[joint.name])
            if rev:
                motion = motion.inverse()
            # The URDF frame of the child stays the joint frame of the SDF
            # configuration, carried by the child, so its contents need no change.
            doc.joint(joint.name, "fixed", parent, name, origin * motion)
            self._record(joint, "frozen", reversed=rev, urdf_joints=(joint.name,))
        elif joint.type in ONE_DOF:
            sign = -1.0 if rev else 1.0
            elem = doc.joint(joint.name, kind, parent, name, origin)
            ET.SubElement(elem, "axis", xyz=_fmt_vec(sign * self._axis_local(joint, 0, f_joint)))
            lower, upper = self._limits(joint, kind)
            effort = self._effort(joint)
            doc.limit(
                elem, lower, upper, effort if effort is not None else 0.0, self._velocity(joint)
            )
            ax = joint.axes[0]
            if ax.damping or ax.friction:
                ET.SubElement(
                    elem, "dynamics", damping=_fmt(ax.damping), friction=_fmt(ax.friction)
                )
            self._record(joint, "tree", reversed=rev, urdf_joints=(joint.name,))
        else:
            # Ball: x, y, z of the joint frame; universal/revolute2: axis then axis2
            # (axis on the parent side). Traversed in reverse, the order is reversed.
            if joint.type == "ball":
                axes = [np.eye(3)[k] for k in range(3)]
            else:
                axes = [self._axis_local(joint, k, f_joint) for k in range(2)]
            if rev:
                axes = [-a for a in reversed(axes)]
            names = [f"{joint.name}_{k + 1}" for k in range(len(axes))]
            chain = [parent] + [f"{joint.name}__link{k + 1}" for k in range(len(axes) - 1)] + [name]
            for k, (jname, axis_j) in enumerate(zip(names, axes, strict=True)):
                if k > 0:
                    doc.link(chain[k])  # massless link between the revolute joints
                placement = origin if k == 0 else pin.SE3.Identity()
                elem = doc.joint(jname, "revolute", chain[k], chain[k + 1], placement)
                ET.SubElement(elem, "axis", xyz=_fmt_vec(axis_j))
                doc.limit(
                    elem, -WIDE_REVOLUTE_LIMIT, WIDE_REVOLUTE_LIMIT, 0.0, self.default_velocity
                )
            self._record(joint, "expanded", reversed=rev, urdf_joints=tuple(names))

    def _link_contents(self, name: str, elem: ET.Element) -> None:
        """Inertial, visuals and collisions of link ``name``, in its URDF frame."""
        link = self.model.links[name]
        to_urdf = self.urdf_frame[name].inverse()
        if link.inertia is not None and link.inertial_pose is not None and link.mass > 0:
            inertial = ET.SubElement(elem, "inertial")
            pose = self.frames.resolve(link.inertial_pose, name, f"link {name!r} inertial")
            _origin(inertial, to_urdf * pose)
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
                pose = self.frames.resolve(shape.pose, name, f"link {name!r} {tag}")
                params: dict[str, Any] = dict(geom.params) if geom else {}
                shape_kind: str | None = geom.kind if geom else None
                if shape_kind == "mesh":
                    found = resolve_mesh(params["uri"], self.sdf_path, self.search)
                    if found is not None:
                        params["filename"] = found[0]
                        if found[1] is not None and found[1] not in self.package_dirs:
                            self.package_dirs.append(found[1])
                    elif tag == "visual":
                        box = inertia_box(link, self.frames)
                        if box is None:
                            continue
                        pose, size = box
                        shape_kind, params = "box", {"size": size}
                    else:
                        continue
                if shape_kind is None:
                    continue
                out = ET.SubElement(elem, tag, name=shape.name)
                _origin(out, to_urdf * pose)
                _geometry(out, shape_kind, params)
                if tag == "visual":
                    self.doc.material(out, shape.rgba)

    # ----------------------------------------------------------------- closures
    def _closure(self, joint: Joint) -> dict[str, Any]:
        """The loop closure of a joint left out of the tree (sites added for frames)."""
        if joint.type not in CLOSABLE:
            raise SdfProblem(
                f"joint {joint.name!r} of type {joint.type!r} closes a loop, which the robot "
                "description cannot express (only point and frame closures); choose another "
                "root link or exclude a joint of this loop"
            )
        frozen = self.selection.frozen
        f_joint = self._joint_frame(joint)
        on_parent = self.urdf_frame[joint.parent].inverse() * f_joint
        on_child = self.urdf_frame[joint.child].inverse() * f_joint
        if joint.name in frozen:
            kind = "prismatic" if joint.type == "prismatic" else "revolute"
            axis_j = self._axis_local(joint, 0, f_joint)
            on_parent = on_parent * joint_motion(kind, axis_j, frozen[joint.name])
        self._record(joint, "closure")
        if joint.type == "ball":
            return {
                "name": joint.name,
                "type": "point",
                "frame_a": joint.parent,
                "offset_a": [float(x) for x in np.round(on_parent.translation, 12)],
                "frame_b": joint.child,
                "offset_b": [float(x) for x in np.round(on_child.translation, 12)],
            }
        if joint.type in ONE_DOF and joint.name not in frozen:
            warnings.warn(
                f"{joint.type} joint {joint.name!r} closes a loop and becomes a 'frame' "
                "closure, which welds its two links: its motion is lost",
                stacklevel=5,
            )
        sites = (f"{joint.name}__a", f"{joint.name}__b")
        for site, owner, placement in (
            (sites[0], joint.parent, on_parent),
            (sites[1], joint.child, on_child),
        ):
            self.doc.link(site)
            self.doc.joint(f"{site}_joint", "fixed", owner, site, placement)
        return {
            "name": joint.name,
            "type": "frame",
            "frame_a": sites[0],
            "offset_a": [0.0, 0.0, 0.0],
            "frame_b": sites[1],
            "offset_b": [0.0, 0.0, 0.0],
        }

    # ----------------------------------------------------------------- all
    def write(self) -> SdfModel:
        """The URDF document, the closures and the role of every joint."""
        order = self.tree.order
        link_elems: dict[str, ET.Element] = {}
        for name in order:
            link_elems[name] = self.doc.link(name)
            if name != self.root_link:
                joint, rev = self.tree.parent_joint[name]
                self._tree_joint(name, joint, rev)
        for name in order:
            self._link_contents(name, link_elems[name])
        closures = []
        for joint in self.tree.closing(self.selection):  # a loop: the warning's stacklevel
            closures.append(self._closure(joint))
        for joint in self.model.joints.values():
            if joint.name not in self.records:
                self._record(joint, self.selection.roles.get(joint.name, "outside"))

        robot = self.doc.robot
        ET.indent(robot, space="  ")
        urdf_xml = '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
        return SdfModel(
            name=self.robot_name,
            root_link=self.root_link,
            urdf_xml=urdf_xml,
            closures=closures,
            joints=tuple(self.records[name] for name in self.model.joints),
            links=tuple(order),
            root_pose=self.urdf_frame[self.root_link].homogeneous,
            package_dirs=tuple(self.package_dirs),
        )
