# climb.yaml on a run of handrails that turns, steps sideways and rises (ISS handrails are not
# laid in a line). ARGOS simulated-microgravity climbing (paper IV-A): the whole robot,
# its upper body held in a stowed posture by its own drives while the legs climb; ARGOS
# carries it at its centre of mass. The legs alone: climb_legs.yaml.
# Schema: r2_drake.station.StationConfig.
name: r2_climb_turning
plant:
  multibody:                # Drake's MultibodyPlantConfig
    time_step: 0.0002       # s, 5 kHz: the drivers' tick
    discrete_contact_approximation: sap
robodyn_period: 0.02        # s, 50 Hz brainstem
robot:
  variant: no_hands
  base_frame: r2/left_leg/gripper/tip
  floating: true
  gravity: argos
  initial_posture:          # rad, the upper body stowed; the legs' posture is the climb's
    r2/left_arm/joint1: -1.5      # upper arms down beside the torso
    r2/left_arm/joint2: -1.57
    r2/left_arm/joint3: -0.5      # elbows a little bent
    r2/right_arm/joint1: -1.5
    r2/right_arm/joint2: 1.57
    r2/right_arm/joint3: -0.5
  initial_grasp: handrail_0
world:
  handrails:                # [x, y, z, yaw]: a run that turns (0.3 rad, then 0.3 more), steps
    - [0.0, 0.0, 0.0, 0.0]  # sideways and up (15 cm, 4 cm), 0.55-0.6 m apart
    - [0.58, 0.05, 0.02, 0.3]
    - [1.10, 0.20, 0.04, 0.6]
    - [1.55, 0.45, 0.05, 0.6]
  seat_track: [0.9, 0.7, 0.0, 0.0]
  panel_size: [3.2, 2.0]
dynamics_targets:          # every limb's at the start; the climb script sets the legs'
  natural_frequency: 20.0   # rad/s (stiff)
  damping_ratio: 1.2
  torque_limit: 40.0        # N m: the upper body's feedback (the climb sets the legs')
  # Under ARGOS each limb still feels its own weight about the body: the stowed arms and the
  # waist are gravity-compensated (the climb sets the legs').
  gravity_scale: 1.0
trajectory_manager:
  generator: trapezoid
  v_max: [1.0]              # rad/s, the legs' velocity limit
  a_max: [2.0]              # rad/s^2
  v_max_linear: 0.3         # m/s
  a_max_linear: 0.5         # m/s^2
  v_max_quaternion: 0.25
  a_max_quaternion: 0.5
  ik:
    # rad: planned postures 0.05 rad inside every joint's range and the ankle pitch (joint5)
    # 0.4 rad or more from the ankle's aligned rolls, as in climb.yaml (its comments say why;
    # models/README.md, "Climb planning limits")
    limit_margin: 0.05
    planning_limits:
      r2/left_leg/joint5: [0.4, 2.68781]
      r2/right_leg/joint5: [0.4, 2.68781]
inverse_dynamics:
  # ARGOS carries the weight through the centre of mass: gravity torques of the model rooted
  # at the body (r2_drake.robodyn.dynamics.inverse_dynamics, "Offloaded robot").
  gravity_root: r2/robot_base
desired_dynamics:
  min_damping: [2.0]        # N m s/rad
  # N m s/rad: the base leg carries the whole robot, and the damping sized on its M_jj
  # (2 zeta sqrt(k m), k at max_stiffness) reaches 915 on left joint2, more than the leg drives
  # render (their 2000 rad/s velocity loop held up to about 630 on the legs alone): the hold
  # oscillated from 1.2 s on (1433 feedback-limit excesses, a 3.6 mm grasp on one step,
  # measured). Capped at 700 (equation (3) lowers that joint's stiffness to keep zeta): 0
  # excesses, 0.27 mm. The upper body's own damping is set low by the climb (upper_body).
  max_damping: [700.0]
  # N m/rad: half the leg spring's 6000. An SEA rendering a stiffness above its spring's is
  # not passive (it chatters against the torque limit); the paper's "stability safety check".
  max_stiffness: [3000.0]
trajectory_monitor:
  # |e| k scale > torque_limit replans: 0.5 lets a moving joint lag twice as far as the
  # point where its feedback saturates before the monitor calls it an obstacle.
  scale: 0.5
