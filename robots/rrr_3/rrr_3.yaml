# A planar 3-RRR parallel platform in a vertical plane: three legs, each with an actuated
# revolute joint at the base, a passive elbow and a passive revolute joint at the platform.
# The platform hangs on leg 1 in the tree; legs 2 and 3 close on it with two point closures.
# Three degrees of freedom (x, y, orientation of the platform): 7 tree joints, and each planar
# point closure has rank 2 (its z row of the constraint Jacobian is zero).
name: rrr_3
urdf: rrr_3.urdf
gravity: [0.0, -9.81, 0.0]
end_effector: load
actuated: [leg1_base, leg2_base, leg3_base]
loop_closures:
  - name: leg2_platform
    type: point
    frame_a: leg2_distal
    offset_a: [0.25, 0.0, 0.0]
    frame_b: platform
    offset_b: [0.0866025404, 0.15, 0.0]
  - name: leg3_platform
    type: point
    frame_a: leg3_distal
    offset_a: [0.25, 0.0, 0.0]
    frame_b: platform
    offset_b: [-0.0866025404, 0.15, 0.0]
poses:
  # Platform centre at the centre of the base circle, (0, 0) m, orientation 0, with every
  # elbow on the counter-clockwise side of its leg.
  home: {leg1_base: 2.498092, leg1_elbow: -1.854590, leg1_platform: -0.643501,
         leg2_base: -1.690699, leg2_elbow: -1.854590, leg3_base: 0.403696, leg3_elbow: -1.854590}
  # Platform centre at (0, 0) m, turned by -1.3 rad, elbows on the same side as in home: in
  # the other assembly mode. Turning from home to here crosses the forward-singularity locus
  # at about -0.665 rad, where the three distal links point at the platform centre.
  twisted: {leg1_base: 2.513862, leg1_elbow: -1.380856, leg1_platform: -2.433006,
            leg2_base: -1.674928, leg2_elbow: -1.380856, leg3_base: 0.419467, leg3_elbow: -1.380856}
# The paper's weights, with which this robot was tested (not the scale-aware defaults)
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
