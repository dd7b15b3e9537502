<?xml version="1.0"?>
<!--
  A 6-DoF UR5e-type arm, written for Duet from Universal Robots' published DH parameters
  (d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m;
  alpha = pi/2, 0, 0, pi/2, -pi/2, 0). Each joint origin is the previous row's
  Tz(d) Tx(a) Rx(alpha), so the joint frames are exactly the DH frames and every joint turns
  about its own z axis. Limits +-360 deg (we use +-2 pi), speeds 180 deg/s, accelerations
  (chosen) 450 deg/s^2. Collision: capsules along each link (radii 60..40 mm), a cylinder for
  the base. Joint names follow UR's ROS driver.
-->
<robot name="ur5e" version="1.2">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="150" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.2125 0 0" rpy="0 1.570796326794897 0"/>
      <geometry><capsule radius="0.055" length="0.345"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141593" upper="3.141593" effort="150" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="forearm_link">
    <collision>
      <origin xyz="-0.1961 0 0" rpy="0 1.570796326794897 0"/>
      <geometry><capsule radius="0.045" length="0.30"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="28" velocity="3.141593" acceleration="7.853982"/>
  </joint>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
