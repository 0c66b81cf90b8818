"""Tree step of the SDF reader: the chosen sub-graph of joints and its spanning tree.

:func:`select` checks the reader's options against the model and gives each joint
its role (``outside`` the included links, ``excluded``, or active).
:func:`spanning_tree` grows a tree from the root link over the active joints:
breadth first over 1-DoF and fixed joints, so that loops close at ball joints when
they can; ball and universal joints enter the tree only to reach links that nothing
else reaches.  The active joints left out of the tree close loops.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from parallel_lqr.sdf.parse import Joint, ParsedModel, SdfProblem
from parallel_lqr.sdf.records import JointRole

ONE_DOF = frozenset({"revolute", "prismatic", "continuous"})
"""SDF joint types with one coordinate."""
TREE_SIMPLE = ONE_DOF | {"fixed"}
"""Joint types written to URDF as one joint."""
TREE_EXPANDABLE = frozenset({"ball", "universal", "revolute2"})
"""Joint types written to URDF as a chain of revolute joints through massless links."""
CLOSABLE = TREE_SIMPLE | {"ball"}
"""Joint types that can close a loop (a ``point`` or a ``frame`` closure)."""


@dataclass(frozen=True)
class Selection:
    """The sub-graph the reader writes, and the options checked against the model.

    Attributes
    ----------
    links:
        The included links.
    active:
        Joints between included links, not excluded, in document order.
    roles:
        Role of the joints that are not active (``outside`` or ``excluded``).
    frozen:
        1-DoF joints written as fixed joints, at their value [rad or m].
    axis_overrides:
        Unit replacement axes in the model frame, by joint.
    """

    links: frozenset[str]
    active: tuple[Joint, ...]
    roles: dict[str, JointRole]
    frozen: dict[str, float]
    axis_overrides: dict[str, NDArray[np.float64]]


@dataclass(frozen=True)
class SpanningTree:
    """A spanning tree of the selected links, rooted at the root link.

    Attributes
    ----------
    order:
        Links in the order they were reached, the root first.
    parent_joint:
        For every link but the root: the tree joint that attaches it, and whether it
        is traversed from its SDF child to its SDF parent (``reversed``).
    joints:
        Names of the joints in the tree.
    """

    order: tuple[str, ...]
    parent_joint: dict[str, tuple[Joint, bool]]
    joints: frozenset[str]

    def closing(self, selection: Selection) -> list[Joint]:
        """The active joints left out of the tree: each closes a loop."""
        return [j for j in selection.active if j.name not in self.joints]


def _check_names(
    names: Iterable[str], known: Mapping[str, Any], what: str, key: str, file: str
) -> None:
    unknown = sorted(set(names) - set(known))
    if unknown:
        raise SdfProblem(
            f"unknown {what} {', '.join(map(repr, unknown))} in {file}; "
            f"available: {', '.join(known)}",
            key,
        )


def select(
    model: ParsedModel,
    file: str,
    *,
    root_link: str,
    include: Iterable[str] | None,
    exclude_joints: Iterable[str],
    freeze: Mapping[str, float] | None,
    efforts: Mapping[str, float] | None,
    velocities: Mapping[str, float] | None,
    axis_overrides: Mapping[str, Sequence[float]] | None,
) -> Selection:
    """Check the reader's options against ``model`` and select the joints to write.

    ``file`` is the SDF file's name, for messages; the other parameters are those of
    :func:`~parallel_lqr.sdf.read_sdf`.

    Raises
    ------
    SdfProblem
        For unknown names, a root link outside ``include``, joints that cannot be
        frozen or have their axis replaced, malformed axes, joints to unknown links,
        and included joints that URDF cannot represent or that lack axes.
    """
    links, joints = model.links, model.joints
    _check_names([root_link], links, "root link", "root_link", file)
    selected = frozenset(links) if include is None else frozenset(include)
    _check_names(selected, links, "link(s) in include", "include", file)
    if root_link not in selected:
        raise SdfProblem(f"root link {root_link!r} is not in include", "include")
    excluded = set(exclude_joints)
    _check_names(excluded, joints, "joint(s) in exclude_joints", "exclude_joints", file)
    frozen = dict(freeze or {})
    _check_names(frozen, joints, "joint(s) in freeze", "freeze", file)
    for name in frozen:
        if joints[name].type not in ONE_DOF:
            raise SdfProblem(
                f"cannot freeze joint {name!r} of type {joints[name].type!r}; "
                "only revolute, continuous and prismatic joints can be frozen"
            )
    _check_names(efforts or {}, joints, "joint(s) in efforts", "efforts", file)
    _check_names(velocities or {}, joints, "joint(s) in velocities", "velocities", file)
    overrides: dict[str, NDArray[np.float64]] = {}
    for name, vec in (axis_overrides or {}).items():
        _check_names([name], joints, "joint in axis_overrides", "axis_overrides", file)
        if joints[name].type not in ONE_DOF:
            raise SdfProblem(
                f"axis_overrides: joint {name!r} has type {joints[name].type!r}; only revolute, "
                "continuous and prismatic axes can be replaced"
            )
        arr = np.asarray(vec, dtype=float).reshape(-1)
        if arr.shape != (3,) or np.linalg.norm(arr) < 1e-12:
            raise SdfProblem(f"axis_overrides[{name!r}] must be a non-zero 3-vector, got {vec!r}")
        overrides[name] = arr / np.linalg.norm(arr)

    roles: dict[str, JointRole] = {}
    active: list[Joint] = []
    for joint in joints.values():
        if joint.parent == "world" or joint.child == "world":
            roles[joint.name] = "outside"
        elif joint.parent not in links or joint.child not in links:
            raise SdfProblem(
                f"joint {joint.name!r} connects unknown link(s) {joint.parent!r} -> {joint.child!r}"
            )
        elif joint.parent not in selected or joint.child not in selected:
            roles[joint.name] = "outside"
        elif joint.name in excluded:
            roles[joint.name] = "excluded"
        else:
            if joint.type not in TREE_SIMPLE | TREE_EXPANDABLE:
                raise SdfProblem(
                    f"joint {joint.name!r} has type {joint.type!r}, which cannot be written to "
                    "URDF; exclude it (exclude_joints) or leave one of its links out of include. "
                    "Supported types: " + ", ".join(sorted(TREE_SIMPLE | TREE_EXPANDABLE))
                )
            needed = (
                0
                if joint.type == "fixed"
                else (1 if joint.type in ONE_DOF or joint.type == "ball" else 2)
            )
            if joint.type != "ball" and len(joint.axes) < needed:
                raise SdfProblem(f"joint {joint.name!r} ({joint.type}) needs {needed} <axis>")
            active.append(joint)
    return Selection(selected, tuple(active), roles, frozen, overrides)


def spanning_tree(selection: Selection, root_link: str) -> SpanningTree:
    """Grow the spanning tree of the selected links from ``root_link``.

    Raises
    ------
    SdfProblem
        If an included link cannot be reached from ``root_link``.
    """
    adjacency: dict[str, list[Joint]] = {name: [] for name in selection.links}
    for joint in selection.active:
        adjacency[joint.parent].append(joint)
        adjacency[joint.child].append(joint)
    parent_joint: dict[str, tuple[Joint, bool]] = {}
    order: list[str] = [root_link]
    visited = {root_link}
    in_tree: set[str] = set()

    def attach(other: str, joint: Joint, here: str) -> None:
        visited.add(other)
        in_tree.add(joint.name)
        parent_joint[other] = (joint, joint.child == here)
        order.append(other)

    def grow(frontier: deque[str]) -> None:
        while frontier:
            here = frontier.popleft()
            for joint in adjacency[here]:
                if joint.name in in_tree or joint.type not in TREE_SIMPLE:
                    continue
                other = joint.child if joint.parent == here else joint.parent
                if other in visited:
                    continue
                attach(other, joint, here)
                frontier.append(other)

    grow(deque([root_link]))
    while True:
        bridge = next(
            (
                j
                for j in selection.active
                if j.type in TREE_EXPANDABLE
                and j.name not in in_tree
                and ((j.parent in visited) != (j.child in visited))
            ),
            None,
        )
        if bridge is None:
            break
        here = bridge.parent if bridge.parent in visited else bridge.child
        other = bridge.child if here == bridge.parent else bridge.parent
        attach(other, bridge, here)
        grow(deque([other]))
    unreached = sorted(selection.links - visited)
    if unreached:
        raise SdfProblem(
            f"link(s) {', '.join(map(repr, unreached))} cannot be reached from {root_link!r} "
            "through the included joints; add the joints' links to include or remove these links"
        )
    return SpanningTree(tuple(order), parent_joint, frozenset(in_tree))
