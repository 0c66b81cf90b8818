<?xml version="1.0"?>
<!-- A Delta robot, gravity along -z (set in delta.yaml). Three arms actuated at the base:
     motor i sits at radius 0.2 m and angle 0, 120, 240 degrees about z, with its axis tangent to
     that circle; upper arms 0.25 m (0.3 kg), forearms 0.55 m (0.1 kg, the two rods of each
     parallelogram lumped into one), platform attachment points at radius 0.05 m, platform
     0.2 kg with a 0.5 kg point load 2 cm below its centre.
     Simplification (see delta.yaml): each parallelogram forearm is one rod with a universal joint
     at the elbow (leg<i>_elbow_u about the motor-axis direction, then leg<i>_elbow_v) and a ball
     joint at the platform (a point closure). The parallelograms' job, keeping the platform
     parallel to the base, is done by a virtual massless Cartesian guide: the platform is the
     child of three passive prismatic joints platform_x, platform_y, platform_z along the world
     axes, so its orientation is fixed by construction and the three joints read its position.
     At zero angles an upper arm points radially outward and a forearm continues it; a positive
     motor angle lowers the arm. -->
<robot name="delta">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.24000000000000002" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <link name="guide_x"/>
  <link name="guide_y"/>
  <link name="platform">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001816666667" ixy="0" ixz="0" iyy="0.0001816666667" iyz="0" izz="0.00036"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.01"/></geometry>
      <material name="purple"><color rgba="0.55 0.3 0.75 1"/></material>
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
      <geometry><sphere radius="0.03"/></geometry>
      <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="platform_x" type="prismatic">
    <parent link="base_link"/>
    <child link="guide_x"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="10"/>
  </joint>
  <joint name="platform_y" type="prismatic">
    <parent link="guide_x"/>
    <child link="guide_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="10"/>
  </joint>
  <joint name="platform_z" type="prismatic">
    <parent link="guide_y"/>
    <child link="platform"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="0.0" effort="0" velocity="10"/>
  </joint>
  <joint name="load_joint" type="fixed">
    <parent link="platform"/>
    <child link="load"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
  </joint>
  <link name="leg1_upper_arm">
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
  <link name="leg1_elbow"/>
  <link name="leg1_forearm">
    <inertial>
      <origin xyz="0.275 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.2e-06" ixy="0" ixz="0" iyy="0.002522433333" iyz="0" izz="0.002522433333"/>
    </inertial>
    <visual>
      <origin xyz="0.275 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.008" length="0.55"/></geometry>
      <material name="lightblue"><color rgba="0.35 0.65 0.95 1"/></material>
    </visual>
  </link>
  <link name="platform_anchor1"/>
  <joint name="leg1_motor" type="revolute">
    <parent link="base_link"/>
    <child link="leg1_upper_arm"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg1_elbow_u" type="revolute">
    <parent link="leg1_upper_arm"/>
    <child link="leg1_elbow"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg1_elbow_v" type="revolute">
    <parent link="leg1_elbow"/>
    <child link="leg1_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="30"/>
  </joint>
  <joint name="platform_anchor1_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_anchor1"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
  <link name="leg2_upper_arm">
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
  <link name="leg2_elbow"/>
  <link name="leg2_forearm">
    <inertial>
      <origin xyz="0.275 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.2e-06" ixy="0" ixz="0" iyy="0.002522433333" iyz="0" izz="0.002522433333"/>
    </inertial>
    <visual>
      <origin xyz="0.275 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.008" length="0.55"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.2 1"/></material>
    </visual>
  </link>
  <link name="platform_anchor2"/>
  <joint name="leg2_motor" type="revolute">
    <parent link="base_link"/>
    <child link="leg2_upper_arm"/>
    <origin xyz="-0.1 0.1732050808 0" rpy="0 0 2.094395102"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg2_elbow_u" type="revolute">
    <parent link="leg2_upper_arm"/>
    <child link="leg2_elbow"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg2_elbow_v" type="revolute">
    <parent link="leg2_elbow"/>
    <child link="leg2_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="30"/>
  </joint>
  <joint name="platform_anchor2_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_anchor2"/>
    <origin xyz="-0.025 0.04330127019 0" rpy="0 0 0"/>
  </joint>
  <link name="leg3_upper_arm">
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
  <link name="leg3_elbow"/>
  <link name="leg3_forearm">
    <inertial>
      <origin xyz="0.275 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.2e-06" ixy="0" ixz="0" iyy="0.002522433333" iyz="0" izz="0.002522433333"/>
    </inertial>
    <visual>
      <origin xyz="0.275 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.008" length="0.55"/></geometry>
      <material name="lightgreen"><color rgba="0.5 0.85 0.5 1"/></material>
    </visual>
  </link>
  <link name="platform_anchor3"/>
  <joint name="leg3_motor" type="revolute">
    <parent link="base_link"/>
    <child link="leg3_upper_arm"/>
    <origin xyz="-0.1 -0.1732050808 0" rpy="0 0 4.188790205"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.5708" effort="20.0" velocity="10"/>
  </joint>
  <joint name="leg3_elbow_u" type="revolute">
    <parent link="leg3_upper_arm"/>
    <child link="leg3_elbow"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="0" velocity="30"/>
  </joint>
  <joint name="leg3_elbow_v" type="revolute">
    <parent link="leg3_elbow"/>
    <child link="leg3_forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="30"/>
  </joint>
  <joint name="platform_anchor3_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_anchor3"/>
    <origin xyz="-0.025 -0.04330127019 0" rpy="0 0 0"/>
  </joint>
</robot>
