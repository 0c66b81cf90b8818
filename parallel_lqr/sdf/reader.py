"""The SDF reader's entry point: parse, tree, write.

:func:`read_sdf` parses the file (:mod:`~parallel_lqr.sdf.parse`), resolves its
frames (:mod:`~parallel_lqr.sdf.frames`), selects the joints and grows the spanning
tree (:mod:`~parallel_lqr.sdf.tree`), and writes the URDF and the loop closures
(:mod:`~parallel_lqr.sdf.write`).  Problems found on the way are reported as
:class:`~parallel_lqr.errors.RobotDescriptionError` naming the file.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from parallel_lqr.errors import RobotDescriptionError
from parallel_lqr.sdf.frames import FrameGraph
from parallel_lqr.sdf.parse import SdfProblem, parse_model
from parallel_lqr.sdf.records import SdfModel
from parallel_lqr.sdf.tree import select, spanning_tree
from parallel_lqr.sdf.write import UrdfWriter


def _as_description_error(function: Callable[..., SdfModel]) -> Callable[..., SdfModel]:
    """Report the reader's internal problems as RobotDescriptionError naming the file."""

    @functools.wraps(function)
    def wrapper(path: str | os.PathLike[str], *args: Any, **kwargs: Any) -> SdfModel:
        try:
            return function(path, *args, **kwargs)
        except SdfProblem as problem:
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
    model = parse_model(sdf_path, model_name)
    selection = select(
        model,
        sdf_path.name,
        root_link=root_link,
        include=include,
        exclude_joints=exclude_joints,
        freeze=freeze,
        efforts=efforts,
        velocities=velocities,
        axis_overrides=axis_overrides,
    )
    tree = spanning_tree(selection, root_link)
    writer = UrdfWriter(
        model,
        FrameGraph.of(model),
        selection,
        tree,
        sdf_path=sdf_path,
        root_link=root_link,
        efforts=efforts,
        velocities=velocities,
        default_velocity=default_velocity,
        robot_name=robot_name,
        mesh_paths=mesh_paths,
    )
    return writer.write()
