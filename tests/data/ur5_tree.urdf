<?xml version="1.0"?>
<!--
  A UR5-like arm for the dynamics tests: six revolute joints with the UR5's
  kinematics and masses, and a tree of fixed links with mass around them, which
  the reader must merge into the right bodies:
    world -> base_link -> base_link_inertia (turned pi about z; merged into the fixed base)
    upper_arm_link -> cable_guide                      (a fixed side branch)
    forearm_link -> camera_bracket -> camera_link      (a fixed side branch of two links)
    wrist_3_link -> flange -> ft_sensor -> tool0 -> gripper   (a fixed chain, the gripper offset and turned)
  Inertias with products of inertia and turned inertial frames; a joint axis
  along -y.  Not a real robot's data: test input only.
-->
<robot name="ur5_tree">
  <link name="world"/>
  <link name="base_link"/>
  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443333156" ixy="0" ixz="0" iyy="0.00443333156" iyz="0" izz="0.0072"/>
    </inertial>
  </link>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 -0.02561" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.010267495893" ixy="0" ixz="0" iyy="0.010267495893" iyz="0" izz="0.00666"/>
    </inertial>
  </link>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.136" rpy="0 1.5707963267948966 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.1338857818" ixy="0" ixz="0" iyy="0.1338857818" iyz="0" izz="0.0151074"/>
    </inertial>
  </link>
  <link name="cable_guide">
    <inertial>
      <origin xyz="0.01 0.02 -0.03" rpy="0.3 -0.2 0.5"/>
      <mass value="0.15"/>
      <inertia ixx="2.0e-4" ixy="1.0e-5" ixz="-2.0e-5" iyy="1.5e-4" iyz="3.0e-5" izz="1.2e-4"/>
    </inertial>
  </link>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.196125 0 0.0165" rpy="0 1.5707963267948966 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.0312093550996" ixy="0" ixz="0" iyy="0.0312093550996" iyz="0" izz="0.004095"/>
    </inertial>
  </link>
  <link name="camera_bracket">
    <inertial>
      <origin xyz="0.0 0.03 0.01" rpy="0 0 0.7"/>
      <mass value="0.3"/>
      <inertia ixx="3.0e-4" ixy="-2.0e-5" ixz="1.0e-5" iyy="2.5e-4" iyz="0" izz="2.0e-4"/>
    </inertial>
  </link>
  <link name="camera_link">
    <inertial>
      <origin xyz="0.02 0 0.015" rpy="-0.4 0.1 0"/>
      <mass value="0.2"/>
      <inertia ixx="1.5e-4" ixy="1.0e-5" ixz="0" iyy="1.0e-4" iyz="-1.0e-5" izz="1.2e-4"/>
    </inertial>
  </link>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.01634 -0.0018" rpy="1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025598989760" ixy="0" ixz="0" iyy="0.0025598989760" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 -0.01634 -0.0018" rpy="0 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025598989760" ixy="0" ixz="0" iyy="0.0025598989760" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.001159" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="9.8904e-5" ixy="0" ixz="0" iyy="9.8904e-5" iyz="0" izz="1.32117e-4"/>
    </inertial>
  </link>
  <link name="flange"/>
  <link name="ft_sensor">
    <inertial>
      <origin xyz="0.012 0.001 0.0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.25"/>
      <inertia ixx="1.2e-4" ixy="0" ixz="0" iyy="1.2e-4" iyz="0" izz="2.0e-4"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <link name="gripper">
    <inertial>
      <origin xyz="0.01 -0.005 0.06" rpy="0.2 0.1 -0.3"/>
      <mass value="0.9"/>
      <inertia ixx="2.5e-3" ixy="1.0e-4" ixz="-2.0e-4" iyy="2.2e-3" iyz="1.5e-4" izz="1.1e-3"/>
    </inertial>
  </link>

  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.1 -0.2 0.5" rpy="0 0 0.3"/>
  </joint>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" velocity="3.15" effort="150"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" velocity="3.15" effort="150"/>
  </joint>
  <joint name="cable_guide_joint" type="fixed">
    <parent link="upper_arm_link"/>
    <child link="cable_guide"/>
    <origin xyz="-0.3 0.04 0.12" rpy="0.1 0 -0.2"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="3.15" effort="150"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="forearm_link"/>
    <child link="camera_bracket"/>
    <origin xyz="-0.2 0.05 0.06" rpy="0.5 0 0"/>
  </joint>
  <joint name="camera_optical" type="fixed">
    <parent link="camera_bracket"/>
    <child link="camera_link"/>
    <origin xyz="0 0.04 0.02" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0.10915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.09465 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-6.283" upper="6.283" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0823 0" rpy="1.5707963267948966 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <joint name="flange-ft_sensor" type="fixed">
    <parent link="flange"/>
    <child link="ft_sensor"/>
    <origin xyz="0.005 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="ft_sensor-tool0" type="fixed">
    <parent link="ft_sensor"/>
    <child link="tool0"/>
    <origin xyz="0.035 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <joint name="tool0-gripper" type="fixed">
    <parent link="tool0"/>
    <child link="gripper"/>
    <origin xyz="0 0.01 0.02" rpy="0 0 0.785"/>
  </joint>
</robot>
