# The RSSR linkage of rssr.urdf with a ball joint at the crank tip (native dialect): the rod
# between two balls (this one and the point closure) spins freely about its axis.
name: rssr_ball
urdf: rssr.urdf
actuated: [crank]
joint_types:
  ball_a: spherical
loop_closures:
  - name: rod_rocker
    type: point
    frame_a: rod_end
    frame_b: rocker_end
poses:
  home: {crank: 0.3, ball_a: [0.0, 0.0, -0.2]}
