"""What a C export holds: a control law reduced to its tables, with the robot's names and units.

An :class:`ExportedLaw` is built from a :class:`~parallel_lqr.lqr.FixedPointLQR` or a
:class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` and keeps exactly the numbers the Python law
evaluates (u0, x0, G = K~ U^T at a fixed point; the knots, reference states and actions
and the gains along a trajectory), so the generated C code can repeat the same arithmetic.
The state layout is described joint by joint (:class:`JointSegment`), because x ⊖ x0
is taken per joint: a plain difference for revolute and prismatic joints, the Lie-group
difference of Pinocchio for joints whose configuration has more coordinates than
velocities.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.trajectory_lqr import TrajectoryLQR

if TYPE_CHECKING:
    import pinocchio as pin

    from parallel_lqr.robot import ParallelRobot

VECTOR, SPHERICAL = "vector", "spherical"
"""Kinds of joint segments, each with its own C difference code (see codegen)."""


@dataclass(frozen=True)
class JointSegment:
    """One joint's place in the state x = (q, v).

    Attributes
    ----------
    name:
        Joint name.
    kind:
        ``"vector"`` (q - q0) or ``"spherical"`` (unit quaternion x, y, z, w;
        Pinocchio's log3 difference).
    idx_q, nq, idx_v, nv:
        Coordinates of the joint in q and in v.
    unit_q, unit_v:
        Units of the joint's coordinates and velocities, for the header's comments.
    """

    name: str
    kind: str
    idx_q: int
    nq: int
    idx_v: int
    nv: int
    unit_q: str
    unit_v: str


@dataclass(frozen=True)
class ExportedLaw:
    """The tables of a fixed-point or trajectory tangent-space LQR, ready for code generation.

    Attributes
    ----------
    kind:
        ``"fixed_point"`` (u = u0 - G (x ⊖ x0), Eq. 25) or ``"trajectory"``
        (u = u0(t) - G(t) (x ⊖ x0(t)), Eq. 35, linear between knots).
    robot_name:
        The robot's name.
    segments:
        The joints in the package's order, with their coordinates.
    actuated_names, actuated_units:
        Actuated joints in the order of u, and the unit of each action [N m or N].
    nq, nv, nu:
        Sizes; the state has nq + nv entries, the tangent difference 2 nv.
    x0, u0, gain:
        Fixed point: reference state (nq + nv), holding action (nu) and
        full-state gain G (nu x 2 nv).  ``None`` for a trajectory law.
    times, states, actions, gains:
        Trajectory: knot times (N,) [s], reference states (N, nq + nv), actions
        (N, nu) and gains (N, nu, 2 nv).  ``None`` for a fixed-point law.
    uniform:
        Whether the knots are uniform, as the Python law sees them (it then
        locates t by one division instead of a search).
    rate:
        Controller rate [Hz] the law was designed for, or ``None`` (a
        continuous-time design for no particular rate).  A fixed-point law with a
        rate is the discrete-time design at that rate; a trajectory law keeps its
        continuous gains at a rate its fastest closed-loop pole allows (see
        ``discrete``).
    discrete:
        Whether the gains are a discrete-time (zero-order hold) design: at
        ``rate`` for a fixed point, over each knot interval along a trajectory.
    fastest_pole:
        Trajectory law designed for a rate: modulus [rad/s] of the continuous
        design's fastest closed-loop pole, on which
        :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` chose between the
        continuous and the discrete gains.  ``None`` otherwise.
    info:
        Free text lines for the header: pose, preload, weights, trajectory file.
    """

    kind: str
    robot_name: str
    segments: tuple[JointSegment, ...]
    actuated_names: tuple[str, ...]
    actuated_units: tuple[str, ...]
    nq: int
    nv: int
    nu: int
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None
    gain: np.ndarray | None = None
    times: np.ndarray | None = None
    states: np.ndarray | None = None
    actions: np.ndarray | None = None
    gains: np.ndarray | None = None
    uniform: bool = False
    rate: float | None = None
    discrete: bool = False
    fastest_pole: float | None = None
    info: tuple[str, ...] = field(default_factory=tuple)

    @property
    def nx(self) -> int:
        return self.nq + self.nv

    @property
    def ndx(self) -> int:
        """Length of the tangent difference x ⊖ x0 (2 nv)."""
        return 2 * self.nv

    @property
    def lie_group(self) -> bool:
        """True when some joint needs a Lie-group difference (nq != nv)."""
        return any(s.kind != VECTOR for s in self.segments)

    @property
    def n_knots(self) -> int:
        return 0 if self.times is None else int(self.times.size)


def joint_segments(model: pin.Model) -> tuple[JointSegment, ...]:
    """The joints of a Pinocchio model as state segments, in the model's order.

    Raises
    ------
    ExportError
        For a joint type that has no C difference code (listing the supported ones).
    """
    out = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        short = joint.shortname()
        name = str(model.names[j])
        if joint.nq == 1 and joint.nv == 1:
            prismatic = short.startswith("JointModelP")
            unit_q, unit_v = ("m", "m/s") if prismatic else ("rad", "rad/s")
            kind = VECTOR
        elif short == "JointModelSpherical":
            kind, unit_q, unit_v = SPHERICAL, "quaternion x, y, z, w", "rad/s (local)"
        else:
            raise ExportError(
                f"joint {name!r} of type {short} has no C difference code; the C export "
                "supports revolute, prismatic and spherical joints"
            )
        out.append(
            JointSegment(name, kind, joint.idx_q, joint.nq, joint.idx_v, joint.nv, unit_q, unit_v)
        )
    return tuple(out)


def _action_units(robot: ParallelRobot, segments: tuple[JointSegment, ...]) -> tuple[str, ...]:
    by_name = {s.name: s for s in segments}
    return tuple("N" if by_name[a].unit_q == "m" else "N m" for a in robot.actuated_names)


def exported_law(
    controller: FixedPointLQR | TrajectoryLQR, *, info: tuple[str, ...] = ()
) -> ExportedLaw:
    """The tables of ``controller``, exactly the arrays its ``__call__`` reads.

    Parameters
    ----------
    controller:
        A fixed-point or trajectory tangent-space LQR.
    info:
        Extra lines for the header (how the law was designed).

    Raises
    ------
    ExportError
        For another kind of controller, a joint type without C difference code,
        or a joint type without C difference code.
    """
    robot = controller.robot
    segments = joint_segments(robot.model)
    common: dict[str, Any] = {
        "robot_name": robot.name,
        "segments": segments,
        "actuated_names": tuple(robot.actuated_names),
        "actuated_units": _action_units(robot, segments),
        "nq": robot.nq,
        "nv": robot.nv,
        "nu": robot.nu,
        "info": tuple(info),
    }
    if isinstance(controller, FixedPointLQR):
        res = controller.result
        return ExportedLaw(
            kind="fixed_point",
            x0=np.array(res.x0, dtype=float),
            u0=np.array(res.u0, dtype=float),
            gain=np.array(res.G, dtype=float),
            rate=None if res.dt is None else 1.0 / res.dt,
            discrete=res.dt is not None,
            **common,
        )
    if isinstance(controller, TrajectoryLQR):
        ref = controller.reference
        # the Python law's own choice between one division and a search
        uniform = getattr(controller, "_uniform", None)
        return ExportedLaw(
            kind="trajectory",
            times=np.array(ref.times, dtype=float),
            states=np.array(ref.states, dtype=float),
            actions=np.array(ref.actions, dtype=float),
            gains=np.array(controller.result.G, dtype=float),
            uniform=bool(ref._uniform if uniform is None else uniform),  # type: ignore[attr-defined]
            # the gains above are the ones the law uses at its rate, continuous or discrete
            rate=controller.rate,
            discrete=controller.discrete,
            fastest_pole=controller.fastest_pole,
            **common,
        )
    raise ExportError(
        f"cannot export a {type(controller).__name__}: expected a FixedPointLQR or a TrajectoryLQR"
    )
