"""Joint replacements: ball (spherical), universal and locked joints on a URDF tree.

URDF has no ball or universal joint, so a description names URDF joints to
replace, with the semantics of Gepetto's *example-parallel-robots* loader
(``example_parallel_robots/loader_tools.py``, read for this module):

``spherical``
    Pinocchio's spherical joint at the URDF joint's placement (nq 4, a unit
    quaternion; nv 3, the angular velocity in the joint frame).  The URDF
    axis is ignored.
``universal_AB`` (A, B in x, y, z)
    Two revolute joints about the axes A then B of the URDF joint frame,
    at the same point, named ``<joint>_A`` and ``<joint>_B`` (the letters
    upper case, as Gepetto writes them); the child link hangs on the second,
    the first carries no mass, and every frame that was attached to the URDF
    joint moves to ``<joint>_B``.
``fixed``
    The joint is locked at its URDF zero (it keeps its frame, as a fixed
    joint).

The native YAML key is ``joint_types: {joint: spherical | universal_xy | ... |
fixed}``; Gepetto's dialect writes ``joint_name: [...]`` and ``joint_type:
[SPHERICAL | UJOINT_XY | ... | FIXED]``, which :mod:`parallel_lqr.description`
maps onto the same names.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

UNIVERSAL_TYPES = tuple(
    f"universal_{a}{b}" for a in "xyz" for b in "xyz" if a != b
)  # universal_xy, universal_xz, ...
JOINT_TYPES = ("spherical", "fixed", *UNIVERSAL_TYPES)
"""Names accepted as replacement joint types."""

_REVOLUTE = {"x": pin.JointModelRX, "y": pin.JointModelRY, "z": pin.JointModelRZ}


UNITS: dict[str, dict[str, str]] = {
    "revolute": {
        "position": "rad",
        "velocity": "rad/s",
        "acceleration": "rad/s^2",
        "effort": "N m",
    },
    "prismatic": {"position": "m", "velocity": "m/s", "acceleration": "m/s^2", "effort": "N"},
}
"""Units of a joint's coordinate, rate, acceleration and generalized force, by joint kind.
A ball joint's rotation vector and angular velocity take the revolute units."""


def joint_kind(joint: pin.JointModel) -> str:
    """``"prismatic"`` for Pinocchio's prismatic joints, ``"revolute"`` otherwise
    (revolute, unbounded revolute, spherical: their coordinates are angles)."""
    name = joint.shortname()
    return "prismatic" if name.startswith("JointModelP") else "revolute"


def unit_label(units: tuple[str, ...] | list[str]) -> str:
    """One label for quantities in several units: ``rad``, or ``rad | m`` when mixed."""
    seen = list(dict.fromkeys(units))
    return " | ".join(seen)


def format_quantity(values, units, digits: int = 4) -> str:
    """``[1.2, 3.4] N m`` when every value has the same unit, else ``[1.2 N, 3.4 N m]``;
    values at rounding level (below 1e-9 of the largest) print as 0."""
    vals = np.asarray(values, dtype=float).ravel()
    units = tuple(units)
    scale = float(np.abs(vals).max()) if vals.size else 0.0
    vals = np.where(np.abs(vals) <= 1e-9 * max(scale, 1.0), 0.0, vals) + 0.0
    if len(set(units)) <= 1:
        suffix = f" {units[0]}" if units else ""
        return "[" + ", ".join(f"{v:.{digits}g}" for v in vals) + "]" + suffix
    return "[" + ", ".join(f"{v:.{digits}g} {u}" for v, u in zip(vals, units, strict=True)) + "]"


def universal_names(joint: str, kind: str) -> tuple[str, str]:
    """Names of the two revolute joints that replace ``joint`` as a universal joint."""
    a, b = kind[-2:]
    return f"{joint}_{a.upper()}", f"{joint}_{b.upper()}"


def replace_joints(model: pin.Model, joint_types: Mapping[str, str]) -> pin.Model:
    """A copy of ``model`` with the joints named in ``joint_types`` replaced.

    Parameters
    ----------
    model:
        The tree built from the URDF.
    joint_types:
        Joint name -> one of :data:`JOINT_TYPES`.  Names are checked by the
        caller (:mod:`parallel_lqr.robot`).

    Returns
    -------
    pin.Model
        The new tree; gravity, limits of unchanged joints and every frame are
        carried over (frames of a universal joint move to its second revolute).
    """
    if not joint_types:
        return model
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    # which new joint a frame attached to old joint i hangs on, by name
    carrier: dict[int, str] = {0: "universe"}
    locked: list[str] = []
    for i in range(1, model.njoints):
        name = model.names[i]
        parent = new.getJointId(carrier[model.parents[i]])
        placement = model.jointPlacements[i]
        kind = joint_types.get(name)
        old = model.joints[i]
        if kind == "spherical":
            jid = new.addJoint(parent, pin.JointModelSpherical(), placement, name)
        elif kind is not None and kind.startswith("universal_"):
            first, second = universal_names(name, kind)
            a, b = kind[-2:]
            mid = new.addJoint(parent, _REVOLUTE[a](), placement, first)
            jid = new.addJoint(mid, _REVOLUTE[b](), pin.SE3.Identity(), second)
            name = second
        else:
            jid = new.addJoint(
                parent,
                old,
                placement,
                name,
                model.effortLimit[old.idx_v : old.idx_v + old.nv],
                model.velocityLimit[old.idx_v : old.idx_v + old.nv],
                model.lowerPositionLimit[old.idx_q : old.idx_q + old.nq],
                model.upperPositionLimit[old.idx_q : old.idx_q + old.nq],
            )
            if kind == "fixed":
                locked.append(name)
        new.appendBodyToJoint(jid, model.inertias[i], pin.SE3.Identity())
        carrier[i] = name
    frame_ids = {0: 0}
    for fid in range(1, model.nframes):
        frame = model.frames[fid]
        old_joint = frame.parentJoint
        kind = joint_types.get(model.names[old_joint]) if old_joint else None
        parent_frame = frame_ids.get(frame.parentFrame, 0)
        if (
            frame.type == pin.FrameType.JOINT
            and frame.name == model.names[old_joint]
            and kind is not None
            and kind.startswith("universal_")
        ):
            # the URDF joint's own frame becomes one joint frame per revolute
            first, second = universal_names(frame.name, kind)
            for jname in (first, second):
                jf = pin.Frame(
                    jname, new.getJointId(jname), parent_frame, pin.SE3.Identity(), frame.type
                )
                frame_ids[fid] = new.addFrame(jf, False)
            continue
        copy = pin.Frame(
            frame.name,
            new.getJointId(carrier[old_joint]),
            parent_frame,
            frame.placement,
            frame.type,
            frame.inertia,
        )
        frame_ids[fid] = new.addFrame(copy, False)
    if locked:
        ids = [new.getJointId(n) for n in locked]
        new = pin.buildReducedModel(new, ids, pin.neutral(new))
    return new


def random_configuration(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """A random configuration: angles in [-pi, pi] within the limits, uniform quaternions."""
    q = pin.neutral(model)
    for joint in model.joints[1:]:
        iq = joint.idx_q
        if joint.nq == 1:
            low = max(float(model.lowerPositionLimit[iq]), -np.pi)
            high = min(float(model.upperPositionLimit[iq]), np.pi)
            if not high > low:
                low, high = -np.pi, np.pi
            q[iq] = rng.uniform(low, high)
        else:
            quat = rng.standard_normal(joint.nq)
            q[iq : iq + joint.nq] = quat / np.linalg.norm(quat)
    return q
