<?xml version="1.0"?>
<!-- Macros for the mavpin importer tests, after the parameters of RotorS'
     rotors_description/urdf/multirotor_base.xacro (multirotor_base_macro, vertical_rotor). -->
<robot xmlns:xacro="http://ros.org/wiki/xacro">
  <xacro:macro name="cuboid_inertia" params="x y z mass">
    <inertia ixx="${mass * (y*y + z*z) / 12}" ixy="0.0" ixz="0.0"
             iyy="${mass * (x*x + z*z) / 12}" iyz="0.0" izz="${mass * (x*x + y*y) / 12}"/>
  </xacro:macro>

  <xacro:macro name="multirotor_base_macro" params="robot_namespace mass body_width body_height *inertia">
    <link name="${robot_namespace}/base_link"/>
    <joint name="${robot_namespace}/base_joint" type="fixed">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <parent link="${robot_namespace}/base_link"/>
      <child link="${robot_namespace}/base_link_inertia"/>
    </joint>
    <link name="${robot_namespace}/base_link_inertia">
      <inertial>
        <mass value="${mass}"/>
        <origin xyz="0 0 0"/>
        <xacro:insert_block name="inertia"/>
      </inertial>
      <visual>
        <geometry><box size="${body_width} ${body_width} ${body_height}"/></geometry>
      </visual>
    </link>
    <gazebo>
      <plugin filename="librotors_gazebo_multirotor_base_plugin.so" name="multirotor_base_plugin">
        <robotNamespace>${robot_namespace}</robotNamespace>
        <linkName>${robot_namespace}/base_link</linkName>
        <rotorVelocitySlowdownSim>${rotor_velocity_slowdown_sim}</rotorVelocitySlowdownSim>
      </plugin>
    </gazebo>
  </xacro:macro>

  <xacro:macro name="vertical_rotor"
    params="robot_namespace suffix direction motor_constant moment_constant parent mass_rotor radius_rotor time_constant_up time_constant_down max_rot_velocity motor_number rotor_drag_coefficient rolling_moment_coefficient color:=Blue *origin *inertia">
    <joint name="${robot_namespace}/rotor_${motor_number}_joint" type="continuous">
      <xacro:insert_block name="origin"/>
      <axis xyz="0 0 1"/>
      <parent link="${parent}"/>
      <child link="${robot_namespace}/rotor_${motor_number}"/>
    </joint>
    <link name="${robot_namespace}/rotor_${motor_number}">
      <inertial>
        <mass value="${mass_rotor}"/>
        <xacro:insert_block name="inertia"/>
      </inertial>
      <visual>
        <geometry><cylinder length="0.005" radius="${radius_rotor}"/></geometry>
      </visual>
    </link>
    <gazebo>
      <plugin name="${robot_namespace}_${suffix}_motor_model" filename="librotors_gazebo_motor_model.so">
        <robotNamespace>${robot_namespace}</robotNamespace>
        <jointName>${robot_namespace}/rotor_${motor_number}_joint</jointName>
        <linkName>${robot_namespace}/rotor_${motor_number}</linkName>
        <turningDirection>${direction}</turningDirection>
        <timeConstantUp>${time_constant_up}</timeConstantUp>
        <timeConstantDown>${time_constant_down}</timeConstantDown>
        <maxRotVelocity>${max_rot_velocity}</maxRotVelocity>
        <motorConstant>${motor_constant}</motorConstant>
        <momentConstant>${moment_constant}</momentConstant>
        <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
        <motorNumber>${motor_number}</motorNumber>
        <rotorDragCoefficient>${rotor_drag_coefficient}</rotorDragCoefficient>
        <rollingMomentCoefficient>${rolling_moment_coefficient}</rollingMomentCoefficient>
        <motorSpeedPubTopic>motor_speed/${motor_number}</motorSpeedPubTopic>
        <rotorVelocitySlowdownSim>${rotor_velocity_slowdown_sim}</rotorVelocitySlowdownSim>
      </plugin>
    </gazebo>
    <gazebo reference="${robot_namespace}/rotor_${motor_number}">
      <material>Gazebo/${color}</material>
    </gazebo>
  </xacro:macro>
</robot>
