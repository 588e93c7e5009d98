"""PositionLoop: the outer loop of the non-series-elastic joints (paper II-C)."""

import numpy as np

from r2_drake import layout
from r2_drake.multiloop.bundle_loop import BundleLoop
from r2_drake.multiloop.config import (
    ActuatorModel,
    PositionLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
    stop_deceleration,
)
from r2_drake.multiloop.kernels import breadcrumb
from r2_drake.multiloop.kernels import position as kernel


class PositionLoop(BundleLoop):
    """Pure position loop producing the velocity command of N rigid (geared) joints.

    .. pydrake_system::

        name: PositionLoop
        input_ports:
        - sensed
        - desired_state
        output_ports:
        - bundle
        - motor_velocity_desired
        - motor_acceleration_desired
        - command_stale

    Replaces the impedance and torque loops on the neck, wrists, fingers and grippers (paper
    II-C: "the torque loop is removed and the outer loop is a pure position loop that
    generates the desired velocity command"); static gains, no RoboDyn impedance parameters.
    Ports: sensed (`layout.sensed`, rigid: 3n) the drivers' signals, of which position
    [rad, joint] = motor_position / gear_ratio; desired_state (2N) = [q_cmd, v_cmd]
    breadcrumbs [rad, rad/s]. Output bundle (`layout.position`), read by the VelocityLoop
    and this loop's update; its named fields (not on the 5 kHz path), MOTOR side:
    motor_velocity_desired [rad/s], motor_acceleration_desired [rad/s^2]; command_stale 1.0
    where the breadcrumbs are too old to extrapolate.

        e       = q_ref - q                       (`kernels.breadcrumb.breadcrumb_reference`)
        w_des   = N (v_ref + kp e + ki I)         v_ref only if velocity_feedforward
        alpha   = N a_ref                         (0 without velocity_feedforward)
        I      += T e                             at each tick

    Period from the config: 0.2 ms on the neck and gripper drivers, 2 ms for the wrists and
    fingers, whose "embedded" loops run on the brainstem. Direct feedthrough (`__init__.py`).
    """

    def __init__(self, configs: list[PositionLoopConfig], actuators: ActuatorModel,
                 deceleration=None):
        super().__init__(common_period(configs, "PositionLoop"))
        n = check_size(actuators, configs, "PositionLoop")
        ki = nonnegative(configs, "ki", "PositionLoop")
        self._any_ki = bool(ki.any())
        feedforward = stack(configs, "velocity_feedforward")
        max_extrapolation = nonnegative(configs, "max_extrapolation", "PositionLoop")
        gear = actuators.gear_ratio
        self._params = layout.table(  # kernels.position.position_law's
            layout.POSITION_PARAMS, max_extrapolation=max_extrapolation,
            kp=nonnegative(configs, "kp", "PositionLoop"), ki=ki,
            velocity_feedforward=feedforward, gear_ratio=gear,
            acceleration_feedforward=gear * feedforward)
        self._max_extrapolation = max_extrapolation.copy()
        self._deceleration = stop_deceleration(deceleration, n, "PositionLoop")
        self._scratch = np.zeros(layout.reference(n).size)  # consumed within one law call

        self._sensed_port = self.DeclareVectorInputPort(
            "sensed", layout.sensed(n, series_elastic=False).size)
        self._desired_state_port = self.DeclareVectorInputPort(
            "desired_state", layout.desired_state(n).size)
        # [breadcrumbs, `layout.POSITION_STATE`: integral of e (n) [rad s]]
        self.DeclareDiscreteState(np.zeros(
            layout.crumbs_size(n) + layout.per_joint(layout.POSITION_STATE, n).size))
        self._declare_update()
        tickets = {self.time_ticket(), self.xd_ticket(), self._sensed_port.ticket(),
                   self._desired_state_port.ticket()}
        ports = self._declare_bundle(layout.position(n), tickets, (
            "motor_velocity_desired", "motor_acceleration_desired", "command_stale"))
        self._motor_velocity_desired_port = ports["motor_velocity_desired"]
        self._motor_acceleration_desired_port = ports["motor_acceleration_desired"]
        self._command_stale_port = ports["command_stale"]

    def _calc_bundle(self, context, out):
        state = context.get_discrete_state_vector().value()
        breadcrumb.breadcrumb_reference(state, self._desired_state_port.Eval(context),
                                        context.get_time(), self._max_extrapolation,
                                        self._deceleration, self._scratch, 0)
        kernel.position_law(self._params, self._sensed_port.Eval(context), state,
                            self._any_ki, self._scratch, out.get_mutable_value())

    def _update(self, context, state):
        kernel.position_update(self._bundle_port.Eval(context), self._period,
                               state.get_mutable_discrete_state().get_mutable_value(0))

    def get_sensed_input_port(self):
        return self._sensed_port

    def get_desired_state_input_port(self):
        return self._desired_state_port

    def get_motor_velocity_desired_output_port(self):
        return self._motor_velocity_desired_port

    def get_motor_acceleration_desired_output_port(self):
        return self._motor_acceleration_desired_port

    def get_command_stale_output_port(self):
        return self._command_stale_port
