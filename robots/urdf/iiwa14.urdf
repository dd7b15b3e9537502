<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, written for Duet from the published facts (DESIGN.md):
  distances along the arm in the zero pose: base to A2 0.360 m (A1 at 0.1575), A2 to A4 0.420 m,
  A4 to A6 0.400 m, A6 to flange 0.126 m; limits (deg) +-170 +-120 +-170 +-120 +-170 +-120 +-175;
  speeds (deg/s) 85 85 100 75 130 135 135.

  Joint frames: every joint frame is parallel to the base frame in the zero pose (the arm
  points straight up). Axes: A1 z, A2 y, A3 z, A4 -y, A5 z, A6 y, A7 z (A4's axis is flipped as on
  the real robot, so positive A2 and positive A4 fold the arm the same way as KUKA's).
  A1/A3 split 0.360 / 0.420 m at 0.2025 / 0.2045, A5 sits 0.1845 above A4, A7 0.081 above A6 and
  the flange 0.045 above A7.

  Acceleration limits (chosen, not published by KUKA): 300, 300, 350, 350, 450, 500, 500 deg/s^2,
  i.e. every joint reaches full speed in 0.21-0.28 s, conservative for a 14 kg payload arm.

  Collision geometry: one capsule per moving link (a cylinder for the base), radii 75..50 mm,
  sized so that only links sharing a joint touch in the zero pose. Capsules: <capsule radius
  length> with length the distance between the two cap centres, along the link z axis.
-->
<robot name="iiwa14" version="1.2">
  <link name="link_0">
    <collision>
      <origin xyz="0 0 0.0800" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.1500"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="1.483530" acceleration="5.235988"/>
  </joint>
  <link name="link_1">
    <collision>
      <origin xyz="0 0 0.1025" rpy="0 0 0"/>
      <geometry><capsule radius="0.075" length="0.1525"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.2025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="1.483530" acceleration="5.235988"/>
  </joint>
  <link name="link_2">
    <collision>
      <origin xyz="0 0 0.1022" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.1645"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.2045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="1.745329" acceleration="6.108652"/>
  </joint>
  <link name="link_3">
    <collision>
      <origin xyz="0 0 0.1328" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.1655"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="1.308997" acceleration="6.108652"/>
  </joint>
  <link name="link_4">
    <collision>
      <origin xyz="0 0 0.0922" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.1345"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.1845" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="2.268928" acceleration="7.853982"/>
  </joint>
  <link name="link_5">
    <collision>
      <origin xyz="0 0 0.0600" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.1200"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="2.356194" acceleration="8.726646"/>
  </joint>
  <link name="link_6">
    <collision>
      <origin xyz="0 0 0.0300" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.0600"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_a7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054326" upper="3.054326" effort="300" velocity="2.356194" acceleration="8.726646"/>
  </joint>
  <link name="link_7">
    <collision>
      <origin xyz="0 0 0.0325" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.0250"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_flange_joint" type="fixed">
    <parent link="link_7"/>
    <child link="iiwa_flange"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <link name="iiwa_flange"/>
</robot>
