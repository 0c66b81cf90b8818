"""Benchmarks: what the controllers, the linearisation, the synthesis and the simulator cost.

:func:`run_benchmarks` measures seven things, each in one run, and returns one
JSON-ready dictionary; :func:`format_report` turns it into text and
:func:`plot_scaling` draws the scaling study.

1. **Control law**: one evaluation of the trajectory LQR law (Eq. 35), of the
   fixed-point law (Eq. 25) and of computed torque, on the same reference and
   states.
2. **Linearisation**: the exact derivatives of g against central finite
   differences (and Pinocchio's own, fused, derivative as a cost floor):
   time and agreement.
3. **Gain synthesis**: a :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR` on a 5 s
   reference at 1 kHz knots, with the share of each part (basis, derivatives,
   Riccati) as the constructor itself records it
   (:attr:`~parallel_lqr.trajectory_lqr.TrajectoryLQRResult.timings`).
4. **Simulation**: the real-time factor of a closed loop (discrete
   fixed-point LQR at 1 kHz, RK4, projection when the drift exceeds its
   tolerance), where each step's time goes, and g against one call of
   Pinocchio's ``constraintDynamics``.
5. **Kinematics**: configuration projection and closed-loop forward
   kinematics against ``scipy.optimize.least_squares`` on the same residual
   and against Pinocchio's proximal iteration: time, iterations, agreement.
6. **Scaling**: a generated family of stacked five-bars
   (:func:`five_bar_chain`), nq = 4 k, with the growth exponent of each cost.
7. **C export**: the fixed-point and trajectory laws exported to C99, timed by a
   compiled C loop, and the cost of calling them from Python through cffi
   (:mod:`~parallel_lqr.bench.c_export`).
8. **MuJoCo**: one 1 ms step of the MuJoCo plant against one of the package's
   plant, as a ratio (:mod:`~parallel_lqr.bench.engines`).

Modules: :mod:`~parallel_lqr.bench.harness` (timing rounds, statistics,
targets), :mod:`~parallel_lqr.bench.machine`, :mod:`~parallel_lqr.bench.references`
(reference trajectories and samples), :mod:`~parallel_lqr.bench.baselines`
(the scipy and Pinocchio implementations compared with),
:mod:`~parallel_lqr.bench.chain` (the generated family),
:mod:`~parallel_lqr.bench.sections` (1-5), :mod:`~parallel_lqr.bench.scaling`
(6), :mod:`~parallel_lqr.bench.runner` and :mod:`~parallel_lqr.bench.report`.
Nothing here replaces or wraps the code it measures: what a measurement needs
is an option of that code (the synthesis records its own part timings, the
projection its iteration count).
"""

from parallel_lqr.bench.baselines import (
    ProximalProjector,
    pinocchio_constraint_dynamics,
    pinocchio_constraint_dynamics_derivatives,
    pinocchio_forward_kinematics,
    scipy_forward_kinematics,
    scipy_projection,
)
from parallel_lqr.bench.chain import five_bar_chain
from parallel_lqr.bench.harness import TARGETS, BenchmarkError, blas_threads_limited
from parallel_lqr.bench.machine import machine_info
from parallel_lqr.bench.references import law_samples, random_states, swing_reference
from parallel_lqr.bench.report import format_report, plot_scaling
from parallel_lqr.bench.runner import FIVE_BAR, SECTIONS, run_benchmarks

__all__ = [
    "FIVE_BAR",
    "SECTIONS",
    "TARGETS",
    "BenchmarkError",
    "ProximalProjector",
    "blas_threads_limited",
    "five_bar_chain",
    "format_report",
    "law_samples",
    "machine_info",
    "pinocchio_constraint_dynamics",
    "pinocchio_constraint_dynamics_derivatives",
    "pinocchio_forward_kinematics",
    "plot_scaling",
    "random_states",
    "run_benchmarks",
    "scipy_forward_kinematics",
    "scipy_projection",
    "swing_reference",
]
