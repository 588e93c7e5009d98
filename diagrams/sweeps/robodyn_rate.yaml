# Draw at 500, 250, 100 and 50 Hz RoboDyn (paper IV-B: 50 Hz shows "no noticeable
# degradation"). Compare rms_path_error_m of the 0.02 s row with the 0.002 s row (target: 50 Hz
# / 500 Hz <= 1.1) in results.csv; the plot is plots/robodyn_period.png.
# Schema: r2_drake.sweep.spec.SweepSpec. Run: r2-sim sweep robodyn_rate.yaml --out out_rate
experiment: draw
config: draw.yaml
args: {laps: 1}
grid:
  robodyn_period: [0.02, 0.01, 0.004, 0.002]   # s: 50, 100, 250, 500 Hz
