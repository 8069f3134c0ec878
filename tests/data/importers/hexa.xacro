<?xml version="1.0"?>
<!-- A hexarotor written for the mavpin importer tests after the structure of RotorS'
     firefly.xacro: properties, property blocks, an included macro file and one
     vertical_rotor call per rotor; $(arg namespace) is given on the command line. -->
<robot name="hexa" xmlns:xacro="http://ros.org/wiki/xacro">
  <xacro:property name="namespace" value="$(arg namespace)"/>
  <xacro:property name="rotor_velocity_slowdown_sim" value="10"/>
  <xacro:property name="mass" value="1.6"/>              <!-- [kg] -->
  <xacro:property name="body_width" value="0.1"/>        <!-- [m] -->
  <xacro:property name="body_height" value="0.16"/>      <!-- [m] -->
  <xacro:property name="mass_rotor" value="0.005"/>      <!-- [kg] -->
  <xacro:property name="arm_length" value="0.215"/>      <!-- [m] -->
  <xacro:property name="rotor_offset_top" value="0.037"/>
  <xacro:property name="radius_rotor" value="0.1"/>
  <xacro:property name="motor_constant" value="8.54858e-06"/>  <!-- [kg m/s^2] -->
  <xacro:property name="moment_constant" value="0.016"/>       <!-- [m] -->
  <xacro:property name="time_constant_up" value="0.0125"/>
  <xacro:property name="time_constant_down" value="0.025"/>
  <xacro:property name="max_rot_velocity" value="838"/>        <!-- [rad/s] -->
  <xacro:property name="sin30" value="0.5"/>
  <xacro:property name="cos30" value="${sqrt(3) / 2}"/>
  <xacro:property name="rotor_drag_coefficient" value="8.06428e-05"/>
  <xacro:property name="rolling_moment_coefficient" value="0.000001"/>

  <xacro:property name="body_inertia">
    <inertia ixx="0.0347563" ixy="0.0" ixz="0.0" iyy="0.0458929" iyz="0.0" izz="0.0787"/>
  </xacro:property>
  <xacro:property name="rotor_inertia">
    <xacro:cuboid_inertia x="${radius_rotor}" y="0.015" z="0.003" mass="${mass_rotor}"/>
  </xacro:property>

  <xacro:include filename="$(find hexa_description)/urdf/multirotor_macros.xacro"/>

  <xacro:multirotor_base_macro robot_namespace="${namespace}" mass="${mass}"
      body_width="${body_width}" body_height="${body_height}">
    <xacro:insert_block name="body_inertia"/>
  </xacro:multirotor_base_macro>

  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="front_left" direction="ccw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="0"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}" color="Red">
    <origin xyz="${cos30*arm_length} ${sin30*arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="left" direction="cw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="1"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}">
    <origin xyz="0 ${arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="back_left" direction="ccw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="2"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}">
    <origin xyz="-${cos30*arm_length} ${sin30*arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="back_right" direction="cw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="3"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}">
    <origin xyz="-${cos30*arm_length} -${sin30*arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="right" direction="ccw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="4"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}">
    <origin xyz="0 -${arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
  <xacro:vertical_rotor robot_namespace="${namespace}" suffix="front_right" direction="cw"
      motor_constant="${motor_constant}" moment_constant="${moment_constant}"
      parent="${namespace}/base_link" mass_rotor="${mass_rotor}" radius_rotor="${radius_rotor}"
      time_constant_up="${time_constant_up}" time_constant_down="${time_constant_down}"
      max_rot_velocity="${max_rot_velocity}" motor_number="5"
      rotor_drag_coefficient="${rotor_drag_coefficient}"
      rolling_moment_coefficient="${rolling_moment_coefficient}" color="Red">
    <origin xyz="${cos30*arm_length} -${sin30*arm_length} ${rotor_offset_top}" rpy="0 0 0"/>
    <xacro:insert_block name="rotor_inertia"/>
  </xacro:vertical_rotor>
</robot>
