<?xml version="1.0"?>
<!-- The PUMA 560's joint ranges (Unimate manual: j1 +-160, j2 -225..45, j3 -45..225, j4 -110..170,
     j5 -100..100, j6 +-266 deg), and no velocity limits: the test case where the quintic through
     the paper's knots overshoots j3's 225 deg between knots 2 and 3. -->
<robot name="puma560_ranges">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="l5"/><link name="l6"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><limit lower="-2.792526803" upper="2.792526803"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><limit lower="-3.926990817" upper="0.785398163"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><limit lower="-0.785398163" upper="3.926990817"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><limit lower="-1.919862177" upper="2.967059728"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><limit lower="-1.745329252" upper="1.745329252"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><limit lower="-4.642575810" upper="4.642575810"/></joint>
</robot>
