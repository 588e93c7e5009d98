# Monte Carlo robustness of a one-step climb of the whole robot (climb.yaml; reach, visual
# servo, grasp, base switch): 20 seeded runs with the plant's friction off the controllers'
# belief by up to +-30 %, a sensor-noise seed each (the drives' sensors and the end-effector
# camera's frames), at the joint bench's sensor noise levels (diagrams/joint_bench.yaml),
# and a payload of 0 to 85 kg in the backpack (215.5 to about 300 kg in all, the paper's
# "nearly 300 kg robot", IV-A; in the plant only, unknown to the controllers:
# r2_drake/model/payload.py; ARGOS carries it, as it carries whatever hangs from it). The
# grasp-error distribution is the grasp_position_error_m column (its max and mean in the report); over the campaign: no
# feedback-limit excess, no hardstop crossing, no NaN (definitions:
# r2_drake/experiments/safety_counts.py).
# Schema: r2_drake.sweep.spec.SweepSpec. Run: r2-sim sweep robustness.yaml --out out_robust
experiment: climb
config: climb.yaml
args: {steps: 1, end_time: 80.0}
grid:                          # one value each: the noise and payload place every run has
  plant.sensors.motor_velocity_noise: [0.02]        # rad/s
  plant.sensors.link_position_resolution: [2.4e-5]  # rad
  plant.sensors.link_velocity_noise: [1.0e-3]       # rad/s
  plant.sensors.deflection_resolution: [1.2e-5]     # rad
  plant.sensors.phase_current_resolution: [0.01]    # A
  plant.sensors.phase_current_noise: [0.02]         # A
  robot.payload.frame: [r2/backpack]
  robot.payload.size: [[0.4, 0.3, 0.3]]             # m, a box at the backpack origin
random:
  samples: 20
  seed: 12
  uniform:
    plant.electrics.coulomb_friction_scale: [0.7, 1.3]
    plant.electrics.viscous_friction_scale: [0.7, 1.3]
    robot.payload.mass: [0.0, 85.0]                 # kg
  integers:
    plant.sensors.seed: [0, 1000000]
report:                        # over the campaign
  - {name: max_grasp_error_m, metric: grasp_position_error_m, stat: max, unit: m}
  - {name: mean_grasp_error_m, metric: grasp_position_error_m, stat: mean, unit: m}
  - {name: runs_without_a_grasp, metric: max_grasp_position_error_m, stat: nonfinite,
     at_most: 0}
  - {name: nonfinite_torque_steps, metric: max_torque_command_step_nm, stat: nonfinite,
     at_most: 0}
  - {name: feedback_limit_excesses, metric: feedback_limit_excesses, stat: max, at_most: 0}
  - {name: hardstop_crossings, metric: hardstop_crossings, stat: max, at_most: 0}
  - {name: nonfinite_values, metric: nonfinite_values, stat: max, at_most: 0}
  - {name: failed_runs, stat: failed, at_most: 0}
