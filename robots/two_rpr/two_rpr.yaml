# A planar 2-RPR parallel robot in a vertical plane: two legs from the ground pivots
# A1 = (-0.5, 0) and A2 = (0.5, 0) m, each a passive revolute then an actuated prismatic
# joint (the leg length, in m; the actuator force, in N), meeting at the end effector P,
# which carries a 1 kg load. Two degrees of freedom: 4 joints, one planar point closure
# (rank 2). Its forward singularities are the poses with P on the line A1 A2 (the legs
# collinear): there the motion of P across the line is free of both leg forces, and gravity
# acts along it, so no action holds such a pose (see 'collinear').
name: two_rpr
urdf: two_rpr.urdf
gravity: [0.0, -9.81, 0.0]
end_effector: load
actuated: [p1, p2]
loop_closures:
  - name: tip
    type: point
    frame_a: rod1
    offset_a: [0.0, 0.0, 0.0]
    frame_b: rod2
    offset_b: [0.0, 0.0, 0.0]
weights:
  # weights over mixed units: k_q on rad (r1, r2) and m (p1, p2), k_u on N. With the default
  # k_u = 2 the loop is too slow to recover between case A's pushes (3 s apart); 0.02 recovers
  # at home, low and reach (docs/theory.md, "Units and weights over mixed joints").
  k_q: 300.0
  k_v: 10.0
  k_u: 0.02
poses:
  # P at (0, 0.8) m, legs 0.943 m long.
  home: {r1: 1.0121970114513341, p1: 0.9433981132056605, r2: 2.129395642138459, p2: 0.9433981132056605}
  # P at (0.3, 1.1) m, leg 1 near its 1.5 m limit.
  reach: {r1: 0.9420000403794637, p1: 1.3601470508735445, r2: 1.750649826587375, p2: 1.118033988749895}
  # P at (0, 0.25) m, near the singular line: the leg forces grow as 1 / sin(angle).
  low: {r1: 0.4636476090008061, p1: 0.5590169943749475, r2: 2.677945044588987, p2: 0.5590169943749475}
  # P at (0, -0.8) m: home mirrored below the line A1 A2, in the other assembly mode (det Phi_r
  # changes sign on the line). The legs pull it up, in tension.
  below: {r1: -1.0121970114513341, p1: 0.9433981132056605, r2: 4.153789665041128, p2: 0.9433981132056605}
  # P at (0.1, 0) m on the line A1 A2: a forward singularity with gravity across the legs.
  # No action holds it; 'check' says so and 'stabilize' refuses it.
  collinear: {r1: 0.0, p1: 0.6, r2: 3.141592653589793, p2: 0.4}
