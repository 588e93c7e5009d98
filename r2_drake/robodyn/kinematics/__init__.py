"""RoboDyn's kinematic half (paper III-A): the Trajectory Manager, which turns goals into
synchronised joint trajectories (`manager`, `goals`, `motion`, `records`), the
Trajectory Monitor, which queues the goals and watches tracking deviation and replans
(`monitor`, `goal_queue`, `deviation_check`, `release`, `fault_stop`), the multi-node
Jacobian pseudo-inverse IK (`inverse_kinematics`), and the pure trajectory generators they
sample (`generators`)."""
