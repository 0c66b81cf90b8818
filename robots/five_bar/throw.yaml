# Five-bar weight-throwing reference; written by make_throw.py, do not edit.
# Units: s, m, m/s, rad, N m.  The load is the end_effector frame E.
task: throw
description: 'five-bar weight throw (paper Fig. 6): from rest with the load at its
  lowest point, three swings of growing amplitude, two crossings of the forward-singularity
  locus (q3 = pi, then q3 = 0), the load released high and fast'
robot: five_bar.yaml
trajectory: throw.npz
duration: 3.4
knot_spacing: 0.001
samples: 3401
crossings:
- time: 2.412717
  q3: 3.1416
  kind: distal links aligned, the load between the elbows (q3 = pi)
  load_position:
  - 0.0053
  - -0.9835
- time: 3.019898
  q3: 0.0
  kind: elbows coincident, the distal links folded onto each other (q3 = 0)
  load_position:
  - 0.0016
  - -0.1931
start:
  position:
  - 0.0
  - -2.004
  velocity:
  - 0.0
  - 0.0
  speed: 0.0
  configuration:
    q1: -1.498897
    q2: 0.2
    q5: -1.642696
    q4: -0.2
  at_rest: true
  holding_action:
  - -1.328208
  - 1.328208
end:
  position:
  - -0.049
  - 1.75
  velocity:
  - -0.2864
  - 6.5089
  speed: 6.5152
actuator_bound:
- 150.0
- 150.0
max_abs_action: 27.6267
generation:
  script: make_throw.py
  api: parallel_lqr.planning.throw_task(robot).solve(robot)
  method: 'single shooting: piecewise-linear torques through 35 knots over [0, 3.4]
    s, bounded by the actuator bound; RK4 with projection onto the state manifold
    after each step, 5 ms while searching and 1 ms for the stored reference; scipy
    least_squares (trf) with sensitivities from the exact g_x, g_u'
  goal:
  - FrameGoal(frame='end_effector', time=None, position=None, velocity=None, min_height=1.75,
    min_speed=3.0, position_tol=0.01, velocity_tol=0.05)
  - ModeVisit(mode=-1, start=None, stop=None, margin=0.2, tol=0.01)
  - ModeVisit(mode=1, start=3.4, stop=3.4, margin=0.2, tol=0.01)
  - JointRange(joint='q2', lower=0.15, upper=2.991592653589793, start=None, stop=None,
    tol=0.01)
  - JointRange(joint='q4', lower=-2.991592653589793, upper=-0.15, start=None, stop=None,
    tol=0.01)
  effort_weight: 0.001
  perturbation: 0.001
  fixed_knots:
  - 0
  seed: 0
  success: true
  goal_residuals:
  - 3.2e-05
  - 0.0
  - 0.0
  - 0.0
  - 1.0e-06
  - 0.001783
  rollouts: 43
  planning_time_s: 9.1
  optimizer: The maximum number of function evaluations is exceeded.
