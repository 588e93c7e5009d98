# ARGOS simulated-microgravity climbing (paper IV-A). Schema: r2_drake.station.StationConfig.
name: r2_climb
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
inverse_dynamics:
  # ARGOS carries the weight through the centre of mass: gravity torques of the model rooted
  # at the body (r2_drake.robodyn.dynamics.inverse_dynamics, "Offloaded robot").
  gravity_root: r2/robot_base
desired_dynamics:
  min_damping: [2.0]        # N m s/rad
  # N m s/rad. The effective inertia M_jj of a base-leg joint is the whole robot's (up to
  # 23 kg m^2), but neighbouring joints with near-parallel axes form internal modes of only a
  # link's inertia; damping sized on M_jj (about 630 N m s/rad at zeta 1.2 once the stiffness
  # is capped at 3000: 2 zeta sqrt(k m)) is more than the 5 kHz
  # torque loop can render on those modes and the leg chatters (45-70 Hz) against its limit.
  # Capped, equation (3) lowers the stiffness to keep zeta. Measured holding 1 s: cap 100
  # still rings at 68 Hz (torque std 25 N m), cap 60 is steady (0.04 N m, <= 2 mrad rms).
  max_damping: [60.0]
  # N m/rad: half the leg spring's 6000. An SEA rendering a stiffness above its spring's is
  # not passive (it chatters against the torque limit); the paper's "stability safety check".
  max_stiffness: [3000.0]
trajectory_monitor:
  # |e| k scale > torque_limit replans: 0.5 lets a moving joint lag twice as far as the
  # point where its feedback saturates before the monitor calls it an obstacle.
  scale: 0.5
