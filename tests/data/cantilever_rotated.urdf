<?xml version="1.0"?>
<!-- Cantilever of length L = 0.8 m, clamped at an offset point, with the beam link rotated by
     rpy = (0.3, -0.5, 0.7) so that the beam (link x axis) is along no world axis.
     base (fixed to the world) -> j1 (revolute, locked) -> beam -> fixed -> tip_frame. -->
<robot name="cantilever_rotated">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="beam"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.5 0.7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="beam"/>
    <child link="tip_frame"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip_frame"/>
</robot>
