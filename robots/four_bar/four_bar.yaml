# A planar four-bar linkage (Grashof crank-rocker: a = 0.2, b = 0.5, c = 0.4, d = 0.5 m) in a
# vertical plane, actuated at the crank, carrying a 0.5 kg point load on the coupler.
# One degree of freedom: 3 joints, one planar point closure (rank 2).
name: four_bar
urdf: four_bar.urdf
gravity: [0.0, -9.81, 0.0]
end_effector: load
actuated: [crank]
loop_closures:
  - name: coupler_rocker_pin
    type: point
    frame_a: coupler_link
    offset_a: [0.5, 0.0, 0.0]
    frame_b: rocker_link
    offset_b: [0.4, 0.0, 0.0]
poses:
  # Crank at 1 rad, rocker branch above the ground line (the branch of every pose here).
  home: {crank: 1.0, coupler: -0.526089, rocker: 1.438018}
  # The maximum of the potential energy along the linkage's motion: the load at its highest
  # point, (0.181, 0.437) m, above the ground pivots. An equilibrium with zero crank torque,
  # and unstable: without control the linkage falls away from it (d2V/dcrank2 = -1.56 J/rad^2).
  upright: {crank: 1.511043, coupler: -1.101120, rocker: 1.644564}
# The paper's weights, with which this robot was tested (not the scale-aware defaults)
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
