<?xml version="1.0"?>
<!--
  octorotor: a flat octorotor with alternating spins (typical parameters, no single source).

  No public octorotor model with complete parameters was found in the sources searched, so this one
  is assembled from documented pieces: the propulsion (rotors, constants, limits) of the RotorS
  firefly (ethz-asl/rotors_simulator rotors_description/urdf/firefly.xacro), arms of L = 0.3 m (the
  smallest radius at which 0.2 m rotors 45 deg apart do not overlap with margin: 2 L sin(22.5 deg) =
  0.230 m), and a body estimated from parts (urdf/README.md).
-->
<robot name="octorotor" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; standard gravity. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!--
    Body: hub + battery 2.0 kg as a solid cylinder r = 0.12 m, h = 0.08 m, plus eight motor
    stators of 0.05 kg as point masses at the arm tips (chosen typical values): mass 2.4 kg,
    Ixx = Iyy = m_hub (3r^2 + h^2)/12 + 4 m_mot L^2, Izz = m_hub r^2/2 + 8 m_mot L^2.
  -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.0262666666667" ixy="0" ixz="0" iyy="0.0262666666667" iyz="0" izz="0.0504"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.08"/></geometry>
    </visual>
  </link>

  <!-- rotor1: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 22.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CCW. -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="0.277163859753 0.11480502971 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor2: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 67.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CW. -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor2"/>
    <origin xyz="0.11480502971 0.277163859753 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor3: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 112.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CCW. -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor3"/>
    <origin xyz="-0.11480502971 0.277163859753 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor4: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 157.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CW. -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor4"/>
    <origin xyz="-0.277163859753 0.11480502971 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor5: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 202.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CCW. -->
  <joint name="rotor5_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor5"/>
    <origin xyz="-0.277163859753 -0.11480502971 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor6: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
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
  <!-- azimuth 247.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CW. -->
  <joint name="rotor6_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor6"/>
    <origin xyz="-0.11480502971 -0.277163859753 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor7: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
  <link name="rotor7">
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
  <!-- azimuth 292.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CCW. -->
  <joint name="rotor7_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor7"/>
    <origin xyz="0.11480502971 -0.277163859753 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor8: firefly rotor (5 g, 0.2 m), uniform-rod inertia. -->
  <link name="rotor8">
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
  <!-- azimuth 337.5 deg, radius 0.3 m, height 0.037 m (firefly's rotor_offset_top); CW. -->
  <joint name="rotor8_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor8"/>
    <origin xyz="0.277163859753 -0.11480502971 0.037" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- firefly.xacro propulsion: motor_constant 8.54858e-06, moment_constant 0.016 m, max_rot_velocity 838 rad/s. -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor5" joint="rotor5_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor6" joint="rotor6_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor7" joint="rotor7_joint" spin="1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
  <mavpin:rotor name="rotor8" joint="rotor8_joint" spin="-1" k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_min="0" speed_max="838"/>
</robot>
