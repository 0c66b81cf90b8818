"""The tangent-space problem at a fixed point (paper Section IV, Eq. 20).

Whether (x0, u0) is a fixed point at all (:func:`check_fixed_point`), its
linearisation A~ = U^T g_x U, B~ = U^T g_u in an orthonormal tangent basis U
(:func:`tangent_linearization`), the split of that basis into controlled and
idle modes (:func:`split_linearization`; idle motions are those of
:mod:`parallel_lqr.idle`), and, when the PBH test fails there, what would make
the mode controllable (:func:`stabilizability_hint`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.errors import ControllerError, RobotDescriptionError
from parallel_lqr.idle import IDLE_NEUTRAL, split_tangent
from parallel_lqr.joints import unit_label
from parallel_lqr.stabilizability import pbh_margins, stabilizability
from parallel_lqr.tangent import tangent_basis

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot

IDLE_CONTROL_MARGIN = 2e-3
"""A stable, non-neutral idle mode (a hanging rod's pendulum) is controlled when
its relative PBH margin is at least this (a rod coupled to a crank by design:
6.9e-3), and left out when it is weakly controllable (Gepetto's talos_like and
wl16_like rods, 10 g on a 13 kg leg: 3.5e-4 to 6.5e-4)."""


def tangent_linearization(
    robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray, basis: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A~, B~, U) at a fixed point: U^T g_x U and U^T g_u (Eq. 20)."""
    lin = dynamics_of(robot).derivatives(x0, u0)
    u_basis = tangent_basis(robot.state_constraint_jacobian(x0)) if basis is None else basis
    return (*lin.in_basis(u_basis), u_basis)


@dataclass(frozen=True)
class SplitLinearization:
    """The tangent linearisation at a fixed point, split into controlled and idle modes.

    Attributes
    ----------
    A, B, U:
        Controlled part: U_c^T g_x U_c, U_c^T g_u and U_c (2 nv x d_c).
    A_full, B_full, U_full:
        The whole tangent space, in the basis [U_c, U_i].
    n_controlled:
        d_c, the number of controlled tangent coordinates.
    n_coupled:
        How many of them are idle coordinates kept because their mode is not
        neutral (:data:`IDLE_NEUTRAL`).
    """

    A: np.ndarray
    B: np.ndarray
    U: np.ndarray
    A_full: np.ndarray
    B_full: np.ndarray
    U_full: np.ndarray
    n_controlled: int
    n_coupled: int = 0

    @property
    def U_idle(self) -> np.ndarray:
        return self.U_full[:, self.n_controlled :]


def split_linearization(
    robot: ParallelRobot,
    x0: np.ndarray,
    u0: np.ndarray,
    *,
    exclude_idle: bool = True,
    keep: str = "unstable",
) -> SplitLinearization:
    """(A~, B~, U) on the modes left once the idle motions are set aside (Eq. 20).

    ``keep`` says which idle modes stay in the controlled set: ``"unstable"``
    (real part >= :data:`IDLE_NEUTRAL`: an inverted rod; and stable modes with
    magnitude >= IDLE_NEUTRAL that are well controllable, PBH margin >=
    :data:`IDLE_CONTROL_MARGIN`) or ``"coupled"`` (every mode of magnitude >=
    IDLE_NEUTRAL: a weakly controllable hanging rod's pendulum too).
    """
    if keep not in ("unstable", "coupled"):
        raise ControllerError(f"keep must be 'unstable' or 'coupled', got {keep!r}")
    lin = dynamics_of(robot).derivatives(x0, u0)
    full = tangent_basis(robot.state_constraint_jacobian(x0))
    if exclude_idle:
        u_c, u_i = split_tangent(robot, x0, full)
        full = np.hstack([u_c, u_i])
    else:
        u_c = full
    a_full, b_full = lin.in_basis(full)
    d = u_c.shape[1]
    coupled = 0
    if d < full.shape[1]:
        # idle modes that must be controlled go back to the controlled set:
        # the invariant subspace of the idle block for those eigenvalues
        idle_eigs = np.linalg.eigvals(a_full[d:, d:])
        controllable = pbh_margins(a_full, b_full, idle_eigs) >= IDLE_CONTROL_MARGIN

        def chosen(re: float, im: float) -> bool:
            size = float(np.hypot(re, im))
            if keep == "coupled" or re >= IDLE_NEUTRAL:
                return size >= IDLE_NEUTRAL
            near = int(np.argmin(np.abs(idle_eigs - complex(re, im))))
            return size >= IDLE_NEUTRAL and bool(controllable[near])

        _, vec, coupled = scipy.linalg.schur(a_full[d:, d:], output="real", sort=chosen)
        rot = scipy.linalg.block_diag(np.eye(d), vec)
        full = full @ rot
        a_full, b_full = rot.T @ a_full @ rot, rot.T @ b_full
        d += coupled
        u_c = full[:, :d]
    return SplitLinearization(
        a_full[:d, :d], b_full[:d], u_c, a_full, b_full, full, d, int(coupled)
    )


def stabilizability_hint(robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray) -> str:
    """What would make the failing mode controllable, tested rather than guessed.

    Along the holding family u = u_min + N s the linearisation is affine in s
    (g is affine in u), so a mode that some preload makes controllable is
    controllable for almost every s; a few members (0, fractions of the effort
    scale along each direction, two generic combinations) are tested with the
    PBH test before any preload is suggested.
    """
    dyn = dynamics_of(robot)
    eq = dyn.equilibrium(x0[: robot.nq], check=False)
    names = robot.passive_names
    passive = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    elsewhere = "hold another pose or actuate another joint" + (f" ({passive})" if passive else "")
    if eq.unique:
        return ". The holding action is unique, so no preload helps: " + elsewhere
    unit = unit_label(robot.actuator_units)
    current = np.round(eq.family.T @ (u0 - eq.u_min), 3).tolist()
    try:
        scale = float(robot.effort_limits().max())
    except RobotDescriptionError:
        scale = max(1.0, 10.0 * float(np.abs(eq.u_min).max()))
    k = eq.family_dim
    members = [np.zeros(k)]
    for c in (0.05, 0.25, 0.5, 1.0):
        for i in range(k):
            for sign in (1.0, -1.0):
                s = np.zeros(k)
                s[i] = sign * c * scale
                members.append(s)
    rng = np.random.default_rng(0)
    members += [0.5 * scale * rng.standard_normal(k) for _ in range(2)]
    found = []
    for s in members:
        a, b, _ = tangent_linearization(robot, x0, eq.u_min + eq.family @ s)
        report = stabilizability(a, b)
        if report.stabilizable:
            found.append((report.margin, s))
    if not found:
        return (
            f". No preload helps ({len(members)} tried on the {k}-parameter holding family, up "
            f"to {scale:.3g} {unit}): " + elsewhere
        )
    margin, s_best = max(found, key=lambda item: item[0])
    return (
        f". Preload {current} {unit} leaves it so, {np.round(s_best, 3).tolist()} {unit} does "
        f"not (PBH {margin:.2g}): holding_equilibrium(robot, pose, preload=...) or the pose's "
        "preload"
    )


def check_fixed_point(robot: ParallelRobot, x0: np.ndarray, u0: np.ndarray, where: str) -> None:
    """Refuse a fixed point that is not one: x0 must be at rest and u0 must hold it.

    Raises
    ------
    EquilibriumError
        When no action at all holds the robot at x0.
    ControllerError
        When x0 moves, or when u0 is not one of the actions that hold it.
    """
    dyn = dynamics_of(robot)
    v = x0[robot.nq :]
    if np.abs(v).max(initial=0.0) > 1e-9:
        raise ControllerError(
            f"{where}: x0 is not at rest (|v| = {np.linalg.norm(v):.3g}); a fixed point has v = 0"
        )
    residual = float(np.linalg.norm(dyn.g(x0, u0)))
    tolerance = dyn.holding_tolerance(x0)
    if residual <= tolerance:
        return
    best = dyn.equilibrium(x0[: robot.nq], check=False)
    if not best.holds:
        raise dyn.equilibrium_error(best)
    raise ControllerError(
        f"{where}: u0 does not hold x0 (acceleration residual {residual:.3g}, tolerance "
        f"{tolerance:.2g}); the actions that do are parallel_lqr.holding_equilibrium(robot, q)"
    )
