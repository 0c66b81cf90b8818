"""Robot descriptions: a URDF kinematic tree plus a YAML file of loop closures.

Two YAML dialects are read by :func:`load_description`:

* the native one (``urdf``, ``actuated``, ``loop_closures``, ``poses``, ...),
  documented in ``docs/description-format.md``;
* the one of Gepetto's *example-parallel-robots* (``closed_loop``, ``type``,
  ``name_mot``, ``joint_name``, ``joint_type``), where ``3d`` closures map to
  ``point`` and ``6d`` to ``frame`` (either case), and ``SPHERICAL``,
  ``UJOINT_AB`` and ``FIXED`` joint types to the native ``spherical``,
  ``universal_ab`` and ``fixed`` of ``joint_types`` (see :mod:`parallel_lqr.joints`).

This module only checks the YAML itself (keys, types, shapes, finite numbers
in sane ranges); names of joints and frames are checked against the URDF by
:mod:`parallel_lqr.robot`.  YAML is read with a subclass of PyYAML's safe
loader, so a description file never executes code, and that loader also
refuses duplicate keys, nesting deeper than :data:`MAX_DEPTH` and documents
that expand (through aliases) to more than :data:`MAX_NODES` nodes.  Values
quoted in messages are cut short.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from parallel_lqr.errors import FileError, RobotDescriptionError
from parallel_lqr.files import MAX_TEXT_BYTES, read_text, short
from parallel_lqr.joints import JOINT_TYPES
from parallel_lqr.registry import robot_path

ClosureType = Literal["point", "frame"]

NATIVE_KEYS = {
    "name": "robot name (string)",
    "urdf": "path of the URDF file, relative to the YAML file, or package://NAME/...",
    "gravity": "gravity vector [gx, gy, gz] in m/s^2",
    "actuated": "list of actuated URDF joint names",
    "loop_closures": "list of loop closures (empty for a serial robot)",
    "poses": "mapping of pose name to {joint: value}",
    "end_effector": "frame where disturbances act and whose path is drawn",
    "weights": "default LQR weights {k_q, k_v, k_u}",
    "push": "default pushes of stabilize {max_force, frame, direction}",
    "joint_types": "mapping of URDF joint name to spherical, universal_xy (..._zy, ...) or fixed",
    "sensors": "list of sensors {type: angle|velocity|position, joint|frame, noise, rate}",
    "effort_limits": "mapping of actuated joint name to its effort limit [N m or N], in place "
    "of the URDF's",
}
GEPETTO_KEYS = {
    "closed_loop": "list of [frame_a, frame_b] pairs",
    "type": "list of '3d' or '6d', one per closed loop",
    "name_mot": "list of actuated joint names",
    "joint_name": "list of URDF joints to replace",
    "joint_type": "list of SPHERICAL, UJOINT_XY (UJOINT_ZY, ...) or FIXED, one per joint_name",
}
GEPETTO_JOINT_TYPES = {
    "SPHERICAL": "spherical",
    "FIXED": "fixed",
    **{f"UJOINT_{a}{b}": f"universal_{a}{b}".lower() for a in "XYZ" for b in "XYZ" if a != b},
}
CLOSURE_KEYS = ("name", "type", "frame_a", "offset_a", "frame_b", "offset_b")
WEIGHT_KEYS = ("k_q", "k_v", "k_u")
PUSH_KEYS = ("max_force", "frame", "direction")
POSE_LONG_KEYS = ("joints", "preload")
SENSOR_KEYS = {
    "type": "what is measured: angle or velocity (of a joint), position (of a frame)",
    "joint": "the joint measured (angle, velocity)",
    "frame": "the frame whose world position is measured (position)",
    "noise": "standard deviation of the Gaussian noise [rad, rad/s or m]",
    "rate": "sampling rate [Hz]",
}
SENSOR_TYPES = ("angle", "velocity", "position")
DEFAULT_SENSOR_NOISE = {"angle": 1e-4, "velocity": 1e-2, "position": 1e-3}
"""Noise of a sensor entry without ``noise``: an encoder, its speed, a camera [rad, rad/s, m]."""
DEFAULT_SENSOR_RATE = 1000.0

MAX_DEPTH = 32
"""Deepest nesting of YAML collections accepted in a description."""

MAX_NODES = 100_000
"""Most YAML nodes a description may expand to, aliases counted at their full size."""

MAX_LENGTH = 1e3
"""Largest magnitude of a length, joint value or gravity component [m, rad, m/s^2]."""

MAX_EFFORT = 1e9
"""Largest magnitude of a preload [N m] or an LQR weight."""


@dataclass(frozen=True)
class LoopClosureSpec:
    """One loop closure: two points (or frames) of the tree that must coincide.

    Attributes
    ----------
    name:
        Label of the closure.
    type:
        ``"point"`` (3 equations: the points coincide) or ``"frame"``
        (6 equations: the frames coincide).
    frame_a, frame_b:
        Names of the URDF links (or Pinocchio frames) the points are fixed to.
    offset_a, offset_b:
        Position of each point in its frame [m].
    """

    name: str
    type: ClosureType
    frame_a: str
    frame_b: str
    offset_a: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_b: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PoseSpec:
    """A named configuration guess.

    Attributes
    ----------
    joints:
        Joint name to value [rad or m]; joints left out take their URDF zero.
        A spherical joint takes a rotation vector (3 numbers) [rad].
    preload:
        Optional antagonistic preload of the holding action at a singular
        equilibrium [N m], a number or one number per family direction.
    """

    joints: dict[str, float | tuple[float, ...]]
    preload: tuple[float, ...] | None = None


@dataclass(frozen=True)
class SensorSpec:
    """One measured quantity (a ``sensors`` entry of the description).

    Attributes
    ----------
    type:
        ``"angle"`` or ``"velocity"`` of a one-degree-of-freedom joint, or
        ``"position"`` (3, world axes) of a frame.
    target:
        The joint or frame name.
    noise:
        Standard deviation of the additive Gaussian noise [rad, rad/s or m].
    rate:
        Sampling rate [Hz].
    """

    type: str
    target: str
    noise: float
    rate: float = DEFAULT_SENSOR_RATE

    @property
    def label(self) -> str:
        return f"{self.type}:{self.target}"


@dataclass(frozen=True)
class RobotDescription:
    """A validated robot description, before it is checked against its URDF.

    Attributes
    ----------
    path:
        The YAML file it was read from.
    name:
        Robot name.
    urdf:
        Absolute path of the URDF file.
    gravity:
        Gravity vector [m/s^2].
    actuated:
        Actuated joint names, in the order of the action vector u.
    loop_closures:
        The loop closures.
    poses:
        Named configuration guesses, in file order.
    end_effector:
        Frame where disturbances act by default, or ``None`` (the first
        closure's ``frame_a`` is used then).
    weights:
        The LQR weights the YAML gives (any of ``k_q, k_v, k_u``); the others
        follow the robot's scale (:func:`parallel_lqr.weights.default_weights`).
    push:
        The default pushes of ``stabilize`` the YAML gives: ``max_force`` [N],
        ``frame``, ``direction`` (any of them); the others follow the robot's
        scale (:func:`parallel_lqr.pushes.default_push`).
    dialect:
        ``"native"`` or ``"gepetto"``.
    joint_types:
        URDF joints replaced by ball, universal or locked joints, name ->
        one of :data:`parallel_lqr.joints.JOINT_TYPES`, in file order.
    sensors:
        What is measured (``sensors`` key); empty means the default, encoders
        (angles) on the actuated joints.
    effort_limits:
        Effort limits [N m or N] of actuated joints that replace the URDF's
        ``<limit effort>`` (``effort_limits`` key), e.g. where the URDF has a
        placeholder 0; each positive and finite.
    """

    path: Path
    name: str
    urdf: Path
    gravity: tuple[float, float, float]
    actuated: tuple[str, ...]
    loop_closures: tuple[LoopClosureSpec, ...]
    poses: dict[str, PoseSpec] = field(default_factory=dict)
    end_effector: str | None = None
    weights: dict[str, float] = field(default_factory=dict)
    push: dict[str, Any] = field(default_factory=dict)
    dialect: str = "native"
    joint_types: dict[str, str] = field(default_factory=dict)
    sensors: tuple[SensorSpec, ...] = ()
    effort_limits: dict[str, float] = field(default_factory=dict)


def load_description(path: str | Path) -> RobotDescription:
    """Read and validate a robot description YAML file.

    Parameters
    ----------
    path:
        The YAML file (native or Gepetto dialect), or the name of a shipped
        robot (:func:`parallel_lqr.registry.shipped_robots`).

    Returns
    -------
    RobotDescription
        The validated description.

    Raises
    ------
    RobotDescriptionError
        When the file is missing, is not valid YAML, or a key is missing,
        unknown or of the wrong type, or when no shipped robot has that name.
    """
    path = robot_path(path)
    if Path(path).suffix.lower() == ".urdf":
        raise RobotDescriptionError(
            path,
            None,
            "this is a URDF; pass the robot description YAML that names it (its 'urdf' key), "
            "which adds the loop closures, actuators and poses",
        )
    try:
        text = read_text(path, "file", MAX_TEXT_BYTES)
    except FileError as exc:
        raise RobotDescriptionError(path, None, exc.reason) from None
    try:
        data = _safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise RobotDescriptionError(path, None, f"invalid YAML{where}: {problem}") from None
    if not isinstance(data, Mapping):
        raise RobotDescriptionError(
            path, None, f"expected a mapping of keys at the top level, got {_kind(data)}"
        )
    if "closed_loop" in data:
        return _parse_gepetto(path, data)
    return _parse_native(path, data)


def _parse_native(path: Path, data: Mapping[str, Any]) -> RobotDescription:
    _check_keys(path, None, data, NATIVE_KEYS)
    for key in ("urdf", "actuated", "loop_closures"):
        if key not in data:
            raise RobotDescriptionError(path, key, f"missing required key ({NATIVE_KEYS[key]})")
    closures_raw = data["loop_closures"]
    if not isinstance(closures_raw, list):
        raise RobotDescriptionError(
            path, "loop_closures", f"expected a list of loop closures, got {_kind(closures_raw)}"
        )
    closures = tuple(
        _parse_closure(path, f"loop_closures[{i}]", item, i) for i, item in enumerate(closures_raw)
    )
    _check_unique(path, "loop_closures", [c.name for c in closures], "closure names")
    raw_types = data.get("joint_types", {}) or {}
    if not isinstance(raw_types, Mapping):
        raise RobotDescriptionError(
            path, "joint_types", f"expected a mapping of joint name to type, got {_kind(raw_types)}"
        )
    joint_types = {}
    for joint, kind in raw_types.items():
        if kind not in JOINT_TYPES:
            raise RobotDescriptionError(
                path,
                f"joint_types.{joint}",
                f"unknown joint type {kind!r}; valid types are: {', '.join(JOINT_TYPES)}",
            )
        joint_types[str(joint)] = kind
    return _common(
        path, data, closures, actuated_key="actuated", dialect="native", joint_types=joint_types
    )


def _parse_gepetto(path: Path, data: Mapping[str, Any]) -> RobotDescription:
    allowed = {**GEPETTO_KEYS, **{k: v for k, v in NATIVE_KEYS.items() if k != "loop_closures"}}
    allowed.pop("actuated")
    allowed.pop("joint_types")  # the dialect has its own joint_name / joint_type
    _check_keys(path, None, data, allowed)
    if "name_mot" not in data:
        raise RobotDescriptionError(path, "name_mot", "missing required key (actuated joints)")
    pairs = data["closed_loop"]
    types = data.get("type", ["6d"] * len(pairs) if isinstance(pairs, list) else None)
    if not isinstance(pairs, list):
        raise RobotDescriptionError(
            path, "closed_loop", f"expected a list of [frame_a, frame_b] pairs, got {_kind(pairs)}"
        )
    if not isinstance(types, list) or len(types) != len(pairs):
        raise RobotDescriptionError(
            path,
            "type",
            f"expected a list of {len(pairs)} entries '3d' or '6d', got {short(types)}",
        )
    closures = []
    for i, (pair, kind) in enumerate(zip(pairs, types, strict=True)):
        if not (
            isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) for p in pair)
        ):
            raise RobotDescriptionError(
                path, f"closed_loop[{i}]", f"expected a pair of frame names, got {short(pair)}"
            )
        mapped = {"3d": "point", "6d": "frame"}.get(str(kind).lower())
        if mapped is None:
            raise RobotDescriptionError(
                path, f"type[{i}]", f"expected '3d' or '6d', got {short(kind)}"
            )
        closures.append(LoopClosureSpec(f"loop{i + 1}", mapped, pair[0], pair[1]))  # type: ignore[arg-type]
    joint_types = _gepetto_joint_types(path, data)
    data = dict(data)
    data.setdefault("urdf", "robot.urdf")
    data.setdefault("name", path.resolve().parent.name)
    return _common(
        path,
        data,
        tuple(closures),
        actuated_key="name_mot",
        dialect="gepetto",
        joint_types=joint_types,
    )


def _gepetto_joint_types(path: Path, data: Mapping[str, Any]) -> dict[str, str]:
    """Gepetto's ``joint_name`` / ``joint_type`` pair, as native ``joint_types``."""
    names = data.get("joint_name")
    kinds = data.get("joint_type")
    if names is None and kinds is None:
        return {}
    for key, value in (("joint_name", names), ("joint_type", kinds)):
        if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
            other = "joint_type" if key == "joint_name" else "joint_name"
            what = "missing key" if value is None else f"expected a list of strings, got {value!r}"
            raise RobotDescriptionError(
                path, key, f"{what} (it goes with {other}, one entry per joint)"
            )
    if len(names) != len(kinds):
        raise RobotDescriptionError(
            path,
            "joint_type",
            f"expected {len(names)} entries, one per joint_name, got {len(kinds)}",
        )
    _check_unique(path, "joint_name", names, "joint names")
    out = {}
    for i, (name, kind) in enumerate(zip(names, kinds, strict=True)):
        if kind not in GEPETTO_JOINT_TYPES:
            raise RobotDescriptionError(
                path,
                f"joint_type[{i}]",
                f"unknown joint type {kind!r}; valid types are: {', '.join(GEPETTO_JOINT_TYPES)}",
            )
        out[name] = GEPETTO_JOINT_TYPES[kind]
    return out


def _common(
    path: Path,
    data: Mapping[str, Any],
    closures: tuple[LoopClosureSpec, ...],
    *,
    actuated_key: str,
    dialect: str,
    joint_types: dict[str, str] | None = None,
) -> RobotDescription:
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise RobotDescriptionError(path, "name", f"expected a non-empty string, got {short(name)}")
    urdf_raw = data.get("urdf")
    if not isinstance(urdf_raw, str) or not urdf_raw:
        raise RobotDescriptionError(
            path, "urdf", f"expected a file path relative to the YAML file, got {short(urdf_raw)}"
        )
    urdf = resolve_package_path(urdf_raw) if urdf_raw.startswith("package://") else None
    if urdf is None:
        urdf = (path.parent / urdf_raw).resolve()
    try:
        exists, regular = urdf.exists(), urdf.is_file()
    except OSError as exc:
        raise RobotDescriptionError(
            path, "urdf", f"cannot use the URDF path {short(str(urdf), 120)} ({exc.strerror})"
        ) from None
    if not exists:
        raise RobotDescriptionError(path, "urdf", f"URDF file not found: {short(str(urdf), 200)}")
    if not regular:
        raise RobotDescriptionError(
            path, "urdf", f"expected a regular file as URDF: {short(str(urdf), 200)}"
        )
    gravity = _vector(path, "gravity", data.get("gravity", [0.0, 0.0, -9.81]), 3)
    actuated = data[actuated_key]
    if not (isinstance(actuated, list) and actuated and all(isinstance(a, str) for a in actuated)):
        raise RobotDescriptionError(
            path, actuated_key, f"expected a non-empty list of joint names, got {short(actuated)}"
        )
    _check_unique(path, actuated_key, actuated, "actuated joints")
    poses = _parse_poses(path, data.get("poses", {}))
    end_effector = data.get("end_effector")
    if end_effector is not None and not isinstance(end_effector, str):
        raise RobotDescriptionError(
            path, "end_effector", f"expected a frame name, got {short(end_effector)}"
        )
    weights: dict[str, float] = {}
    raw_weights = data.get("weights", {})
    if not isinstance(raw_weights, Mapping):
        raise RobotDescriptionError(
            path, "weights", f"expected a mapping with keys {', '.join(WEIGHT_KEYS)}"
        )
    _check_keys(path, "weights", raw_weights, dict.fromkeys(WEIGHT_KEYS, "LQR weight"))
    for key, value in raw_weights.items():
        weights[key] = _number(path, f"weights.{key}", value, MAX_EFFORT)
        if weights[key] < 0 or (key == "k_u" and weights[key] == 0):
            raise RobotDescriptionError(
                path,
                f"weights.{key}",
                f"expected a {'positive' if key == 'k_u' else 'non-negative'} number, "
                f"got {short(value)}",
            )
    return RobotDescription(
        path=path.resolve(),
        name=name,
        urdf=urdf,
        gravity=gravity,  # type: ignore[arg-type]
        actuated=tuple(actuated),
        loop_closures=closures,
        poses=poses,
        end_effector=end_effector,
        weights=weights,
        push=_parse_push(path, data.get("push", {})),
        dialect=dialect,
        joint_types=dict(joint_types or {}),
        sensors=parse_sensors(path, data.get("sensors", [])),
        effort_limits=_parse_effort_limits(path, data.get("effort_limits", {}), actuated),
    )


def _parse_effort_limits(path: Path, raw: Any, actuated: list[str]) -> dict[str, float]:
    """The ``effort_limits`` mapping: actuated joint -> positive, finite limit [N m or N]."""
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise RobotDescriptionError(
            path,
            "effort_limits",
            f"expected a mapping of actuated joint name to effort limit, got {_kind(raw)}",
        )
    out = {}
    for joint, value in raw.items():
        where = f"effort_limits.{joint}"
        if joint not in actuated:
            raise RobotDescriptionError(
                path,
                where,
                f"not an actuated joint; the actuated joints are: {', '.join(actuated)}",
            )
        limit = _number(path, where, value, MAX_EFFORT)
        if limit <= 0:
            raise RobotDescriptionError(
                path, where, f"expected a positive effort limit [N m or N], got {short(value)}"
            )
        out[str(joint)] = limit
    return out


def parse_sensors(path: Path, raw: Any, key: str = "sensors") -> tuple[SensorSpec, ...]:
    """The ``sensors`` list of a description (or of a sensors file), validated.

    Each entry is a mapping ``{type, joint | frame, noise, rate}``; names are
    checked against the robot later (:class:`parallel_lqr.sensors.Sensors`).
    """
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise RobotDescriptionError(path, key, f"expected a list of sensors, got {_kind(raw)}")
    out = []
    for i, item in enumerate(raw):
        where = f"{key}[{i}]"
        if not isinstance(item, Mapping):
            raise RobotDescriptionError(
                path, where, f"expected a mapping with keys {', '.join(SENSOR_KEYS)}"
            )
        _check_keys(path, where, item, SENSOR_KEYS)
        kind = item.get("type")
        if kind not in SENSOR_TYPES:
            raise RobotDescriptionError(
                path, f"{where}.type", f"expected one of {', '.join(SENSOR_TYPES)}, got {kind!r}"
            )
        target_key = "frame" if kind == "position" else "joint"
        target = item.get(target_key)
        if not isinstance(target, str) or not target:
            raise RobotDescriptionError(
                path, f"{where}.{target_key}", f"a {kind} sensor needs a {target_key} name"
            )
        noise = _number(path, f"{where}.noise", item.get("noise", DEFAULT_SENSOR_NOISE[kind]))
        rate = _number(path, f"{where}.rate", item.get("rate", DEFAULT_SENSOR_RATE))
        if noise <= 0:
            raise RobotDescriptionError(
                path, f"{where}.noise", f"expected a positive standard deviation, got {noise!r}"
            )
        if rate <= 0:
            raise RobotDescriptionError(
                path, f"{where}.rate", f"expected a positive rate [Hz], got {rate!r}"
            )
        out.append(SensorSpec(kind, target, noise, rate))
    return tuple(out)


def load_sensors(path: str | Path) -> tuple[SensorSpec, ...]:
    """Read a sensors file: a YAML mapping with one key, ``sensors`` (as in a description)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RobotDescriptionError(path, None, "sensors file not found") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise RobotDescriptionError(path, None, f"cannot read the sensors file ({exc})") from None
    if not isinstance(data, Mapping) or "sensors" not in data:
        raise RobotDescriptionError(
            path, None, f"expected a mapping with the key 'sensors', got {_kind(data)}"
        )
    _check_keys(path, None, data, {"sensors": NATIVE_KEYS["sensors"]})
    specs = parse_sensors(path, data["sensors"])
    if not specs:
        raise RobotDescriptionError(path, "sensors", "expected at least one sensor")
    return specs


def package_share_dirs() -> list[Path]:
    """Folders searched for ``package://NAME/...``: ROS_PACKAGE_PATH, then the
    ``cmeel.prefix/share`` folders of installed wheels (example-robot-data)."""
    import os
    import sys

    dirs = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    for entry in sys.path:
        share = Path(entry) / "cmeel.prefix" / "share"
        if share.is_dir() and share not in dirs:
            dirs.append(share)
    return dirs


def resolve_package_path(uri: str) -> Path | None:
    """File behind a ``package://NAME/rest`` URI, or None when no package folder has it."""
    rest = uri[len("package://") :]
    for base in package_share_dirs():
        candidate = base / rest
        if candidate.is_file():
            return candidate.resolve()
    return None


def _parse_closure(path: Path, key: str, item: Any, index: int) -> LoopClosureSpec:
    if not isinstance(item, Mapping):
        raise RobotDescriptionError(
            path, key, f"expected a mapping with keys {', '.join(CLOSURE_KEYS)}"
        )
    _check_keys(path, key, item, dict.fromkeys(CLOSURE_KEYS, ""))
    for required in ("type", "frame_a", "frame_b"):
        if required not in item:
            raise RobotDescriptionError(path, f"{key}.{required}", "missing required key")
    kind = item["type"]
    if kind not in ("point", "frame"):
        raise RobotDescriptionError(
            path, f"{key}.type", f"expected 'point' or 'frame', got {short(kind)}"
        )
    for frame_key in ("frame_a", "frame_b"):
        if not isinstance(item[frame_key], str) or not item[frame_key]:
            raise RobotDescriptionError(
                path, f"{key}.{frame_key}", f"expected a frame name, got {short(item[frame_key])}"
            )
    name = item.get("name", f"loop{index + 1}")
    if not isinstance(name, str) or not name:
        raise RobotDescriptionError(path, f"{key}.name", f"expected a string, got {short(name)}")
    return LoopClosureSpec(
        name=name,
        type=kind,
        frame_a=item["frame_a"],
        frame_b=item["frame_b"],
        offset_a=_vector(path, f"{key}.offset_a", item.get("offset_a", [0, 0, 0]), 3),  # type: ignore[arg-type]
        offset_b=_vector(path, f"{key}.offset_b", item.get("offset_b", [0, 0, 0]), 3),  # type: ignore[arg-type]
    )


def _parse_push(path: Path, raw: Any) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise RobotDescriptionError(
            path, "push", f"expected a mapping with keys {', '.join(PUSH_KEYS)}"
        )
    _check_keys(path, "push", raw, dict.fromkeys(PUSH_KEYS, ""))
    out: dict[str, Any] = {}
    if "max_force" in raw:
        out["max_force"] = _number(path, "push.max_force", raw["max_force"])
        if out["max_force"] <= 0:
            raise RobotDescriptionError(
                path, "push.max_force", f"expected a positive number, got {raw['max_force']!r}"
            )
    if "frame" in raw:
        if not isinstance(raw["frame"], str) or not raw["frame"]:
            raise RobotDescriptionError(
                path, "push.frame", f"expected a frame name, got {raw['frame']!r}"
            )
        out["frame"] = raw["frame"]
    if "direction" in raw:
        direction = _vector(path, "push.direction", raw["direction"], 3)
        if not any(direction):
            raise RobotDescriptionError(path, "push.direction", "expected a non-zero vector")
        out["direction"] = direction
    return out


def _parse_poses(path: Path, raw: Any) -> dict[str, PoseSpec]:
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise RobotDescriptionError(
            path, "poses", f"expected a mapping of pose names, got {_kind(raw)}"
        )
    poses: dict[str, PoseSpec] = {}
    for name, spec in raw.items():
        key = f"poses.{name}"
        preload: tuple[float, ...] | None = None
        if isinstance(spec, Mapping) and "joints" in spec:
            _check_keys(path, key, spec, dict.fromkeys(POSE_LONG_KEYS, ""))
            if "preload" in spec:
                value = spec["preload"]
                values = value if isinstance(value, list) else [value]
                preload = tuple(_number(path, f"{key}.preload", v, MAX_EFFORT) for v in values)
            spec = spec["joints"]
            key = f"{key}.joints"
        if not isinstance(spec, Mapping):
            raise RobotDescriptionError(
                path, key, f"expected a mapping of joint name to value, got {_kind(spec)}"
            )
        joints = {str(j): _pose_value(path, f"{key}.{j}", v) for j, v in spec.items()}
        poses[str(name)] = PoseSpec(joints=joints, preload=preload)
    return poses


def _check_keys(
    path: Path, where: str | None, data: Mapping[str, Any], allowed: Mapping[str, str]
) -> None:
    for key in data:
        if key not in allowed:
            full = f"{where}.{key}" if where else str(key)
            raise RobotDescriptionError(
                path, full, f"unknown key; valid keys here are: {', '.join(allowed)}"
            )


def _check_unique(path: Path, key: str, names: list[str], what: str) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise RobotDescriptionError(path, key, f"duplicate {what}: {short(name)}")
        seen.add(name)


def _number(path: Path, key: str, value: Any, bound: float = MAX_LENGTH) -> float:
    """A finite number of magnitude at most ``bound``, as a float."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RobotDescriptionError(path, key, f"expected a number, got {short(value)}")
    if isinstance(value, int) and abs(value) > 2**53:
        raise RobotDescriptionError(
            path, key, f"expected a number of magnitude at most {bound:g}, got {short(value)}"
        )
    number = float(value)
    if not math.isfinite(number):
        raise RobotDescriptionError(path, key, f"expected a finite number, got {number}")
    if abs(number) > bound:
        raise RobotDescriptionError(
            path, key, f"expected a number of magnitude at most {bound:g}, got {number:g}"
        )
    return number


def _pose_value(path: Path, key: str, value: Any) -> float | tuple[float, ...]:
    """A joint value: a number, or a rotation vector (3 numbers) for a spherical joint."""
    if isinstance(value, list | tuple):
        return _vector(path, key, value, 3)
    return _number(path, key, value)


def _vector(
    path: Path, key: str, value: Any, size: int, bound: float = MAX_LENGTH
) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != size:
        raise RobotDescriptionError(
            path, key, f"expected a list of {size} numbers, got {short(value)}"
        )
    return tuple(_number(path, f"{key}[{i}]", v, bound) for i, v in enumerate(value))


class _DescriptionLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing duplicate keys and over-deep nesting."""

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"nesting deeper than {MAX_DEPTH} levels",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:
                    continue  # unhashable: the base class reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {short(key)}", key_node.start_mark
                    )
        return super().construct_mapping(node, deep=deep)


