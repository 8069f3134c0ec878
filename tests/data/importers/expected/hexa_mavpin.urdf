<?xml version="1.0"?>
<!-- hexa.xacro written by hand in the mavpin format, for the importer test: body 1.6 kg, six
     rotor bodies 0.215 m from the centre every 60 degrees starting at 30 degrees, 0.037 m up,
     each a 0.1 x 0.015 x 0.003 m cuboid of 5 g (I = m (b^2 + c^2) / 12 ...);
     k_drag = 0.016 m * 8.54858e-06 N s^2/rad^2; ccw rotors 0, 2, 4. -->
<robot name="hexa_by_hand" xmlns:mavpin="https://mavpin.readthedocs.io/urdf/1">
  <link name="body">
    <inertial><mass value="1.6"/>
      <inertia ixx="0.0347563" ixy="0" ixz="0" iyy="0.0458929" iyz="0" izz="0.0787"/></inertial>
  </link>
  <link name="p0">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p0_joint" type="continuous">
    <parent link="body"/><child link="p0"/><origin xyz="0.1861954618136543 0.1075 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <link name="p1">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p1_joint" type="continuous">
    <parent link="body"/><child link="p1"/><origin xyz="0 0.215 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <link name="p2">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p2_joint" type="continuous">
    <parent link="body"/><child link="p2"/><origin xyz="-0.1861954618136543 0.1075 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <link name="p3">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p3_joint" type="continuous">
    <parent link="body"/><child link="p3"/><origin xyz="-0.1861954618136543 -0.1075 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <link name="p4">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p4_joint" type="continuous">
    <parent link="body"/><child link="p4"/><origin xyz="0 -0.215 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <link name="p5">
    <inertial><mass value="0.005"/>
      <inertia ixx="9.75e-08" ixy="0" ixz="0" iyy="4.1704166666666675e-06" iyz="0" izz="4.2604166666666675e-06"/></inertial>
  </link>
  <joint name="p5_joint" type="continuous">
    <parent link="body"/><child link="p5"/><origin xyz="0.1861954618136543 -0.1075 0.037"/><axis xyz="0 0 1"/>
  </joint>
  <mavpin:rotor name="p0" joint="p0_joint" direction="1" spin="1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
  <mavpin:rotor name="p1" joint="p1_joint" direction="-1" spin="-1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
  <mavpin:rotor name="p2" joint="p2_joint" direction="1" spin="1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
  <mavpin:rotor name="p3" joint="p3_joint" direction="-1" spin="-1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
  <mavpin:rotor name="p4" joint="p4_joint" direction="1" spin="1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
  <mavpin:rotor name="p5" joint="p5_joint" direction="-1" spin="-1"
                k_thrust="8.54858e-06" k_drag="1.3677728e-07" speed_max="838"/>
</robot>
