# Twenty point closures (see many_loops.urdf): ten planar chains, and ten whose middle joint is
# a ball. No poses: the robot must be assembled from its URDF zero, where Gauss-Newton stalls.
name: many_loops
urdf: many_loops.urdf
actuated: [j0_1, j1_1, j2_1, j3_1, j4_1, j5_1, j6_1, j7_1, j8_1, j9_1, j10_1, j11_1, j12_1, j13_1, j14_1, j15_1, j16_1, j17_1, j18_1, j19_1]
joint_types:
  j0_2: spherical
  j2_2: spherical
  j4_2: spherical
  j6_2: spherical
  j8_2: spherical
  j10_2: spherical
  j12_2: spherical
  j14_2: spherical
  j16_2: spherical
  j18_2: spherical
loop_closures:
  - {name: chain0, type: point, frame_a: tip0, frame_b: target0}
  - {name: chain1, type: point, frame_a: tip1, frame_b: target1}
  - {name: chain2, type: point, frame_a: tip2, frame_b: target2}
  - {name: chain3, type: point, frame_a: tip3, frame_b: target3}
  - {name: chain4, type: point, frame_a: tip4, frame_b: target4}
  - {name: chain5, type: point, frame_a: tip5, frame_b: target5}
  - {name: chain6, type: point, frame_a: tip6, frame_b: target6}
  - {name: chain7, type: point, frame_a: tip7, frame_b: target7}
  - {name: chain8, type: point, frame_a: tip8, frame_b: target8}
  - {name: chain9, type: point, frame_a: tip9, frame_b: target9}
  - {name: chain10, type: point, frame_a: tip10, frame_b: target10}
  - {name: chain11, type: point, frame_a: tip11, frame_b: target11}
  - {name: chain12, type: point, frame_a: tip12, frame_b: target12}
  - {name: chain13, type: point, frame_a: tip13, frame_b: target13}
  - {name: chain14, type: point, frame_a: tip14, frame_b: target14}
  - {name: chain15, type: point, frame_a: tip15, frame_b: target15}
  - {name: chain16, type: point, frame_a: tip16, frame_b: target16}
  - {name: chain17, type: point, frame_a: tip17, frame_b: target17}
  - {name: chain18, type: point, frame_a: tip18, frame_b: target18}
  - {name: chain19, type: point, frame_a: tip19, frame_b: target19}
