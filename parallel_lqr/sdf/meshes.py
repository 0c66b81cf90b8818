"""Mesh files and stand-in visuals of the SDF reader.

A mesh is kept only if its file is found (``model://`` and ``package://`` URIs in the
search folders, other paths relative to the SDF file); a visual whose mesh is missing
is replaced by the box with the link's mass and principal moments of inertia.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from parallel_lqr.sdf.frames import FrameGraph
from parallel_lqr.sdf.parse import Link


def search_dirs(sdf_path: Path, mesh_paths: Sequence[str | os.PathLike[str]]) -> list[Path]:
    """Where ``model://`` and ``package://`` meshes are looked for, in order: ``mesh_paths``,
    the Gazebo resource variables, then the SDF file's folder and those above it."""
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


def resolve_mesh(uri: str, sdf_path: Path, search: Sequence[Path]) -> tuple[str, str | None] | None:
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


def inertia_box(link: Link, frames: FrameGraph) -> tuple[pin.SE3, list[float]] | None:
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
    return pose * pin.SE3(axes, np.zeros(3)), size
