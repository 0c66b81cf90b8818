"""Reference trajectories x0(t), u0(t): storage, interpolation, files (.npz, CSV).

A :class:`Trajectory` holds only finite values, on strictly increasing finite
knot times that start within :data:`MAX_TIME` of zero.  Files are read through
:mod:`parallel_lqr.files` (regular files only, size-capped; an npz is checked
member by member before it is inflated); a CSV needs its header line
``t,q:...,v:...,u:...``.  :meth:`Trajectory.on_manifold` checks a reference
against a robot's state manifold: within :data:`MANIFOLD_TOL` it is kept, up
to :data:`PROJECT_TOL` it is projected with a warning saying by how much, and
beyond it is refused.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import FileError, TrajectoryError
from parallel_lqr.files import MAX_DATA_BYTES, read_npz, read_text, short
from parallel_lqr.records import json_loads, names_array, write_record

MAX_TIME = 1e6
"""Largest magnitude of a knot time [s] (start and end)."""

MANIFOLD_TOL = 1e-6
"""State-manifold residual ||F(x)|| up to which a reference is used as it is."""

PROJECT_TOL = 1e-3
"""Residual up to which a reference is projected onto the manifold (with a warning)."""


class TrajectoryWarning(UserWarning):
    """A reference was changed to be usable (projected onto the state manifold)."""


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
        ``interpolate(x0, x1, s)`` between knots; linear when not given.
        :meth:`for_robot` sets it to the robot's
        :meth:`~parallel_lqr.robot.ParallelRobot.state_interpolate` when the
        robot has ball joints (nq != nv), so that interpolated quaternions stay
        unit (Pinocchio's ``interpolate``); a reference read from a file for a
        robot (``load(path, robot=...)``, :meth:`on_manifold`) gets it so.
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
        if states.ndim != 2 or actions.ndim != 2:
            raise TrajectoryError(
                f"expected 2-D states and actions, got shapes {states.shape} and {actions.shape}"
            )
        if states.shape[0] != times.size or actions.shape[0] != times.size:
            raise TrajectoryError(
                f"{times.size} times but {states.shape[0]} states and {actions.shape[0]} actions"
            )
        for label, values in (("times", times), ("states", states), ("actions", actions)):
            bad = ~np.isfinite(values)
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise TrajectoryError(
                    f"{label} must be finite; knot {row} (t = {times[row]:.6g}) has "
                    f"{short(values[row].tolist())}"
                )
        if abs(times[0]) > MAX_TIME or abs(times[-1]) > MAX_TIME:
            raise TrajectoryError(
                f"knot times must lie within {MAX_TIME:g} s of zero, got {times[0]:.6g} to "
                f"{times[-1]:.6g} s"
            )
        steps = np.diff(times)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            raise TrajectoryError(
                f"knot times must be strictly increasing; knot {k + 1} (t = {times[k + 1]:.6g}) "
                f"does not come after knot {k} (t = {times[k]:.6g})"
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "actions", actions)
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

    def for_robot(self, robot: Any) -> Trajectory:
        """This reference, interpolated between knots on ``robot``'s configuration manifold.

        With ball joints (``robot.nq != robot.nv``) the states are blended by
        ``robot.state_interpolate`` (the geodesic in q, linear in v); otherwise
        linear blending is that geodesic already, and the reference is returned
        as it is.
        """
        if robot.nq == robot.nv or self.interpolate is not None:
            return self
        return Trajectory(
            self.times,
            self.states,
            self.actions,
            self.joint_names,
            self.actuated_names,
            dict(self.meta),
            robot.state_interpolate,
        )

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated (x0(t), u0(t)): linearly, or with :attr:`interpolate` for the
        states; held constant outside [t0, tf]."""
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
    def load(
        cls,
        path: str | Path,
        nx: int | None = None,
        nu: int | None = None,
        *,
        robot: Any = None,
    ) -> Trajectory:
        """Read a trajectory written by :meth:`save`.

        Parameters
        ----------
        path:
            A ``.npz`` or ``.csv`` file.
        nx, nu:
            Expected numbers of states and actions (checked when given).
        robot:
            The robot the reference is for: its sizes are checked, the
            reference is checked against its state manifold
            (:meth:`on_manifold`) and interpolated on it (:meth:`for_robot`).

        Raises
        ------
        TrajectoryError
            Naming the file: missing or special file, too large, not an npz
            archive, no CSV header, non-finite values, times not strictly
            increasing, wrong sizes.
        """
        path = Path(path)
        try:
            if path.suffix == ".npz":
                traj = cls._load_npz(path)
            elif path.suffix == ".csv":
                traj = cls._load_csv(path)
            else:
                raise TrajectoryError(f"{path}: expected a .npz or .csv file")
        except FileError as exc:
            raise TrajectoryError(str(exc)) from None
        except TrajectoryError as exc:
            text = str(exc)
            raise TrajectoryError(
                text if text.startswith(str(path)) else f"{path}: {text}"
            ) from None
        if robot is not None:
            nx = robot.nx if nx is None else nx
            nu = robot.nu if nu is None else nu
        for label, want, got in (("states", nx, traj.nx), ("actions", nu, traj.nu)):
            if want is not None and got != want:
                raise TrajectoryError(f"{path}: expected {want} {label} per knot, got {got}")
        return traj if robot is None else traj.on_manifold(robot, str(path))

    @classmethod
    def _load_npz(cls, path: Path) -> Trajectory:
        f = read_npz(path, "trajectory file")
        missing = [k for k in ("times", "states", "actions") if k not in f]
        if missing:
            raise TrajectoryError(
                f"not a trajectory file: no {', '.join(missing)} (it has {short(sorted(f))})"
            )
        try:
            meta = json_loads(str(f["meta"])) if "meta" in f else {}
            names = tuple(str(n) for n in f["joint_names"].tolist()) if "joint_names" in f else ()
            acts = (
                tuple(str(n) for n in f["actuated_names"].tolist()) if "actuated_names" in f else ()
            )
            times, states, actions = (
                np.asarray(f[k], dtype=float) for k in ("times", "states", "actions")
            )
        except (ValueError, TypeError, AttributeError) as exc:
            raise TrajectoryError(f"not a trajectory file ({short(str(exc))[1:-1]})") from None
        if not isinstance(meta, dict):
            meta = {}
        return cls(times, states, actions, names, acts, meta)

    @classmethod
    def _load_csv(cls, path: Path) -> Trajectory:
        text = read_text(path, "trajectory file", MAX_DATA_BYTES)
        lines = text.splitlines()
        if not lines or not lines[0].strip():
            raise TrajectoryError("empty CSV file; expected a header t,q:...,v:...,u:... and rows")
        header = [h.strip() for h in lines[0].split(",")]
        if header[0] != "t" or not all(h.startswith(("q:", "v:", "u:")) for h in header[1:]):
            raise TrajectoryError(
                "the first line must be the header t,q:<joint>,...,v:<joint>,...,u:<actuator>,...; "
                f"got {short(lines[0])}"
            )
        kinds = [h[:2] for h in header[1:]]
        if kinds != sorted(kinds, key=("q:", "v:", "u:").index):
            raise TrajectoryError("header columns must come as t, then q:, then v:, then u:")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # an empty table is an error, not a warning
                table = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
        except (ValueError, UserWarning) as exc:
            raise TrajectoryError(f"not a numeric table ({short(str(exc))[1:-1]})") from None
        if table.shape[1] != len(header):
            raise TrajectoryError(
                f"the header has {len(header)} columns, the rows have {table.shape[1]}"
            )
        n_state = sum(1 for k in kinds if k in ("q:", "v:"))
        joints = tuple(h[2:] for h in header if h.startswith("q:"))
        acts = tuple(h[2:] for h in header if h.startswith("u:"))
        return cls(table[:, 0], table[:, 1 : 1 + n_state], table[:, 1 + n_state :], joints, acts)

    def on_manifold(self, robot: Any, name: str = "reference") -> Trajectory:
        """This reference, checked against ``robot``'s state manifold F(x) = 0.

        Knots with ||F(x)|| <= :data:`MANIFOLD_TOL` are kept; if the largest
        residual is at most :data:`PROJECT_TOL` every knot is projected and a
        :class:`TrajectoryWarning` says by how much; beyond, the reference is
        refused.  The result interpolates on the robot's manifold
        (:meth:`for_robot`).

        Parameters
        ----------
        robot:
            A :class:`~parallel_lqr.robot.ParallelRobot` (anything with
            ``state_constraint`` and ``project_state``).
        name:
            How the reference is named in messages (its file).
        """
        if self.nx != robot.nx:
            raise TrajectoryError(f"{name}: expected {robot.nx} states per knot, got {self.nx}")
        residuals = np.array([np.linalg.norm(robot.state_constraint(x)) for x in self.states])
        worst = int(np.argmax(residuals))
        if residuals[worst] <= MANIFOLD_TOL:
            return self.for_robot(robot)
        if residuals[worst] > PROJECT_TOL:
            raise TrajectoryError(
                f"{name}: knot {worst} (t = {self.times[worst]:.6g} s) is off the state manifold "
                f"by ||F(x)|| = {residuals[worst]:.3g}, more than {PROJECT_TOL:g}"
            )
        states = np.array([robot.project_state(x) for x in self.states])
        moved = float(np.abs(states - self.states).max())
        warnings.warn(
            f"{name}: projected onto the state manifold (largest residual "
            f"{residuals[worst]:.3g} at t = {self.times[worst]:.6g} s; states moved by up to "
            f"{moved:.3g})",
            TrajectoryWarning,
            stacklevel=2,
        )
        return Trajectory(
            self.times,
            states,
            self.actions,
            self.joint_names,
            self.actuated_names,
            dict(self.meta),
            self.interpolate,
        ).for_robot(robot)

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
