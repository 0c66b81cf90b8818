# rsur.yaml in Gepetto's dialect.
closed_loop: [["rod_end", "rocker_end"]]
type: ["3d"]
name_mot: ["crank"]
urdf: rssr.urdf
joint_name: ["ball_a"]
joint_type: ["UJOINT_ZX"]
poses:
  home: {crank: 0.3, ball_a_Z: -0.2}
