# a rod between two ball joints, mass symmetric about its axis: one idle motion, its spin
# A spatial RSSR linkage: crank (actuated, about z) - ball A as three revolutes -
# rod - ball B as a point closure - rocker (passive, about y).
name: rssr_rod
urdf: rssr_rod.urdf
actuated: [crank_joint]
end_effector: rocker_tip
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
loop_closures:
  - name: ball_b
    type: point
    frame_a: rod_end
    frame_b: rocker_tip
poses:
  home: {crank_joint: 1.5708, ball_a_z: -1.85, ball_a_y: -0.44, ball_a_x: 0.0, rocker_joint: 0.0}
