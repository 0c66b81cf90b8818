"""Define a new robot: a four-bar linkage, from an empty folder to a stabilized simulation.

This is the script of the guide "Define a new robot" (docs/guide-new-robot.md), whose
code blocks are cut from this file. It writes the two files that describe a robot, a
URDF spanning tree and a YAML file of loop closures, into an empty folder, checks them,
finds the holding equilibrium at the linkage's unstable top pose, builds the
tangent-space LQR there, pushes the load and plots the recovery.

    python examples/new_robot_four_bar.py           # 5 s of simulated time
    python examples/new_robot_four_bar.py --quick   # 2 s

Lines holding ``-8<-`` mark the sections the guide includes (pymdownx.snippets); inside
the URDF they are ordinary XML comments.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

URDF = """\
<!-- -8<- [start:urdf-file] -->
<!-- -8<- [start:urdf-base] -->
<!-- A planar four-bar linkage (crank-rocker) in the x-y plane; gravity along -y.
     Ground pivots at (0, 0) (crank, actuated) and (0.5, 0) m (rocker).
     Crank 0.2 m, coupler 0.5 m, rocker 0.4 m; joint axes +z. -->
<robot name="four_bar">
  <link name="base_link">
    <visual>
      <origin xyz="0.25 -0.03 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.6 0.04 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
<!-- -8<- [end:urdf-base] -->
<!-- -8<- [start:urdf-links] -->
  <link name="crank_link">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="0.000681667" iyz="0" izz="0.000681667"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.03 0.03"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="coupler_link">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0062725" iyz="0" izz="0.0062725"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.03 0.03"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="rocker_link">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0040225" iyz="0" izz="0.0040225"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.03 0.03"/></geometry>
      <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
    </visual>
  </link>
<!-- -8<- [end:urdf-links] -->
<!-- -8<- [start:urdf-load] -->
  <link name="load">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
<!-- -8<- [end:urdf-load] -->
<!-- -8<- [start:urdf-joints] -->
  <joint name="crank" type="revolute">
    <parent link="base_link"/>
    <child link="crank_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="10.0" velocity="10"/>
  </joint>
  <joint name="coupler" type="revolute">
    <parent link="crank_link"/>
    <child link="coupler_link"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="rocker" type="revolute">
    <parent link="base_link"/>
    <child link="rocker_link"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
<!-- -8<- [end:urdf-joints] -->
<!-- -8<- [start:urdf-load-joint] -->
  <joint name="load_joint" type="fixed">
    <parent link="coupler_link"/>
    <child link="load"/>
    <origin xyz="0.25 0.15 0" rpy="0 0 0"/>
  </joint>
</robot>
<!-- -8<- [end:urdf-load-joint] -->
<!-- -8<- [end:urdf-file] -->
"""

YAML = """\
# -8<- [start:yaml-file]
# A planar four-bar linkage in a vertical plane, actuated at the crank,
# carrying a 0.5 kg load on the coupler. 3 joints, one point closure.
name: four_bar
urdf: four_bar.urdf
gravity: [0.0, -9.81, 0.0]     # [m/s^2], the linkage moves in the x-y plane
actuated: [crank]
end_effector: load             # where pushes act by default
loop_closures:
  - name: coupler_rocker_pin
    type: point                # 3 equations, one of them identically zero (planar)
    frame_a: coupler_link
    offset_a: [0.5, 0.0, 0.0]  # end of the coupler [m], in the coupler_link frame
    frame_b: rocker_link
    offset_b: [0.4, 0.0, 0.0]  # end of the rocker [m], in the rocker_link frame
poses:
  # Crank at 1 rad, rocker above the ground line.
  home: {crank: 1.0, coupler: -0.526089, rocker: 1.438018}
  # The top of the potential energy along the motion: an unstable equilibrium.
  upright: {crank: 1.511043, coupler: -1.101120, rocker: 1.644564}
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
# -8<- [end:yaml-file]
"""


def write_description(folder: Path) -> Path:
    """Write the URDF and the YAML into ``folder``; returns the YAML's path."""
    # -8<- [start:write]
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "four_bar.urdf").write_text(URDF)
    (folder / "four_bar.yaml").write_text(YAML)
    # -8<- [end:write]
    return folder / "four_bar.yaml"


