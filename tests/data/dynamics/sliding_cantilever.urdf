<?xml version="1.0"?>
<!-- A flexible cantilever carried by a prismatic carriage (tests/test_dynamics_closed_form.py).
     world -> slide (prismatic along world x) -> carriage (rigid) -> clamp (revolute about z,
     locked in the elastic model: the beam's clamp) -> beam (L = 1 m along y) -> tip_joint
     (fixed) -> tip (massless frame at the free end).
     The beam's URDF inertia is irrelevant when the spec uses mass = "material". -->
<robot name="sliding_cantilever">
  <link name="world"/>
  <joint name="slide" type="prismatic">
    <parent link="world"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1000" velocity="10"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="clamp" type="revolute">
    <parent link="carriage"/>
    <child link="beam"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="2.466150233067988"/>
      <inertia ixx="0.205512519422332" ixy="0" ixz="0" iyy="1.23307511653e-4" iyz="0" izz="0.205512519422332"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="beam"/>
    <child link="tip"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
