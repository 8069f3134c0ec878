<?xml version="1.0"?>
<!--
  quad_arm: an aerial manipulator, the quad_x quadrotor carrying a planar 2-DoF arm below its body.

  Body and rotors: identical to quad_x (see that file and urdf/README.md for the sources). The arm
  hangs from a shoulder 0.06 m below the body origin; both joints turn about body y (pitch plane),
  so at q = 0 the arm points straight down and the hover is that of a quadrotor with its centre of
  mass on the z axis. Link values are chosen (light carbon tubes with servo actuators).
-->
<robot name="quad_arm" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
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

  <!--
    arm_link1: 0.2 m long, 0.1 kg (tube + elbow servo), solid cylinder r = 0.01 m about its centre
    (COM at mid-length): Ixx = Iyy = m l^2/12 + m r^2/4, Izz = m r^2/2.
  -->
  <link name="arm_link1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000335833333333" ixy="0" ixz="0" iyy="0.000335833333333" iyz="0" izz="5e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.2"/></geometry>
    </visual>
  </link>
  <!-- shoulder 0.06 m below the body origin, about body y; +-pi/2; effort 4 N m (servo stall torque, see motor). -->
  <joint name="arm_joint1" type="revolute">
    <parent link="base_link"/>
    <child link="arm_link1"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="4" velocity="6"/>
  </joint>
  <!-- arm_link2: 0.15 m long, 0.06 kg (tube + gripper), same inertia model. -->
  <link name="arm_link2">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="0.000114" ixy="0" ixz="0" iyy="0.000114" iyz="0" izz="3e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.15"/></geometry>
    </visual>
  </link>
  <!-- elbow at the end of link 1, about y; +-pi/2. -->
  <joint name="arm_joint2" type="revolute">
    <parent link="arm_link1"/>
    <child link="arm_link2"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="4" velocity="6"/>
  </joint>

  <!--
    Arm motors: equivalent DC motor of a small smart servo at its output (chosen, representative of
    the 4 N m class at 12 V): k = 1.8 N m/A, R = 5.4 ohm give stall torque k V/R = 4.0 N m and
    no-load speed V/k = 6.7 rad/s.
  -->
  <mavpin:motor joint="arm_joint1" resistance="5.4" torque_constant="1.8" voltage_max="12"/>
  <mavpin:motor joint="arm_joint2" resistance="5.4" torque_constant="1.8" voltage_max="12"/>
</robot>
