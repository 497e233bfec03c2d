<?xml version="1.0"?>
<!-- A 2-link arm whose collision meshes are package://arm_meshes/... URIs: they resolve only
     with the package folder tests/data/xacro/pkgs (package_dirs=...). -->
<robot name="mesh_arm">
  <link name="base_link"/>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="2.0"/>
      <inertia ixx="0.027" ixy="0" ixz="0" iyy="0.027" iyz="0" izz="0.0024"/>
    </inertial>
    <collision>
      <geometry><mesh filename="package://arm_meshes/meshes/link.stl"/></geometry>
    </collision>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.0018"/>
    </inertial>
    <collision>
      <geometry><mesh filename="package://arm_meshes/meshes/link.stl"/></geometry>
    </collision>
  </link>
  <link name="tool0"/>
  <joint name="shoulder_joint" type="revolute">
    <parent link="base_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.4"/>
  </joint>
</robot>
