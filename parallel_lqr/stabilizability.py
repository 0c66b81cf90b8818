"""Can (A, B) be stabilized: the PBH test on its unstable and marginal modes, and why not.

:func:`stabilizability` is the test every controller runs on its tangent-space
problem before a Riccati solve; :func:`raise_not_stabilizable` turns a failed
test into the :class:`~parallel_lqr.errors.NotStabilizableError` that names the
modes.  What would make a robot's failing mode controllable (a preload, another
pose) is :func:`parallel_lqr.fixed_point.stabilizability_hint`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parallel_lqr.errors import NotStabilizableError

PBH_TOL = 1e-7
"""Relative tolerance of the PBH rank test: a mode is uncontrollable when the
smallest singular value of [A - lambda I, B] is below PBH_TOL * ||[A, B]||."""

MARGINAL_TOL = 1e-9
"""Modes with real part above -MARGINAL_TOL count as unstable or marginal."""


@dataclass(frozen=True)
class Stabilizability:
    """PBH test of (A, B) on the unstable and marginal modes.

    Attributes
    ----------
    stabilizable:
        True when every mode with Re >= -MARGINAL_TOL is controllable.
    margin:
        Smallest relative PBH singular value over those modes (0: uncontrollable).
    modes:
        Eigenvalues of those modes.
    uncontrollable:
        The subset that fails the test.
    """

    stabilizable: bool
    margin: float
    modes: np.ndarray
    uncontrollable: np.ndarray


def stabilizability(a: np.ndarray, b: np.ndarray, *, tol: float = PBH_TOL) -> Stabilizability:
    """PBH rank test: rank [A - lambda I, B] = n for every unstable or marginal lambda.

    B is first scaled to the norm of A (a change of the units of u, which does
    not change controllability), so that the relative tolerance means the same
    for a 1e6 kg model, whose B is tiny, as for a 1 kg one.
    """
    n = a.shape[0]
    norm_a, norm_b = float(np.linalg.norm(a, 2)), float(np.linalg.norm(b, 2))
    if norm_a > 0 and norm_b > 0:
        b = b * (norm_a / norm_b)
    scale = max(1.0, float(np.linalg.norm(np.hstack([a, b]), 2)))
    eig = np.linalg.eigvals(a)
    modes = eig[eig.real >= -MARGINAL_TOL]
    margins = []
    for lam in modes:
        pbh = np.hstack([a - lam * np.eye(n), b])
        margins.append(np.linalg.svd(pbh, compute_uv=False)[-1] / scale)
    margins_arr = np.array(margins)
    bad = modes[margins_arr < tol] if modes.size else modes
    margin = float(margins_arr.min()) if modes.size else float("inf")
    return Stabilizability(bad.size == 0, margin, modes, bad)


def pbh_margins(a: np.ndarray, b: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """Relative PBH margin of each of ``modes`` (B scaled to A, as in :func:`stabilizability`)."""
    norm_a, norm_b = float(np.linalg.norm(a, 2)), float(np.linalg.norm(b, 2))
    if norm_a > 0 and norm_b > 0:
        b = b * (norm_a / norm_b)
    scale = max(1.0, float(np.linalg.norm(np.hstack([a, b]), 2)))
    eye = np.eye(a.shape[0])
    return np.array(
        [
            np.linalg.svd(np.hstack([a - lam * eye, b]), compute_uv=False)[-1] / scale
            for lam in modes
        ]
    )


def raise_not_stabilizable(report: Stabilizability, where: str, hint: str = "") -> None:
    """Raise :class:`~parallel_lqr.errors.NotStabilizableError` naming ``where`` and the modes."""
    modes = ", ".join(f"{m.real:+.4g}{m.imag:+.4g}j" for m in report.uncontrollable)
    raise NotStabilizableError(
        f"{where}: the linearisation is not stabilizable: mode(s) {modes} unstable or "
        f"marginal and the actuators cannot reach them (PBH, tolerance {PBH_TOL:g}){hint}",
        modes=report.uncontrollable,
    )
