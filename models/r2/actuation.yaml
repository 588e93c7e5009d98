# Assumed drive-train figures per joint group (the public description has none).
# Every value and its reason: models/README.md, "Actuation". Schema: r2_drake.model.actuation.
flange_mass: 0.001      # kg
flange_inertia: 1.0e-6  # kg m^2
groups:
  leg:
    series_elastic: true
    gear_ratio: 160.0
    rotor_inertia: 6.0e-5
    torque_constant: 0.11
    back_emf_constant: 0.11
    resistance: 0.25
    inductance: 2.5e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.02
    viscous_friction: 2.0e-4
    current_limit: 20.0
    torque_limit: 330.0
    velocity_limit: 1.0
    spring_stiffness: 6000.0
    spring_damping: 2.0
    encoder_counts_per_rev: 4096
  waist:
    series_elastic: true
    gear_ratio: 160.0
    rotor_inertia: 6.0e-5
    torque_constant: 0.11
    back_emf_constant: 0.11
    resistance: 0.25
    inductance: 2.5e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.02
    viscous_friction: 2.0e-4
    current_limit: 20.0
    torque_limit: 330.0
    velocity_limit: 1.0
    spring_stiffness: 10000.0
    spring_damping: 3.0
    encoder_counts_per_rev: 4096
  arm_shoulder:
    series_elastic: true
    gear_ratio: 160.0
    rotor_inertia: 3.0e-5
    torque_constant: 0.07
    back_emf_constant: 0.07
    resistance: 0.5
    inductance: 4.0e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.01
    viscous_friction: 1.0e-4
    current_limit: 15.0
    torque_limit: 150.0
    velocity_limit: 2.0
    spring_stiffness: 3000.0
    spring_damping: 1.0
    encoder_counts_per_rev: 4096
  arm_elbow:
    series_elastic: true
    gear_ratio: 120.0
    rotor_inertia: 1.5e-5
    torque_constant: 0.05
    back_emf_constant: 0.05
    resistance: 0.8
    inductance: 5.0e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.005
    viscous_friction: 5.0e-5
    current_limit: 10.0
    torque_limit: 60.0
    velocity_limit: 2.5
    spring_stiffness: 1500.0
    spring_damping: 0.5
    encoder_counts_per_rev: 4096
  neck:
    gear_ratio: 100.0
    rotor_inertia: 5.0e-6
    torque_constant: 0.03
    back_emf_constant: 0.03
    resistance: 1.5
    inductance: 6.0e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.003
    viscous_friction: 2.0e-5
    current_limit: 5.0
    torque_limit: 12.0
    velocity_limit: 2.0
    encoder_counts_per_rev: 2048
  wrist:
    gear_ratio: 100.0
    rotor_inertia: 2.0e-6
    torque_constant: 0.02
    back_emf_constant: 0.02
    resistance: 2.0
    inductance: 5.0e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.002
    viscous_friction: 1.0e-5
    current_limit: 3.0
    torque_limit: 5.0
    velocity_limit: 3.0
    encoder_counts_per_rev: 2048
  finger:
    gear_ratio: 40.0
    rotor_inertia: 3.0e-7
    torque_constant: 0.01
    back_emf_constant: 0.01
    resistance: 4.0
    inductance: 3.0e-4
    pole_pairs: 2
    bus_voltage: 48.0
    coulomb_friction: 0.0005
    viscous_friction: 2.0e-6
    current_limit: 2.0
    torque_limit: 0.6
    velocity_limit: 5.0
    encoder_counts_per_rev: 1024
  gripper:
    gear_ratio: 100.0
    rotor_inertia: 5.0e-6
    torque_constant: 0.03
    back_emf_constant: 0.03
    resistance: 1.5
    inductance: 5.0e-4
    pole_pairs: 4
    bus_voltage: 48.0
    coulomb_friction: 0.003
    viscous_friction: 2.0e-5
    current_limit: 5.0
    torque_limit: 10.0
    velocity_limit: 2.0
    encoder_counts_per_rev: 2048
members:
  leg: ['r2/(left|right)_leg/joint[0-6]']
  waist: ['r2/waist/joint0']
  arm_shoulder: ['r2/(left|right)_arm/joint[01]']
  arm_elbow: ['r2/(left|right)_arm/joint[234]']
  neck: ['r2/neck/joint[0-2]']
  wrist: ['r2/(left|right)_arm/wrist/(pitch|yaw)']
  finger: ['r2/(left|right)_arm/hand/.*']
  gripper: ['r2/(left|right)_leg/gripper/.*']
