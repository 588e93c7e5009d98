# Human interaction (paper IV-C): R2 on its stanchion, the left arm sweeps its hand sideways
# (upper arm down, forearm forward, shoulder rotation r2/left_arm/joint2 from -1.3 to -2.0
# rad), a person's forearm (the `obstacle`) moves into the hand's path and stays. Schema:
# r2_drake.station.config.StationConfig. Assumed values: models/README.md, "Interact
# experiment". Run: r2-sim interact --out DIR
name: r2_interact
plant:
  multibody:                # Drake's MultibodyPlantConfig
    time_step: 0.0002       # s, 5 kHz: the drivers' tick
    discrete_contact_approximation: sap
robodyn_period: 0.02        # s, 50 Hz brainstem
robot:
  variant: no_hands         # arms needed; hands welded relaxed (the full hands add 24
                            # finger drives at 500 Hz and nothing this experiment uses)
  base_frame: r2/robot_base
  floating: false
  stanchion_pose: [0.0, 0.0, 1.5, 0.0, 3.141592653589793, 3.141592653589793]  # upright
  gravity: earth
  initial_grasp: ""
  initial_posture:          # rad; unnamed joints 0 (legs hang straight)
    r2/left_arm/joint1: -1.5      # upper arm down
    r2/left_arm/joint2: -1.3      # start of the sweep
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
  # The torque-residual detector (RoboDyn's ContactResidual: spring torque against the
  # model's expected torque): replan when |residual| > 0.5 x torque_limit = 7.5 N m, a
  # contact taking half the feedback's budget. Fault-free, on the waist and arms, it stays
  # under 0.05 x the limit in this run's sweep before the touch and 0.12 x over a free 0.9 rad
  # shoulder move (models/README.md, "Interact experiment").
  residual_ratio: 0.5
  # It watches the arms and the waist, the limbs this experiment moves near the person.
  # (It left the legs out while they limit-cycled after any leg move, 72 Hz at +-15 N m;
  # that ended with the legs' 2000 rad/s velocity loop, multiloop_gains.yaml.)
  residual_limbs: [r2/waist, r2/left_arm, r2/right_arm]
obstacle:                   # the person's forearm (r2_drake.model.obstacle.ObstacleConfig)
  name: person_forearm
  radius: 0.04              # m
  length: 0.25              # m, between the hemispherical ends
  mass: 1.5                 # kg
  pose: [0.5, 0.32, 1.647, 0.0, 0.0, 0.0]   # blocking pose: vertical, in the hand's path
  axis: [0.0, 1.0, 0.0]     # travels along world y: in from the robot's left, across the
                            # hand's path, and out the same way (away from the palm face)
  schedule:                 # [t (s), position along axis (m)]: in, stay, out
    - [0.0, 0.4]
    - [0.8, 0.0]
    - [2.0, 0.0]
    - [2.5, 0.4]
  stiffness: 100000.0       # N/m, the person holds their arm where it is
  damping_ratio: 1.0
  contact_stiffness: 40000.0  # N/m, ISO/TS 15066 effective spring constant, lower arm
  contact_dissipation: 2.0  # s/m, Hunt-Crossley (not used by the station's SAP solver)
  contact_relaxation_time: 0.002  # s, SAP's Kelvin-Voigt: c = k tau = 80 N s/m (tissue)
  friction: 0.5
  tap:                      # the person's tap on the back of the hand
    body: r2/left_palm
    point: [0.05, 0.0, 0.0]   # m, palm frame
    force: [0.0, 0.0, -20.0]  # N, peak, world frame (down)
    duration: 0.1             # s, half-sine: impulse 1.27 N s
