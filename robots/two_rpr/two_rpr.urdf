<?xml version="1.0"?>
<!-- A planar 2-RPR parallel robot in the x-y plane, gravity along -y (set in two_rpr.yaml).
     Two legs from the ground pivots A1 = (-0.5, 0) and A2 = (0.5, 0) m: a passive revolute
     (axis +z) carrying a 0.5 kg cylinder, then an actuated prismatic joint along the leg whose
     coordinate is the leg length [m], pushing a 0.3 kg rod whose tip (the rod frame's origin) is
     the leg's end. The two tips meet at the end effector P (a point closure, see two_rpr.yaml),
     where a 1 kg load sits on leg 1's rod. Actuator forces [N] along the legs; limits 100 N,
     leg lengths 0.3 to 1.5 m. The passive revolutes have effort="0" (they carry no actuator) and
     turn a full turn either way, so P can pass between the pivots, through the line A1 A2, where
     r2 goes through pi. -->
<robot name="two_rpr">
  <link name="base_link">
    <visual>
      <origin xyz="0 -0.03 -0.03" rpy="0 0 0"/>
      <geometry><box size="1.1 0.04 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <!-- leg 1: passive revolute r1 at A1 = (-0.5, 0) m, actuated prismatic p1 (the leg length) -->
  <link name="cylinder1">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000208333" ixy="0" ixz="0" iyy="0.00177083" iyz="0" izz="0.00177083"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.05 0.05"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="rod1">
    <inertial>
      <origin xyz="-0.2 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0040225" iyz="0" izz="0.0040225"/>
    </inertial>
    <visual>
      <origin xyz="-0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.03 0.03"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <joint name="r1" type="revolute">
    <parent link="base_link"/>
    <child link="cylinder1"/>
    <origin xyz="-0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="10"/>
  </joint>
  <joint name="p1" type="prismatic">
    <parent link="cylinder1"/>
    <child link="rod1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.3" upper="1.5" effort="100" velocity="2"/>
  </joint>
  <!-- leg 2: passive revolute r2 at A2 = (0.5, 0) m, actuated prismatic p2 (the leg length) -->
  <link name="cylinder2">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000208333" ixy="0" ixz="0" iyy="0.00177083" iyz="0" izz="0.00177083"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.05 0.05"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="rod2">
    <inertial>
      <origin xyz="-0.2 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0040225" iyz="0" izz="0.0040225"/>
    </inertial>
    <visual>
      <origin xyz="-0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.03 0.03"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <joint name="r2" type="revolute">
    <parent link="base_link"/>
    <child link="cylinder2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="10"/>
  </joint>
  <joint name="p2" type="prismatic">
    <parent link="cylinder2"/>
    <child link="rod2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.3" upper="1.5" effort="100" velocity="2"/>
  </joint>
  <link name="load">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="load_mount" type="fixed">
    <parent link="rod1"/>
    <child link="load"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
