# The joint bench (`r2-sim joint-bench`). Schema: r2_drake.joint_bench.config.JointBenchConfig
# (units in its field comments). Reasons for the plant values: models/README.md,
# "Plant electrics and sensors".
plant:
  electrics:
    period: 0.0002                # s, = the plant step and the 5 kHz drivers' tick
    coulomb_friction_scale: 1.2   # the plant has 20 % more Coulomb friction than believed
    viscous_friction_scale: 1.2   # and 20 % more viscous friction
    coulomb_velocity_scale: 1.0   # rad/s motor side (the controller smooths over 2 rad/s)
  sensors:
    period: 0.0002
    seed: 1
    encoder_quantised: true
    motor_velocity_noise: 0.02        # rad/s, motor side
    link_position_resolution: 2.4e-5  # rad, 18-bit absolute link encoder
    link_position_noise: 0.0
    link_velocity_noise: 1.0e-3       # rad/s
    deflection_resolution: 1.2e-5     # rad, 19-bit deflection encoder (0.07 N m on a leg)
    deflection_noise: 0.0
    phase_current_resolution: 0.01    # A, 12-bit ADC over +-20 A
    phase_current_noise: 0.02         # A
targets:
  current_rise_time: 0.001        # s
  current_overshoot_pct: 10.0     # %
  friction_error_ratio: 0.5       # friction's part of the velocity error, with / without friction ff
settle: 0.3
current_step_fraction: 0.25
current_window: 0.01
velocity_amplitude_fraction: 0.1
velocity_frequency: 1.0
velocity_duration: 1.0
natural_frequency: 1.5
hold_damping_ratio: 0.7
step_damping_ratio: 0.4
sweep_start: 2.0
sweep_stop: 500.0
sweep_duration: 2.0
sweep_amplitude_fraction: 0.05
stiffness_deflection: 0.05
stiffness_hold: 1.2
step_size: 0.05
step_duration: 1.2
limit_torque_fraction: 0.2
hardstop_start_offset: 0.3
hardstop_command_offset: 0.2
hardstop_duration: 1.2
latency_impulse_fraction: 0.05
position_step: 0.1
position_duration: 1.0
