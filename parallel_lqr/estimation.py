"""Output feedback: the estimator for a fixed point or a reference, chosen by name.

:func:`make_estimator` builds a :class:`~parallel_lqr.kalman.SteadyStateKalman`
(at a fixed point), a :class:`~parallel_lqr.kalman.TrajectoryKalman` (along a
reference) or the :class:`~parallel_lqr.naive.NaiveEstimator` baseline; the
sensors are in :mod:`parallel_lqr.sensors`, the observability test in
:mod:`parallel_lqr.observability`, the extended Kalman filter in
:mod:`parallel_lqr.ekf`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from parallel_lqr.errors import ControllerError
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.manifold_filter import PROCESS_NOISE, ManifoldFilter
from parallel_lqr.naive import NaiveEstimator

if TYPE_CHECKING:
    from parallel_lqr.robot import ParallelRobot
    from parallel_lqr.trajectory import Trajectory


ESTIMATORS = ("kalman", "naive")
"""Names accepted by :func:`make_estimator`."""


def make_estimator(
    robot: ParallelRobot,
    kind: str,
    sensors: Any,
    *,
    equilibrium: Any = None,
    reference: Trajectory | None = None,
    lqr: Any = None,
    process_noise: float = PROCESS_NOISE,
) -> ManifoldFilter:
    """The estimator ``kind`` (``kalman`` or ``naive``) for a fixed point or a reference."""
    if kind == "naive":
        return NaiveEstimator(robot, sensors)
    if kind != "kalman":
        raise ControllerError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    if reference is not None:
        return TrajectoryKalman(robot, reference, sensors, process_noise=process_noise, lqr=lqr)
    if equilibrium is None:
        raise ControllerError("a Kalman filter needs an equilibrium or a reference")
    return SteadyStateKalman(robot, equilibrium, sensors=sensors, process_noise=process_noise)
