<?xml version="1.0"?>
<!-- Planar four-bar: ground pivots at (0, 0, 0) and (0.7, 0, 0); crank 0.3 m, coupler 0.8 m,
     rocker 0.6 m, all axes z. Tree ground -> crank -> coupler -> rocker; the rocker's far end
     closes on the ground pivot (0.7, 0, 0) through the loop joint j4. -->
<robot name="four_bar" xmlns:pkm="urn:pkm_pin">
  <link name="ground"/>
  <link name="crank"><inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
    <inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="coupler"><inertial><origin xyz="0.4 0 0"/><mass value="2.0"/>
    <inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="rocker"><inertial><origin xyz="0.3 0 0"/><mass value="1.5"/>
    <inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="ground"/><child link="crank"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="crank"/><child link="coupler"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="coupler"/><child link="rocker"/>
    <origin xyz="0.8 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>

  <pkm:loop_joint name="j4" type="revolute">
    <pkm:link_a link="rocker"><origin xyz="0.6 0 0"/></pkm:link_a>
    <pkm:link_b link="ground"><origin xyz="0.7 0 0"/></pkm:link_b>
    <axis xyz="0 0 1"/>
  </pkm:loop_joint>
  <pkm:actuated joints="j1"/>
  <pkm:task frame="coupler" dofs="rz"/>
  <!-- crank at 1 rad, upper branch; the passive angles are rounded and closed on load -->
  <pkm:pose name="home" q="1.0 -0.6 -2.31"/>
</robot>
