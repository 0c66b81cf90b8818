# A test robot with one idle motion: the five-bar, its tip hinge written as two
# coaxial revolutes (hinge_left, hinge_right) whose pucks are welded together.
name: coaxial_five_bar
urdf: coaxial_five_bar.urdf
gravity: [0.0, -9.81, 0.0]
actuated: [q1, q5]
end_effector: end_effector
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
loop_closures:
  - name: tip
    type: frame
    frame_a: puck_left
    frame_b: puck_right
poses:
  home: {q1: 1.9798834983170415, q2: -1.4510577000764302, q5: 1.1617091552727516, q4: 1.4510577000764302, hinge_left: 0.0, hinge_right: -0.2}
