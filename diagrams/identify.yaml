# `r2-sim identify`. Schema: r2_drake.identification.run.IdentifyConfig. Reasons:
# models/README.md, "Identification".
coulomb_velocity_scale: 1.0   # rad/s, motor side: the Coulomb law's tanh width (assumed)
filter_cutoff: 150.0          # Hz, the motor fit's zero-phase low-pass (5x the excitation's top)
filter_trim: 0.05             # s, dropped at each end of a filtered segment
