<?xml version="1.0"?>
<!-- UR10e: standard D-H kinematics as published by Universal Robots
     (d1=0.1807, a2=-0.6127, a3=-0.57155, d4=0.17415, d5=0.11985, d6=0.11655 m;
     alpha = [pi/2, 0, 0, pi/2, -pi/2, 0]). base_link is the D-H base frame, flange is
     D-H frame 6 (what the controller reports with a zero TCP). Each link frame is D-H
     frame i-1 turned by theta_i, so joint i+1's origin is Tz(d_i) Tx(a_i) Rx(alpha_i).
     Collision primitives are ASSUMED sizes (see robots/README.md), not UR data. -->
<robot name="ur10e">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.095" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0.1507" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.24"/></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.30635 0 0.176" rpy="0 1.570796326794896619 0"/>
      <geometry><capsule radius="0.065" length="0.6127"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="-0.285775 0 0.04" rpy="0 1.570796326794896619 0"/>
      <geometry><capsule radius="0.05" length="0.57155"/></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 0.17415" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.11985" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.09154999999999999" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="2.094395102393195"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1807" rpy="1.570796326794896619 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="2.094395102393195"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.6127 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.57155 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.17415" rpy="1.570796326794896619 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.11985" rpy="-1.570796326794896619 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586477" upper="6.283185307179586477" effort="0" velocity="3.141592653589793"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.11655" rpy="0 0 0"/>
  </joint>
</robot>
