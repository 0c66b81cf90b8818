# The double pendulum of example-robot-data as the no-loop case (an acrobot:
# only the elbow is actuated). With no loop closure the tangent space is the
# whole state space, and the tangent-space LQR must equal the classical LQR.
name: double_pendulum
urdf: package://example-robot-data/robots/double_pendulum_description/urdf/double_pendulum.urdf
actuated: [joint2]
loop_closures: []
# The URDF's <limit effort="0" lower="0" upper="0" velocity="0"/> on both joints is the
# SolidWorks exporter's placeholder (a revolute joint with no travel, no speed and no torque
# could not move at all), not a rating, so it cannot be used as a bound. 1 N m is our
# assumption, not a measured rating: 5.7 times the 0.177 N m that holding 'bent' needs, and
# the bound the planned reference (robots/make_plans.py) and the runs are held to.
effort_limits: {joint2: 1.0}
poses:
  # the balance point of the unactuated shoulder (its centre of mass is slightly off-axis)
  upright: {joint1: 7.596283915958534e-06, joint2: 0.0}
  # elbow bent by 1 rad, the shoulder placed so that the centre of mass of both links is
  # over the pivot (no torque on the free shoulder); the elbow holds it with -0.177 N m
  bent: {joint1: -0.4334071705091322, joint2: 1.0}
# The paper's weights, with which this robot was tested (not the scale-aware defaults)
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
