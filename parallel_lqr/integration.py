"""One explicit integrator step, shared by the simulator and the planner.

Classical fourth-order Runge-Kutta for ``x_dot = f(t, x)``, where the
derivative may live in a tangent space of another size than ``x`` (a
configuration with quaternions, nq != nv): the stages are applied through a
retraction ``add(x, dx)`` (Pinocchio's ``integrate`` on the configuration
part), which is plain addition for a vector state.

The sensitivities of a step (for shooting) follow from the same function
applied to the state augmented with its variational equation: explicit
Runge-Kutta methods commute with differentiation when the stage Jacobians
are taken at the stage states, so RK4 on ``(x, X)`` with
``X_dot = g_x X + g_u U`` gives exactly the derivative of the discrete step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

State = TypeVar("State")
Derivative = Callable[[float, State], np.ndarray]
Retraction = Callable[[State, np.ndarray], State]


def rk4_step(f: Derivative, t: float, x: State, h: float, add: Retraction | None = None) -> State:
    """One RK4 step of ``x_dot = f(t, x)`` from ``(t, x)`` with step ``h`` [s].

    Parameters
    ----------
    f:
        ``f(t, x)``, the derivative at time ``t`` [s] and state ``x``.
    t:
        Time at the start of the step [s].
    x:
        State at the start of the step.
    h:
        Step length [s].
    add:
        Retraction ``add(x, dx)`` that moves ``x`` along the tangent vector
        ``dx``; plain addition if not given.

    Returns
    -------
    The state at ``t + h``.
    """
    if add is None:  # a vector state: the same arithmetic without a call per stage
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + (0.5 * h) * k1)
        k3 = f(t + 0.5 * h, x + (0.5 * h) * k2)
        k4 = f(t + h, x + h * k3)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, add(x, (0.5 * h) * k1))
    k3 = f(t + 0.5 * h, add(x, (0.5 * h) * k2))
    k4 = f(t + h, add(x, h * k3))
    return add(x, (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
