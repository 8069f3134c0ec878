<?xml version="1.0"?>
<!--
  phantom2: the "+" quadrotor of the thesis (Noh 2017, §3.3.1 and Table 4.1, a DJI Phantom 2).

  Frames and signs follow docs/conventions.md. Rotor i = 1..4 sits at (-d,0,0), (0,-d,0), (d,0,0),
  (0,d,0) with d = 0.175 m, all centres in the body plane z = 0 (thesis §3.3.1). Its screw axis is
  S_i = (0,0,(-1)^i, 0,0,0) (thesis eq. 3.3.28): URDF joint axis "0 0 -1" for rotors 1 and 3 and
  "0 0 1" for rotors 2 and 4, direction = +1, spin eps_i = (-1)^i, so every thrust eps_i K_l r_i
  points along +z_b and the drag torque -K_d r_i theta_dot^2 reproduces the thesis's matrix
  (rows tau_z = [k_d, -k_d, k_d, -k_d]).

  Mass and inertia. Table 4.1 gives m = 1 kg and I = diag(0.081, 0.081, 0.142) kg m^2 for the
  whole vehicle. The rotors are modelled as small bodies (10 g each), and the BODY link carries the
  rest, so that the TOTAL mass is exactly 1 kg and the total inertia about the centre of mass
  (= body origin) is exactly diag(0.081, 0.081, 0.142) in the "bodies" and "lumped" rotor modes.
  With rotors="ignored" the model keeps only the body link: m = 0.96 kg.

  Hover (acceptance): theta_dot = sqrt(m g / (4 k_l)) = sqrt(1 * 9.81 / (4 * 3.8305e-6)) =
  800.1599 rad/s. The thesis prints 800.1628 rad/s; that value follows from g = 9.810071 m/s^2
  with k_l = 3.8305e-6, or from k_l = 3.83047e-6 with g = 9.81 (Table 4.1 prints k_l to 5 digits).
  mavpin keeps g = 9.81 and the printed k_l: the hover speed differs by 0.003 rad/s.
-->
<robot name="phantom2" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea-level air density [kg/m^3]; g = 9.81 m/s^2 (thesis §4). -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!--
    Body {b}: mass = 1 kg - 4 x 0.01 kg (rotors) = 0.96 kg, COM at the body origin.
    Inertia = Table 4.1 minus the rotors' share: Ixx = 0.081 - 2 m_r d^2 - 4 Ixx_r, Izz = 0.142 - 4 m_r d^2 - 4 Izz_r.
    Visual: a 0.2 x 0.2 x 0.06 m box (illustration only).
  -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.96"/>
      <inertia ixx="0.080291965" ixy="0" ixz="0" iyy="0.080291965" iyz="0" izz="0.140584596667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.06"/></geometry>
    </visual>
  </link>

  <!--
    Rotor 1: 10 g, 9.4-inch propeller as a uniform rod (Izz = m L^2/12 with L = 0.239 m;
      in-plane axes m L^2/24 + m t^2/12, t = 0.01 m: axisymmetric, see urdf/README.md).
  -->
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
  <!-- S_1 = (0,0,-1) (thesis eq. 3.3.28); rotor 1 at (-0.175, 0, 0) m. -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="-0.175 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    Rotor 2: 10 g, 9.4-inch propeller as a uniform rod (Izz = m L^2/12 with L = 0.239 m;
      in-plane axes m L^2/24 + m t^2/12, t = 0.01 m: axisymmetric, see urdf/README.md).
  -->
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
  <!-- S_2 = (0,0,+1) (thesis eq. 3.3.28); rotor 2 at (0, -0.175, 0) m. -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor2"/>
    <origin xyz="0 -0.175 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!--
    Rotor 3: 10 g, 9.4-inch propeller as a uniform rod (Izz = m L^2/12 with L = 0.239 m;
      in-plane axes m L^2/24 + m t^2/12, t = 0.01 m: axisymmetric, see urdf/README.md).
  -->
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
  <!-- S_3 = (0,0,-1) (thesis eq. 3.3.28); rotor 3 at (0.175, 0, 0) m. -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor3"/>
    <origin xyz="0.175 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    Rotor 4: 10 g, 9.4-inch propeller as a uniform rod (Izz = m L^2/12 with L = 0.239 m;
      in-plane axes m L^2/24 + m t^2/12, t = 0.01 m: axisymmetric, see urdf/README.md).
  -->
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
  <!-- S_4 = (0,0,+1) (thesis eq. 3.3.28); rotor 4 at (0, 0.175, 0) m. -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor4"/>
    <origin xyz="0 0.175 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!--
    Rotor coefficients: thesis Table 4.1. k_thrust = k_l [N s^2/rad^2], k_drag = k_d [N m s^2/rad^2],
    speed_max = omega_max = 1047.197 rad/s (10000 rpm), speed_min = 0. spin = eps_i = (-1)^i.
  -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197"/>

  <!--
    Motors (thesis eq. 3.1.22 / 3.3.31; Table 4.1 gives none): DJI 2212 920 rpm/V motor of the Phantom 2,
    torque constant k = 60/(2 pi 920) = 0.0103796702016 V s/rad; winding resistance 0.2 ohm (typical
    for this motor size, no measured source); 3S battery, 12.6 V when full. Hover needs
    u = (R/k) k_d w^2 + k w = 8.58 V.
  -->
  <mavpin:motor rotor="rotor1" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor2" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor3" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor4" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
</robot>