def main(quick: bool, out: Path) -> int:
    folder = out / "my_four_bar"
    write_description(folder)

    # -8<- [start:check]
    from parallel_lqr.report import check_report

    report = check_report(folder / "four_bar.yaml", "upright")  # = parallel-lqr check
    print(report["nq"], report["nu"], report["constraint_rank"], report["state_dim"])  # 3 1 2 2
    print(report["residual"], report["singularity_measure"])  # ~1e-13, 0.354
    # -8<- [end:check]
    assert (report["constraint_rank"], report["state_dim"]) == (2, 2)

    # -8<- [start:load]
    import parallel_lqr

    robot = parallel_lqr.load_robot(folder / "four_bar.yaml")
    print(robot)  # ParallelRobot('four_bar', nq=3, nu=1, closures=1, rank=2, d_X=2)
    q = robot.pose("upright")  # the YAML guess, projected onto Phi(q) = 0
    print(np.linalg.norm(robot.residual(q)))  # ~1e-13 [m]
    print(robot.frame_position("load", q))  # [0.181 0.437 0.] [m]
    # -8<- [end:load]

    # -8<- [start:find-upright]
    import scipy.optimize

    def potential(q: np.ndarray) -> float:
        return parallel_lqr.dynamics_of(robot).energy(robot.state(q))  # [J]; at rest, all potential

    top = scipy.optimize.minimize(
        lambda q: -potential(q),  # the highest point of the potential energy...
        robot.pose("home"),
        method="SLSQP",  # ...over the assembled configurations, Phi(q) = 0
        constraints=[{"type": "eq", "fun": robot.residual, "jac": robot.constraint_jacobian}],
        options={"ftol": 1e-14},
    )
    print(robot.project_configuration(top.x))  # [ 1.511043 -1.10112   1.644564]: 'upright'
    # -8<- [end:find-upright]
    assert np.allclose(robot.project_configuration(top.x), q, atol=1e-5)

    # -8<- [start:equilibrium]
    eq = parallel_lqr.holding_equilibrium(robot, "upright")
    print(eq.unique, eq.u, eq.residual)  # True, ~0 N m (top of the potential), ~1e-13
    # -8<- [end:equilibrium]
    assert eq.unique and abs(eq.u[0]) < 1e-4

    # -8<- [start:lqr]
    from parallel_lqr.lqr import FixedPointLQR

    lqr = FixedPointLQR(robot, eq)  # weights from the YAML: k_q = 300, k_v = 10, k_u = 2
    res = lqr.result
    print(res.open_loop_poles)  # [ 6.68 -6.68] 1/s: unstable without feedback
    print(res.poles)  # [-98.2 -5.48] 1/s
    print(res.K.shape, res.G.shape)  # (1, 2) in the tangent space, (1, 6) on x = (q, v)
    # -8<- [end:lqr]
    assert res.open_loop_poles.real.max() > 0 and res.poles.real.max() < 0

    # -8<- [start:simulate]
    from parallel_lqr.simulation import Disturbance, SimulationOptions, simulate

    duration = 2.0 if quick else 5.0  # [s]
    push = Disturbance(start=0.5, duration=0.2, force=(10.0, 0.0, 0.0))  # 10 N along +x at the load
    options = SimulationOptions(
        rate=1000.0,  # [Hz]
        disturbances=[push],
        effort_limit=True,  # the crank's URDF effort limit, 10 N m
    )
    run = simulate(robot, lqr, eq.x, duration, options)
    error = np.abs(run.states[:, : robot.nq] - eq.x[: robot.nq]).max(axis=1)  # [rad]
    print(f"max error {error.max():.3f} rad, final error {error[-1]:.1e} rad")
    print(f"max torque {np.abs(run.actions).max():.2f} N m")
    # -8<- [end:simulate]

    # -8<- [start:plot]
    from parallel_lqr.plotting import plot_errors, save_figure

    figure = plot_errors(run, eq.x, title="four-bar: LQR at 'upright', 10 N push")
    print(save_figure(figure, out / "new_robot_four_bar"))  # a .png and an .svg
    run.save(out / "new_robot_four_bar.npz")  # replay: parallel-lqr view ... --run
    # -8<- [end:plot]
    return 0 if error[-1] < 1e-3 else 1


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        default=bool(os.environ.get("PARALLEL_LQR_QUICK")),
        help="short run (also: environment variable PARALLEL_LQR_QUICK=1)",
    )
    parser.add_argument("--out", type=Path, default=Path("parallel-lqr-examples"))
    args = parser.parse_args()
    raise SystemExit(main(args.quick, args.out))
