<?xml version="1.0"?>
<!-- A planar four-bar linkage (Grashof crank-rocker) in the x-y plane, gravity along -y
     (set in four_bar.yaml). Ground pivots O2 = (0, 0) (crank, actuated) and O4 = (0.5, 0) m
     (rocker); crank a = 0.2 m, coupler b = 0.5 m, rocker c = 0.4 m. Link masses 0.2 / 0.3 / 0.3 kg
     with the centre of mass at mid-length (inertias of 3 cm square bars); a 0.5 kg point load on the
     coupler at (b/2, 0.15) m in the coupler frame, on a massless post.
     The loop closes at the coupler-rocker pin: end of coupler_link == end of rocker_link
     (see four_bar.yaml). Joint axes are +z. -->
<robot name="four_bar">
  <link name="base_link">
    <visual>
      <origin xyz="0.25 -0.03 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.6 0.04 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <link name="crank_link">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="0.000681667" iyz="0" izz="0.000681667"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.03 0.03"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="coupler_link">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0062725" iyz="0" izz="0.0062725"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.03 0.03"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
    <visual>
      <!-- massless post carrying the load -->
      <origin xyz="0.25 0.075 0" rpy="0 0 0"/>
      <geometry><box size="0.015 0.15 0.015"/></geometry>
      <material name="lightorange"><color rgba="0.95 0.7 0.4 1"/></material>
    </visual>
  </link>
  <link name="rocker_link">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.0040225" iyz="0" izz="0.0040225"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.03 0.03"/></geometry>
      <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
    </visual>
  </link>
  <link name="load">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <link name="rocker_tip"/>
  <joint name="crank" type="revolute">
    <parent link="base_link"/>
    <child link="crank_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="10.0" velocity="10"/>
  </joint>
  <joint name="coupler" type="revolute">
    <parent link="crank_link"/>
    <child link="coupler_link"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="rocker" type="revolute">
    <parent link="base_link"/>
    <child link="rocker_link"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="load_joint" type="fixed">
    <parent link="coupler_link"/>
    <child link="load"/>
    <origin xyz="0.25 0.15 0" rpy="0 0 0"/>
  </joint>
  <joint name="rocker_tip_joint" type="fixed">
    <parent link="rocker_link"/>
    <child link="rocker_tip"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
</robot>
