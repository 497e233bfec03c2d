<?xml version="1.0"?>
<!-- A 2-link planar arm for the xacro input tests: a macro makes each link, the argument
     "upper" sets the upper arm length (m). -->
<robot name="two_link" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="upper" default="0.5"/>
  <xacro:property name="upper" value="$(arg upper)"/>
  <xacro:property name="fore" value="0.4"/>

  <xacro:macro name="arm_link" params="name length mass">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${length / 2}"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * length * length / 12}" ixy="0" ixz="0"
                 iyy="${mass * length * length / 12}" iyz="0" izz="${mass * 0.0012}"/>
      </inertial>
    </link>
  </xacro:macro>

  <link name="base_link"/>
  <xacro:arm_link name="upper_arm" length="${upper}" mass="2.0"/>
  <xacro:arm_link name="forearm" length="${fore}" mass="1.5"/>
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
    <origin xyz="0 0 ${upper}"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="forearm"/>
    <child link="tool0"/>
    <origin xyz="0 0 ${fore}"/>
  </joint>
</robot>
