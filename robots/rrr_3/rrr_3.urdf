<?xml version="1.0"?>
<!-- A planar 3-RRR parallel platform in the x-y plane, gravity along -y (set in rrr_3.yaml).
     Base pivots A_i on a circle of radius 0.4 m at -90, 30 and 150 degrees; proximal links
     0.25 m (0.3 kg), distal links 0.25 m (0.2 kg), box inertias of 3 cm square bars. The platform
     is an equilateral triangle with vertices C_i on a circle of radius 0.1 m (0.5 kg, drawn as a
     disc) carrying a 1 kg point load at its centre. Leg i: leg<i>_base (actuated) at A_i,
     leg<i>_elbow, and a passive revolute at C_i. The tree carries the platform on leg 1
     (joint leg1_platform at C_1); legs 2 and 3 close on the platform at C_2 and C_3 with point
     closures (see rrr_3.yaml). The platform frame sits at C_1 and is parallel to the world frame
     when the platform orientation leg1_base + leg1_elbow + leg1_platform is zero. -->
<robot name="rrr_3">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.43" length="0.01"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 0.4"/></material>
    </visual>
  </link>
  <link name="leg1_proximal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.001585" iyz="0" izz="0.001585"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.85 1"/></material>
    </visual>
  </link>
  <link name="leg1_distal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="0.001056666667" iyz="0" izz="0.001056666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="lightblue"><color rgba="0.35 0.65 0.95 1"/></material>
    </visual>
  </link>
  <link name="leg2_proximal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.001585" iyz="0" izz="0.001585"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="orange"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="leg2_distal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="0.001056666667" iyz="0" izz="0.001056666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.2 1"/></material>
    </visual>
  </link>
  <link name="leg3_proximal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.001585" iyz="0" izz="0.001585"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="green"><color rgba="0.2 0.65 0.3 1"/></material>
    </visual>
  </link>
  <link name="leg3_distal">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="0.001056666667" iyz="0" izz="0.001056666667"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.03 0.03"/></geometry>
      <material name="lightgreen"><color rgba="0.5 0.85 0.5 1"/></material>
    </visual>
  </link>
  <link name="platform">
    <inertial>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.00125" iyz="0" izz="0.0025"/>
    </inertial>
    <visual>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.02"/></geometry>
      <material name="purple"><color rgba="0.55 0.3 0.75 1"/></material>
    </visual>
  </link>
  <link name="load">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="leg1_base" type="revolute">
    <parent link="base_link"/>
    <child link="leg1_proximal"/>
    <origin xyz="0 -0.4 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg1_elbow" type="revolute">
    <parent link="leg1_proximal"/>
    <child link="leg1_distal"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg2_base" type="revolute">
    <parent link="base_link"/>
    <child link="leg2_proximal"/>
    <origin xyz="0.3464101615 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg2_elbow" type="revolute">
    <parent link="leg2_proximal"/>
    <child link="leg2_distal"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg3_base" type="revolute">
    <parent link="base_link"/>
    <child link="leg3_proximal"/>
    <origin xyz="-0.3464101615 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg3_elbow" type="revolute">
    <parent link="leg3_proximal"/>
    <child link="leg3_distal"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg1_platform" type="revolute">
    <parent link="leg1_distal"/>
    <child link="platform"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="load_joint" type="fixed">
    <parent link="platform"/>
    <child link="load"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_vertex2"/>
  <joint name="platform_vertex2_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_vertex2"/>
    <origin xyz="0.08660254038 0.15 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_vertex3"/>
  <joint name="platform_vertex3_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_vertex3"/>
    <origin xyz="-0.08660254038 0.15 0" rpy="0 0 0"/>
  </joint>
</robot>
