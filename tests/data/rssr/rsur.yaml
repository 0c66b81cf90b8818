# The RSSR linkage of rssr.urdf with a universal joint (about z, then x) at the crank tip
# (native dialect): the rod can no longer spin, one degree of freedom remains.
name: rsur
urdf: rssr.urdf
actuated: [crank]
joint_types:
  ball_a: universal_zx
loop_closures:
  - name: rod_rocker
    type: point
    frame_a: rod_end
    frame_b: rocker_end
poses:
  home: {crank: 0.3, ball_a_Z: -0.2}
