"""What the SDF reader returns: the URDF tree, the loop closures, and every joint's role."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from parallel_lqr.errors import RobotDescriptionError

JointRole = Literal["tree", "expanded", "fixed", "frozen", "closure", "excluded", "outside"]

#: Limits written for revolute joints that have none in the SDF [rad].
WIDE_REVOLUTE_LIMIT: float = 2.0 * math.pi
#: Limits written for prismatic joints that have none in the SDF [m].
WIDE_PRISMATIC_LIMIT: float = 1.0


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
