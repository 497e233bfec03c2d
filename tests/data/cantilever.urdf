<?xml version="1.0"?>
<!-- Cantilever of length L = 1 m along the beam link's x axis, clamped at the world origin.
     base (fixed to the world) -> j1 (revolute, locked by default) -> beam -> fixed -> tip_frame.
     The beam's URDF inertia is irrelevant when the spec uses mass = "material". -->
<robot name="cantilever">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="beam"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="beam"/>
    <child link="tip_frame"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip_frame"/>
</robot>
