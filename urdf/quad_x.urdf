<?xml version="1.0"?>
<!--
  quad_x: an X-configuration quadrotor of the 450-class (460 mm motor-to-motor diagonal).

  Geometry, masses and inertia: JBannwarth/multirotor_model, scripts/UavQuadcopter460mm.m (a
  measured 460 mm quadrotor). Propulsion: the PX4 SITL iris (10-inch propellers),
  PX4/PX4-SITL_gazebo-classic models/iris/iris.sdf.jinja. Rotor numbering and spins follow PX4's
  quadrotor-X convention. Frames and signs: docs/conventions.md; parameter table: urdf/README.md.
-->
<robot name="quad_x" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <!-- ISA sea level; standard gravity. -->
  <mavpin:vehicle air_density="1.225" gravity="9.81"/>

  <!--
    Body {b}: frame 1.48 kg with inertia diag(0.0176, 0.0176, 0.0362) kg m^2 (trifilar-pendulum
    values of a 460 mm quadrotor, JBannwarth/multirotor_model scripts/UavQuadcopter460mm.m) plus four
    motor stators of 0.054 kg (same source; solid cylinders r = 16 mm, h = 19.3 mm) fixed at the arm
    tips: mass 1.696 kg, COM at the origin. The measured frame Izz = 0.0362 exceeds Ixx + Iyy = 0.0352,
    which no mass distribution allows (triangle inequality, a 3 % measurement error): the frame's Izz
    is taken as Ixx + Iyy - 2 m h^2/12 = 0.034312 (a frame of height h = 0.06 m).
  -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.696"/>
      <inertia ixx="0.02323480082" ixy="0" ixz="0" iyy="0.02323480082" iyz="0" izz="0.045568192"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.08"/></geometry>
    </visual>
  </link>

  <!-- rotor1 (front right, CCW seen from above): 10-inch propeller, 11 g (UavQuadcopter460mm.m), uniform-rod inertia. -->
  <link name="rotor1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.011"/>
      <inertia ixx="2.96615e-05" ixy="0" ixz="0" iyy="2.96615e-05" iyz="0" izz="5.91396666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm length L = 0.228 m at azimuth -45 deg; propeller plane 0.025 m above the arms (chosen). -->
  <joint name="rotor1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="0.161220346111 -0.161220346111 0.025" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor2 (back left, CCW seen from above): 10-inch propeller, 11 g (UavQuadcopter460mm.m), uniform-rod inertia. -->
  <link name="rotor2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.011"/>
      <inertia ixx="2.96615e-05" ixy="0" ixz="0" iyy="2.96615e-05" iyz="0" izz="5.91396666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm length L = 0.228 m at azimuth +135 deg; propeller plane 0.025 m above the arms (chosen). -->
  <joint name="rotor2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor2"/>
    <origin xyz="-0.161220346111 0.161220346111 0.025" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <!-- rotor3 (front left, CW seen from above): 10-inch propeller, 11 g (UavQuadcopter460mm.m), uniform-rod inertia. -->
  <link name="rotor3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.011"/>
      <inertia ixx="2.96615e-05" ixy="0" ixz="0" iyy="2.96615e-05" iyz="0" izz="5.91396666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm length L = 0.228 m at azimuth +45 deg; propeller plane 0.025 m above the arms (chosen). -->
  <joint name="rotor3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor3"/>
    <origin xyz="0.161220346111 0.161220346111 0.025" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!-- rotor4 (back right, CW seen from above): 10-inch propeller, 11 g (UavQuadcopter460mm.m), uniform-rod inertia. -->
  <link name="rotor4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.011"/>
      <inertia ixx="2.96615e-05" ixy="0" ixz="0" iyy="2.96615e-05" iyz="0" izz="5.91396666667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <!-- arm length L = 0.228 m at azimuth -135 deg; propeller plane 0.025 m above the arms (chosen). -->
  <joint name="rotor4_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor4"/>
    <origin xyz="-0.161220346111 -0.161220346111 0.025" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>

  <!--
    Propulsion of the PX4 SITL iris (10-inch propellers, like a 450-class frame):
    PX4/PX4-SITL_gazebo-classic models/iris/iris.sdf.jinja: motorConstant 5.84e-06 [N s^2/rad^2],
    momentConstant 0.06 [m] (k_drag = 0.06 x 5.84e-06), maxRotVelocity 1100 [rad/s].
    CCW rotors: joint axis +z, spin +1; CW rotors: joint axis -z, spin -1 (thrust always along +z_b).
  -->
  <mavpin:rotor name="rotor1" joint="rotor1_joint" spin="1" k_thrust="5.84e-06" k_drag="3.504e-07" speed_min="0" speed_max="1100"/>
  <mavpin:rotor name="rotor2" joint="rotor2_joint" spin="1" k_thrust="5.84e-06" k_drag="3.504e-07" speed_min="0" speed_max="1100"/>
  <mavpin:rotor name="rotor3" joint="rotor3_joint" spin="-1" k_thrust="5.84e-06" k_drag="3.504e-07" speed_min="0" speed_max="1100"/>
  <mavpin:rotor name="rotor4" joint="rotor4_joint" spin="-1" k_thrust="5.84e-06" k_drag="3.504e-07" speed_min="0" speed_max="1100"/>
</robot>
