"""Settings of a MuJoCo model of a robot: softness, realism terms, integration.

One frozen record, :class:`MujocoOptions`, read by the MJCF writer
(:mod:`parallel_lqr.mujoco.mjcf`) and by the plant
(:mod:`parallel_lqr.mujoco.plant`).  The defaults make MuJoCo as close to the
package's own rigid, frictionless plant as MuJoCo allows: the stiffest
constraint impedance (solimp ``d`` = 0.9999, MuJoCo's maximum), no damping,
friction loss, armature or delay, RK4 at the control rate, no contacts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from parallel_lqr.errors import MujocoError

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
"""MuJoCo's integrators, as MJCF writes them."""

JointValue = float | Mapping[str, float]
"""One value for every joint, or a value per joint name (others 0)."""


@dataclass(frozen=True)
class MujocoOptions:
    """How a robot becomes a MuJoCo model.

    Attributes
    ----------
    solref:
        Equality-constraint reference (timeconst [s], dampratio [-]): how
        fast MuJoCo pulls a drifted closure back.  It does not change the
        accelerations at an assembled state (the reference acceleration is
        zero there), only the drift along a run.  The default, 5 ms (five
        steps at 1 kHz), kept case A's joint angles within 5e-6 rad of the
        package's plant over 6 s on the five-bar (0.02 s, MuJoCo's default:
        7e-5 rad).
    solimp:
        Equality-constraint impedance (d0, d_width, width [m], midpoint,
        power).  At an assembled state the impedance is d0; MuJoCo's soft
        constraints then give accelerations that differ from the rigid ones
        by a relative error of about (1 - d)/d (0.9999 is MuJoCo's maximum).
    damping:
        Joint viscous damping [N m s/rad or N s/m]: a number for every
        joint or ``{joint: value}``.
    frictionloss:
        Joint dry friction [N m or N] (MuJoCo's ``frictionloss``).
    armature:
        Rotor inertia added to each joint's diagonal of the mass matrix
        [kg m^2 or kg].
    actuator_delay:
        Transport delay of every actuator [s] (MuJoCo's actuator ``delay``,
        a zero-order-hold history buffer); 0 for none.
    timestep:
        MuJoCo's step [s]; ``None`` takes the control period divided by
        the simulation's substeps.
    integrator:
        One of :data:`INTEGRATORS`.
    ctrl_limited:
        Write the URDF effort limits as each motor's ``ctrlrange`` (MuJoCo
        then clamps the command).  The simulator turns it off when it runs
        without saturation, so both plants see the same torques.
    contacts:
        Let the drawn shapes collide (off: the package's plant has no
        contacts, and the links of a linkage overlap at the joints).
    solver_tolerance:
        Tolerance of MuJoCo's constraint solver.
    """

    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
    damping: JointValue = 0.0
    frictionloss: JointValue = 0.0
    armature: JointValue = 0.0
    actuator_delay: float = 0.0
    timestep: float | None = None
    integrator: str = "RK4"
    ctrl_limited: bool = True
    contacts: bool = False
    solver_tolerance: float = 1e-12

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise MujocoError(
                f"integrator must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}"
            )
        if len(self.solref) != 2 or not all(math.isfinite(v) for v in self.solref):
            raise MujocoError(f"solref must be two finite numbers, got {self.solref!r}")
        if len(self.solimp) != 5 or not 0 < self.solimp[0] < 1 or not 0 < self.solimp[1] < 1:
            raise MujocoError(
                f"solimp must be five numbers with 0 < d0, d_width < 1, got {self.solimp!r}"
            )
        if not self.actuator_delay >= 0:
            raise MujocoError(f"actuator_delay must be >= 0 s, got {self.actuator_delay!r}")
        if self.timestep is not None and not self.timestep > 0:
            raise MujocoError(f"timestep must be positive, got {self.timestep!r}")
        for name in ("damping", "frictionloss", "armature"):
            value = getattr(self, name)
            values = value.values() if isinstance(value, Mapping) else [value]
            if not all(isinstance(v, int | float) and v >= 0 for v in values):
                raise MujocoError(f"{name} must be >= 0 (a number or {{joint: number}})")

    def joint_value(self, name: str, joint: str) -> float:
        """The value of ``damping``, ``frictionloss`` or ``armature`` at one joint."""
        value = getattr(self, name)
        if isinstance(value, Mapping):
            return float(value.get(joint, 0.0))
        return float(value)

    def unknown_joints(self, joints: set[str]) -> list[str]:
        """Joint names given per joint that the robot does not have."""
        out = []
        for name in ("damping", "frictionloss", "armature"):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                out += [j for j in value if j not in joints]
        return sorted(set(out))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready settings, for records and reports."""
        out = asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
            elif isinstance(value, Mapping):
                out[key] = dict(value)
        return out
