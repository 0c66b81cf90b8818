"""Where a mechanism's forward singularities are: a search over its configuration manifold.

A forward singularity is an assembled configuration where Phi_r, the
constraint Jacobian restricted to the passive joints, loses rank: the passive
joints can then move with the actuators locked, and the holding action stops
being unique.  Those configurations form a subset of codimension one (or more)
of the configuration manifold, curves for the planar five-bar, so "the"
singular poses are not a finite list.  The search returns a spread of
distinct members of that set, found as follows:

1. Seeds: the description's named poses, then random configurations within
   the joint limits, each projected onto the loop closures.
2. Descent: from each seed, Newton steps of minimum norm on the signed
   measure s(q) (det Phi_r when square, else its smallest singular value)
   taken in a chart of the manifold (q moved along an orthonormal basis of
   null Phi_q, then re-projected).  A minimum-norm Newton step on a scalar
   equation heads for the nearest zero, so each seed lands on the singular
   set near where it started.
3. Selection: converged points (smallest singular value below
   ``tol * max(1, sigma_max)``) are deduplicated and chosen by farthest-point
   order in the configuration space (Pinocchio's ``difference``), named poses
   first, then the poses some action can hold at rest, then the others, so the
   result covers the set rather than one corner of it.

At a forward singularity gravity may act along the motion the actuators cannot
stop; no action holds such a pose (:meth:`ConstrainedDynamics.equilibrium`),
and each result says whether one does.

Each result carries the passive motion that the actuators cannot stop there
(the right singular vector of Phi_r).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import AssemblyError, DynamicsError, RobotDescriptionError
from parallel_lqr.joints import joint_kind
from parallel_lqr.linalg import null_space
from parallel_lqr.robot import ParallelRobot

SINGULAR_TOL = 1e-8
"""Relative smallest singular value of Phi_r below which a pose counts as singular."""


@dataclass(frozen=True)
class SingularPose:
    """One forward-singular configuration found by :func:`find_singular_poses`.

    Attributes
    ----------
    name:
        A pose name, new unless the configuration is a named pose of the description.
    configuration:
        The assembled configuration q (nq), in the robot's joint order.
    singularity_measure:
        Smallest singular value of Phi_r at q [m/rad or -].
    end_effector:
        World position of the end-effector frame [m], or None without one.
    motion:
        Unit passive-joint velocity (len(passive_v)) that the locked actuators
        cannot stop: the right singular vector of Phi_r.
    named:
        True when the configuration is one of the description's poses.
    holds:
        True when some action holds the pose at rest (gravity has no
        component along the motion the actuators cannot stop).
    """

    name: str
    configuration: np.ndarray
    singularity_measure: float
    end_effector: np.ndarray | None
    motion: np.ndarray
    named: bool = False
    holds: bool = True
    joints: dict[str, float | list[float]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        """The JSON record of ``parallel-lqr singularities --json``."""
        return {
            "name": self.name,
            "configuration": self.joints,
            "singularity_measure": self.singularity_measure,
            "end_effector": None if self.end_effector is None else self.end_effector.tolist(),
            "named_pose": self.named,
            "holds": self.holds,
            "singular_motion": self.motion.tolist(),
        }


@dataclass(frozen=True)
class SingularitySearch:
    """What :func:`find_singular_poses` found, and how hard it looked.

    Attributes
    ----------
    poses:
        The distinct singular poses, named poses first.
    seeds:
        Seeds tried (named poses plus random samples).
    assembled:
        Seeds that assembled (the others did not close their loops).
    converged:
        Descents that ended on the singular set.
    smallest_measure:
        Smallest singular value of Phi_r reached over all descents; with no
        pose found it says how close the mechanism comes to a singularity.
    """

    poses: tuple[SingularPose, ...]
    seeds: int
    assembled: int
    converged: int
    smallest_measure: float

    def as_dict(self) -> dict[str, object]:
        """The JSON object of ``parallel-lqr singularities --json``."""
        return {
            "singular_poses": [p.as_dict() for p in self.poses],
            "search": {
                "seeds": self.seeds,
                "assembled": self.assembled,
                "converged": self.converged,
                "smallest_measure": self.smallest_measure,
            },
        }


def find_singular_poses(
    robot: ParallelRobot,
    *,
    samples: int = 48,
    seed: int = 0,
    max_poses: int = 8,
    min_distance: float = 0.25,
    tol: float = SINGULAR_TOL,
) -> SingularitySearch:
    """Search the configuration manifold for distinct forward-singular poses.

    Parameters
    ----------
    robot:
        The robot; it must have passive joints and loop closures.
    samples:
        Random seeds, in addition to the named poses.
    seed:
        Seed of the random configurations.
    max_poses:
        At most this many poses are returned.
    min_distance:
        Two results closer than this in configuration space
        (``||difference(q1, q2)||`` [rad or m]) count as one.
    tol:
        A point is singular when the smallest singular value of Phi_r is
        below ``tol * max(1, sigma_max)``.

    Returns
    -------
    The search record; its poses come named poses first, then in
    farthest-point order.

    Raises
    ------
    DynamicsError
        For a robot without loops or without passive joints, which has no
        forward singularities.
    """
    if not robot.closures or robot.passive_v.size == 0:
        raise DynamicsError(
            f"{robot.name} has no {'loop closures' if not robot.closures else 'passive joints'}, "
            "so it has no forward singularities"
        )
    if samples < 0 or max_poses < 1 or not min_distance > 0 or not 0 < tol < 1:
        raise DynamicsError(
            "expected samples >= 0, max_poses >= 1, min_distance > 0 and 0 < tol < 1, got "
            f"{samples}, {max_poses}, {min_distance}, {tol}"
        )
    named = _named_configurations(robot)
    rng = np.random.default_rng(seed)
    seeds = list(named.values()) + [_random_seed(robot, rng) for _ in range(samples)]
    found: list[np.ndarray] = []
    smallest = math.inf
    for q0 in seeds:
        if q0 is None:
            continue
        q = _descend(robot, q0)
        if q is None:
            continue
        smallest = min(smallest, robot.singularity_measure(q))
        if _is_singular(robot, q, tol):
            found.append(q)
    # a generic point of the singular set cannot be held: gravity has a component along
    # the motion the actuators cannot stop; slide along the set to where it has none
    found = [q if _holds(robot, q) else _held_or_same(robot, q, tol) for q in found]
    # the same pose a full turn away is the same pose: compare (and write) angles in
    # [-pi, pi), where the URDF limits of a revolute joint usually allow them
    found = [_wrapped(robot, q) for q in found]
    holdable = [_holds(robot, q) for q in found]
    chosen = _spread(robot, found, holdable, named, max_poses, min_distance)
    fresh = iter(singular_pose_names(robot, sum(name is None for name, _ in chosen)))
    poses = tuple(
        _record(robot, q, name if name is not None else next(fresh), name is not None)
        for name, q in chosen
    )
    return SingularitySearch(
        poses=poses,
        seeds=len(seeds),
        assembled=sum(q is not None for q in seeds),
        converged=len(found),
        smallest_measure=smallest,
    )


def nearest_singular_configuration(
    robot: ParallelRobot, q: np.ndarray, *, tol: float = SINGULAR_TOL
) -> np.ndarray | None:
    """A forward-singular configuration near ``q``: the descent of step 2 from one seed.

    Minimum-norm Newton steps on the signed measure head for the nearest point
    of the singular set, so the result keeps the working mode of ``q`` (unlike
    the spread of :func:`find_singular_poses`, whose random seeds land
    anywhere).  None when the descent ends off the set.
    """
    if not robot.closures or robot.passive_v.size == 0:
        return None
    found = _descend(robot, np.asarray(q, dtype=float))
    return found if found is not None and _is_singular(robot, found, tol) else None


def singular_pose_names(robot: ParallelRobot, count: int, prefix: str = "singular") -> list[str]:
    """``count`` pose names ``prefix_1``, ``prefix_2``, ... not used by the description."""
    names, k = [], 1
    while len(names) < count:
        name = f"{prefix}_{k}"
        if name not in robot.description.poses:
            names.append(name)
        k += 1
    return names


def write_poses(robot: ParallelRobot, poses: tuple[SingularPose, ...]) -> list[str]:
    """Add the new (unnamed) poses to the robot's YAML file, keeping the rest of it intact.

    The file is edited as text, so its comments, order and formatting
    survive; the new entries go at the end of the ``poses`` block (which is
    created if absent).  The result is read back with the safe loader and
    must give the old content plus exactly the new poses, or nothing is
    written.

    Returns
    -------
    The names of the poses written.

    Raises
    ------
    RobotDescriptionError
        When the file does not name its URDF, its ``poses`` mapping is not in
        block style, or the edited file would not read back.
    """
    path = Path(robot.description.path)
    text = path.read_text(encoding="utf-8")
    old = yaml.safe_load(text)
    if not isinstance(old, dict) or "urdf" not in old:
        raise RobotDescriptionError(
            path,
            None,
            "poses can be written only into a description that names its URDF ('urdf' key)",
        )
    new = [p for p in poses if not p.named]
    if not new:
        return []
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines[-1] += "\n"
    entries = [f"{p.name}: {_flow(p.joints)}" for p in new]
    comment = "# forward-singular poses found by 'parallel-lqr singularities --write-poses'"
    start = next((i for i, line in enumerate(lines) if re.match(r"poses\s*:", line)), None)
    if start is None:
        block = ["poses:\n", f"  {comment}\n"] + [f"  {e}\n" for e in entries]
        lines += block
    else:
        if lines[start].split(":", 1)[1].split("#", 1)[0].strip():
            raise RobotDescriptionError(
                path, "poses", "poses can be added only to a block mapping (one pose per line)"
            )
        end, indent = start + 1, None
        for i in range(start + 1, len(lines)):
            stripped = lines[i].strip()
            if not stripped or stripped.startswith("#"):
                continue
            width = len(lines[i]) - len(lines[i].lstrip())
            if width == 0:
                break
            indent = width if indent is None else indent
            end = i + 1
        pad = " " * (indent or 2)
        lines[end:end] = [f"{pad}{comment}\n"] + [f"{pad}{e}\n" for e in entries]
    edited = "".join(lines)
    back = yaml.safe_load(edited)
    expected = dict(old)
    expected["poses"] = dict(old.get("poses") or {})
    expected["poses"].update({p.name: p.joints for p in new})
    if back != expected:
        raise RobotDescriptionError(
            path, "poses", "the edited description would not read back as written; left unchanged"
        )
    # the description is this command's input, edited on purpose: through a temporary
    # file in its folder and os.replace, keeping its permissions, so a crash leaves it whole
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(edited)
        os.chmod(tmp, path.stat().st_mode & 0o7777)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return [p.name for p in new]


# ------------------------------------------------------------------ internals
def _named_configurations(robot: ParallelRobot) -> dict[str, np.ndarray | None]:
    out: dict[str, np.ndarray | None] = {}
    for name in robot.pose_names:
        try:
            out[name] = robot.pose(name)
        except (AssemblyError, RobotDescriptionError):
            out[name] = None
    return out


def _random_seed(robot: ParallelRobot, rng: np.random.Generator) -> np.ndarray | None:
    """A random assembled configuration, drawn from ``rng`` only (so the search repeats).

    One-coordinate joints are drawn within their limits (at most +-pi); other joints
    (balls) by a random rotation vector from their neutral configuration.
    """
    model = robot.model
    low = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -math.pi)
    high = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, math.pi)
    low, high = np.maximum(low, -math.pi), np.minimum(high, math.pi)
    dq = np.empty(model.nv)
    for joint in model.joints[1:]:
        v = slice(joint.idx_v, joint.idx_v + joint.nv)
        if joint.nq == joint.nv:
            q = slice(joint.idx_q, joint.idx_q + joint.nq)
            dq[v] = rng.uniform(low[q], np.maximum(high[q], low[q]))
        else:
            dq[v] = rng.uniform(-math.pi, math.pi, joint.nv)
    try:
        return robot.project_configuration(
            pin.integrate(model, pin.neutral(model), dq), max_iter=60
        )
    except (AssemblyError, DynamicsError, np.linalg.LinAlgError):
        return None


def _signed_measure(robot: ParallelRobot, q: np.ndarray) -> float:
    phi_r = robot.constraint_jacobian(q)[:, robot.passive_v]
    if phi_r.shape[0] == phi_r.shape[1]:
        return float(np.linalg.det(phi_r))
    return float(np.linalg.svd(phi_r, compute_uv=False).min())


def _move(robot: ParallelRobot, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    return robot.project_configuration(pin.integrate(robot.model, q, dq), max_iter=40)


def _descend(robot: ParallelRobot, q: np.ndarray, iters: int = 40) -> np.ndarray | None:
    """Minimum-norm Newton steps on s(q) = 0 in charts of the configuration manifold."""
    h = 1e-6
    try:
        s = _signed_measure(robot, q)
        for _ in range(iters):
            basis = null_space(robot.constraint_jacobian(q))
            grad = np.array(
                [
                    (
                        _signed_measure(robot, _move(robot, q, h * n))
                        - _signed_measure(robot, _move(robot, q, -h * n))
                    )
                    / (2 * h)
                    for n in basis.T
                ]
            )
            norm2 = float(grad @ grad)
            if norm2 == 0.0 or abs(s) < 1e-14 * max(1.0, math.sqrt(norm2)):
                break
            step = -(s / norm2) * grad
            length = float(np.linalg.norm(step))
            if length > 0.5:  # a chart is good for a bounded step only
                step *= 0.5 / length
            alpha = 1.0
            while True:
                trial = _move(robot, q, alpha * (basis @ step))
                s_trial = _signed_measure(robot, trial)
                if abs(s_trial) < abs(s) or alpha < 1e-3:
                    break
                alpha *= 0.5
            if abs(s_trial) >= abs(s):
                break
            q, s = trial, s_trial
    except (AssemblyError, DynamicsError, np.linalg.LinAlgError):
        return None
    return q


def _is_singular(robot: ParallelRobot, q: np.ndarray, tol: float) -> bool:
    sv = np.linalg.svd(robot.constraint_jacobian(q)[:, robot.passive_v], compute_uv=False)
    return bool(sv.size and sv.min() < tol * max(1.0, sv.max()))


def _wrapped(robot: ParallelRobot, q: np.ndarray) -> np.ndarray:
    """``q`` with each revolute angle taken into [-pi, pi) [rad] (the same configuration)."""
    out = q.copy()
    for joint in robot.model.joints[1:]:
        if joint.nq == 1 and joint_kind(joint) == "revolute":
            out[joint.idx_q] = (out[joint.idx_q] + math.pi) % (2 * math.pi) - math.pi
    return out


def _distance(robot: ParallelRobot, a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(pin.difference(robot.model, a, b)))


def _holds(robot: ParallelRobot, q: np.ndarray) -> bool:
    return dynamics_of(robot).equilibrium(q, check=False).holds


def _gravity_along_singular_motion(robot: ParallelRobot, q: np.ndarray) -> float:
    """w^T G(q): the gravity torque along the left singular vector w of [S, J^T] (nv).

    It is zero where some action and constraint force balance gravity at rest, and
    smooth across the singular set, unlike the least-squares residual, which jumps.
    """
    a = np.hstack([robot.S, robot.velocity_jacobian(q).T])
    w = np.linalg.svd(a)[0][:, -1]
    w = w * (1.0 if w[np.argmax(np.abs(w))] > 0 else -1.0)
    gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    return float(w @ gravity)


def _held_or_same(robot: ParallelRobot, q: np.ndarray, tol: float) -> np.ndarray:
    held = _descend_held(robot, q, tol)
    return q if held is None else held


def _descend_held(robot: ParallelRobot, q: np.ndarray, tol: float, iters: int = 40):
    """Minimum-norm Newton steps on (s(q), w^T G(q)) = 0 in charts of the manifold.

    A zero of both is a singular pose some action holds; None when the descent
    does not end on one.
    """

    def f(q: np.ndarray) -> np.ndarray:
        return np.array([_signed_measure(robot, q), _gravity_along_singular_motion(robot, q)])

    h = 1e-6
    try:
        value = f(q)
        for _ in range(iters):
            if _is_singular(robot, q, tol) and _holds(robot, q):
                return q
            basis = null_space(robot.constraint_jacobian(q))
            jac = np.column_stack(
                [
                    (f(_move(robot, q, h * n)) - f(_move(robot, q, -h * n))) / (2 * h)
                    for n in basis.T
                ]
            )
            step = -np.linalg.lstsq(jac, value, rcond=None)[0]
            length = float(np.linalg.norm(step))
            if not math.isfinite(length) or length == 0.0:
                return None
            if length > 0.5:
                step *= 0.5 / length
            alpha = 1.0
            while True:
                trial = _move(robot, q, alpha * (basis @ step))
                trial_value = f(trial)
                if np.linalg.norm(trial_value) < np.linalg.norm(value) or alpha < 1e-3:
                    break
                alpha *= 0.5
            if not np.linalg.norm(trial_value) < np.linalg.norm(value):
                break
            q, value = trial, trial_value
        return q if _is_singular(robot, q, tol) and _holds(robot, q) else None
    except (AssemblyError, DynamicsError, np.linalg.LinAlgError):
        return None


def _spread(
    robot: ParallelRobot,
    found: list[np.ndarray],
    holdable: list[bool],
    named: dict[str, np.ndarray | None],
    max_poses: int,
    min_distance: float,
) -> list[tuple[str | None, np.ndarray]]:
    chosen: list[tuple[str | None, np.ndarray]] = []
    for name, q in named.items():
        if q is not None and any(_distance(robot, _wrapped(robot, q), f) < 1e-6 for f in found):
            chosen.append((name, q))
    for wanted in (True, False):  # poses some action holds first
        pool = [q for q, h in zip(found, holdable, strict=True) if h is wanted]
        _farthest(robot, pool, chosen, max_poses, min_distance)
    return chosen[:max_poses]


def _farthest(
    robot: ParallelRobot,
    pool: list[np.ndarray],
    chosen: list[tuple[str | None, np.ndarray]],
    max_poses: int,
    min_distance: float,
) -> None:
    """Add poses of ``pool`` to ``chosen`` in farthest-point order, ``min_distance`` apart."""
    pool = [q for q in pool if all(_distance(robot, q, c) >= min_distance for _, c in chosen)]
    while pool and len(chosen) < max_poses:
        if chosen:
            gaps = [min(_distance(robot, q, c) for _, c in chosen) for q in pool]
            k = int(np.argmax(gaps))
        else:
            k = int(np.argmin([robot.singularity_measure(q) for q in pool]))
        q = pool.pop(k)
        chosen.append((None, q))
        pool = [p for p in pool if _distance(robot, p, q) >= min_distance]


def _record(robot: ParallelRobot, q: np.ndarray, name: str, named: bool) -> SingularPose:
    phi_r = robot.constraint_jacobian(q)[:, robot.passive_v]
    _, sv, vt = np.linalg.svd(phi_r)
    motion = vt[-1] * (1.0 if vt[-1][np.argmax(np.abs(vt[-1]))] > 0 else -1.0)
    ee = None if robot.end_effector is None else robot.frame_position(robot.end_effector, q)
    return SingularPose(
        name=name,
        configuration=q.copy(),
        singularity_measure=float(sv.min()),
        end_effector=ee,
        motion=motion,
        named=named,
        holds=_holds(robot, q),
        joints=_joint_values(robot, q),
    )


def _joint_values(robot: ParallelRobot, q: np.ndarray) -> dict[str, float | list[float]]:
    out: dict[str, float | list[float]] = {}
    for j, name in enumerate(robot.joint_names, start=1):
        joint = robot.model.joints[j]
        values = q[joint.idx_q : joint.idx_q + joint.nq]
        if joint.nq == 1:
            out[name] = float(values[0])
        else:  # a ball joint: the rotation vector that poses take
            rotation = pin.Quaternion(np.asarray(values, dtype=float)).toRotationMatrix()
            out[name] = [float(v) for v in pin.log3(rotation)]
    return out


def _flow(joints: dict[str, float | list[float]]) -> str:
    def value(v: float | list[float]) -> str:
        return repr(float(v)) if not isinstance(v, list) else "[" + ", ".join(map(repr, v)) + "]"

    return "{" + ", ".join(f"{k}: {value(v)}" for k, v in joints.items()) + "}"
