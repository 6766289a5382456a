<?xml version="1.0"?>
<!--
  PUMA 560 with link inertias, for torques (docs/dynamics.md): the joints j1..j6
  of the knot table puma560.yaml.  Rigid-body parameters of Armstrong, Khatib and
  Burdick (ICRA 1986) as tabulated by Corke and Armstrong-Helouvry (ICRA 1994),
  ../../shared/reference/puma560_dynamics.yaml, in the standard Denavit-Hartenberg
  convention:

    link  d [m]    a [m]   alpha     mass [kg]  com [m] (DH frame i)         Ixx, Iyy, Izz [kg m^2]
    1     0        0        pi/2     0          0, 0, 0                      0, 0.35, 0       (see below)
    2     0        0.4318   0        17.4       -0.3638, 0.006, 0.2275       0.13, 0.524, 0.539
    3     0.15005  0.0203  -pi/2     4.8        -0.0203, -0.0141, 0.070      0.066, 0.086, 0.0125 (see below)
    4     0.4318   0        pi/2     0.82       0, 0.019, 0                  1.8e-3, 1.3e-3, 1.8e-3
    5     0        0       -pi/2     0.34       0, 0, 0                      0.3e-3, 0.4e-3, 0.3e-3
    6     0        0        0        0.09       0, 0, 0.032                  0.15e-3, 0.15e-3, 0.04e-3

  From DH to URDF: joint i's frame is DH frame i-1 turned by theta_i, so link i's
  URDF frame L_i and its DH frame F_i differ by the constant Tz(d_i) Tx(a_i) Rx(alpha_i).
  That is joint i+1's <origin xyz="a_i 0 d_i" rpy="alpha_i 0 0">, and link i's
  <inertial><origin> is  xyz = (a_i, 0, d_i) + Rx(alpha_i) com_i,  rpy = "alpha_i 0 0",
  with the published diagonal inertia unchanged (its axes are F_i's).

  Two published inertias are not those of any rigid body (their principal moments
  break the triangle inequality, which minjerk refuses):
  * link 1's [0, 0.35, 0] is its moment about the joint-1 axis (DH y1) only.  Link 1
    turns about that fixed axis, so its other moments only load the base and change
    no joint torque: they are set to 0.175 each (a flat disc), keeping every torque.
  * link 3's [0.066, 0.086, 0.0125] has Iyy > Ixx + Izz by 0.0075.  The nearest
    consistent diagonal (least squares) is used: [0.0685, 0.0835, 0.015].
  Rotor inertias (armature G^2 Jm, 0.78 / 2.32 / 0.58 / 0.19 / 0.17 / 0.19 kg m^2) are
  not URDF data: puma560_torque.yaml gives them in its dynamics: section.

  Joint ranges are those of puma560.urdf (j3's range wider than the real arm's, as
  there); velocity="0" leaves the speeds unlimited (puma560.urdf's 0.35 rad/s are
  there to make a duration fit work, and would make the 7 s torque sample
  infeasible); efforts are the rated torques [N m], which a duration fit keeps.  The base height 0.6604 m
  moves the arm along gravity and changes no torque.
-->
<robot name="puma560">
  <link name="base_link"/>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.175" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.175"/>
    </inertial>
  </link>

  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>

  <link name="link3">
    <inertial>
      <origin xyz="0 0.070 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.0685" ixy="0" ixz="0" iyy="0.0835" iyz="0" izz="0.015"/>
    </inertial>
  </link>

  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.4508" rpy="1.5707963267948966 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="1.8e-3" ixy="0" ixz="0" iyy="1.3e-3" iyz="0" izz="1.8e-3"/>
    </inertial>
  </link>

  <link name="link5">
    <inertial>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.3e-3" ixy="0" ixz="0" iyy="0.4e-3" iyz="0" izz="0.3e-3"/>
    </inertial>
  </link>

  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.15e-3" ixy="0" ixz="0" iyy="0.15e-3" iyz="0" izz="0.04e-3"/>
    </inertial>
  </link>

  <link name="tool0"/>

  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.6604" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925" upper="2.7925" velocity="0" effort="97.6"/>
  </joint>

  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="0" effort="186.4"/>
  </joint>

  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="4.4" velocity="0" effort="89.4"/>
  </joint>

  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="0" effort="24.2"/>
  </joint>

  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="0" effort="20.1"/>
  </joint>

  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="0" effort="21.3"/>
  </joint>

  <joint name="tool_flange" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0563" rpy="0 0 0"/>
  </joint>
</robot>
