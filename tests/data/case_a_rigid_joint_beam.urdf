<?xml version="1.0"?>
<!-- Seed case a) (Fig. 3): rigid body R - passive revolute joint - flexible beam F.
     Load with free_flyer=True: R is the floating root (its CoM node carries the 6 free-flyer
     coordinates). R's CoM is off its link origin and its inertia is full and rotated.
     The joint "jp" sits at d = (0.25, 0.13, -0.07) m from R's CoM, its axis is along no world
     axis, and the beam (0.6 m along the beam link's x axis) ends at the massless frame "tip". -->
<robot name="case_a_rigid_joint_beam">
  <link name="R">
    <inertial>
      <origin xyz="0.05 -0.03 0.02" rpy="0.2 0.1 -0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/>
    </inertial>
  </link>
  <joint name="jp" type="revolute">
    <parent link="R"/>
    <child link="beam"/>
    <origin xyz="0.3 0.1 -0.05" rpy="0.4 -0.2 0.6"/>
    <axis xyz="0.267261241912424 0.534522483824849 0.801783725737273"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="beam"/>
    <child link="tip"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
