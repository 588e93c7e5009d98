"""The TrajectoryMonitor tests' shared set-up: R2's left leg monitored, and one tick of the
monitor alone with every input fixed (`OneTick.check`)."""

import unittest

import numpy as np
from pydrake.systems.analysis import Simulator

from r2_drake.robodyn.kinematics.goals import ManagerProgress
from r2_drake.robodyn.kinematics.manager import TrajectoryManager
from r2_drake.robodyn.kinematics.monitor import TrajectoryMonitor, TrajectoryMonitorParams
from r2_drake.robodyn.rigid_models import build_r2_rigid_models

DT = 0.02  # s
LEG = [f"r2/left_leg/joint{i}" for i in range(7)]
K, TAU, SCALE = 200.0, 10.0, 1.5  # N m/rad, N m, unitless
THRESHOLD = TAU / (K * SCALE)  # rad


def params(**overrides):
    return TrajectoryMonitorParams(scale=SCALE, monitored_joints=LEG, stiffness=[K],
                                   torque_limit=[TAU], **overrides)


class OneTick(unittest.TestCase):
    """The monitor alone on the legs' spec, one tick with fixed inputs."""

    @classmethod
    def setUpClass(cls):
        cls.spec = TrajectoryManager(build_r2_rigid_models("legs")).command_spec()

    def check(self, error, others=None, residual=None, faults=None, **overrides):
        """One tick with LEG[3] `error` past its command (others: the measured positions of
        the rest) and, if given, the `contact_residual` input (N m, LEG order) and the
        drives' `joint_fault` codes."""
        monitor = TrajectoryMonitor(self.spec, params(**overrides))
        simulator = Simulator(monitor)
        context = simulator.get_mutable_context()
        goal_id = monitor.submit_joint_goal(context, {LEG[3]: 1.0})
        request = monitor.status(context).request
        n = len(self.spec.joint_names)
        command = np.zeros(n)
        command[self.spec.joint_names.index(LEG[3])] = 0.5
        monitor.get_trajectory_progress_input_port().FixValue(
            context, ManagerProgress(request.request_id, "running", started=0.0))
        monitor.get_position_command_input_port().FixValue(context, command)
        measured = np.zeros(7) if others is None else np.array(others, dtype=float)
        measured[3] = 0.5 + error
        monitor.get_position_measured_input_port().FixValue(context, measured)
        if residual is not None:
            monitor.get_contact_residual_input_port().FixValue(context, residual)
        if faults is not None:
            monitor.get_joint_fault_input_port().FixValue(context, faults)
        simulator.AdvanceTo(DT)  # one tick (t = 0)
        return monitor, monitor.status(context), goal_id
