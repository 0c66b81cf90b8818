"""MJCF text for a robot: its Pinocchio tree, loop closures and actuators, at full precision.

The model is written from the robot's Pinocchio model (not from the URDF), so
every description the package reads (URDF, SDF, replaced joints) comes out the
same way, and MuJoCo's dynamics equal Pinocchio's to rounding.

Bodies.  One MuJoCo body per moving Pinocchio joint, carrying that joint's
inertia (Pinocchio has already merged the links fixed to it).  MuJoCo rejects
massless moving bodies, so a massless link whose joint has exactly one child
joint (the middle of a universal joint, a Cartesian guide) is absorbed into
the child's body: MuJoCo applies the joints of one body in order, each about
its own anchor and axis in the current body frame, which composes to exactly
the Pinocchio chain when joint ``i`` is written at ``D_i = C_r^-1 C_i`` with
``C_i = P_2 ... P_i`` the product of the chain's joint placements (``r`` the
chain's reference joint: its ball joint if it has one, else its last joint).
Links fixed to a body (end effectors, loads) become jointless massless child
bodies, so they keep their names in MuJoCo.

Closures.  A point closure is a ``connect`` between two sites, a frame closure
a ``weld`` between two sites (their frames coincide); solref/solimp from the
options.  Actuators are ``motor`` s with gear 1 on the actuated joints, in the
package's action order.  Floats are written with ``repr`` (17 significant
digits), never MuJoCo's 6-digit ``mj_saveLastXML``.

Quaternions: MJCF writes (w, x, y, z); Pinocchio stores (x, y, z, w).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from parallel_lqr.errors import MujocoError
from parallel_lqr.files import check_output, write_file
from parallel_lqr.mujoco.options import MujocoOptions

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

MESH_SUFFIXES = (".stl", ".obj", ".msh")
"""Mesh files MuJoCo reads; other visual meshes are left out with a comment."""

_AXES = {
    "X": np.array([1.0, 0.0, 0.0]),
    "Y": np.array([0.0, 1.0, 0.0]),
    "Z": np.array([0.0, 0.0, 1.0]),
}


@dataclass(frozen=True)
class JointMap:
    """Where one Pinocchio joint sits in MuJoCo.

    Attributes
    ----------
    name:
        The Pinocchio joint name.
    kind:
        ``"hinge"``, ``"slide"``, ``"ball"`` or ``"universal"`` (two hinges).
    mujoco_names:
        The MuJoCo joint name(s) written for it.
    idx_q, idx_v, nq, nv:
        Its slice in Pinocchio's configuration and velocity.
    """

    name: str
    kind: str
    mujoco_names: tuple[str, ...]
    idx_q: int
    idx_v: int
    nq: int
    nv: int


@dataclass(frozen=True)
class FrameAnchor:
    """A Pinocchio frame as a point of a MuJoCo body: body name and local placement."""

    body: str
    placement: pin.SE3


@dataclass
class Mjcf:
    """An MJCF document for a robot and how its parts map to the package's.

    Attributes
    ----------
    xml:
        The MJCF text.
    joints:
        One :class:`JointMap` per moving Pinocchio joint, in Pinocchio order.
    actuators:
        MuJoCo actuator names, in the order of the package's action u.
    anchors:
        Pinocchio frame id -> :class:`FrameAnchor`, for every frame whose
        body is a MuJoCo body (forces are applied there).
    absorbed:
        Names of the massless joints written into their child's body.
    """

    xml: str
    joints: list[JointMap]
    actuators: tuple[str, ...]
    anchors: dict[int, FrameAnchor] = field(default_factory=dict)
    absorbed: tuple[str, ...] = ()

    def save(self, path: str | Path) -> Path:
        """Write the MJCF text to ``path`` (an ``.xml`` file), atomically."""
        return write_file(check_output(path, "MJCF file"), self.xml, "MJCF file")


def robot_mjcf(
    robot: ParallelRobot,
    options: MujocoOptions | None = None,
    *,
    visual_model: pin.GeometryModel | None = None,
    timestep: float = 1e-3,
) -> Mjcf:
    """Write the MJCF of a robot.

    Parameters
    ----------
    robot:
        The robot (its Pinocchio model, closures, actuated joints, gravity).
    options:
        Softness, damping, friction loss, armature, delay, integrator
        (default :class:`MujocoOptions`).
    visual_model:
        Shapes to draw (``parallel_lqr.viewer.load_visual_model``); none by
        default, since the dynamics do not need them.
    timestep:
        MuJoCo step [s] when ``options.timestep`` is not set.

    Raises
    ------
    MujocoError
        A joint type MuJoCo cannot represent exactly, a massless link that
        cannot be absorbed, a moving body with a degenerate inertia, or an
        unknown joint name in the options.
    """
    options = options or MujocoOptions()
    writer = _Writer(robot, options, visual_model, options.timestep or timestep)
    return writer.write()


def qpos_values(q: np.ndarray, order: list[str], by_name: dict[str, JointMap]) -> list[float]:
    """MuJoCo qpos (joints in ``order``) from a Pinocchio configuration ``q``."""
    out: list[float] = []
    for name in order:
        joint = by_name[name]
        if joint.kind == "ball":
            x, y, z, w = q[joint.idx_q : joint.idx_q + 4]
            out += [w, x, y, z]
        else:
            out.append(q[joint.idx_q + joint.mujoco_names.index(name)])
    return out


# ----------------------------------------------------------------------------- helpers
def _num(x: float) -> str:
    value = float(x)
    if value == 0.0:
        return "0"
    return repr(value)


def _vec(values: np.ndarray | list[float] | tuple[float, ...]) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float).ravel())


def _quat(rotation: np.ndarray) -> str:
    q = pin.Quaternion(np.asarray(rotation, dtype=float)).normalized()
    return _vec([q.w, q.x, q.y, q.z])


def _place(element: ET.Element, placement: pin.SE3) -> None:
    if np.any(placement.translation != 0):
        element.set("pos", _vec(placement.translation))
    if not np.array_equal(placement.rotation, np.eye(3)):
        element.set("quat", _quat(placement.rotation))


def _joint_kind(joint: pin.JointModel) -> tuple[str, list[np.ndarray]]:
    """MuJoCo kind of a Pinocchio joint and its axes in the joint frame."""
    short = joint.shortname()
    if hasattr(joint, "extract"):  # the variant wrapper hides the concrete joint's axes
        joint = joint.extract()
    if short in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return "hinge", [_AXES[short[-1]]]
    if short in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return "slide", [_AXES[short[-1]]]
    if short == "JointModelRevoluteUnaligned":
        return "hinge", [np.asarray(joint.axis, dtype=float)]
    if short == "JointModelPrismaticUnaligned":
        return "slide", [np.asarray(joint.axis, dtype=float)]
    if short == "JointModelSpherical":
        return "ball", []
    if short == "JointModelUniversal":
        return "universal", [np.asarray(joint.axis1, dtype=float), np.asarray(joint.axis2)]
    raise MujocoError(
        f"joint type {short} has no exact MuJoCo counterpart here; supported: revolute, "
        "prismatic, fixed, spherical (ball) and universal joints"
    )


class _Writer:
    def __init__(
        self,
        robot: ParallelRobot,
        options: MujocoOptions,
        visual_model: pin.GeometryModel | None,
        timestep: float,
    ) -> None:
        self.robot = robot
        self.model = robot.model
        self.options = options
        self.visual_model = visual_model
        self.timestep = timestep
        unknown = options.unknown_joints(set(robot.joint_names))
        if unknown:
            raise MujocoError(
                f"MuJoCo options name unknown joint(s) {', '.join(unknown)}; "
                f"joints are: {', '.join(robot.joint_names)}"
            )

    # ---------------------------------------------------------------- layout
    def _chains(self) -> tuple[dict[int, list[int]], dict[int, int]]:
        """Body joint -> its chain of joints (massless ones first); joint -> body joint."""
        model = self.model
        children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
        for j in range(1, model.njoints):
            children[model.parents[j]].append(j)
        massless = {j for j in range(1, model.njoints) if model.inertias[j].mass <= 0.0}
        for j in massless:
            if len(children[j]) != 1 or np.any(model.inertias[j].inertia != 0):
                raise MujocoError(
                    f"joint {model.names[j]!r} moves a massless link with "
                    f"{len(children[j])} child joint(s); MuJoCo rejects massless moving "
                    "bodies, and such a link can be absorbed exactly only into a single child"
                )
        chains: dict[int, list[int]] = {}
        owner: dict[int, int] = {0: 0}
        for j in range(1, model.njoints):
            if j in massless:
                continue
            chain = [j]
            while chain[0] != 0 and model.parents[chain[0]] in massless:
                chain.insert(0, model.parents[chain[0]])
            inertia = model.inertias[j]
            eig = np.linalg.eigvalsh(inertia.inertia)
            if eig.min() <= 1e-14 * max(1.0, eig.max()):
                raise MujocoError(
                    f"the body moved by joint {model.names[j]!r} has principal inertias "
                    f"{eig.tolist()} kg m^2; MuJoCo needs every moving body to have positive "
                    "inertia (a point mass on its own joint cannot be written exactly)"
                )
            chains[j] = chain
            for i in chain:
                owner[i] = j
        return chains, owner

    def write(self) -> Mjcf:
        model, robot, options = self.model, self.robot, self.options
        chains, owner = self._chains()
        self.owner = owner
        # D_i for every joint: its placement in its MuJoCo body's frame (identity at r)
        self.offset: dict[int, pin.SE3] = {0: pin.SE3.Identity()}
        # E: MuJoCo body frame of body joint k = Pinocchio frame of k times E
        self.body_offset: dict[int, pin.SE3] = {0: pin.SE3.Identity()}
        head_placement: dict[int, pin.SE3] = {}
        kinds: dict[int, tuple[str, list[np.ndarray]]] = {}
        for k, chain in chains.items():
            cum = [pin.SE3.Identity()]
            for i in chain[1:]:
                cum.append(cum[-1] * model.jointPlacements[i])
            for i in chain:
                kinds[i] = _joint_kind(model.joints[i])
            balls = [n for n, i in enumerate(chain) if kinds[i][0] == "ball"]
            if len(balls) > 1:
                raise MujocoError(
                    f"joints {', '.join(model.names[chain[n]] for n in balls)} are two ball "
                    "joints around massless links; MuJoCo cannot write them in one body"
                )
            r = balls[0] if balls else len(chain) - 1
            for n, i in enumerate(chain):
                self.offset[i] = pin.SE3.Identity() if n == r else cum[r].inverse() * cum[n]
            self.body_offset[k] = (
                pin.SE3.Identity() if r == len(chain) - 1 else cum[-1].inverse() * cum[r]
            )
            head_placement[k] = model.jointPlacements[chain[0]] * cum[r]

        root = ET.Element("mujoco", model=robot.name)
        ET.SubElement(
            root,
            "compiler",
            angle="radian",
            inertiafromgeom="false",
            balanceinertia="false",
            boundmass="0",
            boundinertia="0",
            autolimits="true",
        )
        opt = ET.SubElement(
            root,
            "option",
            timestep=_num(self.timestep),
            integrator=options.integrator,
            gravity=_vec(model.gravity.linear),
            tolerance=_num(options.solver_tolerance),
            iterations="100",
            jacobian="dense",
        )
        if not options.contacts:
            ET.SubElement(opt, "flag", contact="disable")
        ET.SubElement(root, "visual").append(ET.Element("global", offwidth="1280", offheight="960"))
        self.asset = ET.SubElement(root, "asset")
        self.meshes: dict[tuple[str, str], str] = {}
        world = ET.SubElement(root, "worldbody")
        ET.SubElement(
            world, "light", pos="0 0 3", dir="0 0 -1", directional="true", diffuse="0.8 0.8 0.8"
        )
        self.bodies: dict[int, ET.Element] = {0: world}
        self.body_names: dict[int, str] = {0: "world"}
        joint_maps: dict[int, JointMap] = {}
        used_names = {"world"}
        for k in sorted(chains):  # parents have smaller indices than their children
            chain = chains[k]
            parent = owner[model.parents[chain[0]]]
            placement = self.body_offset[parent].inverse() * head_placement[k]
            name = self._body_name(k, used_names)
            body = ET.SubElement(self.bodies[parent], "body", name=name)
            _place(body, placement)
            self._inertial(body, k)
            for i in chain:
                joint_maps[i] = self._joints(body, i, kinds[i])
            self.bodies[k] = body
            self.body_names[k] = name
        anchors = self._frames(used_names)
        self._sites_and_equalities(root)
        self._geoms()
        actuators = self._actuators(root)
        self._keyframes(root, joint_maps)
        if not len(self.asset):
            root.remove(self.asset)
        ET.indent(root)
        xml = ET.tostring(root, encoding="unicode")
        header = (
            f"<!-- {robot.name}: written by parallel_lqr from {robot.description.path.name}, "
            "full precision. Joint order and units as in the package; quaternions (w, x, y, z). "
            "-->\n"
        )
        return Mjcf(
            xml=header + xml + "\n",
            joints=[joint_maps[j] for j in range(1, model.njoints)],
            actuators=actuators,
            anchors=anchors,
            absorbed=tuple(model.names[j] for j in sorted(owner) if j and owner[j] != j),
        )

    def _body_name(self, k: int, used: set[str]) -> str:
        """The URDF link moved by joint k (a BODY frame at its origin), else the joint's name."""
        model = self.model
        for frame in model.frames:
            if (
                frame.type == pin.FrameType.BODY
                and frame.parentJoint == k
                and frame.placement.isIdentity()
                and frame.name not in used
            ):
                used.add(frame.name)
                return frame.name
        name = model.names[k]
        while name in used:
            name += "_"
        used.add(name)
        return name

    def _inertial(self, body: ET.Element, k: int) -> None:
        inertia = self.model.inertias[k]
        local = self.body_offset[k].inverse()  # Pinocchio joint frame -> MuJoCo body frame
        com = local.act(inertia.lever)
        rot = local.rotation @ inertia.inertia @ local.rotation.T
        ET.SubElement(
            body,
            "inertial",
            pos=_vec(com),
            mass=_num(inertia.mass),
            fullinertia=_vec([rot[0, 0], rot[1, 1], rot[2, 2], rot[0, 1], rot[0, 2], rot[1, 2]]),
        )

    def _joints(self, body: ET.Element, i: int, kind: tuple[str, list[np.ndarray]]) -> JointMap:
        model, options = self.model, self.options
        name = model.names[i]
        joint = model.joints[i]
        d = self.offset[i]
        attrs = {
            "damping": options.joint_value("damping", name),
            "frictionloss": options.joint_value("frictionloss", name),
            "armature": options.joint_value("armature", name),
        }
        kind_name, axes = kind
        names: list[str]
        if kind_name == "ball":
            if not np.array_equal(d.rotation, np.eye(3)):  # cannot happen: r is the ball
                raise MujocoError(f"ball joint {name!r} needs a rotated frame in MuJoCo")
            names = [name]
            element = ET.SubElement(body, "joint", name=name, type="ball", limited="false")
            if np.any(d.translation != 0):
                element.set("pos", _vec(d.translation))
            elements = [element]
        else:
            names = [name] if len(axes) == 1 else [f"{name}:1", f"{name}:2"]
            elements = []
            for jname, axis in zip(names, axes, strict=True):
                element = ET.SubElement(
                    body,
                    "joint",
                    name=jname,
                    type="slide" if kind_name == "slide" else "hinge",
                    axis=_vec(d.rotation @ axis),
                    limited="false",
                )
                if np.any(d.translation != 0):
                    element.set("pos", _vec(d.translation))
                elements.append(element)
        for element in elements:
            for key, value in attrs.items():
                if value:
                    element.set(key, _num(value))
        return JointMap(
            name, kind_name, tuple(names), int(joint.idx_q), int(joint.idx_v), joint.nq, joint.nv
        )

    def _local(self, parent_joint: int, placement: pin.SE3) -> tuple[int, pin.SE3]:
        """MuJoCo body (its body joint) and local placement of a placement on a joint."""
        return self.owner[parent_joint], self.offset[parent_joint] * placement

    def _frames(self, used: set[str]) -> dict[int, FrameAnchor]:
        """Links fixed to a body become jointless child bodies; every frame gets an anchor."""
        model = self.model
        anchors: dict[int, FrameAnchor] = {}
        named = set(self.body_names.values())
        for fid, frame in enumerate(model.frames):
            j = frame.parentJoint
            if j and self.owner[j] != j:
                continue  # on an absorbed massless link: no exact MuJoCo point
            body, local = self._local(j, frame.placement)
            anchors[fid] = FrameAnchor(self.body_names[body], local)
            if frame.type != pin.FrameType.BODY or frame.name in named:
                continue
            element = ET.SubElement(self.bodies[body], "body", name=frame.name)
            _place(element, local)
            named.add(frame.name)
            used.add(frame.name)
        return anchors

    def _sites_and_equalities(self, root: ET.Element) -> None:
        model, options = self.model, self.options
        if not self.robot.closures:
            return
        equality = ET.SubElement(root, "equality")
        for closure in self.robot.closures:
            sites = []
            for fid in (closure.frame_a, closure.frame_b):
                frame = model.frames[fid]
                j = frame.parentJoint
                if j and self.owner[j] != j:
                    raise MujocoError(
                        f"closure {closure.spec.name!r} is on the massless link of joint "
                        f"{model.names[j]!r}, which MuJoCo cannot keep as a body"
                    )
                body, local = self._local(j, frame.placement)
                site = ET.SubElement(self.bodies[body], "site", name=frame.name, size="0.01")
                _place(site, local)
                sites.append(frame.name)
            ET.SubElement(
                equality,
                "connect" if closure.spec.type == "point" else "weld",
                name=closure.spec.name,
                site1=sites[0],
                site2=sites[1],
                solref=_vec(options.solref),
                solimp=_vec(options.solimp),
            )

    def _actuators(self, root: ET.Element) -> tuple[str, ...]:
        model, options = self.model, self.options
        actuator = ET.SubElement(root, "actuator")
        names = []
        for name in self.robot.actuated_names:
            jid = model.getJointId(name)
            element = ET.SubElement(actuator, "motor", name=name, joint=name, gear="1")
            effort = float(model.effortLimit[model.joints[jid].idx_v])
            if options.ctrl_limited and np.isfinite(effort) and effort > 0:
                element.set("ctrlrange", _vec([-effort, effort]))
            else:
                element.set("ctrllimited", "false")
            if options.actuator_delay > 0:
                steps = int(np.ceil(options.actuator_delay / self.timestep - 1e-9))
                element.set("delay", _num(options.actuator_delay))
                element.set("nsample", str(steps + 2))
            names.append(name)
        return tuple(names)

    def _keyframes(self, root: ET.Element, joint_maps: dict[int, JointMap]) -> None:
        """The description's poses (assembled) as keyframes, in MuJoCo's qpos order."""
        if not self.robot.pose_names:
            return
        by_name = {n: m for m in joint_maps.values() for n in m.mujoco_names}
        order = [j.get("name") for j in root.find("worldbody").iter("joint")]
        keyframe = ET.SubElement(root, "keyframe")
        for pose in self.robot.pose_names:
            q = self.robot.pose(pose)
            ET.SubElement(keyframe, "key", name=pose, qpos=_vec(qpos_values(q, order, by_name)))

    def _geoms(self) -> None:
        if self.visual_model is None:
            return
        for g in self.visual_model.geometryObjects:
            body, local = self._local(g.parentJoint, g.placement)
            geometry = g.geometry
            kind = type(geometry).__name__
            attrs: dict[str, str] = {"name": g.name, "contype": "0", "conaffinity": "0"}
            if not self.options.contacts:
                attrs["group"] = "1"
            else:
                attrs.pop("contype")
                attrs.pop("conaffinity")
            if kind == "Box":
                attrs.update(type="box", size=_vec(geometry.halfSide))
            elif kind == "Sphere":
                attrs.update(type="sphere", size=_num(geometry.radius))
            elif kind == "Cylinder":
                attrs.update(type="cylinder", size=_vec([geometry.radius, geometry.halfLength]))
            elif kind == "Capsule":
                attrs.update(type="capsule", size=_vec([geometry.radius, geometry.halfLength]))
            elif g.meshPath and Path(g.meshPath).suffix.lower() in MESH_SUFFIXES:
                key = (g.meshPath, _vec(g.meshScale))
                if key not in self.meshes:
                    mesh_name = f"mesh{len(self.meshes)}_{Path(g.meshPath).stem}"
                    ET.SubElement(
                        self.asset,
                        "mesh",
                        name=mesh_name,
                        file=str(Path(g.meshPath).resolve()),
                        scale=key[1],
                    )
                    self.meshes[key] = mesh_name
                attrs.update(type="mesh", mesh=self.meshes[key])
            else:
                self.bodies[body].append(
                    ET.Comment(f" visual {g.name}: {kind} {g.meshPath} not drawn by MuJoCo ")
                )
                continue
            attrs["rgba"] = " ".join(f"{c:.4g}" for c in g.meshColor)  # a colour, not a length
            element = ET.SubElement(self.bodies[body], "geom", attrs)
            _place(element, local)
