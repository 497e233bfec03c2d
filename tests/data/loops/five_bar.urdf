<?xml version="1.0"?>
<!-- Planar five-bar: base pivots at (-0.1, 0, 0) and (0.1, 0, 0), proximal links 0.2 m,
     distal links 0.3 m, all axes z. Spanning tree: two serial legs; the tip joint, where
     the two distal links meet, is the loop joint. q = [left_base left_elbow right_base right_elbow]. -->
<robot name="five_bar" xmlns:pkm="urn:pkm_pin">
  <link name="base"/>
  <link name="left_proximal"><inertial><origin xyz="0.1 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-5" iyy="7e-4" izz="7e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left_distal"><inertial><origin xyz="0.15 0 0"/><mass value="0.3"/>
    <inertia ixx="1e-5" iyy="2.3e-3" izz="2.3e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right_proximal"><inertial><origin xyz="0.1 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-5" iyy="7e-4" izz="7e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right_distal"><inertial><origin xyz="0.15 0 0"/><mass value="0.3"/>
    <inertia ixx="1e-5" iyy="2.3e-3" izz="2.3e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tcp"/>
  <joint name="left_base" type="revolute"><parent link="base"/><child link="left_proximal"/>
    <origin xyz="-0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="left_elbow" type="revolute"><parent link="left_proximal"/><child link="left_distal"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="right_base" type="revolute"><parent link="base"/><child link="right_proximal"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="right_elbow" type="revolute"><parent link="right_proximal"/><child link="right_distal"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="tcp_fix" type="fixed"><parent link="left_distal"/><child link="tcp"/>
    <origin xyz="0.3 0 0"/></joint>

  <pkm:loop_joint name="c_joint" type="revolute">
    <pkm:link_a link="left_distal"><origin xyz="0.3 0 0" rpy="0 0 0"/></pkm:link_a>
    <pkm:link_b link="right_distal"><origin xyz="0.3 0 0" rpy="0 0 0"/></pkm:link_b>
    <axis xyz="0 0 1"/>
  </pkm:loop_joint>
  <pkm:actuated joints="left_base right_base"/>
  <pkm:task frame="tcp" dofs="x y"/>
  <!-- elbows out; q is a rounded guess that picks the working mode, task is exact -->
  <pkm:pose name="home" q="2.26 -1.55 0.88 1.55" task="0 0.35"/>
  <pkm:pose name="left" q="2.5 -1.6 1.2 1.4"/>
</robot>
