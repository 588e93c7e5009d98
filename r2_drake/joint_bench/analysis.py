"""Reading the bench's metrics off sampled responses (plain numpy, no simulation)."""

import math

import numpy as np


def crossing_time(t, y, level) -> float:
    """First time y reaches `level` (rising), linearly interpolated; nan if never."""
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return float("nan")
    k = above[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def step_metrics(t, y, start, final) -> tuple[float, float]:
    """(10-90 % rise time [s], overshoot [% of the step]) of y stepping from start to final."""
    sign = 1.0 if final >= start else -1.0
    z = sign * (np.asarray(y) - start)
    size = sign * (final - start)
    rise = crossing_time(t, z, 0.9 * size) - crossing_time(t, z, 0.1 * size)
    overshoot = max(0.0, (float(np.max(z)) - size) / size * 100.0)
    return rise, overshoot


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def excess_rms(total: float, floor: float) -> float:
    """The rms part of `total` that `floor` (an uncorrelated error both runs share) does not
    explain, sqrt(total^2 - floor^2); 0 when total is at or below the floor (none
    measurable), never NaN."""
    return float(np.sqrt(max(total * total - floor * floor, 0.0)))


def part_ratio(part: float, whole: float) -> float:
    """part / whole for rms parts >= 0: 0 when both are 0 (nothing to remove, nothing left),
    infinite when only `whole` is 0 (an error where there was none: a target fails)."""
    if whole > 0.0:
        return part / whole
    return 0.0 if part == 0.0 else math.inf


def damping_ratio_from_overshoot(overshoot_pct: float) -> float:
    """zeta of a second-order system with that step overshoot (1.0 without overshoot)."""
    if overshoot_pct <= 0.0:
        return 1.0
    log_os = np.log(overshoot_pct / 100.0)
    return float(-log_os / np.sqrt(np.pi**2 + log_os**2))


def exponential_chirp_phase(t, f_start, f_stop, duration):
    """Phase [rad] of a sweep whose frequency rises exponentially from f_start to f_stop."""
    rate = np.log(f_stop / f_start) / duration
    return 2.0 * np.pi * f_start * np.expm1(rate * np.asarray(t)) / rate


def frequency_response(x, y, period, f_start, f_stop, bins: int = 24):
    """(f [Hz], |H|) of y/x from one sweep record, averaged in log-spaced bins.

    Each bin's gain is |sum(Y conj(X))| / sum(|X|^2) (the H1 estimate), so bins where the
    input has little energy do not dominate.
    """
    x = np.asarray(x, dtype=float) - np.mean(x)
    y = np.asarray(y, dtype=float) - np.mean(y)
    freqs = np.fft.rfftfreq(x.size, period)
    X, Y = np.fft.rfft(x), np.fft.rfft(y)
    edges = np.geomspace(f_start, f_stop, bins + 1)
    centres, gains = [], []
    for low, high in zip(edges[:-1], edges[1:], strict=True):
        sel = (freqs >= low) & (freqs < high)
        power = np.sum(np.abs(X[sel]) ** 2)
        if power > 0:
            centres.append(np.sqrt(low * high))
            gains.append(np.abs(np.sum(Y[sel] * np.conj(X[sel]))) / power)
    return np.array(centres), np.array(gains)


def bandwidth(freqs, gains) -> tuple[float, bool]:
    """(-3 dB frequency [Hz], whether it was reached) of a unity-DC-gain tracking loop.

    The first frequency where |H| falls below 1/sqrt(2) (absolute: an integrating loop's
    static gain is 1, and the sweep's lowest bin carries its start transient),
    log-interpolated between the bins around it; (last bin, False) when it never does.
    """
    level = 1.0 / np.sqrt(2.0)
    below = np.nonzero(gains < level)[0]
    if below.size == 0:
        return float(freqs[-1]), False
    k = below[0]
    if k == 0:
        return float(freqs[0]), True
    lf = np.log(freqs[k - 1:k + 1])
    fraction = (gains[k - 1] - level) / (gains[k - 1] - gains[k])
    return float(np.exp(lf[0] + fraction * (lf[1] - lf[0]))), True
