# The five-bar of five_bar.yaml with its left forearm (left_distal, carrying the load at E) on a
# ball joint at the left elbow instead of the revolute q2. The forearm then hangs between two
# balls (this one and the point closure at E) and spins freely about its own axis: one idle
# motion, which moves no other body. Its centre of mass and the load lie on that axis and its
# inertia is symmetric about it, so every other mode is the planar five-bar's; tests check that
# the controlled poles equal five_bar.yaml's.
name: five_bar_ball
urdf: five_bar.urdf
gravity: [0.0, -9.81, 0.0]
actuated: [q1, q5]
end_effector: end_effector
joint_types:
  q2: spherical
loop_closures:
  - name: tip
    type: point
    frame_a: left_distal
    offset_a: [0.9, 0.0, 0.0]
    frame_b: right_distal
    offset_b: [0.9, 0.0, 0.0]
poses:
  # as in five_bar.yaml; the ball takes the elbow angle as a rotation vector about z
  home: {q1: 1.9798834983170415, q2: [0.0, 0.0, -1.4510577000764302], q5: 1.1617091552727516, q4: 1.4510577000764302}
  upright:
    joints: {q1: 1.2829793788484856, q2: [0.0, 0.0, 0.287816947946411], q5: 1.8586132747413076, q4: -0.287816947946411}
    preload: 100.45
