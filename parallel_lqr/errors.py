"""Exceptions of parallel_lqr.

Every error the package raises on purpose derives from :class:`ParallelLQRError`,
so a caller can catch the whole family at once; most also derive from
``ValueError`` because they report a value the caller gave.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path
from typing import Any


class ParallelLQRError(Exception):
    """Root of every exception raised by parallel_lqr."""


class RobotDescriptionError(ParallelLQRError, ValueError):
    """A robot description (YAML, URDF or SDF) is malformed.

    Parameters
    ----------
    path:
        The file that holds the error.
    key:
        The key (dotted path, e.g. ``loop_closures[0].frame_a``) at fault, or
        ``None`` when the file as a whole is at fault.
    message:
        What was wrong and what was expected.
    """

    def __init__(self, path: str | Path | None, key: str | None, message: str) -> None:
        self.path = None if path is None else Path(path)
        self.key = key
        self.reason = message
        where = str(self.path) if self.path is not None else "<description>"
        if key:
            shown = key if len(key) <= 80 else key[:77] + "..."
            where += f": key '{shown}'"
        super().__init__(f"{where}: {message}")


class FileError(ParallelLQRError, ValueError):
    """A file cannot be read or written as asked (missing, special, too large, an input).

    Attributes
    ----------
    path:
        The file at fault.
    reason:
        What was wrong.
    """

    def __init__(self, path: str | Path, message: str) -> None:
        self.path = Path(path)
        self.reason = message
        super().__init__(f"{self.path}: {message}")


class AssemblyError(RobotDescriptionError):
    """A configuration could not be projected onto the loop closures.

    Attributes
    ----------
    residual:
        The constraint residual norm where Newton's method stopped [m or rad].
    """

    def __init__(
        self, path: str | Path | None, key: str | None, message: str, residual: float
    ) -> None:
        self.residual = residual
        super().__init__(path, key, message)


class DynamicsError(ParallelLQRError, ValueError):
    """The constrained dynamics cannot be evaluated as asked (bad shapes, names)."""


class SingularityError(DynamicsError):
    """An inverse-dynamics problem has no bounded solution (forward singularity).

    Attributes
    ----------
    condition:
        Condition number of the matrix that had to be inverted.
    """

    def __init__(self, message: str, condition: float) -> None:
        self.condition = condition
        super().__init__(message)


class EquilibriumError(DynamicsError):
    """No action holds the robot at rest at a pose (the statics have no solution).

    The best (least-squares) action leaves an acceleration residual above
    :data:`parallel_lqr.dynamics.EQUILIBRIUM_TOL` of the free-fall acceleration:
    gravity drives a motion that no actuator force, with any constraint force,
    can resist (typically a forward singularity with gravity along the
    singular motion).

    Attributes
    ----------
    equilibrium:
        The :class:`~parallel_lqr.dynamics.Equilibrium` with the best action
        (``holds`` is False).
    residual:
        Norm of the acceleration the best action leaves [rad/s^2, m/s^2].
    tolerance:
        The tolerance it exceeds.
    motion:
        Unit vector (nv) of the joint accelerations gravity drives.
    """

    def __init__(
        self, message: str, equilibrium: Any, residual: float, tolerance: float, motion: Any
    ) -> None:
        self.equilibrium = equilibrium
        self.residual = residual
        self.tolerance = tolerance
        self.motion = motion
        super().__init__(message)


class ControllerError(ParallelLQRError, ValueError):
    """A controller cannot be built from the given weights or reference."""


class NotStabilizableError(ControllerError):
    """The linearisation has unstable or marginal modes the actuators cannot reach.

    Attributes
    ----------
    modes:
        The eigenvalues of the uncontrollable modes.
    """

    def __init__(self, message: str, modes: Any = None) -> None:
        self.modes = modes
        super().__init__(message)


class EffortLimitError(ControllerError):
    """Holding a pose (or following a reference) needs more than the effort limits allow.

    Attributes
    ----------
    needed, allowed:
        Per actuator: the force needed and the limit [N m or N].
    joints:
        Names of the actuated joints over their limit.
    """

    def __init__(self, message: str, needed: Any, allowed: Any, joints: Any) -> None:
        self.needed = needed
        self.allowed = allowed
        self.joints = joints
        super().__init__(message)


class NotObservableError(ControllerError):
    """The chosen sensors cannot see a mode of the linearisation (dual PBH test).

    Attributes
    ----------
    modes:
        The eigenvalues of the unobservable modes.
    suggestions:
        For each mode, a sensor label (``angle:q3``) that would see it, or None.
    """

    def __init__(self, message: str, modes: Any = None, suggestions: Any = None) -> None:
        self.modes = modes
        self.suggestions = suggestions
        super().__init__(message)


class TrajectoryError(ParallelLQRError, ValueError):
    """A reference trajectory is malformed or cannot be read."""


class SimulationDiverged(ParallelLQRError, RuntimeError):
    """A closed-loop simulation left its bounds; ``result`` keeps the data so far."""

    def __init__(self, message: str, result: Any = None) -> None:
        self.result = result
        super().__init__(message)


class ViewerError(ParallelLQRError, RuntimeError):
    """The viewer cannot show the robot (missing mesh, server problem)."""


class ExportError(ParallelLQRError, RuntimeError):
    """A control law cannot be exported to C, compiled or loaded (unsupported joint,
    missing or failing C compiler, a directory that is not an export)."""


class NativeCoreError(ParallelLQRError, RuntimeError):
    """The native core (:mod:`parallel_lqr.native`) cannot be built or loaded.

    Attributes
    ----------
    cause:
        What failed (no C++ compiler, a compile error, missing headers).
    fix:
        What to do about it.
    """

    def __init__(self, cause: str, fix: str) -> None:
        self.cause = cause
        self.fix = fix
        super().__init__(f"the native core is unavailable: {cause}; {fix}")


class NativeCoreWarning(UserWarning):
    """The native core could not be built: the package runs on its Python path
    (the same results, slower).  The message names the cause and the fix."""


class MujocoError(ParallelLQRError, ValueError):
    """A robot cannot be taken into MuJoCo as asked (missing extra, unsupported feature)."""


class PlanningError(TrajectoryError):
    """No plan meets the goal, and why: ``reason`` is one of ``"unreachable"``,
    ``"limits"``, ``"no crossing possible"`` or ``"goal missed"``; ``result`` keeps
    the best plan found (a :class:`~parallel_lqr.planning.PlanResult`) when there is one."""

    def __init__(self, message: str, reason: str, result: Any = None) -> None:
        self.reason = reason
        self.result = result
        super().__init__(message)


def did_you_mean(name: object, choices: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest of ``choices`` to a misspelled name, else ''."""
    close = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
