"""Regenerate the five-bar weight-throwing reference: throw.npz and throw.yaml.

The reference is planned by single shooting (:func:`parallel_lqr.planning.throw_task`):
a piecewise-linear torque profile integrated with RK4 at 1 ms and tuned until
the load leaves high and fast after two crossings of the forward-singularity
locus.  It is feasible by construction: the stored states are the integrated
motion under the stored actions.

    python robots/five_bar/make_throw.py            # plan and write both files
    python robots/five_bar/make_throw.py --check    # also track it with the trajectory LQR
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

import parallel_lqr
from parallel_lqr import planning
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.integration import rk4_step
from parallel_lqr.trajectory import Trajectory

HERE = Path(__file__).resolve().parent


def distal_angle(robot, q: np.ndarray) -> float:
    """q3, the angle between the two distal links at the load E [rad], in [0, pi]."""
    e = robot.frame_position("end_effector", q)
    a = robot.frame_position("left_distal", q) - e  # left elbow
    b = robot.frame_position("right_distal", q) - e  # right elbow
    cos = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def load_motion(robot, x: np.ndarray) -> dict:
    """Position [m] and velocity [m/s] of the load, as plain lists for YAML."""
    p, v = planning.frame_motion(robot, "end_effector", x)
    return {
        "position": [_num(c) for c in p[:2]],
        "velocity": [_num(c) for c in v[:2]],
        "speed": _num(np.linalg.norm(v)),
    }


def _num(value: float, digits: int = 4) -> float:
    return round(float(value), digits) + 0.0  # + 0.0 turns -0.0 into 0.0


def describe(robot, result: planning.PlanResult, problem: planning.ShootingProblem) -> dict:
    """The YAML summary of a planned throw."""
    traj = result.trajectory
    crossings = []
    for t in result.crossings:
        x, _ = traj.at(t)
        q3 = distal_angle(robot, x[: robot.nq])
        kind = (
            "distal links aligned, the load between the elbows (q3 = pi)"
            if q3 > np.pi / 2
            else "elbows coincident, the distal links folded onto each other (q3 = 0)"
        )
        crossings.append(
            {
                "time": _num(t, 6),
                "q3": round(q3, 4),
                "kind": kind,
                "load_position": load_motion(robot, x)["position"],
            }
        )
    options = problem.options
    return {
        "task": problem.name,
        "description": problem.description,
        "robot": "five_bar.yaml",
        "trajectory": "throw.npz",
        "duration": float(traj.duration),
        "knot_spacing": float(options["dt"]),
        "samples": int(traj.times.size),
        "crossings": crossings,
        "start": {
            **load_motion(robot, traj.states[0]),
            "configuration": {
                name: _num(value, 6)
                for name, value in zip(robot.joint_names, traj.states[0, : robot.nq], strict=True)
            },
            "at_rest": bool(np.all(traj.states[0, robot.nq :] == 0.0)),
            "holding_action": [_num(u, 6) for u in traj.actions[0]],
        },
        "end": load_motion(robot, traj.states[-1]),
        "actuator_bound": [float(b) for b in problem.bound],
        "max_abs_action": round(result.peak_action, 4),
        "generation": {
            "script": "make_throw.py",
            "api": "parallel_lqr.planning.throw_task(robot).solve(robot)",
            "method": (
                "single shooting: piecewise-linear torques through "
                f"{problem.n_knots} knots over [0, {problem.duration}] s, bounded by the "
                "actuator bound; RK4 with projection onto the state manifold after each "
                f"step, {options['search_dt'] * 1e3:g} ms while searching and "
                f"{options['dt'] * 1e3:g} ms for the stored reference; scipy least_squares "
                "(trf) with sensitivities from the exact g_x, g_u"
            ),
            "goal": [repr(term) for term in problem.goal],
            "effort_weight": options["effort_weight"],
            "perturbation": options["perturbation"],
            "fixed_knots": list(options.get("fixed_knots", ())),
            "seed": int(result.seed),
            "success": bool(result.success),
            "goal_residuals": [round(float(r), 6) for r in result.goal_residuals],
            "rollouts": int(result.evaluations),
            "planning_time_s": round(result.wall_time, 1),
            "optimizer": result.message,
        },
    }


def track(robot, reference: Trajectory, scale: float, seed: int = 1) -> dict:
    """Closed loop of the trajectory LQR (default weights) from a perturbed start.

    RK4 at 1 ms with projection after each step, the controller evaluated at
    every stage.  Returns the joint-angle errors [rad].
    """
    from parallel_lqr.tangent import tangent_basis
    from parallel_lqr.trajectory_lqr import TrajectoryLQR

    ctrl = TrajectoryLQR(robot, reference)
    rng = np.random.default_rng(seed)
    x = reference.states[0]
    basis = tangent_basis(robot.state_constraint_jacobian(x))
    dx = basis @ rng.standard_normal(basis.shape[1])
    x = robot.project_state(x + scale * dx / np.linalg.norm(dx))
    g, dt, nq = dynamics_of(robot).g, 1e-3, robot.nq
    errors = [np.abs(x[:nq] - reference.states[0, :nq]).max()]
    peak = 0.0

    def closed_loop(s: float, y: np.ndarray) -> np.ndarray:
        return g(y, ctrl(y, s))

    for k in range(reference.times.size - 1):
        t = reference.times[k]
        peak = max(peak, float(np.abs(ctrl(x, t)).max()))
        x = robot.project_state(rk4_step(closed_loop, t, x, dt))
        errors.append(np.abs(x[:nq] - reference.states[k + 1, :nq]).max())
    err = np.array(errors)
    at = {f"{c:.3f}": float(err[int(round(c / dt))]) for c in reference.meta["crossings"]}
    return {"initial": err[0], "max": err.max(), "final": err[-1], "at_crossings": at, "peak": peak}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the initial perturbation")
    parser.add_argument("--out", type=Path, default=HERE, help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--check", action="store_true", help="track it with the trajectory LQR")
    args = parser.parse_args(argv)

    robot = parallel_lqr.load_robot(HERE / "five_bar.yaml")
    problem = planning.throw_task(robot, seed=args.seed)
    result = problem.solve(robot, progress=not args.quiet)
    if not result.success or len(result.crossings) < 2:
        print(
            f"make_throw: the planner missed the goal (residuals {result.goal_residuals}, "
            f"crossings {result.crossings}): {result.message}",
            file=sys.stderr,
        )
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    result.trajectory.save(args.out / "throw.npz")
    summary = describe(robot, result, problem)
    header = (
        "# Five-bar weight-throwing reference; written by make_throw.py, do not edit.\n"
        "# Units: s, m, m/s, rad, N m.  The load is the end_effector frame E.\n"
    )
    (args.out / "throw.yaml").write_text(header + yaml.safe_dump(summary, sort_keys=False))
    end = summary["end"]
    print(
        f"throw: {result.trajectory.duration:g} s, crossings at "
        f"{', '.join(f'{c:.3f}' for c in result.crossings)} s, load ends at "
        f"{end['position']} m moving at {end['speed']:.2f} m/s, max |u| "
        f"{result.peak_action:.1f} N m, planned in {result.wall_time:.1f} s "
        f"({result.evaluations} rollouts)"
    )
    if args.check:
        for scale in (1e-2, 5e-2):
            rep = track(robot, result.trajectory, scale)
            print(
                f"LQR tracking from a {scale:g} perturbation: error {rep['initial']:.2e} -> "
                f"max {rep['max']:.2e}, at crossings "
                f"{', '.join(f'{v:.1e}' for v in rep['at_crossings'].values())}, "
                f"final {rep['final']:.2e} rad; max |u| {rep['peak']:.1f} N m"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
