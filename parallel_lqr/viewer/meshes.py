"""Visual geometry of a robot from its URDF, with every mesh file found first.

Mesh file names (``package://pkg/...``, ``file://...``, relative or absolute) are
resolved as installed packages first, then with yourdfpy's rules, so that a missing
mesh is reported by name before Pinocchio is asked to build anything.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin
from yourdfpy import filename_handler_magic

from parallel_lqr.description import resolve_package_path
from parallel_lqr.errors import ViewerError


def load_visual_model(urdf_path: str | Path, model: pin.Model) -> pin.GeometryModel:
    """Build the visual geometry model of ``model`` from its URDF.

    Mesh file names (``package://pkg/...``, ``file://...``, relative or absolute) are
    resolved first as installed packages (:func:`parallel_lqr.description.resolve_package_path`:
    ROS_PACKAGE_PATH, then the ``cmeel.prefix/share`` of wheels such as
    example-robot-data), then with yourdfpy's rules
    (:func:`yourdfpy.filename_handler_magic`): after dropping ``package://pkg/``,
    relative to the URDF's folder, then to each folder above it.  Every visual mesh
    must resolve to an existing file.

    Parameters
    ----------
    urdf_path:
        The URDF file that ``model`` was built from.
    model:
        The kinematic model whose joints the visuals are attached to.

    Returns
    -------
    pinocchio.GeometryModel
        The visual geometries, with absolute mesh paths.

    Raises
    ------
    ViewerError
        If the URDF cannot be read, a mesh file cannot be found (the message names the
        URDF and every missing mesh, as written in the URDF), or Pinocchio rejects the
        geometry.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise ViewerError(f"URDF file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ViewerError(f"{path}: not a well-formed URDF: {exc}") from exc

    missing: list[str] = []
    for visual in root.iter("visual"):
        for mesh in visual.iter("mesh"):
            name = mesh.get("filename", "")
            found = resolve_package_path(name) if name.startswith("package://") else None
            resolved = str(found) if found else filename_handler_magic(name, dir=str(path.parent))
            if not name or not os.path.isfile(resolved):
                missing.append(name)
            else:
                mesh.set("filename", str(Path(resolved).resolve()))
    if missing:
        listed = ", ".join(repr(m) for m in missing)
        raise ViewerError(
            f"{path}: cannot find mesh file(s) {listed} (looked in the installed packages, "
            f"then relative to {path.parent} and the folders above it, package:// prefix "
            "dropped)"
        )
    try:
        return pin.buildGeomFromUrdfString(
            model, ET.tostring(root, encoding="unicode"), pin.GeometryType.VISUAL
        )
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"{path}: Pinocchio cannot build the visual model: {exc}") from exc
