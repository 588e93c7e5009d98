# The bench station: R2 welded on its stanchion under Earth gravity, nothing to touch. The
# cost bench (`r2-sim bench`), the fault campaign (`r2-sim faults`) and the golden trace
# (tests/golden_trace.py) run on it; its own file so that editing an experiment's config
# cannot move the golden trace. `bench_config(variant)` swaps the variant (other variants
# start at the model's default angles). Schema: r2_drake.station.config.StationConfig.
name: bench
plant:
  multibody:                # Drake's MultibodyPlantConfig
    time_step: 0.0002       # s, 5 kHz: the drivers' tick
    discrete_contact_approximation: sap
robodyn_period: 0.02        # s, 50 Hz brainstem
robot:
  variant: no_hands         # hands welded relaxed
  base_frame: r2/robot_base
  floating: false
  stanchion_pose: [0.0, 0.0, 1.5, 0.0, 3.141592653589793, 3.141592653589793]  # upright
  gravity: earth
  initial_grasp: ""
  initial_posture:          # rad (interact.yaml's start); unnamed joints 0 (legs hang)
    r2/left_arm/joint1: -1.5      # upper arm down
    r2/left_arm/joint2: -1.3
    r2/left_arm/joint3: -1.57     # elbow bent 90 deg: forearm forward
    r2/right_arm/joint1: -1.5
    r2/right_arm/joint2: 1.57
    r2/right_arm/joint3: -0.5
world:
  handrails: []
  seat_track: []
  panel_size: [3.0, 2.0]
dynamics_targets:
  natural_frequency: 20.0   # rad/s: stiff, tracks (paper IV-A)
  damping_ratio: 1.2
  torque_limit: 15.0        # N m, feedback only, every joint: a person can stop any limb
  gravity_scale: 1.0        # gravity compensation on (arms, waist, the hanging legs)
trajectory_manager:
  generator: trapezoid
  v_max: [0.5]              # rad/s: a safe speed next to a person
  a_max: [1.0]              # rad/s^2
  release_v_max: [2.0]      # rad/s: the rapid release of the replan
  release_a_max: [8.0]      # rad/s^2
trajectory_monitor:
  scale: 1.0                # the paper's deviation scaling factor
  residual_ratio: 0.5       # the torque-residual detector, as in interact.yaml
  residual_limbs: [r2/waist, r2/left_arm, r2/right_arm]
