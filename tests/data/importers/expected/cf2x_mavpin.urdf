<?xml version="1.0"?>
<!-- cf2x.urdf written by hand in the mavpin format, for the importer test.
     k_thrust = 3.16e-10 N/RPM^2 * (60/(2 pi))^2, k_drag = 7.94e-12 N m/RPM^2 * (60/(2 pi))^2;
     speed_max = sqrt(2.25 * 9.8 * 0.027 / (4 * 3.16e-10)) RPM in rad/s; gravity 9.8 (gym-pybullet-drones).
     Rotors 0 and 2 turn about +z, 1 and 3 about -z (yaw torque -t0 + t1 - t2 + t3). -->
<robot name="cf2x_by_hand" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <link name="body">
    <inertial>
      <mass value="0.027"/>
      <inertia ixx="1.4e-5" ixy="0" ixz="0" iyy="1.4e-5" iyz="0" izz="2.17e-5"/>
    </inertial>
  </link>
  <mavpin:vehicle gravity="9.8"/>
  <mavpin:rotor name="r0" link="body" xyz=" 0.028  0.028 0" axis="0 0 1"  spin="1"
                k_thrust="2.8815744627880866e-08" k_drag="7.240411783081459e-10" speed_max="2272.6955415934985"/>
  <mavpin:rotor name="r1" link="body" xyz="-0.028  0.028 0" axis="0 0 -1" spin="-1"
                k_thrust="2.8815744627880866e-08" k_drag="7.240411783081459e-10" speed_max="2272.6955415934985"/>
  <mavpin:rotor name="r2" link="body" xyz="-0.028 -0.028 0" axis="0 0 1"  spin="1"
                k_thrust="2.8815744627880866e-08" k_drag="7.240411783081459e-10" speed_max="2272.6955415934985"/>
  <mavpin:rotor name="r3" link="body" xyz=" 0.028 -0.028 0" axis="0 0 -1" spin="-1"
                k_thrust="2.8815744627880866e-08" k_drag="7.240411783081459e-10" speed_max="2272.6955415934985"/>
</robot>
