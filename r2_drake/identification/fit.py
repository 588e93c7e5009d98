"""The two fits of a series-elastic drive's figures, from its sensed signals alone.

Known (datasheet) figures: the period T, gear ratio N, torque constant k_t, bus voltage, the
flange's inertia J_f; the Coulomb law's smoothing w_s. The models are the drive's physics
(models/README.md, "Identification"):

Winding, every tick k -> k+1 (the bridge holds V over the tick; exact for held V and w):

    i[k+1] = a i[k] + (1 - a) (V[k] - k_e w[k]) / R,    a = exp(-R T / L)

fit for (R, L, k_e) with `scipy.optimize.least_squares` on the simulation error: the
winding run from the sensed first current on the bridge voltages and sensed speeds, against
the sensed currents. (Regressing on the sensed i[k] instead puts the current noise in a
regressor and biases a, so L, low: 2 % on an elbow drive with 0.02 A of noise.)

Motor (joint side, the motor coordinate's equation with the link's own one subtracted, so
neither the link's inertia nor gravity enters):

    N k_t i_mean = J q''_m + N F_c tanh(w / w_s) + N^2 b q'_m + k delta + d delta'

with i_mean the winding's mean current over the tick (from the winding fit), J = J_m N^2 +
J_f, delta the sensed spring deflection and delta' = w / N - link velocity. Linear in
(J, F_c, b, k, d): `numpy.linalg.lstsq` on every column low-passed by the same zero-phase
filter (q''_m is the sensed motor speed differentiated: unfiltered, its noise would bias J).
"""

import dataclasses

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, lfilter, sosfiltfilt

from r2_drake.multiloop.phase_currents import q_current_from_phases

WINDING = ("resistance", "inductance", "back_emf_constant")
MOTOR = ("rotor_inertia", "coulomb_friction", "viscous_friction", "spring_stiffness",
         "spring_damping")


@dataclasses.dataclass(frozen=True)
class KnownFigures:
    """What the fit takes as known (SI units; see the module docstring)."""

    period: float
    gear_ratio: float
    torque_constant: float
    bus_voltage: float
    flange_inertia: float
    coulomb_velocity_scale: float  # rad/s, motor side
    filter_cutoff: float  # Hz, the motor fit's low-pass
    filter_trim: float  # s, dropped at each end of a filtered segment


@dataclasses.dataclass(frozen=True)
class Fit:
    """Estimates and standard errors by figure name; per segment, the rms residual and the
    (time, measured, predicted) traces of `signal`."""

    estimate: dict
    standard_error: dict
    residual_rms: dict  # segment -> rms of measured - predicted, in the signal's unit
    traces: dict  # segment -> (t, measured, predicted)
    signal: str  # what is compared, e.g. "q-axis current [A]"


def q_current(columns) -> np.ndarray:
    """The drive's q-axis current [A] from its phases and the encoder's electrical angle."""
    return q_current_from_phases(columns["phase_current_a"], columns["phase_current_b"],
                                 columns["electrical_angle"])


def _winding_terms(columns, known: KnownFigures):
    i = q_current(columns)
    v = np.clip(columns["bridge_voltage"], -known.bus_voltage, known.bus_voltage)
    return i, v, columns["motor_velocity"]


def _step(x, i, v, w, period):
    resistance, inductance, k_e = x
    a = np.exp(-resistance * period / inductance)
    i_inf = (v - k_e * w) / resistance
    return a * i + (1.0 - a) * i_inf, i_inf, a


def simulate_winding(x, i, v, w, period) -> np.ndarray:
    """The winding's current [A] at ticks 1.. run from i[0] on v, w (ticks 0..n-2)."""
    resistance, inductance, k_e = x
    a = np.exp(-resistance * period / inductance)
    drive = (1.0 - a) * (v[:-1] - k_e * w[:-1]) / resistance
    return lfilter([1.0], [1.0, -a], drive, zi=[a * i[0]])[0]


def _covariance(jac, residual, dof_samples: float):
    """Parameter covariance s^2 (J^T J)^-1, s^2 from the residual over its `dof_samples`
    independent samples (fewer than the rows where the rows are filtered)."""
    p = jac.shape[1]
    s2 = float(residual @ residual) / max(residual.size - p, 1)
    scale = residual.size / max(dof_samples - p, 1.0)
    return np.linalg.pinv(jac.T @ jac) * s2 * scale


