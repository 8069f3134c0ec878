<?xml version="1.0"?>
<!-- hexacopter.yaml + hexacopter.urdf written by hand in the mavpin format, for the importer
     test: massless rotors on the base, yawed by 30, 90, 150, -150, -90, -30 degrees;
     eagle_mpc spin_direction -1 (CCW): axis +z, spin 1; +1: axis -z, spin -1.
     speed limits sqrt(0.1 / cf) and sqrt(20.6991 / cf) rad/s. -->
<robot name="hexacopter_by_hand" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <link name="base">
    <inertial><origin xyz="0 0 0.01"/><mass value="1.52"/>
      <inertia ixx="0.0347" ixy="0" ixz="0" iyy="0.0458" iyz="0" izz="0.0789"/></inertial>
  </link>
  <mavpin:rotor name="h0" link="base" xyz="0.1602147 0.0925 0" rpy="0 0 0.5235987755982988"
                axis="0 0 1" spin="1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
  <mavpin:rotor name="h1" link="base" xyz="0.0 0.185 0" rpy="0 0 1.5707963267948966"
                axis="0 0 -1" spin="-1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
  <mavpin:rotor name="h2" link="base" xyz="-0.1602147 0.0925 0" rpy="0 0 2.6179938779914944"
                axis="0 0 1" spin="1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
  <mavpin:rotor name="h3" link="base" xyz="-0.1602147 -0.0925 0" rpy="0 0 -2.6179938779914944"
                axis="0 0 -1" spin="-1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
  <mavpin:rotor name="h4" link="base" xyz="0.0 -0.185 0" rpy="0 0 -1.5707963267948966"
                axis="0 0 1" spin="1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
  <mavpin:rotor name="h5" link="base" xyz="0.1602147 -0.0925 0" rpy="0 0 -0.5235987755982988"
                axis="0 0 -1" spin="-1" k_thrust="4.138394792004922e-06" k_drag="6.991478005829954e-08"
                speed_min="155.44760692089488" speed_max="2236.4529803557607"/>
</robot>
