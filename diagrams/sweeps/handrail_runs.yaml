# The whole robot's three-step climb (climb.yaml) on handrail runs that are not a line (ISS
# handrails are laid where the structure allows): turns of up to 0.5 rad between rails,
# sideways offsets of up to 15 cm from the run's line, steps of up to 5 cm in height, and
# spacings of 0.5 to 0.65 m (between grasp points), each run at one corner of that envelope.
# Every target of the climb holds on each (its own summary.json); over the campaign: no
# feedback-limit excess, no hardstop crossing, no NaN, every grasp within 1 mm.
# Schema: r2_drake.sweep.spec.SweepSpec. Run: r2-sim sweep handrail_runs.yaml --out out_runs
experiment: climb
config: climb.yaml
args: {steps: 3, end_time: 150.0}
grid:
  world.seat_track: [[]]     # no seat track: only the run's rails in the cameras' view
  world.handrails:           # [x, y, z (m), yaw (rad)] of handrail_0..3
    # a left turn of 0.5 rad at handrail_1, 0.55 m apart
    - [[0.0, 0.0, 0.0, 0.0], [0.55, 0.0, 0.0, 0.5], [1.033, 0.264, 0.0, 0.5],
       [1.516, 0.528, 0.0, 0.5]]
    # a right turn of 0.5 rad, 5 cm up at handrail_1 and 5 cm down at handrail_3, 0.6 m apart
    - [[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.05, -0.5], [1.127, -0.288, 0.05, -0.5],
       [1.654, -0.576, 0.0, -0.5]]
    # 15 cm sideways at every rail, alternating, 0.65 m apart, 5 cm up at handrail_2
    - [[0.0, 0.0, 0.0, 0.0], [0.632, 0.15, 0.0, 0.0], [1.264, 0.0, 0.05, 0.0],
       [1.896, 0.15, 0.05, 0.0]]
    # a straight line of rails yawed +0.5, 0, -0.5 rad in turn, 0.5 m apart, 5 cm up
    - [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.5], [1.0, 0.0, 0.05, 0.0],
       [1.5, 0.0, 0.05, -0.5]]
    # all at once: the run turns 0.25 rad a rail and back, rails yawed up to 0.5 rad,
    # 15 cm sideways, 5 cm up and down, 0.65 and 0.5 m apart
    - [[0.0, 0.0, 0.0, 0.0], [0.576, 0.302, 0.05, 0.5], [1.066, 0.399, 0.0, 0.5],
       [1.642, 0.701, 0.05, 0.0]]
    # diagrams/climb_turning.yaml's run: turning 0.3 and 0.3 rad, 15 cm sideways, 5 cm up
    - [[0.0, 0.0, 0.0, 0.0], [0.58, 0.05, 0.02, 0.3], [1.10, 0.20, 0.04, 0.6],
       [1.55, 0.45, 0.05, 0.6]]
report:                        # over the campaign
  - {name: max_grasp_error_m, metric: grasp_position_error_m, stat: max, unit: m,
     at_most: 0.001}
  - {name: runs_without_a_grasp, metric: max_grasp_position_error_m, stat: nonfinite,
     at_most: 0}
  - {name: min_steps_completed, metric: steps_completed, stat: min, at_least: 3}
  - {name: min_reach_after_first_step_m, metric: min_reach_after_first_step_m, stat: min,
     unit: m, at_least: 1.0}
  - {name: max_upper_body_error_rad, metric: max_upper_body_error_rad, stat: max, unit: rad,
     at_most: 0.005}
  - {name: max_torque_command_step_nm, metric: max_torque_command_step_nm, stat: max,
     unit: N m, at_most: 10.0}
  - {name: max_feedback_torque_ratio_first_s, metric: max_feedback_torque_ratio_first_s,
     stat: max, at_most: 0.2}
  - {name: feedback_limit_excesses, metric: feedback_limit_excesses, stat: max, at_most: 0}
  - {name: hardstop_crossings, metric: hardstop_crossings, stat: max, at_most: 0}
  - {name: nonfinite_values, metric: nonfinite_values, stat: max, at_most: 0}
  - {name: failed_runs, stat: failed, at_most: 0}
