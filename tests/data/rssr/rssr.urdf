<?xml version="1.0"?>
<!-- A spatial RSSR linkage laid out in the horizontal plane, gravity along -z: a crank (revolute
     about z, actuated) at the origin, a rod, and a rocker (revolute about z) pivoting at
     (0.5, 0.7, 0) m. The rod hangs on the crank tip A = (0.2, 0, 0) m through the URDF joint
     "ball_a", which the descriptions replace by a ball (spherical) or a universal joint; its far
     end B is pinned (3D point closure: a second ball) to the rocker tip. At the URDF zero the rod
     lies along (0.6, 0.8, 0) from A to B = (0.5, 0.4, 0), so the zero configuration is
     assembled. Crank 0.2 m, rod 0.5 m, rocker 0.3 m.
     The rod is a bar symmetric about its axis, its centre of mass on the axis: with
     two balls it spins freely about that axis (an idle motion). Used by tests/test_joints.py. -->
<robot name="rssr">
  <link name="base_link"/>
  <link name="crank_link">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="0.0017" iyz="0" izz="0.0017"/>
    </inertial>
    <visual><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.02 0.02"/></geometry></visual>
  </link>
  <link name="rod">
    <inertial>
      <origin xyz="0.15 0.2 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.004036" ixy="-0.002952" ixz="0" iyy="0.002314" iyz="0" izz="0.00625"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0.2 0" rpy="0 0 -0.6435"/><geometry><box size="0.02 0.5 0.02"/></geometry>
    </visual>
  </link>
  <link name="rod_end"/>
  <link name="rocker_link">
    <inertial>
      <origin xyz="0 -0.15 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="4e-05" iyz="0" izz="0.003"/>
    </inertial>
    <visual><origin xyz="0 -0.15 0"/><geometry><box size="0.02 0.3 0.02"/></geometry></visual>
  </link>
  <link name="rocker_end"/>
  <joint name="crank" type="revolute">
    <parent link="base_link"/><child link="crank_link"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="20" velocity="20"/>
  </joint>
  <joint name="ball_a" type="revolute">
    <parent link="crank_link"/><child link="rod"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="0" velocity="20"/>
  </joint>
  <joint name="rod_end_fixed" type="fixed">
    <parent link="rod"/><child link="rod_end"/><origin xyz="0.3 0.4 0"/>
  </joint>
  <joint name="rocker" type="revolute">
    <parent link="base_link"/><child link="rocker_link"/>
    <origin xyz="0.5 0.7 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" effort="0" velocity="20"/>
  </joint>
  <joint name="rocker_end_fixed" type="fixed">
    <parent link="rocker_link"/><child link="rocker_end"/><origin xyz="0 -0.3 0"/>
  </joint>
</robot>
