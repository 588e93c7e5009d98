"""The series-elastic TorqueLoop's law and update, compiled."""

from r2_drake.multiloop.kernels import JIT


@JIT
def torque_law(p, command, sensed, state, out):
    """TorqueLoop. p rows: 0 k_s, 1 rate feedforward, 2 torque-rate gain, 3 kp / k_s,
    4 ki / k_s, 5 gear, 6 gear * acceleration feedforward. state = [I, tau_des[k-1]];
    out: `layout.torque`."""
    n = p.shape[1]
    for i in range(n):
        tau_des = command[i]
        error = tau_des - p[0, i] * sensed[3 * n + i]
        link_rate = p[1, i] * sensed[2 * n + i] + p[2, i] * (tau_des - state[n + i])
        out[i] = p[5, i] * (link_rate + p[3, i] * error + p[4, i] * state[i])
        out[n + i] = p[6, i] * command[n + i]
        out[2 * n + i] = error
        out[3 * n + i] = tau_des


@JIT
def torque_update(bundle, period, state):
    n = state.size // 2
    for i in range(n):
        state[i] = state[i] + period * bundle[2 * n + i]
        state[n + i] = bundle[3 * n + i]
