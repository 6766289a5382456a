<?xml version="1.0"?>
<!--
  A made-up gantry arm for the dynamics tests: a prismatic rail along x, a
  continuous joint about a slanted axis, a revolute joint about -y, a prismatic
  joint along a slanted, unnormalized axis, and a prismatic finger a knot table
  leaves out (locked at 0).  The joints are listed children first, so file order
  is not tree order.  Test input only.
-->
<robot name="gantry_mixed">
  <link name="base">
    <inertial>
      <mass value="20"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <link name="carriage">
    <inertial>
      <origin xyz="0.05 0 0.1" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0.002" ixz="0" iyy="0.04" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <link name="turret">
    <inertial>
      <origin xyz="0 0.02 0.15" rpy="0.2 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.025" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="boom">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <origin xyz="0 0.01 0.05" rpy="0.1 0.2 0.3"/>
      <mass value="1.0"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.003" iyz="-0.0001" izz="0.002"/>
    </inertial>
  </link>
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
  </link>

  <joint name="finger_joint" type="prismatic">
    <parent link="slider"/>
    <child link="finger"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.1" effort="20"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="boom"/>
    <child link="slider"/>
    <origin xyz="0.5 0 0.02" rpy="0 0.3 0"/>
    <axis xyz="0 0.6 1.6"/>
    <limit lower="-0.2" upper="0.3" velocity="0.5" effort="300"/>
  </joint>
  <joint name="pitch" type="revolute">
    <parent link="turret"/>
    <child link="boom"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.4"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" velocity="1.5" effort="120"/>
  </joint>
  <joint name="swivel" type="continuous">
    <parent link="carriage"/>
    <child link="turret"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit velocity="2" effort="80"/>
  </joint>
  <joint name="rail" type="prismatic">
    <parent link="base"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="500"/>
  </joint>
</robot>
