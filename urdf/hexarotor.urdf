<?xml version="1.0"?>
<!--
  hexarotor: a flat hexarotor with alternating spins: the AscTec Firefly of the RotorS simulator,
  ethz-asl/rotors_simulator rotors_description/urdf/firefly.xacro (mass, inertia, arm length,
  rotor height, motor and moment constants, speed limit, rotor order and spins).

  Differences from that file: Izz of the body (see below); the rotor inertia is a uniform rod of the rotor diameter (the xacro
  multiplies its rotor inertia by rotor_velocity_slowdown_sim = 10 for Gazebo's sake, which is not
  physical); the rotor mass is the xacro's 5 g. Frames and signs: docs/conventions.md.
-->
<robot name="hexarotor" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; standard gravity. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!--
    Body: mass 1.5 kg, Ixx = 0.0347563, Iyy = 0.0458929 kg m^2 (firefly.xacro). The xacro's
    izz = 0.0977 exceeds ixx + iyy = 0.0806492, which no mass distribution allows (triangle
    inequality); mavpin uses Izz = ixx + iyy - 2 m h^2/12 = 0.0742492 kg m^2 with the xacro's
    body_height h = 0.16 m (the value for a body of that height).
  -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0347563" ixy="0" ixz="0" iyy="0.0458929" iyz="0" izz="0.0742492"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.16"/></geometry>
    </visual>
  </link>

  <!-- rotor1: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 30 deg, rotor_offset_top 0.037 m; CCW (firefly.xacro motor 0). -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="0.186195461814 0.1075 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor2: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 90 deg, rotor_offset_top 0.037 m; CW (firefly.xacro motor 1). -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor2"/>
    <origin xyz="1.31649530908e-17 0.215 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor3: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 150 deg, rotor_offset_top 0.037 m; CCW (firefly.xacro motor 2). -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor3"/>
    <origin xyz="-0.186195461814 0.1075 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor4: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 210 deg, rotor_offset_top 0.037 m; CW (firefly.xacro motor 3). -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor4"/>
    <origin xyz="-0.186195461814 -0.1075 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor5: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 270 deg, rotor_offset_top 0.037 m; CCW (firefly.xacro motor 4). -->
  <joint name="rotor5_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor5"/>
    <origin xyz="-3.94948592725e-17 -0.215 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor6: 5 g, 0.2 m diameter (radius_rotor 0.1 m in firefly.xacro), uniform-rod inertia. -->
  <link name="rotor6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="8.34375e-06" ixy="0" ixz="0" iyy="8.34375e-06" iyz="0" izz="1.66666666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm_length 0.215 m at azimuth 330 deg, rotor_offset_top 0.037 m; CW (firefly.xacro motor 5). -->
  <joint name="rotor6_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor6"/>
    <origin xyz="0.186195461814 -0.1075 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    firefly.xacro: motor_constant 8.54858e-06 N s^2/rad^2, moment_constant 0.016 m
    (k_drag = 0.016 x 8.54858e-06), max_rot_velocity 838 rad/s.
  -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor5" joint="rotor5_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor6" joint="rotor6_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
</robot>
