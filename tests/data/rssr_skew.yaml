# The RSSR linkage of rssr_skew.urdf: ball A as three revolutes whose axes miss each other by
# a fraction of a millimetre, so that the rod's spin is only nearly idle and drags the rocker; its
# centre of mass 1 mm off the rod, and the pose 1 rad from where the rod hangs.
name: rssr_skew
urdf: rssr_skew.urdf
actuated: [crank_joint]
end_effector: rocker_tip
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
loop_closures:
  - name: ball_b
    type: point
    frame_a: rod_end
    frame_b: rocker_tip
poses:
  home: {crank_joint: 1.5708, ball_a_z: -1.85, ball_a_y: -0.44, ball_a_x: 1.0, rocker_joint: 0.0}
