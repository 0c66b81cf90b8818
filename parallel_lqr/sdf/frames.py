"""Frames of an SDF model: every pose resolved in the model frame.

An SDF pose is relative to the default frame of its element (the model frame for
links, the child link for joints, the link for inertials, visuals and collisions) or
to the frame it names (``relative_to``, SDF >= 1.7; ``frame``, SDF 1.5 and 1.6).  A
named frame is ``__model__``, ``world`` (the model's own ``<pose>``), a link, a joint
or a ``<frame>``.  :class:`FrameGraph` follows those references, with Pinocchio's SE3
composition, and refuses cycles.
"""

from __future__ import annotations

from collections.abc import Mapping

import pinocchio as pin

from parallel_lqr.sdf.parse import Joint, Link, ParsedModel, Pose, SdfProblem


class FrameGraph:
    """Resolves poses of links, joints and ``<frame>`` elements in the model frame.

    Parameters
    ----------
    model_pose:
        The model's own ``<pose>`` in the world.
    links, joints:
        The model's links and joints by name.
    frames:
        Its ``<frame>`` elements: pose and the frame they are attached to.
    """

    def __init__(
        self,
        model_pose: pin.SE3,
        links: Mapping[str, Link],
        joints: Mapping[str, Joint],
        frames: Mapping[str, tuple[Pose, str | None]],
    ) -> None:
        self._model_pose = model_pose
        self._links = links
        self._joints = joints
        self._frames = frames
        self._cache: dict[str, pin.SE3] = {}
        self._active: set[str] = set()

    @classmethod
    def of(cls, model: ParsedModel) -> FrameGraph:
        """The frame graph of a parsed model."""
        return cls(model.pose, model.links, model.joints, model.frames)

    def resolve(self, pose: Pose, default: str, what: str) -> pin.SE3:
        """Pose in the model frame of ``pose``, read relative to its frame or ``default``."""
        base = pose.relative_to if pose.relative_to else default
        return self.frame(base, what) * pose.local

    def frame(self, name: str, what: str) -> pin.SE3:
        """Placement of frame ``name`` in the model frame; ``what`` names the asker in errors."""
        if name == "__model__":
            return pin.SE3.Identity()
        if name == "world":
            return self._model_pose.inverse()
        if name in self._cache:
            return self._cache[name]
        if name in self._active:
            raise SdfProblem(f"{what}: the poses around frame {name!r} form a cycle")
        self._active.add(name)
        try:
            if name in self._links:
                out = self.resolve(self._links[name].pose, "__model__", f"link {name!r}")
            elif name in self._joints:
                joint = self._joints[name]
                out = self.resolve(joint.pose, joint.child, f"joint {name!r}")
            elif name in self._frames:
                pose, attached_to = self._frames[name]
                out = self.resolve(pose, attached_to or "__model__", f"frame {name!r}")
            else:
                raise SdfProblem(
                    f"{what}: unknown frame {name!r}; frames are '__model__', 'world', "
                    "the links, the joints and the <frame> elements of the model"
                )
        finally:
            self._active.discard(name)
        self._cache[name] = out
        return out
