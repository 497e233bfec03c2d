<?xml version="1.0"?>
<!-- A 3T1R (Schoenflies) parallel machine: two SCARA legs (RRPR, all axes z, shoulders at
     (-0.3, 0, 0.5) and (0.3, 0, 0.5), arms 0.25 m, forearms 0.2 m) carrying one platform, a bar
     0.2 m long along its x axis. The tree carries the platform on leg 1; leg 2's flange welds
     to the bar's far end (loop joint "weld", fixed). Mobility 4: x y z rz, no tilt. -->
<robot name="scara_pair" xmlns:pkm="urn:pkm_pin">
  <link name="base"/>
  <link name="arm1"><inertial><origin xyz="0.125 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="forearm1"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="quill1"><inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="flange1"><inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm2"><inertial><origin xyz="0.125 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="forearm2"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="quill2"><inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="flange2"><inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="platform"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="1e-4" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder1" type="revolute"><parent link="base"/><child link="arm1"/>
    <origin xyz="-0.3 0 0.5"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="elbow1" type="revolute"><parent link="arm1"/><child link="forearm1"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="slide1" type="prismatic"><parent link="forearm1"/><child link="quill1"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="wrist1" type="revolute"><parent link="quill1"/><child link="flange1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="shoulder2" type="revolute"><parent link="base"/><child link="arm2"/>
    <origin xyz="0.3 0 0.5"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="elbow2" type="revolute"><parent link="arm2"/><child link="forearm2"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="slide2" type="prismatic"><parent link="forearm2"/><child link="quill2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="wrist2" type="revolute"><parent link="quill2"/><child link="flange2"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6" upper="6" effort="1" velocity="1"/></joint>
  <joint name="platform_fix" type="fixed"><parent link="flange1"/><child link="platform"/>
    <origin xyz="0 0 0"/></joint>

  <pkm:loop_joint name="weld" type="fixed">
    <pkm:link_a link="flange2"/>
    <pkm:link_b link="platform"><origin xyz="0.2 0 0"/></pkm:link_b>
  </pkm:loop_joint>
  <pkm:actuated joints="shoulder1 shoulder2 slide1 wrist1"/>
  <pkm:task frame="platform" dofs="x y z rz"/>
  <pkm:pose name="home" q="1.0 -1.0 -0.1 0 1.6 1.0 -0.1 -2.6" task="-0.1 0.3 0.4 0"/>
</robot>
