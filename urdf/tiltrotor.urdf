<?xml version="1.0"?>
<!--
  tiltrotor: the quadrotor with tilting rotors of the thesis (Noh 2017, §3.3.2, Fig. 3.7).

  Four tilting assemblies at the arm tips, rotor i = 1..4 on arm (-d,0,0), (0,-d,0), (d,0,0), (0,d,0),
  d = 0.175 m (thesis layout of §3.3.1, Table 4.1). Each assembly is a revolute "tilt" joint whose axis is
  the arm (pointing outwards), limits +-pi/2, carrying a tilt link (motor stator and mount) and, on
  it, a rotor body on a continuous joint 0.02 m above the tilt axis. At tilt angle 0 every rotor
  axis is vertical and the vehicle is the thesis's standard quadrotor (S_i = (0,0,(-1)^i),
  eps_i = (-1)^i, thesis eq. 3.3.28); tilting rotor i by phi_i turns its thrust about its arm.
  Rotor coefficients are those of Table 4.1; the masses add up to 1 kg as in Table 4.1.
  Motors drive the rotors (eq. 3.1.22) and the tilt joints (eq. 3.3.36).
-->
<robot name="tiltrotor" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; g as in thesis §4. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!--
    Body: 0.76 kg (1 kg total minus four tilt links and four rotors), inertia of a solid box
    0.18 x 0.18 x 0.06 m (chosen: hub, battery and arms lumped into a box).
  -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.76"/>
      <inertia ixx="0.00228" ixy="0" ixz="0" iyy="0.00228" iyz="0" izz="0.004104"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.06"/></geometry>
    </visual>
  </link>

  <!-- tilt1: motor stator + mount, 0.05 kg, solid cylinder r = 0.014 m, h = 0.03 m (chosen, 2212-size motor). -->
  <link name="tilt1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.2e-06" ixy="0" ixz="0" iyy="6.2e-06" iyz="0" izz="4.9e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014" length="0.03"/></geometry>
    </visual>
  </link>
  <!-- tilt axis = arm 1 direction (-1, 0, 0); limits +-pi/2; effort 0.3 N m and 7.5 rad/s (servo, see motor). -->
  <joint name="tilt1_joint" type="revolute">
    <parent link="base_link"/>
    <child link="tilt1"/>
    <origin xyz="-0.175 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="0.3" velocity="7.5"/>
  </joint>
  <!-- rotor: as phantom2 (10 g, 9.4-inch propeller, uniform-rod inertia). -->
  <link name="rotor1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.388375e-05" ixy="0" ixz="0" iyy="2.388375e-05" iyz="0" izz="4.76008333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1195" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- S_1 = (0,0,-1) in the tilt frame, 0.02 m above the tilt axis (chosen). -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="tilt1"/>
    <child link="rotor1"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- tilt2: motor stator + mount, 0.05 kg, solid cylinder r = 0.014 m, h = 0.03 m (chosen, 2212-size motor). -->
  <link name="tilt2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.2e-06" ixy="0" ixz="0" iyy="6.2e-06" iyz="0" izz="4.9e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014" length="0.03"/></geometry>
    </visual>
  </link>
  <!-- tilt axis = arm 2 direction (0, -1, 0); limits +-pi/2; effort 0.3 N m and 7.5 rad/s (servo, see motor). -->
  <joint name="tilt2_joint" type="revolute">
    <parent link="base_link"/>
    <child link="tilt2"/>
    <origin xyz="0 -0.175 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="0.3" velocity="7.5"/>
  </joint>
  <!-- rotor: as phantom2 (10 g, 9.4-inch propeller, uniform-rod inertia). -->
  <link name="rotor2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.388375e-05" ixy="0" ixz="0" iyy="2.388375e-05" iyz="0" izz="4.76008333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1195" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- S_2 = (0,0,+1) in the tilt frame, 0.02 m above the tilt axis (chosen). -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="tilt2"/>
    <child link="rotor2"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- tilt3: motor stator + mount, 0.05 kg, solid cylinder r = 0.014 m, h = 0.03 m (chosen, 2212-size motor). -->
  <link name="tilt3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.2e-06" ixy="0" ixz="0" iyy="6.2e-06" iyz="0" izz="4.9e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014" length="0.03"/></geometry>
    </visual>
  </link>
  <!-- tilt axis = arm 3 direction (1, 0, 0); limits +-pi/2; effort 0.3 N m and 7.5 rad/s (servo, see motor). -->
  <joint name="tilt3_joint" type="revolute">
    <parent link="base_link"/>
    <child link="tilt3"/>
    <origin xyz="0.175 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="0.3" velocity="7.5"/>
  </joint>
  <!-- rotor: as phantom2 (10 g, 9.4-inch propeller, uniform-rod inertia). -->
  <link name="rotor3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.388375e-05" ixy="0" ixz="0" iyy="2.388375e-05" iyz="0" izz="4.76008333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1195" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- S_3 = (0,0,-1) in the tilt frame, 0.02 m above the tilt axis (chosen). -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="tilt3"/>
    <child link="rotor3"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- tilt4: motor stator + mount, 0.05 kg, solid cylinder r = 0.014 m, h = 0.03 m (chosen, 2212-size motor). -->
  <link name="tilt4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.2e-06" ixy="0" ixz="0" iyy="6.2e-06" iyz="0" izz="4.9e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014" length="0.03"/></geometry>
    </visual>
  </link>
  <!-- tilt axis = arm 4 direction (0, 1, 0); limits +-pi/2; effort 0.3 N m and 7.5 rad/s (servo, see motor). -->
  <joint name="tilt4_joint" type="revolute">
    <parent link="base_link"/>
    <child link="tilt4"/>
    <origin xyz="0 0.175 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="0.3" velocity="7.5"/>
  </joint>
  <!-- rotor: as phantom2 (10 g, 9.4-inch propeller, uniform-rod inertia). -->
  <link name="rotor4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.388375e-05" ixy="0" ixz="0" iyy="2.388375e-05" iyz="0" izz="4.76008333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1195" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- S_4 = (0,0,+1) in the tilt frame, 0.02 m above the tilt axis (chosen). -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="tilt4"/>
    <child link="rotor4"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- Rotor coefficients: thesis Table 4.1; spin eps_i = (-1)^i. -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>

  <!--
    Motors: rotors as phantom2 (DJI 2212 920 rpm/V: k = 0.0103796702016 V s/rad, R = 0.2 ohm, 12.6 V).
    Tilt joints: equivalent DC motor of a standard hobby servo at the output shaft, k = 0.8 N m/A,
    R = 16 ohm, 6 V: stall torque k V / R = 0.3 N m, no-load speed V / k = 7.5 rad/s (chosen).
  -->
  <mavpin:motor rotor="rotor1" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor2" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor3" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor4" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor joint="tilt1_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="tilt2_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="tilt3_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="tilt4_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>

  <!--
    Servos (used by actuation="servo", mavpin plan with the servo actuation; the default actuation
    "acceleration" ignores them). Tilt joints: a standard hobby servo, 0.14 s per 60 deg at 6 V, i.e.
    rate_max = (pi/3) / 0.14 = 7.5 rad/s, the no-load speed of the motor above and the URDF
    <limit velocity>. Time constant 0.05 s of its first-order position response: an assumption
    (hobby servos settle a small step in about 3 time constants, 0.1-0.2 s). Command range: the
    URDF position limits (the default).
  -->
  <mavpin:servo joint="tilt1_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="tilt2_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="tilt3_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="tilt4_joint" time_constant="0.05" rate_max="7.5"/>
</robot>
