# Line drawing (paper IV-B): R2's legs on the stanchion, the left leg holding a pen, drawing a
# rectangle on a vertical whiteboard in front of it, stiff yet weak (torque-limited) so that a
# person could stop it. Schema: r2_drake.station.StationConfig. The rectangle, press depth
# and targets: r2_drake.experiments.draw_params.DrawParams. Assumptions: models/README.md, "Draw
# experiment".
name: r2_draw
plant:
  multibody:                # Drake's MultibodyPlantConfig
    time_step: 0.0002       # s, 5 kHz: the drivers' tick
    discrete_contact_approximation: sap
robodyn_period: 0.02        # s, 50 Hz brainstem
multiloop_gains: multiloop_gains.yaml   # impedance integrator on for the legs
robot:
  variant: legs
  base_frame: r2/robot_base
  floating: false
  stanchion_pose: [0.0, 0.0, 1.5, 0.0, 3.141592653589793, 3.141592653589793]  # upright
  gravity: earth
  initial_grasp: ""
  pen_gripper: r2/left_leg/gripper/tip
  # Link angles (rad): the pen 3 cm in front of the board centre, pointing at it (+x world),
  # knee and ankle bent (far from the straight-leg singularity); solved offline by IK.
  initial_posture:
    r2/left_leg/joint0: 0.5716
    r2/left_leg/joint1: -0.7124
    r2/left_leg/joint2: 1.2501
    r2/left_leg/joint3: 1.3340
    r2/left_leg/joint4: 1.8389
    r2/left_leg/joint5: 1.7993
    r2/left_leg/joint6: 0.0
world:
  handrails: []
  seat_track: []
  panel_size: []
  # Face 0.40 m in front of the stanchion, centre at 0.70 m height in line with the left hip;
  # face normal toward the robot (-x world); face x is world up, face y is world y.
  whiteboard: [0.40, 0.25, 0.70, 0.0, -1.5707963267948966, 0.0]
# The pen's press is a force Inverse Dynamics feeds forward at the gripper (the draw
# supervisor sets it), not a position error the board blocks.
inverse_dynamics:
  contact_frame: r2/left_leg/gripper/tip
dynamics_targets:
  natural_frequency: 20.0   # rad/s: the paper's stiff setting
  damping_ratio: 1.2
  torque_limit: 30.0        # N m: weak, on every leg joint (feedback only)
  gravity_scale: 1.0        # gravity compensation on
desired_dynamics:
  min_damping: [2.0]        # N m s/rad
  # No damping cap: the damping sized on M_jj (about 300 N m s/rad on left joint0 at wn 20)
  # is rendered since the leg drives' velocity loop runs at 2000 rad/s
  # (diagrams/multiloop_gains.yaml); at 400 rad/s both legs oscillated at 60-100 Hz and a cap
  # of 40 held them, at the cost of a left joint0 stiffness of about 45 N m/rad (eq. 3).
  # N m/rad: half the leg spring's 6000. An SEA rendering a stiffness above its spring's is
  # not passive (the paper's "stability safety check").
  max_stiffness: [3000.0]
trajectory_manager:
  generator: trapezoid
  v_max_linear: 0.1         # m/s per axis: drawing speed
  a_max_linear: 0.2         # m/s^2
