"""The robots shipped with the package, found by name.

Each shipped robot is a folder ``robots/<name>/`` holding ``<name>.yaml`` (and
its URDF and data).  In a source checkout (or an editable install) that is the
repository's top-level ``robots/``; in an installed wheel the same files are
package data under ``parallel_lqr/robots/``.  :func:`robot_path` turns a name
(``"five_bar"``) or a path into the YAML file, so every function and command
that takes a robot takes either.
"""

from __future__ import annotations

from pathlib import Path

from parallel_lqr.errors import RobotDescriptionError

_PACKAGE = Path(__file__).resolve().parent


def robots_dir() -> Path | None:
    """The folder of the shipped robots: package data, else the source tree's ``robots/``."""
    for candidate in (_PACKAGE / "robots", _PACKAGE.parent / "robots"):
        if candidate.is_dir():
            return candidate
    return None


def shipped_robots() -> dict[str, Path]:
    """Shipped robot name -> its YAML description, sorted by name."""
    root = robots_dir()
    if root is None:
        return {}
    found = {}
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        yaml_file = folder / f"{folder.name}.yaml"
        if yaml_file.is_file():
            found[folder.name] = yaml_file
    return found


def robot_path(robot: str | Path) -> Path:
    """The YAML description of ``robot``: an existing file, or a shipped robot's name.

    Raises
    ------
    RobotDescriptionError
        When ``robot`` is neither an existing file nor a shipped name; the
        message lists the shipped names.
    """
    path = Path(robot)
    if path.is_file() or not _looks_like_name(robot):
        return path
    shipped = shipped_robots()
    if str(robot) in shipped:
        return shipped[str(robot)]
    names = ", ".join(shipped) or "(none found)"
    raise RobotDescriptionError(
        path,
        None,
        f"no such file, and no shipped robot has that name; shipped robots are: {names}",
    )


def _looks_like_name(robot: str | Path) -> bool:
    text = str(robot)
    return bool(text) and "/" not in text and "\\" not in text and not Path(text).suffix
