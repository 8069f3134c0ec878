<?xml version="1.0"?>
<!-- The body of a 370 mm hexacopter for the eagle_mpc importer test: an eagle_mpc platform file
     names this base link; mass and inertia are here (the rotors are massless). -->
<robot name="hexacopter">
  <link name="hexacopter__base_link">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="1.52"/>
      <inertia ixx="0.0347" ixy="0" ixz="0" iyy="0.0458" iyz="0" izz="0.0789"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.185" length="0.04"/></geometry>
    </visual>
  </link>
</robot>
