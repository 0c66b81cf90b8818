"""Sections 1 to 5 of the benchmarks, on one robot: control law, linearisation,
gain synthesis, closed-loop simulation, kinematics.

Each section returns a JSON-ready dictionary with its figures and the
``targets`` it checks (:data:`~parallel_lqr.bench.harness.TARGETS`).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from parallel_lqr.bench.baselines import (
    ProximalProjector,
    pinocchio_constraint_dynamics,
    pinocchio_constraint_dynamics_derivatives,
    pinocchio_forward_kinematics,
    scipy_forward_kinematics,
    scipy_projection,
)
from parallel_lqr.bench.harness import RATE, Settings, measure, ratio, stats, target
from parallel_lqr.bench.references import law_samples, random_states, swing_reference
from parallel_lqr.ct import ComputedTorque
from parallel_lqr.dynamics import Equilibrium, dynamics_of
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.kalman import SteadyStateKalman, TrajectoryKalman
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.native import native_status
from parallel_lqr.plant import PROJECTION_TOL, PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.robot import KinematicsSolution, ParallelRobot
from parallel_lqr.simulation import SimulationOptions, simulate
from parallel_lqr.tangent import tangent_basis
from parallel_lqr.trajectory import Trajectory
from parallel_lqr.trajectory_lqr import TrajectoryLQR

__all__ = [
    "Case",
    "bench_control_law",
    "bench_kinematics",
    "bench_linearisation",
    "bench_simulation",
    "bench_synthesis",
    "case",
]

_PARTS = ("basis", "linearisation", "riccati")
"""The parts of a synthesis that TrajectoryLQR times itself."""


@dataclass(frozen=True)
class Case:
    """What the sections of one robot share."""

    robot: ParallelRobot
    equilibrium: Equilibrium
    hold: Trajectory
    swing: Trajectory | None
    swing_error: str | None


def case(robot: ParallelRobot, settings: Settings) -> Case:
    eq = holding_equilibrium(robot)
    hold = Trajectory.constant(eq.x, eq.u, settings.reference_duration, 1.0 / RATE)
    try:
        swing, error = swing_reference(robot, settings.reference_duration), None
    except ParallelLQRError as exc:
        swing, error = None, str(exc)
    return Case(robot, eq, hold, swing, error)


def bench_control_law(case: Case, settings: Settings) -> dict[str, Any]:
    robot = case.robot
    reference = case.swing if case.swing is not None else case.hold
    lqr = TrajectoryLQR(robot, reference)
    ct = ComputedTorque(robot, reference)
    fixed = FixedPointLQR(robot, case.equilibrium.x, case.equilibrium.u)
    samples = law_samples(robot, reference, settings.law_samples)
    eq_x = case.equilibrium.x
    fixed_samples = [(robot.project_state(eq_x + (x - reference.at(t)[0])), t) for x, t in samples]

    def batch(law: Callable[[np.ndarray, float], np.ndarray], points: list) -> Callable[[], None]:
        def run() -> None:
            for x, t in points:
                law(x, t)

        return run

    n = len(samples)
    laws = {
        "trajectory_lqr": batch(lqr, samples),
        "computed_torque": batch(ct, samples),
        "fixed_point_lqr": batch(fixed, fixed_samples),
    }
    try:  # one step of the output-feedback estimator: predict over 1 ms, then correct
        kalman = SteadyStateKalman(robot, case.equilibrium)
    except ParallelLQRError:
        kalman = None
    if kalman is not None:
        readings = [kalman.sensors.h(x) for x, _ in fixed_samples]

        def estimator_steps() -> None:
            kalman.reset(eq_x)
            for k, y in enumerate(readings, start=1):
                kalman.update(k / RATE, y, case.equilibrium.u)

        laws["kalman_step"] = estimator_steps
    times = measure(laws, settings, dict.fromkeys(laws, n))
    law_ratio = ratio(times["computed_torque"], times["trajectory_lqr"])
    lqr_time = float(np.median(times["trajectory_lqr"]))
    fixed_time = float(np.median(times["fixed_point_lqr"]))
    return {
        "reference": reference.meta.get("kind", "hold"),
        "reference_duration_s": reference.duration,
        "knots": int(reference.times.size),
        "samples": n,
        "timings": {name: stats(values) for name, values in times.items()},
        "ratios": {"computed_torque/trajectory_lqr": law_ratio},
        "targets": [
            target("computed torque / trajectory LQR", law_ratio["median_x"], "law_ratio"),
            # the limit: the fixed-point law, one product with a stored gain
            target("trajectory LQR per call [s]", lqr_time, "law_time", limit=fixed_time),
        ],
    }


def bench_linearisation(case: Case, settings: Settings) -> dict[str, Any]:
    robot = case.robot
    dyn = dynamics_of(robot)
    states = random_states(robot, case.equilibrium, settings.derivative_states)
    worst = {"g_x": 0.0, "g_u": 0.0, "g_x_tangent": 0.0}
    for x, u in states:
        exact, fd = dyn.derivatives(x, u), dyn.finite_difference_derivatives(x, u)
        basis = tangent_basis(robot.state_constraint_jacobian(x))
        for key, a, b in (
            ("g_x", exact.g_x, fd.g_x),
            ("g_u", exact.g_u, fd.g_u),
            ("g_x_tangent", exact.g_x @ basis, fd.g_x @ basis),
        ):
            worst[key] = max(worst[key], float(np.abs(a - b).max() / np.abs(a).max()))

    def batch(fn: Callable[[np.ndarray, np.ndarray], object]) -> Callable[[], None]:
        def run() -> None:
            for x, u in states:
                fn(x, u)

        return run

    cases: dict[str, Callable[[], None]] = {
        "exact": batch(dyn.derivatives),
        "finite_differences": batch(dyn.finite_difference_derivatives),
        "g": batch(dyn.g),
    }
    try:  # Pinocchio's own derivatives (wrong for loops between moving bodies): a cost floor
        pin_derivatives = pinocchio_constraint_dynamics_derivatives(robot)
        cases["pin_constraint_dynamics_derivatives"] = batch(
            lambda x, u: pin_derivatives(x, robot.S @ u)
        )
    except (RuntimeError, ValueError):
        pass
    n = len(states)
    times = measure(cases, settings, dict.fromkeys(cases, n))
    fd_ratio = ratio(times["finite_differences"], times["exact"])
    fd_time = float(np.median(times["finite_differences"]))
    limit = (
        fd_time / float(np.median(times["pin_constraint_dynamics_derivatives"]))
        if "pin_constraint_dynamics_derivatives" in times
        else None
    )
    return {
        "states": n,
        "g_evaluations_per_fd": 2 * (robot.nx + robot.nu) + 1,
        "timings": {name: stats(values) for name, values in times.items()},
        "ratios": {"finite_differences/exact": fd_ratio},
        "max_relative_difference": worst,
        "targets": [
            target("finite differences / exact", fd_ratio["median_x"], "fd_ratio", limit=limit)
        ],
    }


def bench_synthesis(case: Case, settings: Settings) -> dict[str, Any]:
    robot = case.robot
    out: dict[str, Any] = {"references": {}, "targets": []}
    references = [("hold", case.hold)]
    if case.swing is not None:
        references.append(("swing", case.swing))
    for name, reference in references:
        rounds = []
        kalman_totals = []
        for _ in range(settings.repeats):
            gc.collect()
            lqr = TrajectoryLQR(robot, reference)
            rounds.append(dict(lqr.result.timings))
            try:  # the dual (filter) Riccati along the same reference, the LQR's A~ reused
                kalman_totals.append(TrajectoryKalman(robot, reference, lqr=lqr).result.timings)
            except ParallelLQRError:
                pass
        totals = np.array([r["total"] for r in rounds])
        entry: dict[str, Any] = {
            "duration_s": reference.duration,
            "knots": int(reference.times.size),
            "total": stats(totals),
            "parts": {},
        }
        for part in ("basis", "linearisation", "riccati", "other"):
            if part == "other":  # weights, checks, gains: what the three parts leave
                values = totals - sum(np.array([r[p] for r in rounds]) for p in _PARTS)
            else:
                values = np.array([r[part] for r in rounds])
            entry["parts"][part] = {
                **stats(values),
                "share": float(np.median(values / totals)),
                "per_knot_s": float(np.median(values)) / reference.times.size,
            }
        if kalman_totals:
            entry["kalman_synthesis"] = stats(np.array([t["total"] for t in kalman_totals]))
        out["references"][name] = entry
        if robot.name == "five_bar":
            # every part is a loop over the knots: scale to the 5 s of the target
            knots_5s = int(round(5.0 * RATE)) + 1
            scale = knots_5s / reference.times.size
            note = (
                None
                if abs(scale - 1.0) < 1e-9
                else f"extrapolated linearly in knots from the {reference.duration:g} s reference"
            )
            out["targets"].append(
                target(
                    f"TrajectoryLQR synthesis on 5 s, {name} reference [s]",
                    entry["total"]["median_s"] * scale,
                    "synthesis_time",
                    note,
                )
            )
    return out


def bench_simulation(robot: ParallelRobot, settings: Settings) -> dict[str, Any]:
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    eq = holding_equilibrium(robot, pose)
    controller = FixedPointLQR(robot, eq.x, eq.u, rate=RATE)  # designed for the 1 kHz hold
    rng = np.random.default_rng(2)
    x0 = robot.project_state(
        eq.x + np.concatenate([0.01 * rng.standard_normal(robot.nq), np.zeros(robot.nv)])
    )
    duration = settings.simulation_duration
    steps = int(round(duration * RATE))
    elapsed, drift, projections = [], 0.0, 0
    simulate(robot, controller, x0, min(duration, 0.05))  # warm-up
    for _ in range(settings.repeats):
        gc.collect()
        start = time.perf_counter()
        run = simulate(robot, controller, x0, duration, SimulationOptions(rate=RATE))
        elapsed.append(time.perf_counter() - start)
        drift = max(drift, float(run.residuals.max()))
        # the plant projects a step's state when its drift is above PROJECTION_TOL
        projections = int(np.count_nonzero(run.residuals[1:] > PROJECTION_TOL))
    elapsed_arr = np.array(elapsed)
    rtf = duration / elapsed_arr

    # where one step's time goes: the same calls, timed alone at the start state
    dyn = dynamics_of(robot)
    native = dyn.native is not None
    u = controller(x0, 0.0)
    h = 1.0 / RATE
    plant = PinocchioPlant(robot)
    x1 = plant.integrate(x0, u, {}, h)
    parts = measure(
        {
            # in the native core, one call that also returns the drift of the new state
            "rk4_step (4 g)": lambda: plant.integrate(x0, u, {}, h),
            "g": lambda: dyn.g(x0, u),
            "project_state": lambda: robot.project_state(x1),
            # ||F(x)|| in Python: what the Python path's loop pays for its drift check
            "drift_check": lambda: robot.drift(x1),
            "controller": lambda: controller(x0, 0.0),
        },
        settings,
    )
    floor: dict[str, Any] = {}
    g_ratio = None
    try:
        accel = pinocchio_constraint_dynamics(robot)
        tau = robot.S @ u
        ours = dyn.g(x0, u)[robot.nq :]
        # g and one constraintDynamics call, interleaved, for their ratio
        pair = measure({"cd": lambda: accel(x0, tau), "g": lambda: dyn.g(x0, u)}, settings)
        floor["pin_constraint_dynamics"] = stats(pair["cd"])
        floor["g"] = stats(pair["g"])
        g_ratio = ratio(pair["g"], pair["cd"])
        floor["g/pin_constraint_dynamics"] = g_ratio
        floor["max_abs_difference_to_g"] = float(np.abs(accel(x0, tau) - ours).max())
    except (RuntimeError, ValueError) as exc:  # a closure Pinocchio cannot express
        floor["error"] = str(exc)
    per_step = float(np.median(elapsed_arr)) / steps
    g_time = float(np.median(parts["g"]))
    floor_time = (
        floor["pin_constraint_dynamics"]["median_s"] if "pin_constraint_dynamics" in floor else None
    )
    law_time = float(np.median(parts["controller"]))
    breakdown = {name: stats(values) for name, values in parts.items()}
    # the projection only runs on the steps whose drift is above its tolerance
    # the native step returns the drift with the state: no separate drift check then
    step_parts = (
        ("rk4_step (4 g)", "controller")
        if native
        else ("rk4_step (4 g)", "drift_check", "controller")
    )
    per_part = {name: float(np.median(parts[name])) for name in step_parts}
    per_part["project_state (share of steps)"] = (
        float(np.median(parts["project_state"])) * projections / steps
    )
    accounted = sum(per_part.values())
    per_part["loop bookkeeping (rest)"] = per_step - accounted
    out: dict[str, Any] = {
        "pose": pose,
        "duration_s": duration,
        "steps": steps,
        "rate_hz": RATE,
        "integrator": "RK4, 1 substep, projection when the drift exceeds its tolerance",
        # where the g and the plant step ran: the native core (and how it was built) or Python
        "native_core": native_status() if native else {"used": False},
        # one step of the closed loop, part by part [s]: the parts above and the rest
        "per_step_breakdown_s": per_part,
        "wall_time": stats(elapsed_arr),
        "real_time_factor": stats(rtf, unit="x"),
        "per_step_s": per_step,
        "max_drift": drift,
        "projections": projections,
        "step_breakdown": breakdown,
        "unaccounted_per_step_s": per_step - accounted,
        "floor": floor,
        # what the real-time factor would be with only the 4 evaluations of g per step,
        # and with g replaced by one pin.constraintDynamics call (the rest unchanged)
        "rtf_bound_g_only": 1.0 / (RATE * 4 * g_time),
        # (not with the native core, whose step calls no g from Python)
        "rtf_estimate_pinocchio_g": (
            1.0 / (RATE * (per_step - 4 * (g_time - floor_time)))
            if floor_time is not None and not native
            else None
        ),
        # the limit: the plant step and one law evaluation per step, nothing else; the
        # native step is 4 constraintDynamics in C++ (cheaper than 4 calls from Python)
        "rtf_limit": (
            1.0 / (RATE * (per_part["rk4_step (4 g)"] + law_time))
            if native
            else 1.0 / (RATE * (4 * floor_time + law_time))
            if floor_time is not None
            else None
        ),
        "targets": [],
    }
    if robot.name == "five_bar":
        out["targets"].append(
            target(
                "closed-loop real-time factor",
                out["real_time_factor"]["median_x"],
                "real_time_factor",
                limit=out["rtf_limit"],
            )
        )
        if g_ratio is not None:
            out["targets"].append(
                target("g / pin.constraintDynamics", g_ratio["median_x"], "g_ratio", limit=1.0)
            )
    return out


def bench_kinematics(robot: ParallelRobot, settings: Settings) -> dict[str, Any]:
    rng = np.random.default_rng(3)
    q0 = robot.pose()
    n = settings.kinematics_samples
    starts = [q0 + 0.05 * rng.standard_normal(robot.nq) for _ in range(n)]
    projector = ProximalProjector.for_robot(robot)

    projection_methods: dict[str, Callable[[np.ndarray], KinematicsSolution]] = {
        "package": robot.assemble,
        "scipy_least_squares": lambda q: scipy_projection(robot, q),
        "pinocchio_proximal": lambda q: projector.solve(q),
    }
    projection = _compare_solvers(projection_methods, starts, settings)
    _distances(projection, "package")

    actuated = [q0[robot.actuated_v] + 0.05 * rng.standard_normal(robot.nu) for _ in range(n)]
    fk_methods: dict[str, Callable[[np.ndarray], KinematicsSolution]] = {
        "package_gauss_newton": lambda a: robot.forward_kinematics(a, q0),
        "scipy_least_squares": lambda a: scipy_forward_kinematics(robot, a, q0),
        "pinocchio_proximal_reduced": lambda a: pinocchio_forward_kinematics(robot, a, q0),
    }
    fk = _compare_solvers(fk_methods, actuated, settings)
    _distances(fk, "package_gauss_newton")
    # the reduction alone, to split the Pinocchio figure
    locked = [robot.model.getJointId(name) for name in robot.actuated_names]
    reduce_times = measure(
        {
            "reduce": lambda: ProximalProjector.for_robot(
                robot, pin.buildReducedModel(robot.model, locked, q0)
            )
        },
        settings,
    )["reduce"]
    fk["pinocchio_proximal_reduced"]["model_reduction"] = stats(reduce_times)
    return {
        "samples": n,
        "perturbation_rad": 0.05,
        "tolerance": 1e-12,
        "projection": projection,
        "forward_kinematics": fk,
        "targets": [],
    }


def _compare_solvers(
    methods: Mapping[str, Callable[[np.ndarray], KinematicsSolution]],
    inputs: list[np.ndarray],
    settings: Settings,
) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, fn in methods.items():
        try:
            sols = [fn(p) for p in inputs]
        except (ParallelLQRError, RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            out[name] = {"error": str(exc)}
            continue
        out[name] = {
            "solutions": sols,
            "iterations_mean": float(np.mean([s.iterations for s in sols])),
            "max_residual": float(max(s.residual for s in sols)),
        }

    def batch(fn: Callable[[np.ndarray], KinematicsSolution]) -> Callable[[], None]:
        def run() -> None:
            for p in inputs:
                fn(p)

        return run

    ok = [name for name in methods if "error" not in out[name]]
    times = measure(
        {name: batch(methods[name]) for name in ok},
        settings,
        dict.fromkeys(ok, len(inputs)),
    )
    for name in ok:
        out[name]["time"] = stats(times[name])
    return out


def _distances(results: dict[str, dict[str, Any]], reference: str) -> None:
    """Max |q - q_reference| over samples, then drop the solutions (not JSON)."""
    ref = results[reference].get("solutions")
    for entry in results.values():
        sols = entry.pop("solutions", None)
        if sols is not None and ref is not None:
            entry[f"max_distance_to_{reference}"] = float(
                max(np.abs(s.q - r.q).max() for s, r in zip(sols, ref, strict=True))
            )
