"""Reference trajectories x0(t), u0(t): storage, interpolation, files (.npz, CSV)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import TrajectoryError
from parallel_lqr.records import json_loads, names_array, write_record


@dataclass(frozen=True)
class Trajectory:
    """A time-indexed reference of states and actions.

    Attributes
    ----------
    times:
        Strictly increasing knot times (N,) [s].
    states:
        States x = (q, v) at the knots (N, nx).
    actions:
        Actions u at the knots (N, nu) [N m or N].
    joint_names, actuated_names:
        Names of the configuration and action entries (for files and plots).
    meta:
        Free-form metadata (robot name, task, crossing times, ...).
    interpolate:
        ``interpolate(x0, x1, s)`` between knots; linear when not given.  A
        robot with ball joints passes
        :meth:`~parallel_lqr.robot.ParallelRobot.state_interpolate`, so that
        interpolated quaternions stay unit (Pinocchio's ``interpolate``).
    """

    times: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    joint_names: tuple[str, ...] = ()
    actuated_names: tuple[str, ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)
    interpolate: Callable[[np.ndarray, np.ndarray, float], np.ndarray] | None = field(
        default=None, compare=False, repr=False
    )

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        states = np.atleast_2d(np.asarray(self.states, dtype=float))
        actions = np.asarray(self.actions, dtype=float)
        if actions.ndim == 1:
            actions = actions[:, None]
        if times.ndim != 1 or times.size < 2:
            raise TrajectoryError(f"expected at least 2 knot times, got shape {times.shape}")
        if np.any(np.diff(times) <= 0):
            raise TrajectoryError("knot times must be strictly increasing")
        if states.shape[0] != times.size or actions.shape[0] != times.size:
            raise TrajectoryError(
                f"{times.size} times but {states.shape[0]} states and {actions.shape[0]} actions"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "actions", actions)
        steps = np.diff(times)
        uniform = bool(np.allclose(steps, steps[0], rtol=1e-9, atol=1e-12))
        object.__setattr__(self, "_uniform", uniform)

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    @property
    def nx(self) -> int:
        return int(self.states.shape[1])

    @property
    def nu(self) -> int:
        return int(self.actions.shape[1])

    def locate(self, t: float) -> tuple[int, float]:
        """Knot index k and blend w in [0, 1] such that t lies between knots k and k+1."""
        times = self.times
        if t <= times[0]:
            return 0, 0.0
        if t >= times[-1]:
            return times.size - 2, 1.0
        if self._uniform:  # type: ignore[attr-defined]
            k = min(int((t - times[0]) / (times[1] - times[0])), times.size - 2)
        else:
            k = int(np.searchsorted(times, t, side="right")) - 1
        return k, float((t - times[k]) / (times[k + 1] - times[k]))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Linearly interpolated (x0(t), u0(t)); held constant outside [t0, tf]."""
        k, w = self.locate(t)
        s, a = self.states, self.actions
        if self.interpolate is not None:
            return self.interpolate(s[k], s[k + 1], w), a[k] + w * (a[k + 1] - a[k])
        return s[k] + w * (s[k + 1] - s[k]), a[k] + w * (a[k + 1] - a[k])

    def resample(self, dt: float) -> Trajectory:
        """The same reference on uniform knots of spacing ``dt`` [s]."""
        n = int(round(self.duration / dt)) + 1
        times = self.times[0] + dt * np.arange(n)
        times[-1] = min(times[-1], self.times[-1])
        states = np.array([self.at(t)[0] for t in times])
        actions = np.array([self.at(t)[1] for t in times])
        return Trajectory(
            times,
            states,
            actions,
            self.joint_names,
            self.actuated_names,
            dict(self.meta),
            self.interpolate,
        )

    @classmethod
    def constant(cls, x: np.ndarray, u: np.ndarray, duration: float, dt: float) -> Trajectory:
        """A fixed point held for ``duration`` seconds, on knots ``dt`` apart."""
        n = int(round(duration / dt)) + 1
        return cls(dt * np.arange(n), np.tile(x, (n, 1)), np.tile(u, (n, 1)))

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.csv`` (by suffix)."""
        arrays = {
            "times": self.times,
            "states": self.states,
            "actions": self.actions,
            "joint_names": names_array(self.joint_names),
            "actuated_names": names_array(self.actuated_names),
        }

        def table() -> tuple[list[str], np.ndarray]:
            header = ["t", *self._state_labels(), *self._action_labels()]
            return header, np.column_stack([self.times, self.states, self.actions])

        return write_record(path, arrays, self.meta, table, error=TrajectoryError)

    @classmethod
    def load(cls, path: str | Path, nx: int | None = None) -> Trajectory:
        """Read a trajectory written by :meth:`save` (``nx`` is needed for CSV without names)."""
        path = Path(path)
        if not path.is_file():
            raise TrajectoryError(f"{path}: file not found")
        try:
            if path.suffix == ".npz":
                with np.load(path, allow_pickle=False) as f:
                    meta = json_loads(str(f["meta"])) if "meta" in f else {}
                    return cls(
                        f["times"],
                        f["states"],
                        f["actions"],
                        tuple(f["joint_names"].tolist()) if "joint_names" in f else (),
                        tuple(f["actuated_names"].tolist()) if "actuated_names" in f else (),
                        meta,
                    )
            if path.suffix == ".csv":
                header = path.read_text().splitlines()[0].split(",")
                table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
                n_state = (
                    nx if nx is not None else sum(1 for h in header if h.startswith(("q:", "v:")))
                )
                joints = tuple(h[2:] for h in header if h.startswith("q:"))
                acts = tuple(h[2:] for h in header if h.startswith("u:"))
                return cls(
                    table[:, 0], table[:, 1 : 1 + n_state], table[:, 1 + n_state :], joints, acts
                )
        except (KeyError, ValueError, OSError) as exc:
            raise TrajectoryError(f"{path}: not a trajectory file ({exc})") from None
        raise TrajectoryError(f"{path}: expected a .npz or .csv file")

    def _state_labels(self) -> list[str]:
        # joint_names label the configuration entries; with ball joints nq > nv
        n_q = len(self.joint_names) if 0 < len(self.joint_names) < self.nx else self.nx // 2
        n_v = self.nx - n_q
        names = list(self.joint_names) if self.joint_names else [str(i) for i in range(n_q)]
        v_names = names if n_v == n_q else [str(i) for i in range(n_v)]
        return [f"q:{j}" for j in names] + [f"v:{j}" for j in v_names]

    def _action_labels(self) -> list[str]:
        names = self.actuated_names if len(self.actuated_names) == self.nu else range(self.nu)
        return [f"u:{j}" for j in names]
