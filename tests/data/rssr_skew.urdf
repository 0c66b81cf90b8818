<?xml version="1.0"?>
<!-- Test robot (parallel_lqr tests): the RSSR linkage with a rod that does not point along any axis of its three-revolute ball, whose last axis misses the other two by 0.3 mm in y and z (as in a CAD export), and a centre of mass 1 mm off the rod: the rod's spin is nearly idle and drags the rocker (coupling 8e-4) -->
<robot name="rssr_skew">
  <link name="base_link"/>
  <link name="crank">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="crank_joint" type="revolute">
    <parent link="base_link"/>
    <child link="crank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="30"/>
  </joint>
  <link name="ball_a_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <link name="ball_a_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="ball_a_z" type="revolute">
    <parent link="crank"/>
    <child link="ball_a_1"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="30"/>
  </joint>
  <joint name="ball_a_y" type="revolute">
    <parent link="ball_a_1"/>
    <child link="ball_a_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="30"/>
  </joint>
  <link name="rod">
    <inertial>
      <origin xyz="0.239317 0.199431 0.158545" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0204" ixy="0" ixz="0" iyy="0.0204" iyz="0" izz="0.0204"/>
    </inertial>
  </link>
  <joint name="ball_a_x" type="revolute">
    <parent link="ball_a_2"/>
    <child link="rod"/>
    <origin xyz="0 0.0003 -0.0003" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="30"/>
  </joint>
  <link name="rod_end"/>
  <joint name="rod_end_joint" type="fixed">
    <parent link="rod"/>
    <child link="rod_end"/>
    <origin xyz="0.478634 0.398862 0.319090" rpy="0 0 0"/>
  </joint>
  <link name="rocker">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="rocker_joint" type="revolute">
    <parent link="base_link"/>
    <child link="rocker"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="30"/>
  </joint>
  <link name="rocker_tip"/>
  <joint name="rocker_tip_joint" type="fixed">
    <parent link="rocker"/>
    <child link="rocker_tip"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
</robot>
