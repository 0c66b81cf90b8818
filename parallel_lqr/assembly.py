"""Assembly from a poor guess: damped least squares on the closures, with restarts.

:meth:`ParallelRobot.project_configuration` is Gauss-Newton with minimum-norm
steps: fast, and the right tool to pull a nearly assembled configuration back
onto Phi(q) = 0.  From a URDF zero it can fail.  Models written elsewhere
often put every link along one axis at zero, a stationary point of
||Phi(q)||^2 where the gradient Phi_q^T Phi vanishes although Phi does not (a
stretched chain asked to reach a nearer point), and Gauss-Newton stays there.

:func:`solve_assembly` minimises (1/2) ||Phi(q)||^2 by Levenberg-Marquardt in
the tangent space (steps dq = -Phi_q^T (Phi_q Phi_q^T + lambda I)^-1 Phi,
applied with ``integrate``, so ball joints stay unit quaternions), with
Nielsen's update of the damping lambda.  When it stalls above the tolerance (a
saddle or a local minimum), it restarts from the best point found, moved along
a random tangent direction whose size grows with the restart count, and when
those restarts run out, from random configurations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Residual = Callable[[np.ndarray], np.ndarray]
Jacobian = Callable[[np.ndarray], np.ndarray]
Retraction = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class AssemblyResult:
    """The outcome of :func:`solve_assembly`.

    Attributes
    ----------
    q:
        The best configuration found (nq).
    residual:
        ||Phi(q)|| there [m, rad].
    iterations:
        Levenberg-Marquardt iterations over all starts (one Jacobian each).
    restarts:
        Restarts taken after a stall.
    converged:
        Whether ``residual`` reached the tolerance.
    """

    q: np.ndarray
    residual: float
    iterations: int
    restarts: int
    converged: bool


def solve_assembly(
    residual: Residual,
    jacobian: Jacobian,
    integrate: Retraction,
    q0: np.ndarray,
    nv: int,
    *,
    tol: float = 1e-12,
    max_iter: int = 400,
    restarts: int = 30,
    random_start: Callable[[np.random.Generator], np.ndarray] | None = None,
    seed: int = 0,
    patience: int = 10,
) -> AssemblyResult:
    """Find q with ||Phi(q)|| <= tol from the guess q0 (Levenberg-Marquardt with restarts).

    Parameters
    ----------
    residual, jacobian:
        Phi(q) (m) and its Jacobian Phi_q (m x nv), in tangent coordinates.
    integrate:
        ``integrate(q, dq)``, q moved along the tangent vector dq (nv).
    q0:
        The guess (nq).
    nv:
        Tangent dimension.
    tol:
        Residual norm to reach [m, rad].
    max_iter:
        Iterations per start.
    restarts:
        Starts after the first one: half perturb the best point, the rest are
        ``random_start(rng)`` (when given).
    seed:
        Seed of the perturbations, so the result is reproducible.
    patience:
        Give up after this many restarts in a row that do not lower the best
        residual by 1e-6 of itself: every start then ends in the same
        minimum, which is the sign of closures that cannot close at all.
    """
    rng = np.random.default_rng(seed)
    best_q = np.array(q0, dtype=float)
    best = float(np.linalg.norm(residual(best_q)))
    total = 0
    start = best_q
    idle = 0
    attempt = 0
    for attempt in range(restarts + 1):  # noqa: B007 (the count is reported)
        q, norm, its = _levenberg_marquardt(residual, jacobian, integrate, start, tol, max_iter)
        total += its
        idle = 0 if norm < best * (1 - 1e-6) else idle + 1
        if norm < best:
            best_q, best = q, norm
        if best <= tol:
            return AssemblyResult(best_q, best, total, attempt, True)
        if attempt and idle >= patience:
            break
        if random_start is not None and attempt >= restarts // 2:
            start = random_start(rng)
        else:
            scale = min(np.pi, 0.1 * (attempt + 1))
            start = integrate(best_q, scale * rng.standard_normal(nv))
    # no start closes every loop: settle the best one at a stationary point, so that
    # the closures that can close do and the residual left is the unavoidable one
    q, norm, its = _levenberg_marquardt(
        residual, jacobian, integrate, best_q, tol, max_iter, patient=True
    )
    if norm < best:
        best_q, best = q, norm
    return AssemblyResult(best_q, best, total + its, attempt, best <= tol)


def _levenberg_marquardt(
    residual: Residual,
    jacobian: Jacobian,
    integrate: Retraction,
    q: np.ndarray,
    tol: float,
    max_iter: int,
    *,
    patient: bool = False,
) -> tuple[np.ndarray, float, int]:
    """Levenberg-Marquardt from q; stops at tol, at a stationary point, or on a stall.

    A stall is 30 steps without a relative decrease of 1e-6 in the cost (a
    restart does better); ``patient`` waits for the gradient to vanish instead.
    """
    r = residual(q)
    cost = 0.5 * float(r @ r)
    lam, nu = None, 2.0
    it = 0
    stall = 0
    while it < max_iter and np.sqrt(2 * cost) > tol:
        jac = jacobian(q)
        it += 1
        gram = jac @ jac.T
        if lam is None:
            lam = 1e-3 * max(float(np.max(np.diag(gram), initial=0.0)), 1e-12)
        grad = jac.T @ r
        if float(np.linalg.norm(grad)) <= 1e-14 * max(1.0, np.sqrt(2 * cost)):
            break  # stationary point above the tolerance: a restart must move it
        try:
            y = np.linalg.solve(gram + lam * np.eye(gram.shape[0]), r)
        except np.linalg.LinAlgError:
            lam *= 10
            continue
        step = -jac.T @ y
        trial = integrate(q, step)
        r_trial = residual(trial)
        cost_trial = 0.5 * float(r_trial @ r_trial)
        # gain ratio: actual decrease over the decrease the damped model predicts; the
        # decrease as (r - r')(r + r')/2 keeps its accuracy when one closure that cannot
        # close dominates the cost
        decrease = 0.5 * float((r - r_trial) @ (r + r_trial))
        predicted = 0.5 * float(step @ (lam * step - grad))
        rho = decrease / predicted if predicted > 0 else -1.0
        if rho > 0:
            slow = decrease < 1e-6 * cost and not patient
            stall = stall + 1 if slow else 0
            q, r, cost = trial, r_trial, cost_trial
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
        else:
            lam *= nu
            nu *= 2.0
            stall += 1
        if stall > 30 or lam > 1e12:
            break
    return q, float(np.sqrt(2 * cost)), it
