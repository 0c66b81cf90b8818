# The double pendulum of example-robot-data as the no-loop case (an acrobot:
# only the elbow is actuated). With no loop closure the tangent space is the
# whole state space, and the tangent-space LQR must equal the classical LQR.
name: double_pendulum
urdf: package://example-robot-data/robots/double_pendulum_description/urdf/double_pendulum.urdf
actuated: [joint2]
loop_closures: []
poses:
  # the balance point of the unactuated shoulder (its centre of mass is slightly off-axis)
  upright: {joint1: 7.596283915958534e-06, joint2: 0.0}
# The paper's weights, with which this robot was tested (not the scale-aware defaults)
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
