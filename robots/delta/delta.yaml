# A Delta robot: three arms actuated at the base, a translating platform carrying a load.
#
# Simplification of the parallelogram forearms (the URDF comment has the dimensions):
# - each parallelogram is one rod, with a universal joint at the elbow (leg<i>_elbow_u about
#   the direction of the motor axis, then leg<i>_elbow_v) and a ball joint at the platform,
#   written as the point closures below. The universal joint leaves out the rod's spin about
#   its own axis, which would be an idle degree of freedom.
# - on the real robot the parallelograms keep the platform parallel to the base. Here a
#   virtual, massless Cartesian guide does it: the platform is the child of three passive
#   prismatic joints (platform_x, platform_y, platform_z, along the world axes), so its
#   orientation is fixed by construction and those joints read the platform position [m].
#   The guide carries no mass and no actuation; it only removes the platform's rotations
#   (the moments that the parallelograms would carry go to the base through the guide).
# Mobility: 12 tree joints, three point closures of rank 3 each: 12 - 9 = 3 (translations).
name: delta
urdf: delta.urdf
gravity: [0.0, 0.0, -9.81]
end_effector: load
actuated: [leg1_motor, leg2_motor, leg3_motor]
loop_closures:
  - name: leg1_ball
    type: point
    frame_a: leg1_forearm
    offset_a: [0.55, 0.0, 0.0]
    frame_b: platform
    offset_b: [0.05, 0.0, 0.0]
  - name: leg2_ball
    type: point
    frame_a: leg2_forearm
    offset_a: [0.55, 0.0, 0.0]
    frame_b: platform
    offset_b: [-0.025, 0.0433012702, 0.0]
  - name: leg3_ball
    type: point
    frame_a: leg3_forearm
    offset_a: [0.55, 0.0, 0.0]
    frame_b: platform
    offset_b: [-0.025, -0.0433012702, 0.0]
poses:
  # Platform centre 0.5 m below the centre of the base, arms 24 degrees below horizontal.
  home: {platform_x: 0.0, platform_y: 0.0, platform_z: -0.5,
         leg1_motor: 0.416298, leg1_elbow_u: 1.913849, leg1_elbow_v: 0.0,
         leg2_motor: 0.416298, leg2_elbow_u: 1.913849, leg2_elbow_v: 0.0,
         leg3_motor: 0.416298, leg3_elbow_u: 1.913849, leg3_elbow_v: 0.0}
# The paper's weights, with which this robot was tested (not the scale-aware defaults)
weights: {k_q: 300.0, k_v: 10.0, k_u: 2.0}
