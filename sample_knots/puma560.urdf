<?xml version="1.0"?>
<!--
  PUMA 560: the six revolute joints j1..j6 of the knot table puma560.yaml,
  with the joint frames of the standard DH parameters (a2 = 0.4318 m,
  a3 = 0.0203 m, d3 = 0.15005 m, d4 = 0.4318 m).  Kinematic skeleton only:
  no meshes or inertias, which limit checking does not need.

  The shoulder and elbow (j1..j3) are limited to 0.35 rad/s (20.05 deg/s):
  the 35 s plan of the knot table peaks at about 26 deg/s on j1 and 46 deg/s
  on j3, so it breaks these limits and fitting the duration has to stretch it.
  The wrist (j4..j6) is fast.  j3's range is wider than the real arm's,
  because the paper's knots reach 200 deg and the smooth plan swings past
  them to about 231 deg.  Efforts are the arm's rated torques [N m].
-->
<robot name="puma560">
  <link name="base_link"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="tool0"/>

  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.6604" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925" upper="2.7925" velocity="0.35" effort="97.6"/>
  </joint>

  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="0.35" effort="186.4"/>
  </joint>

  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0.15005" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="4.4" velocity="0.35" effort="89.4"/>
  </joint>

  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 -0.4318 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="2.5" effort="24.2"/>
  </joint>

  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="2.5" effort="20.1"/>
  </joint>

  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2" upper="3.2" velocity="2.5" effort="21.3"/>
  </joint>

  <joint name="tool_flange" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0563" rpy="0 0 0"/>
  </joint>
</robot>
