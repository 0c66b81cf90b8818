<?xml version="1.0"?>
<!-- Test robot (parallel_lqr tests): the five-bar of robots/five_bar with its tip hinge
     modelled as a body between two coaxial revolutes; one idle motion. -->
<robot name="coaxial_five_bar">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.7672 0.06 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <link name="left_proximal">
    <inertial>
      <origin xyz="0.57 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.0541" iyz="0" izz="0.0541"/>
    </inertial>
    <visual>
      <origin xyz="0.57 0 0" rpy="0 0 0"/>
      <geometry><box size="1.14 0.04 0.04"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="left_distal">
    <inertial>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.0338" iyz="0" izz="0.0338"/>
    </inertial>
    <visual>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <geometry><box size="0.9 0.04 0.04"/></geometry>
      <material name="lightblue"><color rgba="0.35 0.65 0.95 1"/></material>
    </visual>
  </link>
  <link name="right_proximal">
    <inertial>
      <origin xyz="0.57 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.0541" iyz="0" izz="0.0541"/>
    </inertial>
    <visual>
      <origin xyz="0.57 0 0" rpy="0 0 0"/>
      <geometry><box size="1.14 0.04 0.04"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="right_distal">
    <inertial>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.0338" iyz="0" izz="0.0338"/>
    </inertial>
    <visual>
      <origin xyz="0.45 0 0" rpy="0 0 0"/>
      <geometry><box size="0.9 0.04 0.04"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.2 1"/></material>
    </visual>
  </link>
  <joint name="q1" type="revolute">
    <parent link="base_link"/>
    <child link="left_proximal"/>
    <origin xyz="-0.3236 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
  <joint name="q2" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <origin xyz="1.14 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
  <joint name="q5" type="revolute">
    <parent link="base_link"/>
    <child link="right_proximal"/>
    <origin xyz="0.3236 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
  <joint name="q4" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <origin xyz="1.14 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
  <link name="end_effector">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="load" type="fixed">
    <parent link="left_distal"/>
    <child link="end_effector"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_tip"/>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_distal"/>
    <child link="right_tip"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
  </joint>
  <!-- the tip hinge written as two coaxial revolutes, one on each distal link, each
       carrying a puck; the pucks are welded by a frame closure (as Gepetto's
       5bar_linkage does): the welded pucks spin freely about the hinge axis -->
  <link name="puck_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="5e-5" ixy="0" ixz="0" iyy="5e-5" iyz="0" izz="1e-4"/>
    </inertial>
  </link>
  <joint name="hinge_left" type="revolute">
    <parent link="left_distal"/>
    <child link="puck_left"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
  <link name="puck_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="5e-5" ixy="0" ixz="0" iyy="5e-5" iyz="0" izz="1e-4"/>
    </inertial>
  </link>
  <joint name="hinge_right" type="revolute">
    <parent link="right_distal"/>
    <child link="puck_right"/>
    <origin xyz="0.9 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="150.0" velocity="30"/>
  </joint>
</robot>
