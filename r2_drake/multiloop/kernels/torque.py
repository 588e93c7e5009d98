"""The series-elastic TorqueLoop's law and update, compiled."""

from r2_drake import layout
from r2_drake.layout import IMPEDANCE, SENSED, TORQUE
from r2_drake.layout import TORQUE_PARAMS as P
from r2_drake.layout import TORQUE_STATE as S
from r2_drake.multiloop.kernels import JIT


@JIT
def torque_law(p, command, sensed, state, out):
    """TorqueLoop. p rows (`layout.TORQUE_PARAMS`): stiffness k_s, rate_feedforward (1/0),
    rate_gain (the torque rate's), kp / k_s, ki / k_s, gear_ratio, acceleration_feedforward
    (gear, or 0). state: `layout.TORQUE_STATE` = [I, tau_des[k-1]]; command: the
    ImpedanceLoop's bundle; out: `layout.torque`."""
    n = p.shape[1]
    for i in range(n):
        tau_des = command[IMPEDANCE.torque_desired * n + i]
        integral = state[S.integral * n + i]
        error = tau_des - p[P.stiffness, i] * sensed[SENSED.spring_deflection * n + i]
        link_rate = (p[P.rate_feedforward, i] * sensed[SENSED.velocity * n + i]
                     + p[P.rate_gain, i] * (tau_des - state[S.previous_command * n + i]))
        out[TORQUE.motor_velocity_desired * n + i] = p[P.gear_ratio, i] * (
            link_rate + p[P.kp, i] * error + p[P.ki, i] * integral)
        out[TORQUE.motor_acceleration_desired * n + i] = \
            p[P.acceleration_feedforward, i] * command[IMPEDANCE.acceleration_desired * n + i]
        out[TORQUE.error * n + i] = error
        out[TORQUE.torque_desired * n + i] = tau_des


@JIT
def torque_update(bundle, period, state):
    n = state.size // len(S)
    for i in range(n):
        integral = S.integral * n + i
        state[integral] = state[integral] + period * bundle[TORQUE.error * n + i]
        state[S.previous_command * n + i] = bundle[TORQUE.torque_desired * n + i]


layout.recompile_if_stale(globals(), JIT(lambda: layout.FINGERPRINT))
