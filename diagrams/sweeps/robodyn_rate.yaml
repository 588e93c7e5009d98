# Draw at 500, 250, 100 and 50 Hz RoboDyn (paper IV-B: 50 Hz shows "no noticeable
# degradation"): the report's path-error ratio 50 Hz / 500 Hz (target <= 1.1); the plot is
# plots/robodyn_period.png.
# Schema: r2_drake.sweep.spec.SweepSpec. Run: r2-sim sweep robodyn_rate.yaml --out out_rate
experiment: draw
config: draw.yaml
args: {laps: 1}
grid:
  robodyn_period: [0.02, 0.01, 0.004, 0.002]   # s: 50, 100, 250, 500 Hz
report:                        # DIR/report.json; a missed target: exit status 1
  - name: rms_path_error_50_over_500_hz
    metric: rms_path_error_m
    stat: mean
    where: {robodyn_period: 0.02}
    divide_by: {robodyn_period: 0.002}
    at_most: 1.1
  - {name: failed_runs, stat: failed, at_most: 0}
