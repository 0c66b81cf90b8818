"""Plants: what :func:`parallel_lqr.simulation.simulate` integrates.

A plant holds the true state of the simulated robot and advances it under an
action held over one control period.  The closed loop
(:mod:`parallel_lqr.simulation`) asks nothing else of it, so another physics
engine (a MuJoCo plant, say) fits in without touching the loop.  The state is
always given in the coordinates of the plant's :attr:`Plant.robot`:
x = (q, v), joints in the order of its Pinocchio model, actions in the order
of its actuated joints.

:class:`PinocchioPlant` is the package's own: fixed-step RK4
(:func:`parallel_lqr.integration.rk4_step`) on the exact constrained dynamics
g (Eq. 6), then a projection back onto the state manifold.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from parallel_lqr.dynamics import ConstrainedDynamics, External, dynamics_of
from parallel_lqr.errors import DynamicsError
from parallel_lqr.integration import rk4_step

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

PROJECTION_TOL = 1e-12
"""Drift ||F(x)|| below which a step's state is kept as it is (already on X)."""


@runtime_checkable
class Plant(Protocol):
    """What the simulation loop needs from a plant.

    Attributes
    ----------
    robot:
        The model whose coordinates the plant's states use (sizes, joint and
        frame names, the end effector where pushes act by default).
    name:
        Short name of the physics, recorded in the run (``"pinocchio"``).
    settings:
        The plant's settings (integrator, step, tolerances, model changes),
        JSON-ready; recorded in the run.
    """

    robot: ParallelRobot

    @property
    def name(self) -> str: ...

    @property
    def settings(self) -> dict[str, Any]: ...

    def reset(self, x0: np.ndarray) -> np.ndarray:
        """Start from ``x0``; returns the state actually taken (e.g. projected onto X)."""
        ...

    def step(self, u: np.ndarray, external: External, h: float) -> np.ndarray:
        """Advance the plant's state by ``h`` [s] with ``u`` held and the external
        wrenches applied (frame name or id of :attr:`robot` -> world-axis force (3)
        [N] or wrench (6) [N, N m] at the frame origin); returns the new state,
        before any correction of the constraint drift."""
        ...

    def residual(self, x: np.ndarray) -> float:
        """||F(x)||, the loop-closure drift of a state (Eq. 3)."""
        ...

    def project(self, x: np.ndarray) -> np.ndarray:
        """Correct the drift of the state last returned by :meth:`step` and go on from
        the result, which is returned; a plant that keeps its constraints itself
        returns ``x`` unchanged."""
        ...


class PinocchioPlant:
    """The package's plant: RK4 on the exact constrained dynamics, with projection.

    Parameters
    ----------
    robot:
        The simulated robot: the controller's model, or one with other
        parameters for model-error studies (e.g. :meth:`ParallelRobot.scaled`).
    substeps:
        RK4 steps per :meth:`step` call (per control period).
    native:
        Step in the native core (:mod:`parallel_lqr.native`: the same states,
        bit for bit, several times faster): None (default) when it can be built,
        True to require it, False for the Python path (the reference).

    Notes
    -----
    With the native core, a period (external wrenches included) is one C++ call
    that also returns the state's drift, equal to :meth:`ParallelRobot.drift` to
    rounding (1e-14 relative or 1e-18 absolute).  After each period the state is
    projected back onto the manifold
    (Gauss-Newton on Phi, then v onto null(J)) when its drift exceeds
    :data:`PROJECTION_TOL`; the drift before projection is what
    :meth:`residual` reports.
    """

    name = "pinocchio"

    def __init__(
        self, robot: ParallelRobot, *, substeps: int = 1, native: bool | None = None
    ) -> None:
        if int(substeps) != substeps or substeps < 1:
            raise DynamicsError(f"substeps must be a positive integer, got {substeps}")
        self.robot = robot
        self.substeps = int(substeps)
        self._dyn = (
            dynamics_of(robot) if native is None else ConstrainedDynamics(robot, native=native)
        )
        # the RK4 stages move along the manifold: Pinocchio's integrate for ball joints
        self._add = robot.state_integrate if robot.nq != robot.nv else None
        self._x = np.zeros(robot.nx)
        self._checked: tuple[np.ndarray | None, float] = (None, 0.0)
        # one field for the whole run, its action set at each period (no wrenches)
        self._held = self._dyn.held_field()
        # the whole period in C++ (the same doubles), and its drift in the same call
        self._native = self._dyn.native

    @property
    def settings(self) -> dict[str, Any]:
        return {
            "robot": self.robot.name,
            "integrator": "rk4",
            "substeps": self.substeps,
            "projection_tol": PROJECTION_TOL,
        }

    def reset(self, x0: np.ndarray) -> np.ndarray:
        self._x = self.robot.project_state(np.asarray(x0, dtype=float))
        return self._x

    def step(self, u: np.ndarray, external: External, h: float) -> np.ndarray:
        native = self._native
        if native is not None:
            u = self._dyn._check_u(u)
            wrenches = self._dyn._wrenches(external) if external else []
            done = native.step(self._x, u, wrenches, h, self.substeps)
            if done is not None:  # else a stage did not converge: the Python path redoes it
                x, drift = done
                self._x = x
                self._checked = (x, drift)
                return x
        x, hs = self._x, h / self.substeps
        for _ in range(self.substeps):
            x = self.integrate(x, u, external, hs)
        self._x = x
        return x

    def integrate(self, x: np.ndarray, u: np.ndarray, external: External, h: float) -> np.ndarray:
        """One RK4 step of g from ``x`` (no projection, no state kept), through the
        robot's retraction when nq != nv (ball joints); in the native core when there."""
        native = self._native
        if native is not None:
            wrenches = self._dyn._wrenches(external) if external else []
            done = native.step(x, self._dyn._check_u(u), wrenches, h, 1)
            if done is not None:
                return done[0]
        if external:
            return rk4_step(self._dyn.field(u, external), 0.0, x, h, self._add)
        f, hold = self._held
        hold(u)
        return rk4_step(f, 0.0, x, h, self._add)

    def residual(self, x: np.ndarray) -> float:
        last, value = self._checked
        if last is x:  # the drift the native step computed with x
            return value
        value = self.robot.drift(x)
        self._checked = (x, value)
        return value

    def project(self, x: np.ndarray) -> np.ndarray:
        last, value = self._checked
        drift = value if last is x else self.residual(x)
        self._x = self.robot.project_state(x) if drift > PROJECTION_TOL else x
        return self._x


def as_plant(plant: Plant | None, robot: ParallelRobot) -> Plant:
    """``plant``, checked against the controller's model ``robot``; default its own plant."""
    if plant is None:
        return PinocchioPlant(robot)
    if not isinstance(plant, Plant):
        raise DynamicsError(
            f"plant must implement parallel_lqr.plant.Plant (reset, step, residual, project, "
            f"name, settings, robot), got {type(plant).__name__}; wrap a robot as "
            "PinocchioPlant(robot)"
        )
    other = plant.robot
    if other.nx != robot.nx or other.nu != robot.nu:
        raise DynamicsError(
            f"the plant ({other.name}: {other.nx} states, {other.nu} actions) must have the "
            f"controller model's sizes ({robot.name}: {robot.nx} states, {robot.nu} actions)"
        )
    return plant
