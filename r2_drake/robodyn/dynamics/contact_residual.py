"""ContactResidual: the joint torque the rigid model cannot explain, from the torque sensors.

.. pydrake_system::

    name: ContactResidual
    input_ports:
    - torque_measured
    - velocity_measured
    - feedforward_torque
    - gravity_torque
    - mass_matrix
    - acceleration_command
    output_ports:
    - residual

Why: the paper's monitor sees an obstacle only once the position error has grown to
|e| k scale > tau_lim, which at a slow, stiff approach takes several RoboDyn cycles while the
arm keeps pushing. A series-elastic joint measures its own torque (spring deflection times
stiffness), so RoboDyn can compare it at every tick with what its rigid model expects for the
motion the link actually made; what is left is the torque of an unmodelled contact.

Over the tick interval [t_k - T, t_k] (the discrete momentum balance of the links; <x> the
mean of x at the interval's two ends), for the series-elastic joints S together:

    a          = (v(t_k) - v(t_k - T)) / T              the links' mean acceleration, measured
    expected   = [tau_ff + tau_g](t_k - T) + M_SS (a - <a_cmd>)
    residual   = <tau_measured> - expected               ~ minus the external joint torque

tau_ff, tau_g and M_SS are InverseDynamics' feedforward, gravity torque and the series-elastic
block of its mass matrix M(q) (the model's expected torque for the commanded motion), a_cmd
the manager's acceleration. The torques are the ones sent at the interval's start, which the
drives held over it: Inverse Dynamics evaluates them at the middle of that hold, so they
already stand for the interval (the mean of both ends would be half a period ahead). The
M_SS term corrects the model for the acceleration the links really had. The whole block,
not its diagonal: when one joint lags its command, the others' springs carry the coupling
M_ij (a_j - a_cmd_j) too (a 0.9 rad shoulder move in 2 s on the interact
station left 18 N m of it on the waist with the diagonal alone, no contact). The means match
the torques to the mean acceleration: at the start of a motion the feedback ramps within a
tick, and its end sample alone would read as a contact. The output is direct feedthrough of
the inputs and of the values held at the last tick, so a 50 Hz consumer reads the current
residual at the tick (meaningful only at the ticks); before the first tick has held them it
is 0 (nothing to compare yet; at t = 0 the springs may not yet carry the load). All ports: n
joints, the series-elastic order (`mass_matrix` n x n, row-major); torques N m, velocities
rad/s, accelerations rad/s^2, inertia kg m^2.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from r2_drake.robodyn.validation import require_positive


class ContactResidual(LeafSystem):
    def __init__(self, n: int, period: float):
        super().__init__()
        require_positive("period", period)
        self._n, self._period = n, period
        port = self.DeclareVectorInputPort
        self._torque = port("torque_measured", n)
        self._velocity = port("velocity_measured", n)
        self._feedforward = port("feedforward_torque", n)
        self._gravity = port("gravity_torque", n)
        self._mass = port("mass_matrix", n * n)
        self._acceleration = port("acceleration_command", n)
        # At the last tick: [v, tau_measured, tau_ff + tau_g, a_cmd] (n each), 1 once held
        self._state = self.DeclareDiscreteState(np.zeros(4 * n + 1))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self._residual = self.DeclareVectorOutputPort("residual", n, self._calc)

    def _now(self, context) -> np.ndarray:
        return np.concatenate([
            self._velocity.Eval(context), self._torque.Eval(context),
            self._feedforward.Eval(context) + self._gravity.Eval(context),
            self._acceleration.Eval(context)])

    def _calc(self, context, out):
        n, held = self._n, context.get_discrete_state(self._state).value()
        if not held[4 * n]:
            out.SetFromVector(np.zeros(n))
            return
        # The model torque is the one held over the interval (centred on it): the ports'
        # present feedforward and gravity are not needed here.
        v_before, tau_before, model, a_cmd_before = held[:4 * n].reshape(4, n)
        a = (self._velocity.Eval(context) - v_before) / self._period
        tau = 0.5 * (self._torque.Eval(context) + tau_before)
        a_cmd = 0.5 * (self._acceleration.Eval(context) + a_cmd_before)
        mass = self._mass.Eval(context).reshape(n, n)
        out.SetFromVector(tau - model - mass @ (a - a_cmd))

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.append(self._now(context), 1.0))

    def get_torque_measured_input_port(self):
        return self._torque

    def get_velocity_measured_input_port(self):
        return self._velocity

    def get_feedforward_torque_input_port(self):
        return self._feedforward

    def get_gravity_torque_input_port(self):
        return self._gravity

    def get_mass_matrix_input_port(self):
        return self._mass

    def get_acceleration_command_input_port(self):
        return self._acceleration

    def get_residual_output_port(self):
        return self._residual