def fit_winding(segments: dict, known: KnownFigures, nominal: dict) -> Fit:
    """(R, L, k_e) from every segment's simulated winding current (least_squares, started
    at `nominal`, each figure scaled by its nominal value)."""
    rows = {name: _winding_terms(c, known) for name, c in segments.items()}
    x0 = np.array([nominal[f] for f in WINDING], dtype=float)

    def residual(z):
        out = []
        for i, v, w in rows.values():
            out.append(i[1:] - simulate_winding(z * x0, i, v, w, known.period))
        return np.concatenate(out)

    result = least_squares(residual, np.ones(3), x_scale="jac", method="lm")
    x = result.x * x0
    cov = _covariance(result.jac, result.fun, result.fun.size) * np.outer(x0, x0)
    traces, rms = {}, {}
    for name, (i, v, w) in rows.items():
        predicted = simulate_winding(x, i, v, w, known.period)
        t = segments[name]["time"][1:]
        traces[name] = (t, i[1:], predicted)
        rms[name] = float(np.sqrt(np.mean((i[1:] - predicted) ** 2)))
    return Fit(dict(zip(WINDING, x.tolist(), strict=True)),
               dict(zip(WINDING, np.sqrt(np.diag(cov)).tolist(), strict=True)),
               rms, traces, "q-axis current [A]")


def mean_current(columns, known: KnownFigures, winding: dict) -> np.ndarray:
    """The winding's mean current over each tick [A] (the torque's), from the fitted winding."""
    i, v, w = _winding_terms(columns, known)
    x = [winding[f] for f in WINDING]
    _, i_inf, a = _step(x, i, v, w, known.period)
    factor = (1.0 - a) * winding["inductance"] / (winding["resistance"] * known.period)
    return i_inf + (i - i_inf) * factor


def _motor_rows(columns, known: KnownFigures, winding: dict):
    """(y, X) of the motor equation for one segment, filtered and trimmed (rows: ticks)."""
    n, period = known.gear_ratio, known.period
    w = columns["motor_velocity"]
    torque = n * known.torque_constant * mean_current(columns, known, winding)
    acceleration = np.append(np.diff(w), np.nan) / (n * period)  # q''_m over tick k
    rate = w / n - columns["link_velocity"]
    X = np.column_stack([acceleration, n * np.tanh(w / known.coulomb_velocity_scale),
                         n * w, columns["spring_deflection"], rate])
    y, X = torque[:-1], X[:-1]
    sos = butter(4, known.filter_cutoff, fs=1.0 / period, output="sos")
    y, X = sosfiltfilt(sos, y), sosfiltfilt(sos, X, axis=0)
    trim = int(round(known.filter_trim / period))
    keep = slice(trim, y.size - trim)
    return y[keep], X[keep], columns["time"][:-1][keep]


def fit_motor(segments: dict, known: KnownFigures, winding: dict) -> Fit:
    """(J_m, F_c, b, k, d) by linear least squares over every segment's motor equation."""
    parts = {name: _motor_rows(c, known, winding) for name, c in segments.items()}
    y = np.concatenate([p[0] for p in parts.values()])
    X = np.concatenate([p[1] for p in parts.values()])
    scale = np.max(np.abs(X), axis=0)  # columns of comparable size for the solver
    theta, *_ = np.linalg.lstsq(X / scale, y, rcond=None)
    theta /= scale
    residual = y - X @ theta
    seconds = y.size * known.period
    cov = _covariance(X, residual, 2.0 * known.filter_cutoff * seconds)
    n2 = known.gear_ratio**2
    to_figures = np.array([1.0 / n2, 1.0, 1.0, 1.0, 1.0])  # J = J_m N^2 + J_f -> J_m
    estimate = theta * to_figures
    estimate[0] -= known.flange_inertia / n2
    se = np.sqrt(np.diag(cov)) * to_figures
    traces, rms = {}, {}
    for name, (yy, XX, t) in parts.items():
        predicted = XX @ theta
        traces[name] = (t, yy, predicted)
        rms[name] = float(np.sqrt(np.mean((yy - predicted) ** 2)))
    return Fit(dict(zip(MOTOR, estimate.tolist(), strict=True)),
               dict(zip(MOTOR, se.tolist(), strict=True)), rms, traces,
               "motor torque N k_t i [N m]")
