# The RSSR linkage of rssr_coupled.urdf with a ball joint at the crank tip: the rod between two
# balls, whose spin is coupled to the rest by an offset centre of mass and tilted principal axes.
# The zero configuration (pose "rest") is an equilibrium of the spin.
name: rssr_coupled
urdf: rssr_coupled.urdf
actuated: [crank]
joint_types:
  ball_a: spherical
loop_closures:
  - name: rod_rocker
    type: point
    frame_a: rod_end
    frame_b: rocker_end
poses:
  rest: {crank: 0.0}
