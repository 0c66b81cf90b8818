"""The robots shipped with the package, found by name.

Each shipped robot is a native YAML description (one with a ``urdf`` key)
directly in a folder ``robots/<folder>/``, named by its file's stem:
``robots/five_bar/five_bar.yaml`` is ``five_bar``, and the variant beside it,
``robots/five_bar/five_bar_ball.yaml``, is ``five_bar_ball``.  In a source
checkout (or an editable install) ``robots/`` is the repository's top-level
folder; in an installed wheel the same files are package data under
``parallel_lqr/robots/``.  :func:`robot_path` turns a name
(``"five_bar"``) or a path into the YAML file, so every function and command
that takes a robot takes either.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from parallel_lqr.errors import RobotDescriptionError, did_you_mean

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
    for path in sorted(root.glob("*/*.yaml")):
        if path.stem not in found and _is_description(path):
            found[path.stem] = path
    return dict(sorted(found.items()))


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
        f"no such file, and no shipped robot has that name{did_you_mean(robot, shipped)}; "
        f"shipped robots are: {names}",
    )


def _is_description(path: Path) -> bool:
    """A native robot description (not, e.g., a trajectory's metadata beside it)."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and "urdf" in data


def _looks_like_name(robot: str | Path) -> bool:
    text = str(robot)
    return bool(text) and "/" not in text and "\\" not in text and not Path(text).suffix
