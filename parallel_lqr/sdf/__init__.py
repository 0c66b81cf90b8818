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
file, and it refuses documents that declare XML entities.  Its steps are modules:
:mod:`~parallel_lqr.sdf.parse` (XML to records), :mod:`~parallel_lqr.sdf.frames`
(poses in the model frame), :mod:`~parallel_lqr.sdf.tree` (the selected joints and
the spanning tree), :mod:`~parallel_lqr.sdf.write` (URDF and closures, with
:mod:`~parallel_lqr.sdf.meshes`), and :mod:`~parallel_lqr.sdf.reader`
(:func:`read_sdf`); the rigid-body maths is Pinocchio's (``SE3``, ``rpy``,
``exp3``, ``Quaternion``).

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

from parallel_lqr.sdf.reader import read_sdf
from parallel_lqr.sdf.records import (
    WIDE_PRISMATIC_LIMIT,
    WIDE_REVOLUTE_LIMIT,
    JointRole,
    SdfJoint,
    SdfModel,
)

__all__ = [
    "WIDE_PRISMATIC_LIMIT",
    "WIDE_REVOLUTE_LIMIT",
    "JointRole",
    "SdfJoint",
    "SdfModel",
    "read_sdf",
]
