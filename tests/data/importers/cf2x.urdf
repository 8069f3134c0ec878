<?xml version="1.0" ?>
<!-- A Crazyflie 2.x in X configuration, written for the mavpin importer tests after the schema
     of gym-pybullet-drones' assets (BaseAviary._parseURDFParameters reads <properties>, the
     mass and inertia of the first link and its collision cylinder; rotor i is the child link of
     joint i, its force acts at that link's centre of mass). -->
<robot name="cf2">
  <properties arm="0.0397" kf="3.16e-10" km="7.94e-12" thrust2weight="2.25" max_speed_kmh="30"
              gnd_eff_coeff="11.36859" prop_radius="2.31348e-2" drag_coeff_xy="9.1785e-7"
              drag_coeff_z="10.311e-7" dw_coeff_1="2267.18" dw_coeff_2=".16" dw_coeff_3="-.11"/>
  <link name="base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.027"/>
      <inertia ixx="1.4e-5" ixy="0.0" ixz="0.0" iyy="1.4e-5" iyz="0.0" izz="2.17e-5"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><box size="0.09 0.09 0.02"/></geometry>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry><cylinder radius=".06" length=".025"/></geometry>
    </collision>
  </link>
  <link name="prop0_link">
    <inertial><origin rpy="0 0 0" xyz="0.028 0.028 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="prop0_joint" type="fixed"><parent link="base_link"/><child link="prop0_link"/></joint>
  <link name="prop1_link">
    <inertial><origin rpy="0 0 0" xyz="-0.028 0.028 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="prop1_joint" type="fixed"><parent link="base_link"/><child link="prop1_link"/></joint>
  <link name="prop2_link">
    <inertial><origin rpy="0 0 0" xyz="-0.028 -0.028 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="prop2_joint" type="fixed"><parent link="base_link"/><child link="prop2_link"/></joint>
  <link name="prop3_link">
    <inertial><origin rpy="0 0 0" xyz="0.028 -0.028 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="prop3_joint" type="fixed"><parent link="base_link"/><child link="prop3_link"/></joint>
  <link name="center_of_mass_link">
    <inertial><origin rpy="0 0 0" xyz="0 0 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="center_of_mass_joint" type="fixed">
    <parent link="base_link"/><child link="center_of_mass_link"/>
  </joint>
</robot>
