# ARGOS simulated-microgravity climbing (paper IV-A) with the legs alone (pelvis and legs,
# 73.9 kg), for comparison with the whole robot (climb.yaml).
# Schema: r2_drake.station.StationConfig. Run: r2-sim climb --config climb_legs.yaml
name: r2_climb_legs
plant:
  multibody:                # Drake's MultibodyPlantConfig
    time_step: 0.0002       # s, 5 kHz: the drivers' tick
    discrete_contact_approximation: sap
robodyn_period: 0.02        # s, 50 Hz brainstem
robot:
  variant: legs
  base_frame: r2/left_leg/gripper/tip
  floating: true
  gravity: argos
  initial_grasp: handrail_0
world:
  handrails:                # [x, y, z, yaw]: a straight run, 0.6 m apart
    - [0.0, 0.0, 0.0, 0.0]
    - [0.6, 0.0, 0.0, 0.0]
    - [1.2, 0.0, 0.0, 0.0]
    - [1.8, 0.0, 0.0, 0.0]
  seat_track: [0.9, 0.7, 0.0, 0.0]
  panel_size: [3.2, 2.0]
dynamics_targets:
  natural_frequency: 20.0   # rad/s (stiff)
  damping_ratio: 1.2
  torque_limit: 20.0        # N m (the climb script makes the base leg strong)
  gravity_scale: 0.0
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
  # No damping cap: the leg drives render the damping sized on M_jj (up to about 630 N m
  # s/rad here once the stiffness is capped: 2 zeta sqrt(k m)) since their velocity loop runs
  # at 2000 rad/s (diagrams/multiloop_gains.yaml; models/README.md, "Multi-Loop gains"). At
  # 400 rad/s it chattered at 45-70 Hz and needed a cap of 60, which equation (3) turned into
  # a base-leg stiffness of only 39-107 N m/rad (a 2 mm grasp).
  # N m/rad: half the leg spring's 6000. An SEA rendering a stiffness above its spring's is
  # not passive (it chatters against the torque limit); the paper's "stability safety check".
  max_stiffness: [3000.0]
trajectory_monitor:
  # |e| k scale > torque_limit replans: 0.5 lets a moving joint lag twice as far as the
  # point where its feedback saturates before the monitor calls it an obstacle.
  scale: 0.5
