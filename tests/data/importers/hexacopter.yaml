# A 370 mm hexacopter written for the mavpin importer tests after the schema of eagle_mpc's
# platform files (yaml/<vehicle>/platform/<vehicle>.yaml, MultiCopterBaseParams::autoSetup):
# rotor poses in the base link frame, quaternions x, y, z, w; spin_direction -1 = CCW.
platform:
  cf: 4.138394792004922e-06
  cm: 6.991478005829954e-08
  max_thrust: 20.6991
  min_thrust: 0.1
  base_link_name: "hexacopter__base_link"
  n_rotors: 6
  $rotors:
    - translation: [0.1602147, 0.0925, 0.0]
      orientation: [0, 0, 0.258819, 0.965926] # x, y, z, w
      spin_direction: [-1]

    - translation: [0.0, 0.185, 0.0]
      orientation: [0, 0, 0.707107, 0.707107]
      spin_direction: [1]

    - translation: [-0.1602147, 0.0925, 0.0]
      orientation: [0, 0, 0.965926, 0.258819]
      spin_direction: [-1]

    - translation: [-0.1602147, -0.0925, 0.0]
      orientation: [0, 0, 0.965926, -0.258819]
      spin_direction: [1]

    - translation: [0.0, -0.185, 0.0]
      orientation: [0, 0, -0.707107, 0.707107]
      spin_direction: [-1]

    - translation: [0.1602147, -0.0925, 0.0]
      orientation: [0, 0, -0.258819, 0.965926]
      spin_direction: [1]
