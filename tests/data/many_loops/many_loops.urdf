<?xml version="1.0"?>
<!-- Twenty independent three-link chains hanging in vertical x-z planes (gravity -z), chain i
     from a ground pivot at (0, 0.4 i, 0) m. Each chain: joint j<i>_1 (revolute about y,
     actuated), link <i>_1, joint j<i>_2 (revolute about y; a ball joint in many_loops.yaml for
     even i), link <i>_2, joint j<i>_3 (revolute about y), link <i>_3, whose tip is pinned (3D
     point closure) to the ground point target<i> at (1.0, 0.4 i, 0). Links 0.5 m, 0.4 kg.
     At the URDF zero every chain is stretched along +x with its tip at x = 1.5 m: the residual
     (0.5, 0, 0) per chain is along the chain, where no joint moves the tip at first order, so
     the gradient of ||Phi||^2 vanishes there and Gauss-Newton cannot leave the zero
     configuration. Used by tests/test_assembly.py. -->
<robot name="many_loops">
  <link name="base_link"/>
  <link name="link0_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link0_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link0_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip0"/>
  <link name="target0"/>
  <joint name="j0_1" type="revolute"><parent link="base_link"/><child link="link0_1"/>
    <origin xyz="0 0.0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j0_2" type="revolute"><parent link="link0_1"/><child link="link0_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j0_3" type="revolute"><parent link="link0_2"/><child link="link0_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip0_fixed" type="fixed"><parent link="link0_3"/><child link="tip0"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target0_fixed" type="fixed"><parent link="base_link"/><child link="target0"/>
    <origin xyz="1.0 0.0 0"/></joint>
  <link name="link1_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link1_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link1_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip1"/>
  <link name="target1"/>
  <joint name="j1_1" type="revolute"><parent link="base_link"/><child link="link1_1"/>
    <origin xyz="0 0.4 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j1_2" type="revolute"><parent link="link1_1"/><child link="link1_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j1_3" type="revolute"><parent link="link1_2"/><child link="link1_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip1_fixed" type="fixed"><parent link="link1_3"/><child link="tip1"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target1_fixed" type="fixed"><parent link="base_link"/><child link="target1"/>
    <origin xyz="1.0 0.4 0"/></joint>
  <link name="link2_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link2_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link2_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip2"/>
  <link name="target2"/>
  <joint name="j2_1" type="revolute"><parent link="base_link"/><child link="link2_1"/>
    <origin xyz="0 0.8 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j2_2" type="revolute"><parent link="link2_1"/><child link="link2_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j2_3" type="revolute"><parent link="link2_2"/><child link="link2_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip2_fixed" type="fixed"><parent link="link2_3"/><child link="tip2"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target2_fixed" type="fixed"><parent link="base_link"/><child link="target2"/>
    <origin xyz="1.0 0.8 0"/></joint>
  <link name="link3_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link3_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link3_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip3"/>
  <link name="target3"/>
  <joint name="j3_1" type="revolute"><parent link="base_link"/><child link="link3_1"/>
    <origin xyz="0 1.2 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j3_2" type="revolute"><parent link="link3_1"/><child link="link3_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j3_3" type="revolute"><parent link="link3_2"/><child link="link3_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip3_fixed" type="fixed"><parent link="link3_3"/><child link="tip3"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target3_fixed" type="fixed"><parent link="base_link"/><child link="target3"/>
    <origin xyz="1.0 1.2 0"/></joint>
  <link name="link4_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link4_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link4_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip4"/>
  <link name="target4"/>
  <joint name="j4_1" type="revolute"><parent link="base_link"/><child link="link4_1"/>
    <origin xyz="0 1.6 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j4_2" type="revolute"><parent link="link4_1"/><child link="link4_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j4_3" type="revolute"><parent link="link4_2"/><child link="link4_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip4_fixed" type="fixed"><parent link="link4_3"/><child link="tip4"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target4_fixed" type="fixed"><parent link="base_link"/><child link="target4"/>
    <origin xyz="1.0 1.6 0"/></joint>
  <link name="link5_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link5_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link5_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip5"/>
  <link name="target5"/>
  <joint name="j5_1" type="revolute"><parent link="base_link"/><child link="link5_1"/>
    <origin xyz="0 2.0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j5_2" type="revolute"><parent link="link5_1"/><child link="link5_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j5_3" type="revolute"><parent link="link5_2"/><child link="link5_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip5_fixed" type="fixed"><parent link="link5_3"/><child link="tip5"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target5_fixed" type="fixed"><parent link="base_link"/><child link="target5"/>
    <origin xyz="1.0 2.0 0"/></joint>
  <link name="link6_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link6_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link6_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip6"/>
  <link name="target6"/>
  <joint name="j6_1" type="revolute"><parent link="base_link"/><child link="link6_1"/>
    <origin xyz="0 2.4 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j6_2" type="revolute"><parent link="link6_1"/><child link="link6_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j6_3" type="revolute"><parent link="link6_2"/><child link="link6_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip6_fixed" type="fixed"><parent link="link6_3"/><child link="tip6"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target6_fixed" type="fixed"><parent link="base_link"/><child link="target6"/>
    <origin xyz="1.0 2.4 0"/></joint>
  <link name="link7_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link7_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link7_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip7"/>
  <link name="target7"/>
  <joint name="j7_1" type="revolute"><parent link="base_link"/><child link="link7_1"/>
    <origin xyz="0 2.8 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j7_2" type="revolute"><parent link="link7_1"/><child link="link7_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j7_3" type="revolute"><parent link="link7_2"/><child link="link7_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip7_fixed" type="fixed"><parent link="link7_3"/><child link="tip7"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target7_fixed" type="fixed"><parent link="base_link"/><child link="target7"/>
    <origin xyz="1.0 2.8 0"/></joint>
  <link name="link8_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link8_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link8_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip8"/>
  <link name="target8"/>
  <joint name="j8_1" type="revolute"><parent link="base_link"/><child link="link8_1"/>
    <origin xyz="0 3.2 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j8_2" type="revolute"><parent link="link8_1"/><child link="link8_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j8_3" type="revolute"><parent link="link8_2"/><child link="link8_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip8_fixed" type="fixed"><parent link="link8_3"/><child link="tip8"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target8_fixed" type="fixed"><parent link="base_link"/><child link="target8"/>
    <origin xyz="1.0 3.2 0"/></joint>
  <link name="link9_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link9_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link9_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip9"/>
  <link name="target9"/>
  <joint name="j9_1" type="revolute"><parent link="base_link"/><child link="link9_1"/>
    <origin xyz="0 3.6 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j9_2" type="revolute"><parent link="link9_1"/><child link="link9_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j9_3" type="revolute"><parent link="link9_2"/><child link="link9_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip9_fixed" type="fixed"><parent link="link9_3"/><child link="tip9"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target9_fixed" type="fixed"><parent link="base_link"/><child link="target9"/>
    <origin xyz="1.0 3.6 0"/></joint>
  <link name="link10_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link10_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link10_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip10"/>
  <link name="target10"/>
  <joint name="j10_1" type="revolute"><parent link="base_link"/><child link="link10_1"/>
    <origin xyz="0 4.0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j10_2" type="revolute"><parent link="link10_1"/><child link="link10_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j10_3" type="revolute"><parent link="link10_2"/><child link="link10_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip10_fixed" type="fixed"><parent link="link10_3"/><child link="tip10"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target10_fixed" type="fixed"><parent link="base_link"/><child link="target10"/>
    <origin xyz="1.0 4.0 0"/></joint>
  <link name="link11_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link11_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link11_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip11"/>
  <link name="target11"/>
  <joint name="j11_1" type="revolute"><parent link="base_link"/><child link="link11_1"/>
    <origin xyz="0 4.4 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j11_2" type="revolute"><parent link="link11_1"/><child link="link11_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j11_3" type="revolute"><parent link="link11_2"/><child link="link11_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip11_fixed" type="fixed"><parent link="link11_3"/><child link="tip11"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target11_fixed" type="fixed"><parent link="base_link"/><child link="target11"/>
    <origin xyz="1.0 4.4 0"/></joint>
  <link name="link12_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link12_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link12_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip12"/>
  <link name="target12"/>
  <joint name="j12_1" type="revolute"><parent link="base_link"/><child link="link12_1"/>
    <origin xyz="0 4.8 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j12_2" type="revolute"><parent link="link12_1"/><child link="link12_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j12_3" type="revolute"><parent link="link12_2"/><child link="link12_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip12_fixed" type="fixed"><parent link="link12_3"/><child link="tip12"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target12_fixed" type="fixed"><parent link="base_link"/><child link="target12"/>
    <origin xyz="1.0 4.8 0"/></joint>
  <link name="link13_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link13_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link13_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip13"/>
  <link name="target13"/>
  <joint name="j13_1" type="revolute"><parent link="base_link"/><child link="link13_1"/>
    <origin xyz="0 5.2 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j13_2" type="revolute"><parent link="link13_1"/><child link="link13_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j13_3" type="revolute"><parent link="link13_2"/><child link="link13_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip13_fixed" type="fixed"><parent link="link13_3"/><child link="tip13"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target13_fixed" type="fixed"><parent link="base_link"/><child link="target13"/>
    <origin xyz="1.0 5.2 0"/></joint>
  <link name="link14_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link14_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link14_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip14"/>
  <link name="target14"/>
  <joint name="j14_1" type="revolute"><parent link="base_link"/><child link="link14_1"/>
    <origin xyz="0 5.6 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j14_2" type="revolute"><parent link="link14_1"/><child link="link14_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j14_3" type="revolute"><parent link="link14_2"/><child link="link14_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip14_fixed" type="fixed"><parent link="link14_3"/><child link="tip14"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target14_fixed" type="fixed"><parent link="base_link"/><child link="target14"/>
    <origin xyz="1.0 5.6 0"/></joint>
  <link name="link15_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link15_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link15_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip15"/>
  <link name="target15"/>
  <joint name="j15_1" type="revolute"><parent link="base_link"/><child link="link15_1"/>
    <origin xyz="0 6.0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j15_2" type="revolute"><parent link="link15_1"/><child link="link15_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j15_3" type="revolute"><parent link="link15_2"/><child link="link15_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip15_fixed" type="fixed"><parent link="link15_3"/><child link="tip15"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target15_fixed" type="fixed"><parent link="base_link"/><child link="target15"/>
    <origin xyz="1.0 6.0 0"/></joint>
  <link name="link16_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link16_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link16_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip16"/>
  <link name="target16"/>
  <joint name="j16_1" type="revolute"><parent link="base_link"/><child link="link16_1"/>
    <origin xyz="0 6.4 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j16_2" type="revolute"><parent link="link16_1"/><child link="link16_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j16_3" type="revolute"><parent link="link16_2"/><child link="link16_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip16_fixed" type="fixed"><parent link="link16_3"/><child link="tip16"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target16_fixed" type="fixed"><parent link="base_link"/><child link="target16"/>
    <origin xyz="1.0 6.4 0"/></joint>
  <link name="link17_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link17_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link17_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip17"/>
  <link name="target17"/>
  <joint name="j17_1" type="revolute"><parent link="base_link"/><child link="link17_1"/>
    <origin xyz="0 6.8 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j17_2" type="revolute"><parent link="link17_1"/><child link="link17_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j17_3" type="revolute"><parent link="link17_2"/><child link="link17_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip17_fixed" type="fixed"><parent link="link17_3"/><child link="tip17"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target17_fixed" type="fixed"><parent link="base_link"/><child link="target17"/>
    <origin xyz="1.0 6.8 0"/></joint>
  <link name="link18_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link18_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link18_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip18"/>
  <link name="target18"/>
  <joint name="j18_1" type="revolute"><parent link="base_link"/><child link="link18_1"/>
    <origin xyz="0 7.2 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j18_2" type="revolute"><parent link="link18_1"/><child link="link18_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j18_3" type="revolute"><parent link="link18_2"/><child link="link18_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip18_fixed" type="fixed"><parent link="link18_3"/><child link="tip18"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target18_fixed" type="fixed"><parent link="base_link"/><child link="target18"/>
    <origin xyz="1.0 7.2 0"/></joint>
  <link name="link19_1">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link19_2">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="link19_3">
    <inertial><origin xyz="0.25 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0084" iyz="0" izz="0.0084"/></inertial>
    <visual><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.02 0.02"/></geometry></visual>
  </link>
  <link name="tip19"/>
  <link name="target19"/>
  <joint name="j19_1" type="revolute"><parent link="base_link"/><child link="link19_1"/>
    <origin xyz="0 7.6 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j19_2" type="revolute"><parent link="link19_1"/><child link="link19_2"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="j19_3" type="revolute"><parent link="link19_2"/><child link="link19_3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3.2" upper="3.2" effort="50" velocity="20"/></joint>
  <joint name="tip19_fixed" type="fixed"><parent link="link19_3"/><child link="tip19"/>
    <origin xyz="0.5 0 0"/></joint>
  <joint name="target19_fixed" type="fixed"><parent link="base_link"/><child link="target19"/>
    <origin xyz="1.0 7.6 0"/></joint>
</robot>
