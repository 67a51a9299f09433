<?xml version="1.0"?>
<!-- 3-DoF articulated arm of the paper's Section 5.1, with the PRINTED inertias I_c1, I_c2, I_c3
     read in standard Denavit-Hartenberg link frames (they violate the triangle inequality).
     See models/README.md for where every number comes from. -->
<!-- hostile corpus: the paper arm with a massless last link (link3 and payload) -->
<robot name="paper_arm">
  <link name="base_link"/>
  <!-- link 1: vertical column, length d1 = 0.6 m, CoM at its midpoint -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="6.25e-4" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="6.25e-4"/>
    </inertial>
  </link>
  <!-- link 2: a2 = 0.5 m along +x, CoM at its midpoint -->
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0417" ixy="0" ixz="0" iyy="6.25e-4" iyz="0" izz="6.25e-4"/>
    </inertial>
  </link>
  <!-- link 3: a3 = 0.4 m along +x, CoM at its midpoint -->
  <link name="link3">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <!-- payload m_p = 0.25 kg, a point mass at the tip -->
  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <!-- massless tool frame at the same point -->
  <link name="tip"/>

  <!-- joint 1 about the vertical -->
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <!-- joint 2 (shoulder), horizontal, at height d1; positive q2 turns the arm down -->
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <!-- joint 3 (elbow), horizontal, at the end of link 2 -->
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <joint name="payload_joint" type="fixed">
    <parent link="link3"/>
    <child link="payload"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="payload"/>
    <child link="tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
