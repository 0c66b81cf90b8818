"""Frames of an animation at a given rate, from samples of a motion.

The one resampling path of the viewer: configurations are interpolated on the
configuration manifold (Pinocchio's ``interpolate``, so quaternions stay unit), forces
and the singularity measure linearly.  The frames are at ``t0 + k / fps`` and at the
last sample time, so the animation lasts as long as the motion.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray


class Frames(NamedTuple):
    """Animation frames: times (F,) [s], configurations (F, nq), forces (F, 3) [N] or
    ``None``, singularity measure (F,) or ``None``."""

    times: NDArray[np.float64]
    qs: NDArray[np.float64]
    forces: NDArray[np.float64] | None
    singularity: NDArray[np.float64] | None


def resample(
    model: pin.Model,
    times: NDArray[np.float64],
    qs: NDArray[np.float64],
    fps: float,
    forces: NDArray[np.float64] | None = None,
    singularity: NDArray[np.float64] | None = None,
) -> Frames:
    """Resample a motion at ``fps`` frames per second [1/s].

    Parameters
    ----------
    model:
        The model the configurations belong to.
    times:
        Sample times, strictly increasing (N,) [s].
    qs:
        Configurations (N, nq).
    fps:
        Frame rate [1/s], > 0.
    forces:
        Forces at the samples (N, 3) [N], or ``None``.
    singularity:
        Singularity measure at the samples (N,), or ``None``.
    """
    t = np.asarray(times, dtype=float)
    q = np.asarray(qs, dtype=float)
    tr = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * fps)) + 1) / fps
    if t[-1] - tr[-1] > 1e-9:
        tr = np.append(tr, t[-1])
    idx = np.clip(np.searchsorted(t, tr, side="right") - 1, 0, max(t.size - 2, 0))
    qr = np.empty((tr.size, q.shape[1]))
    for j, (i, tj) in enumerate(zip(idx, tr, strict=True)):
        if t.size == 1:
            qr[j] = q[0]
            continue
        alpha = float(np.clip((tj - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0))
        qr[j] = pin.interpolate(model, q[i], q[i + 1], alpha)
    fr = None
    if forces is not None:
        fr = np.column_stack([np.interp(tr, t, forces[:, c]) for c in range(3)])
    sr = None if singularity is None else np.interp(tr, t, singularity)
    return Frames(tr, qr, fr, sr)
