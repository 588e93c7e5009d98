# Multi-Loop start-up gains, limits and periods per joint group.
# Schema: r2_drake.multiloop.config.MultiLoopGains (units in its field comments).
# Tuned against models/r2/actuation.yaml; the rules are in models/README.md, "Multi-Loop gains":
#   current:  deadbeat feedforward (its R a / (1 - a) on i_hat is the proportional action),
#             kp = 0 (more would over-correct), ki = R w_c with w_c = 2000 rad/s
#   velocity: kp = J_m w_v, ki = kp w_v / 4 with w_v = 400 rad/s (150 rad/s at 500 Hz,
#             where ki = 40 kp); the legs 2000 rad/s, with their impedance filter at 10 ms:
#             what it takes to render the damping sized on their whole-robot inertias
#             (models/README.md); above the rule, the neck's kp is 2 x and the gripper's
#             1.5 x J_m w_v (0.004, 0.003), their ki = 100 kp
#   torque:   kp = 80 1/s (below the SEA's motor-side resonance x velocity bandwidth), ki = 10 kp
# Wrists and fingers run at 500 Hz on the brainstem without current sensing (sensorless).
# Drive safety (CurrentLoopConfig; the defaults everywhere, reasons in models/README.md,
# "Multi-Loop gains"): a joint whose measured current vector stays above trip_current_ratio
# (1.2) x its limit for trip_time (0.8 ms), that reads a non-finite input, or (sensor_check,
# on here for the 5 kHz sensed groups) whose motor encoder disagrees with its integrated motor
# speed by speed_tolerance (0.02 rad motor side) or with link position + spring deflection by
# position_tolerance (5e-4 rad), or whose link position disagrees with its integrated link
# speed by position_tolerance, for sensor_time (0.4 ms; integrals leaking over check_window,
# 20 ms), opens its bridge and latches a joint fault; phase currents more than
# plausibility_ratio (0.1) x its limit off the winding model for plausibility_time (0.6 ms)
# make it run sensorless. Torque plausibility (with sensor_check, series-elastic groups): the
# spring torque k_s x deflection against k_t N i minus the modelled friction and rotor
# inertia, low-passed over torque_filter_time (5 ms), off by more than
# torque_tolerance_ratio (0.2) x k_t N current_limit for torque_check_time (2 ms): fault 7,
# bridge open. Command watchdog (impedance/position max_extrapolation, 25 ms: a
# 50 Hz breadcrumb 5 ms overdue): the link is lost, the reference brakes to rest at the
# group's velocity.hardstop_deceleration.
leg:
  impedance: {period: 0.0002, ki: 20.0, integrator_enabled: true, filter_time_constant: 0.01, max_extrapolation: 0.025}
  torque: {period: 0.0002, kp: 80.0, ki: 800.0, rate_feedforward: true, acceleration_feedforward: true}
  velocity: {period: 0.0002, kp: 0.12, ki: 60.0, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 5.0, hardstop_margin: 0.02}
  current: {period: 0.0002, kp: 0.0, ki: 500.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
waist:
  impedance: {period: 0.0002, ki: 20.0, integrator_enabled: true, filter_time_constant: 0.002, max_extrapolation: 0.025}
  torque: {period: 0.0002, kp: 80.0, ki: 800.0, rate_feedforward: true, acceleration_feedforward: true}
  velocity: {period: 0.0002, kp: 0.024, ki: 2.4, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 5.0, hardstop_margin: 0.02}
  current: {period: 0.0002, kp: 0.0, ki: 500.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
arm_shoulder:
  impedance: {period: 0.0002, ki: 10.0, integrator_enabled: false, filter_time_constant: 0.002, max_extrapolation: 0.025}
  torque: {period: 0.0002, kp: 80.0, ki: 800.0, rate_feedforward: true, acceleration_feedforward: true}
  velocity: {period: 0.0002, kp: 0.012, ki: 1.2, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 10.0, hardstop_margin: 0.02}
  current: {period: 0.0002, kp: 0.0, ki: 1000.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
arm_elbow:
  impedance: {period: 0.0002, ki: 10.0, integrator_enabled: false, filter_time_constant: 0.002, max_extrapolation: 0.025}
  torque: {period: 0.0002, kp: 80.0, ki: 800.0, rate_feedforward: true, acceleration_feedforward: true}
  velocity: {period: 0.0002, kp: 0.006, ki: 0.6, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 10.0, hardstop_margin: 0.02}
  current: {period: 0.0002, kp: 0.0, ki: 1600.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
neck:
  position: {period: 0.0002, kp: 40.0, ki: 0.0, velocity_feedforward: true, max_extrapolation: 0.025}
  velocity: {period: 0.0002, kp: 0.004, ki: 0.4, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 10.0, hardstop_margin: 0.02}
  current: {period: 0.0002, kp: 0.0, ki: 3000.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
wrist:
  position: {period: 0.002, kp: 20.0, ki: 0.0, velocity_feedforward: true, max_extrapolation: 0.025}
  velocity: {period: 0.002, kp: 0.0003, ki: 0.012, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 15.0, hardstop_margin: 0.02}
  current: {period: 0.002, kp: 0.0, ki: 0.0, current_feedback: false, electrical_feedforward: true}
finger:
  position: {period: 0.002, kp: 20.0, ki: 0.0, velocity_feedforward: true, max_extrapolation: 0.025}
  velocity: {period: 0.002, kp: 4.5e-5, ki: 0.0018, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 50.0, hardstop_margin: 0.01}
  current: {period: 0.002, kp: 0.0, ki: 0.0, current_feedback: false, electrical_feedforward: true}
gripper:
  position: {period: 0.0002, kp: 40.0, ki: 0.0, velocity_feedforward: true, max_extrapolation: 0.025}
  velocity: {period: 0.0002, kp: 0.003, ki: 0.3, friction_feedforward: true, inertia_feedforward: true, coulomb_smoothing_velocity: 2.0, hardstop_deceleration: 10.0, hardstop_margin: 0.01}
  current: {period: 0.0002, kp: 0.0, ki: 3000.0, current_feedback: true, electrical_feedforward: true, sensor_check: true}
