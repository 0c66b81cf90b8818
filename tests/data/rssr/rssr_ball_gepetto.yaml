# rssr_ball.yaml in Gepetto's dialect (closed_loop, type, name_mot, joint_name, joint_type).
closed_loop: [["rod_end", "rocker_end"]]
type: ["3D"]
name_mot: ["crank"]
urdf: rssr.urdf
joint_name: ["ball_a"]
joint_type: ["SPHERICAL"]
poses:
  home: {crank: 0.3, ball_a: [0.0, 0.0, -0.2]}
