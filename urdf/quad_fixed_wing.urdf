<?xml version="1.0"?>
<!--
  quad_fixed_wing: the quadrotor with two fixed wings of the thesis (Noh 2017, §3.3.3, Fig. 3.8).

  Two wings (left, right) on fixed joints, two rotors on each wing. All frames keep the body
  orientation and sit at the centres of mass (thesis §3.3.3). Rotor 1 is at (-d, h, w) as in
  the thesis, rotor 2 at (d, h, w) (both on the left wing), rotor 3 at (d, -h, w) and rotor 4 at
  (-d, -h, w) (right wing), with d = 0.28 m (booms ahead of and behind the wing), h = 0.3 m
  (mid-span), w = 0.04 m (rotor plane above the wing). Spins eps_i = (-1)^i (rotors 1, 3 and 2, 4
  are diagonal pairs) and S_i as in thesis eq. 3.3.28. Rotor coefficients: thesis Table 4.1.

  Wings: chord along body x, span along body y, lift along body z; span 0.5 m, chord 0.2 m
  (area 0.1 m^2, AR 2.5) each, +3 deg incidence set by the mavpin:wing rpy. With m = 1.10 kg
  the two wings would carry the weight at alpha = 8 deg (incl. incidence, body 5 deg nose-up)
  from about 14.5 m/s; in steady level flight the z_b thrust needs a nose-down pitch instead,
  so the rotors always carry part of the weight (mavpin trim: about 9 % power saved at 8 m/s).
-->
<robot name="quad_fixed_wing" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; standard gravity. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!-- Fuselage: 0.9 kg, solid box 0.3 x 0.08 x 0.08 m (chosen). -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.00096" ixy="0" ixz="0" iyy="0.00723" iyz="0" izz="0.00723"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.08 0.08"/></geometry>
    </visual>
  </link>

  <!--
    wing_left: 0.08 kg foam wing, thin plate 0.2 x 0.5 x 0.01 m (Ixx = m(b^2+t^2)/12,
    Iyy = m(c^2+t^2)/12, Izz = m(b^2+c^2)/12); the link frame (= centre of mass) is at the quarter chord.
  -->
  <link name="wing_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.00166733333333" ixy="0" ixz="0" iyy="0.000267333333333" iyz="0" izz="0.00193333333333"/>
    </inertial>
    <visual>
      <origin xyz="-0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.5 0.01"/></geometry>
    </visual>
  </link>
  <!-- fixed wing, quarter chord at x = 0, mid-span at y = +0.3 m, orientation of the body. -->
  <joint name="wing_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="wing_left"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
  </joint>

  <!--
    wing_right: 0.08 kg foam wing, thin plate 0.2 x 0.5 x 0.01 m (Ixx = m(b^2+t^2)/12,
    Iyy = m(c^2+t^2)/12, Izz = m(b^2+c^2)/12); the link frame (= centre of mass) is at the quarter chord.
  -->
  <link name="wing_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.00166733333333" ixy="0" ixz="0" iyy="0.000267333333333" iyz="0" izz="0.00193333333333"/>
    </inertial>
    <visual>
      <origin xyz="-0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.5 0.01"/></geometry>
    </visual>
  </link>
  <!-- fixed wing, quarter chord at x = 0, mid-span at y = -0.3 m, orientation of the body. -->
  <joint name="wing_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="wing_right"/>
    <origin xyz="0 -0.3 0" rpy="0 0 0"/>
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
  <!-- rotor 1 at (-0.28, +h, w) in {b}; S_1 = (0,0,-1). -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="wing_left"/>
    <child link="rotor1"/>
    <origin xyz="-0.28 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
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
  <!-- rotor 2 at (+0.28, +h, w) in {b}; S_2 = (0,0,+1). -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="wing_left"/>
    <child link="rotor2"/>
    <origin xyz="0.28 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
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
  <!-- rotor 3 at (+0.28, -h, w) in {b}; S_3 = (0,0,-1). -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="wing_right"/>
    <child link="rotor3"/>
    <origin xyz="0.28 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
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
  <!-- rotor 4 at (-0.28, -h, w) in {b}; S_4 = (0,0,+1). -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="wing_right"/>
    <child link="rotor4"/>
    <origin xyz="-0.28 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- Rotor coefficients: thesis Table 4.1; spin eps_i = (-1)^i. -->
  <!-- Rotors in moving air: model="momentum" (docs/aerodynamics.md) with a 10 x 4.7 in propeller
       (radius 0.127 m, pitch 0.119 m; chosen), so that forward flight and climb cost the power they
       do (thrust x axial speed + induced + profile) instead of the static k_d w^3. -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>

  <!--
    Wing coefficients (Beard & McLain, Small Unmanned Aircraft, 2012, ch. 4 model; mavpin:analytic):
    CL0 = 0 (flat, uncambered plate); CL_alpha = 2 pi AR / (2 + sqrt(AR^2 + 4)) = 3.0199 /rad (the same
    book's finite-wing formula, AR = 2.5); CD0 = 0.03, oswald = 0.9, alpha_stall = 0.4712 rad and
    blend_rate = 50 are the book's Aerosonde values (C_D_0, e, alpha_0, M), dimensionless and used
    unscaled. Cm0 = Cm_alpha = 0: {wa'} (the link's centre of mass) is placed at the
    quarter chord, the aerodynamic centre of thin-airfoil theory. The Aerosonde's whole-aircraft
    stability derivatives (Cm_q, CY_beta, Cl_p, ...) describe a tail and fuselage, not a wing panel,
    and are left at 0; the rotors provide the damping and control.
    rpy = (0, -3 deg, 0) tilts the chord (x) 3 deg nose-up: the incidence.
  -->
  <mavpin:wing name="left" link="wing_left" rpy="0 -0.0523598775598 0" area="0.1" chord="0.2" span="0.5">
    <mavpin:analytic CL0="0" CL_alpha="3.01985497999" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>
  <mavpin:wing name="right" link="wing_right" rpy="0 -0.0523598775598 0" area="0.1" chord="0.2" span="0.5">
    <mavpin:analytic CL0="0" CL_alpha="3.01985497999" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>
</robot>
