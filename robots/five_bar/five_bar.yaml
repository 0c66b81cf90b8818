# The five-bar robot of Bordalba, Porta and Ros, "A Singularity-Robust LQR
# Controller for Parallel Robots" (Section VI): a planar closed chain in a
# vertical plane, actuated at the two base joints, carrying a 1 kg load at E.
name: five_bar
urdf: five_bar.urdf
gravity: [0.0, -9.81, 0.0]
actuated: [q1, q5]
end_effector: end_effector   # where the disturbances of test case A act
loop_closures:
  - name: tip
    type: point
    frame_a: left_distal
    offset_a: [0.9, 0.0, 0.0]
    frame_b: right_distal
    offset_b: [0.9, 0.0, 0.0]
poses:
  # E at (0, 1.5) m with both elbows pointing outward.
  home: {q1: 1.9798834983170415, q2: -1.4510577000764302, q5: 1.1617091552727516, q4: 1.4510577000764302}
  # Paper Fig. 5: the two distal links coincident, E at its highest point
  # above the coincident elbows (a forward singularity, q3 = 0).
  # The holding action there is a one-parameter family; the preload [N m] along
  # it is the one parallel_lqr.preload.choose_holding_action finds: holding
  # torques at half the effort limit (150 N m), sign by simulated pushes
  # (recovers a single 0.2 s push of 20 N at E; the other sign 13 N).
  upright:
    joints: {q1: 1.2829793788484856, q2: 0.287816947946411, q5: 1.8586132747413076, q4: -0.287816947946411}
    preload: 100.45
# The paper's case A pushes (up to half the robot's weight, along +x); the
# scale-aware weights (parallel_lqr.scale) are normalised on this robot and give
# it the paper's k_q = 300, k_v = 10, k_u = 2 exactly.
push: {max_force: 15.0, direction: [1.0, 0.0, 0.0]}
