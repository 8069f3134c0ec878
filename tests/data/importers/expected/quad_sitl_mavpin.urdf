<?xml version="1.0"?>
<!-- quad_sitl.sdf written by hand in the mavpin format, for the importer test: the body, the IMU
     2 cm above it (fixed), the camera at (0.1, 0, 0.05) in the body, pitched by 0.2 rad, its mass
     1 cm ahead along its own x; four rotor bodies. ccw rotors: direction 1, spin 1; cw: -1, -1;
     k_drag = 0.06 m * 5.84e-6 N s^2/rad^2. -->
<robot name="quad_sitl_by_hand" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <link name="body">
    <inertial><mass value="1.5"/>
      <inertia ixx="0.029125" ixy="0" ixz="0" iyy="0.029125" iyz="0" izz="0.055225"/></inertial>
  </link>
  <link name="imu">
    <inertial><mass value="0.015"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <parent link="body"/><child link="imu"/><origin xyz="0 0 0.02"/>
  </joint>
  <link name="camera">
    <inertial><origin xyz="0.01 0 0"/><mass value="0.05"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="imu"/><child link="camera"/><origin xyz="0.1 0 0.03" rpy="0 0.2 0"/>
  </joint>
  <link name="prop0">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-07" ixy="0" ixz="0" iyy="0.000273104" iyz="0" izz="0.000274004"/></inertial>
  </link>
  <joint name="prop0_joint" type="continuous">
    <parent link="body"/><child link="prop0"/>
    <origin xyz="0.13 -0.22 0.023"/><axis xyz="0 0 1"/>
  </joint>
  <link name="prop1">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-07" ixy="0" ixz="0" iyy="0.000273104" iyz="0" izz="0.000274004"/></inertial>
  </link>
  <joint name="prop1_joint" type="continuous">
    <parent link="body"/><child link="prop1"/>
    <origin xyz="-0.13 0.2 0.023"/><axis xyz="0 0 1"/>
  </joint>
  <link name="prop2">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-07" ixy="0" ixz="0" iyy="0.000273104" iyz="0" izz="0.000274004"/></inertial>
  </link>
  <joint name="prop2_joint" type="continuous">
    <parent link="body"/><child link="prop2"/>
    <origin xyz="0.13 0.22 0.023"/><axis xyz="0 0 1"/>
  </joint>
  <link name="prop3">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-07" ixy="0" ixz="0" iyy="0.000273104" iyz="0" izz="0.000274004"/></inertial>
  </link>
  <joint name="prop3_joint" type="continuous">
    <parent link="body"/><child link="prop3"/>
    <origin xyz="-0.13 -0.2 0.023"/><axis xyz="0 0 1"/>
  </joint>
  <mavpin:rotor name="m0" joint="prop0_joint" direction="1" spin="1"
                k_thrust="5.84e-6" k_drag="3.504e-7" speed_max="1100"/>
  <mavpin:rotor name="m1" joint="prop1_joint" direction="1" spin="1"
                k_thrust="5.84e-6" k_drag="3.504e-7" speed_max="1100"/>
  <mavpin:rotor name="m2" joint="prop2_joint" direction="-1" spin="-1"
                k_thrust="5.84e-6" k_drag="3.504e-7" speed_max="1100"/>
  <mavpin:rotor name="m3" joint="prop3_joint" direction="-1" spin="-1"
                k_thrust="5.84e-6" k_drag="3.504e-7" speed_max="1100"/>
</robot>
