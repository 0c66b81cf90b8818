# The five-bar of robots/five_bar with its left elbow (q2) made a ball joint: the
# left forearm, between the elbow ball and the tip point closure, spins about its
# own axis (one idle motion); everything else is the planar five-bar.
name: ball_five_bar
urdf: ../../robots/five_bar/five_bar.urdf
gravity: [0.0, -9.81, 0.0]
actuated: [q1, q5]
end_effector: end_effector
joint_types: {q2: spherical}
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
loop_closures:
  - name: tip
    type: point
    frame_a: left_distal
    offset_a: [0.9, 0.0, 0.0]
    frame_b: right_distal
    offset_b: [0.9, 0.0, 0.0]
poses:
  home: {q1: 1.9798834983170415, q2: [0.0, 0.0, -1.4510577000764302], q5: 1.1617091552727516, q4: 1.4510577000764302}
  upright:
    joints: {q1: 1.2829793788484856, q2: [0.0, 0.0, 0.287816947946411], q5: 1.8586132747413076, q4: -0.287816947946411}
    preload: 100.45
