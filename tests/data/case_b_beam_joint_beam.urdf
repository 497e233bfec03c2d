<?xml version="1.0"?>
<!-- Seed case b) (Fig. 4): flexible beam 1 - passive revolute joint - flexible beam 2.
     Load with free_flyer=True: the floating rigid root R0 carries beam 1 through the locked
     revolute "j0", so u_1^1 (beam 1 root) is free and the whole 12x12 K_b can be compared.
     beam1: 0.5 m from j0 to jp along its link x; beam2: 0.45 m from jp to the frame "tip".
     jp: axis along no world axis and not normal to either beam. -->
<robot name="case_b_beam_joint_beam">
  <link name="R0">
    <inertial>
      <origin xyz="0.01 -0.02 0.015" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.014"/>
    </inertial>
  </link>
  <joint name="j0" type="revolute">
    <parent link="R0"/>
    <child link="beam1"/>
    <origin xyz="0.05 0.1 -0.02" rpy="0.2 -0.35 0.45"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="jp" type="revolute">
    <parent link="beam1"/>
    <child link="beam2"/>
    <origin xyz="0.5 0 0" rpy="-0.5 0.3 0.8"/>
    <axis xyz="0.371390676354104 0.557086014531156 0.742781352708207"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam2">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="beam2"/>
    <child link="tip"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
