<?xml version="1.0"?>
<!--
  quad_tilt_wing: the quadrotor with four tilting wings of the thesis (Noh 2017, §3.3.4, Fig. 3.9).

  Four identical wings (front-left, front-right, rear-right, rear-left), each on a revolute joint
  about its span axis through its centre of mass (thesis §3.3.4), and one rotor on each wing,
  0.15 m ahead of the hinge along the chord. Joint angle 0 = hover: the chords are vertical and
  the rotor axes point up (+z_b), so at q = 0 the vehicle is a standard quadrotor (eps_i = (-1)^i,
  thesis eq. 3.3.28). Joint angle +pi/2 = cruise: chords along +x_b, rotors pull forward. The joint
  origin rpy (0, -pi/2, 0) makes this so; each rotor joint origin rpy (0, pi/2, 0) turns the rotor
  frame back so that its z axis is the rotor axis. Wing hinges at x = +-0.25 m, y = +-0.24 m.
  Rotor coefficients: thesis Table 4.1. Motors drive the rotors and the wing hinges.
-->
<robot name="quad_tilt_wing" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; standard gravity. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!-- Fuselage: 0.7 kg, solid box 0.4 x 0.08 x 0.08 m (chosen). -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.000746666666667" ixy="0" ixz="0" iyy="0.00970666666667" iyz="0" izz="0.00970666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.08 0.08"/></geometry>
    </visual>
  </link>

  <!--
    wing1 (front_left): 0.06 kg plate 0.15 x 0.4 x 0.01 m (chosen), link frame = centre of mass =
    hinge = quarter chord; x along the chord (forward in cruise), y along the span, z = lift direction.
  -->
  <link name="wing1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0008005" ixy="0" ixz="0" iyy="0.000113" iyz="0" izz="0.0009125"/>
    </inertial>
    <visual>
      <origin xyz="-0.0375 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.4 0.01"/></geometry>
    </visual>
  </link>
  <!-- hinge about the span (wing y = body y); 0 = hover (chord up), pi/2 = cruise; -15 deg allows braking (chosen). -->
  <joint name="wing1_joint" type="revolute">
    <parent link="base_link"/>
    <child link="wing1"/>
    <origin xyz="0.25 0.24 0" rpy="0 -1.57079632679 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.261799387799" upper="1.57079632679" effort="0.3" velocity="7.5"/>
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
  <!-- rotor 0.15 m ahead of the hinge along the chord; rotor z = wing x; S_1 = (0,0,-1). -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="wing1"/>
    <child link="rotor1"/>
    <origin xyz="0.15 0 0" rpy="0 1.57079632679 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    wing2 (front_right): 0.06 kg plate 0.15 x 0.4 x 0.01 m (chosen), link frame = centre of mass =
    hinge = quarter chord; x along the chord (forward in cruise), y along the span, z = lift direction.
  -->
  <link name="wing2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0008005" ixy="0" ixz="0" iyy="0.000113" iyz="0" izz="0.0009125"/>
    </inertial>
    <visual>
      <origin xyz="-0.0375 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.4 0.01"/></geometry>
    </visual>
  </link>
  <!-- hinge about the span (wing y = body y); 0 = hover (chord up), pi/2 = cruise; -15 deg allows braking (chosen). -->
  <joint name="wing2_joint" type="revolute">
    <parent link="base_link"/>
    <child link="wing2"/>
    <origin xyz="0.25 -0.24 0" rpy="0 -1.57079632679 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.261799387799" upper="1.57079632679" effort="0.3" velocity="7.5"/>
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
  <!-- rotor 0.15 m ahead of the hinge along the chord; rotor z = wing x; S_2 = (0,0,+1). -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="wing2"/>
    <child link="rotor2"/>
    <origin xyz="0.15 0 0" rpy="0 1.57079632679 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!--
    wing3 (rear_right): 0.06 kg plate 0.15 x 0.4 x 0.01 m (chosen), link frame = centre of mass =
    hinge = quarter chord; x along the chord (forward in cruise), y along the span, z = lift direction.
  -->
  <link name="wing3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0008005" ixy="0" ixz="0" iyy="0.000113" iyz="0" izz="0.0009125"/>
    </inertial>
    <visual>
      <origin xyz="-0.0375 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.4 0.01"/></geometry>
    </visual>
  </link>
  <!-- hinge about the span (wing y = body y); 0 = hover (chord up), pi/2 = cruise; -15 deg allows braking (chosen). -->
  <joint name="wing3_joint" type="revolute">
    <parent link="base_link"/>
    <child link="wing3"/>
    <origin xyz="-0.25 -0.24 0" rpy="0 -1.57079632679 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.261799387799" upper="1.57079632679" effort="0.3" velocity="7.5"/>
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
  <!-- rotor 0.15 m ahead of the hinge along the chord; rotor z = wing x; S_3 = (0,0,-1). -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="wing3"/>
    <child link="rotor3"/>
    <origin xyz="0.15 0 0" rpy="0 1.57079632679 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    wing4 (rear_left): 0.06 kg plate 0.15 x 0.4 x 0.01 m (chosen), link frame = centre of mass =
    hinge = quarter chord; x along the chord (forward in cruise), y along the span, z = lift direction.
  -->
  <link name="wing4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.0008005" ixy="0" ixz="0" iyy="0.000113" iyz="0" izz="0.0009125"/>
    </inertial>
    <visual>
      <origin xyz="-0.0375 0 0" rpy="0 0 0"/>
      <geometry><box size="0.15 0.4 0.01"/></geometry>
    </visual>
  </link>
  <!-- hinge about the span (wing y = body y); 0 = hover (chord up), pi/2 = cruise; -15 deg allows braking (chosen). -->
  <joint name="wing4_joint" type="revolute">
    <parent link="base_link"/>
    <child link="wing4"/>
    <origin xyz="-0.25 0.24 0" rpy="0 -1.57079632679 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.261799387799" upper="1.57079632679" effort="0.3" velocity="7.5"/>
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
  <!-- rotor 0.15 m ahead of the hinge along the chord; rotor z = wing x; S_4 = (0,0,+1). -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="wing4"/>
    <child link="rotor4"/>
    <origin xyz="0.15 0 0" rpy="0 1.57079632679 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- Rotor coefficients: thesis Table 4.1; spin eps_i = (-1)^i (rotors 1, 3 and 2, 4 are diagonal pairs). -->
  <!-- Rotors in moving air: model="momentum" (docs/aerodynamics.md) with a 10 x 4.7 in propeller
       (radius 0.127 m, pitch 0.119 m; chosen), so that forward flight and climb cost the power they
       do (thrust x axial speed + induced + profile) instead of the static k_d w^3. -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"/>

  <!--
    Wing coefficients (Beard & McLain, Small Unmanned Aircraft, 2012, ch. 4 model; mavpin:analytic):
    CL0 = 0 (flat, uncambered plate); CL_alpha = 2 pi AR / (2 + sqrt(AR^2 + 4)) = 3.1416 /rad (the same
    book's finite-wing formula, AR = 2.667); CD0 = 0.03, oswald = 0.9, alpha_stall = 0.4712 rad and
    blend_rate = 50 are the book's Aerosonde values (C_D_0, e, alpha_0, M), dimensionless and used
    unscaled. Cm0 = Cm_alpha = 0: {wa'} (the link's centre of mass) is placed at the
    quarter chord, the aerodynamic centre of thin-airfoil theory. The Aerosonde's whole-aircraft
    stability derivatives (Cm_q, CY_beta, Cl_p, ...) describe a tail and fuselage, not a wing panel,
    and are left at 0; the rotors provide the damping and control.
  -->
  <mavpin:wing name="front_left" link="wing1" area="0.06" chord="0.15" span="0.4">
    <mavpin:analytic CL0="0" CL_alpha="3.14159265359" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>
  <mavpin:wing name="front_right" link="wing2" area="0.06" chord="0.15" span="0.4">
    <mavpin:analytic CL0="0" CL_alpha="3.14159265359" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>
  <mavpin:wing name="rear_right" link="wing3" area="0.06" chord="0.15" span="0.4">
    <mavpin:analytic CL0="0" CL_alpha="3.14159265359" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>
  <mavpin:wing name="rear_left" link="wing4" area="0.06" chord="0.15" span="0.4">
    <mavpin:analytic CL0="0" CL_alpha="3.14159265359" CD0="0.03" oswald="0.9" alpha_stall="0.4712" blend_rate="50" Cm0="0" Cm_alpha="0"/>
  </mavpin:wing>

  <!--
    Motors: rotors as phantom2 (k = 0.0103796702016 V s/rad, R = 0.2 ohm, 12.6 V); wing hinges: the
    servo-class equivalent DC motor of tiltrotor (k = 0.8 N m/A, R = 16 ohm, 6 V).
  -->
  <mavpin:motor rotor="rotor1" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor2" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor3" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor rotor="rotor4" resistance="0.2" torque_constant="0.0103796702016" voltage_max="12.6"/>
  <mavpin:motor joint="wing1_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="wing2_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="wing3_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>
  <mavpin:motor joint="wing4_joint" resistance="16" torque_constant="0.8" voltage_max="6"/>

  <!--
    Servos (used by actuation="servo", mavpin plan with the servo actuation; the default actuation
    "acceleration" ignores them). Wing hinges: a standard hobby servo, 0.14 s per 60 deg at 6 V, i.e.
    rate_max = (pi/3) / 0.14 = 7.5 rad/s, the no-load speed of the motor above and the URDF
    <limit velocity>. Time constant 0.05 s of its first-order position response: an assumption
    (hobby servos settle a small step in about 3 time constants, 0.1-0.2 s). Command range: the
    URDF position limits (the default).
  -->
  <mavpin:servo joint="wing1_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="wing2_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="wing3_joint" time_constant="0.05" rate_max="7.5"/>
  <mavpin:servo joint="wing4_joint" time_constant="0.05" rate_max="7.5"/>
</robot>
