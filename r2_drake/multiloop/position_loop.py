"""PositionLoop: the outer loop of the non-series-elastic joints (paper II-C)."""

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from r2_drake.multiloop import breadcrumbs
from r2_drake.multiloop.config import (
    ActuatorModel,
    PositionLoopConfig,
    check_size,
    common_period,
    nonnegative,
    stack,
)


class PositionLoop(LeafSystem):
    """Pure position loop producing the velocity command of N rigid (geared) joints.

    .. pydrake_system::

        name: PositionLoop
        input_ports:
        - position_measured
        - desired_state
        output_ports:
        - motor_velocity_desired
        - motor_acceleration_desired
        - command_stale

    Replaces the impedance and torque loops on the neck, wrists, fingers and grippers (paper
    II-C: "the torque loop is removed and the outer loop is a pure position loop that
    generates the desired velocity command"); static gains, no RoboDyn impedance parameters.
    Ports: position_measured (N) [rad, joint] = motor_position / gear_ratio; desired_state
    (2N) = [q_cmd, v_cmd] breadcrumbs [rad, rad/s]. Outputs (N, MOTOR side, to the
    VelocityLoop): motor_velocity_desired [rad/s], motor_acceleration_desired [rad/s^2];
    command_stale 1.0 where the breadcrumbs are too old to extrapolate.

        e       = q_ref - q                       (q_ref, v_ref, a_ref: `breadcrumbs.py`)
        w_des   = N (v_ref + kp e + ki I)         v_ref only if velocity_feedforward
        alpha   = N a_ref                         (0 without velocity_feedforward)
        I      += T e                             at each tick

    Period from the config: 0.2 ms on the neck and gripper drivers, 2 ms for the wrists and
    fingers, whose "embedded" loops run on the brainstem. Direct feedthrough (`__init__.py`).
    """

    def __init__(self, configs: list[PositionLoopConfig], actuators: ActuatorModel):
        super().__init__()
        n = check_size(actuators, configs, "PositionLoop")
        self._period = common_period(configs, "PositionLoop")
        self._kp = nonnegative(configs, "kp", "PositionLoop")
        self._ki = nonnegative(configs, "ki", "PositionLoop")
        self._any_ki = bool(self._ki.any())
        self._feedforward = stack(configs, "velocity_feedforward")
        self._crumbs = breadcrumbs.Breadcrumbs(
            nonnegative(configs, "max_extrapolation", "PositionLoop"))
        self._gear = actuators.gear_ratio
        self._gear_feedforward = self._gear * self._feedforward

        self._position_measured_port = self.DeclareVectorInputPort("position_measured", n)
        self._desired_state_port = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._crumbs_index = self.DeclareDiscreteState(breadcrumbs.initial_state(n))
        self._integral_index = self.DeclareDiscreteState(n)  # integral of e [rad s]
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The law once per tick, shared by the outputs and the update.
        self._law = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=AbstractValue.Make(()).Clone, calc=self._calc_law),
            {self.time_ticket(), self.xd_ticket(), self._position_measured_port.ticket(),
             self._desired_state_port.ticket()})
        law = {self._law.ticket()}

        def output(name, item):
            return self.DeclareVectorOutputPort(
                name, n, lambda c, out: out.SetFromVector(self._law.Eval(c)[item]), law)

        self._motor_velocity_desired_port = output("motor_velocity_desired", 0)
        self._motor_acceleration_desired_port = output("motor_acceleration_desired", 1)
        self._command_stale_port = self.DeclareVectorOutputPort(
            "command_stale", n,
            lambda c, out: out.SetFromVector(self._law.Eval(c)[2].astype(float)), law)

    @property
    def period(self) -> float:
        return self._period

    def _calc_law(self, context, value):
        """(w_des, alpha, stale, error, next breadcrumb state) at this tick."""
        xd = context.get_discrete_state()
        q_ref, v_ref, a_ref, stale, crumbs_next = self._crumbs.reference(
            xd.value(self._crumbs_index), self._desired_state_port.Eval(context),
            context.get_time())
        error = q_ref - self._position_measured_port.Eval(context)
        rate = self._feedforward * v_ref + self._kp * error
        if self._any_ki:  # else k_i I = 0
            rate = rate + self._ki * xd.value(self._integral_index)
        value.set_value((self._gear * rate, self._gear_feedforward * a_ref, stale, error,
                         crumbs_next))

    def _update(self, context, discrete_state):
        # discrete_state starts as a copy of the context's: write only what changes.
        _, _, _, error, crumbs_next = self._law.Eval(context)
        if crumbs_next is not None:
            discrete_state.set_value(self._crumbs_index, crumbs_next)
        discrete_state.set_value(self._integral_index,
                                 discrete_state.value(self._integral_index)
                                 + self._period * error)

    def get_position_measured_input_port(self):
        return self._position_measured_port

    def get_desired_state_input_port(self):
        return self._desired_state_port

    def get_motor_velocity_desired_output_port(self):
        return self._motor_velocity_desired_port

    def get_motor_acceleration_desired_output_port(self):
        return self._motor_acceleration_desired_port

    def get_command_stale_output_port(self):
        return self._command_stale_port
