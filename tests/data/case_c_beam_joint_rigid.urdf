<?xml version="1.0"?>
<!-- Seed case c) (Fig. 5): flexible beam - passive revolute joint - rigid body R2.
     Load with free_flyer=True: the floating rigid root R0 carries the beam through the locked
     revolute "j0", so the beam's root node u_1^1 is free (a rigid offset of R0's CoM node)
     instead of clamped, and the whole 12x12 K_c of eq. 31 can be compared.
     beam: from the origin of j0 to the origin of "jp" (0.7 m along the beam link's x axis).
     jp: axis along no world axis; R2's CoM is off the joint point, its inertia full. -->
<robot name="case_c_beam_joint_rigid">
  <link name="R0">
    <inertial>
      <origin xyz="-0.02 0.01 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.014"/>
    </inertial>
  </link>
  <joint name="j0" type="revolute">
    <parent link="R0"/>
    <child link="beam"/>
    <origin xyz="0.1 0.05 0.0" rpy="-0.3 0.25 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="beam">
    <inertial>
      <origin xyz="0.35 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <joint name="jp" type="revolute">
    <parent link="beam"/>
    <child link="R2"/>
    <origin xyz="0.7 0 0" rpy="0.1 0.7 -0.4"/>
    <axis xyz="0.624695047554424 -0.624695047554424 0.468521285665818"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <link name="R2">
    <inertial>
      <origin xyz="0.08 0.04 -0.06" rpy="-0.2 0.3 0.1"/>
      <mass value="1.5"/>
      <inertia ixx="0.006" ixy="0.0005" ixz="0.0002" iyy="0.008" iyz="-0.0004" izz="0.007"/>
    </inertial>
  </link>
</robot>
