# Draw: path error against the commanded natural frequency and the feedback torque limit
# (9 one-lap runs). Schema: r2_drake.sweep.spec.SweepSpec.
# Run: r2-sim sweep draw_gains.yaml --out out_gains
experiment: draw
config: draw.yaml
args: {laps: 1}
grid:
  dynamics_targets.natural_frequency: [10.0, 20.0, 40.0]   # rad/s
  dynamics_targets.torque_limit: [15.0, 30.0, 60.0]        # N m
report:
  - {name: best_rms_path_error_m, metric: rms_path_error_m, stat: min, unit: m}
  - {name: worst_rms_path_error_m, metric: rms_path_error_m, stat: max, unit: m}
  - {name: failed_runs, stat: failed, at_most: 0}