def _safe_load(text: str) -> Any:
    """``yaml.safe_load`` with the limits of :class:`_DescriptionLoader` and :data:`MAX_NODES`."""
    loader = _DescriptionLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _check_expansion(root: Any) -> None:
    """Refuse a node graph whose expanded size (aliases copied out) exceeds MAX_NODES."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes:
            continue
        if not done and id(node) in open_nodes:  # reached again from its own subtree
            raise yaml.composer.ComposerError(
                None, None, "recursive alias (a collection that contains itself)", node.start_mark
            )
        children = (
            [v for kv in node.value for v in kv]
            if isinstance(node, yaml.MappingNode)
            else node.value
            if isinstance(node, yaml.SequenceNode)
            else []
        )
        if done:
            open_nodes.discard(id(node))
            sizes[id(node)] = 1 + sum(sizes.get(id(c), 1) for c in children)
            if sizes[id(node)] > MAX_NODES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"the document expands to more than {MAX_NODES} nodes (aliases counted "
                    "in full)",
                    node.start_mark,
                )
            continue
        open_nodes.add(id(node))
        stack.append((node, True))
        stack.extend((c, False) for c in children if id(c) not in sizes)


def _kind(value: Any) -> str:
    return "nothing (empty file)" if value is None else type(value).__name__
