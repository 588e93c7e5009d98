"""The joint bench's tests: each runs the stand in one mode and returns metrics and traces.

A test returns `Outcome(metrics, traces)`: metrics are the JSON figures (SI units, names as
in `joint_bench.json`), traces are the plotted signals, `{panel: {label: (t, y)}}`.
Tracking errors are measured on the plant's TRUE state, not on the (noisy) sensors.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import UniformGravityFieldElement

from r2_drake.joint_bench import analysis
from r2_drake.joint_bench.config import JointBenchConfig, load_joint_bench_config
from r2_drake.joint_bench.stand import StandJoint, stand_joint
from r2_drake.joint_bench.stand_diagram import StandDiagram
from r2_drake.model.actuation import ActuationConfig, ActuatorGroup, load_actuation
from r2_drake.model.actuation_overlay import overlaid
from r2_drake.multiloop import MultiLoopGains, load_multiloop_gains


@dataclasses.dataclass(frozen=True)
class Outcome:
    metrics: dict
    traces: dict


@dataclasses.dataclass(frozen=True)
class Bench:
    """Everything a test needs: the stand joint, its gains and the bench config."""

    stand: StandJoint
    gains: object  # SeriesElasticGains or RigidJointGains of the joint's group
    actuation: ActuationConfig
    config: JointBenchConfig
    simulators: list = dataclasses.field(default_factory=list)  # of every diagram made
    # the controllers' figures of the joint (None: the plant's own, `stand.group`)
    model_group: ActuatorGroup | None = None

    @property
    def period(self) -> float:
        return self.config.plant.electrics.period

    def ticks(self, duration) -> np.ndarray:
        return self.period * np.arange(int(round(duration / self.period)) + 1)

    def diagram(self, mode, signals, *, angle=None, gains=None, log=("state",), locked=False):
        diagram = StandDiagram(
            self.stand, mode=mode, gains=gains or self.gains, actuation=self.actuation,
            plant_config=self.config.plant, signals=signals, log=log,
            initial_angle=self.stand.start_angle() if angle is None else angle,
            model_group=self.model_group, locked=locked)
        self.simulators.append(diagram.simulator)
        return diagram

    def simulated_time(self) -> float:
        """Simulated seconds summed over every diagram this bench has run [s]."""
        return sum(s.get_context().get_time() for s in self.simulators)

    def impedance(self, zeta):
        """(k [N m/rad], d [N m s/rad]) from the link inertia, natural frequency and zeta."""
        inertia = self.stand.link_inertia
        k = inertia * (2.0 * np.pi * self.config.natural_frequency) ** 2
        return k, 2.0 * zeta * np.sqrt(k * inertia)

    def with_gains(self, loop, **changes):
        return dataclasses.replace(self.gains, **{
            loop: dataclasses.replace(getattr(self.gains, loop), **changes)})

    @property
    def gravity(self) -> np.ndarray:
        """The stand's gravity [m/s^2, world]: MultibodyPlant's default field."""
        return np.array([0.0, 0.0, -UniformGravityFieldElement.kDefaultStrength])

    def holding_current(self, angle) -> float:
        """The q-axis current [A] whose torque holds the load at rest at `angle`."""
        group = self.stand.group
        return -self.stand.gravity_torque(angle, self.gravity) / (
            group.gear_ratio * group.torque_constant)

    def link(self, record):
        x = record["state"]
        return x[:, 0] + x[:, 1] if self.stand.series_elastic else x[:, 0]


def configured_bench(joint: str, config: JointBenchConfig | None = None,
                     actuation: ActuationConfig | None = None,
                     gains: MultiLoopGains | None = None) -> Bench:
    """`joint`'s stand as the bench config (default: diagrams/joint_bench.yaml) sets it: the
    plant's figures and the controllers' (they differ by plant.actuation_overlay)."""
    config = config or load_joint_bench_config()
    config.check()
    truth, model = overlaid(actuation or load_actuation(), robot=config.actuation_overlay,
                            plant=config.plant.actuation_overlay,
                            robot_field="actuation_overlay")
    stand = stand_joint(joint, actuation=truth, posture=config.posture)
    gains = gains or load_multiloop_gains()
    return Bench(stand=stand, gains=gains.for_groups([stand.group_name])[0], actuation=truth,
                 config=config, model_group=model.group_of(joint))


def current_step(bench: Bench) -> Outcome:
    """A q-axis current step through the CurrentLoop alone, with and without sensing, from
    the current that holds the load at the start angle.

    The sensorless error is measured from the first sample the loop can have set: its
    deadbeat voltage, computed at the step's tick, takes the winding to the command over one
    loop period (plus the plant step a slower loop's voltage hold adds); the samples before
    are the winding's own rise, not the model's error (at 5 kHz the one step sample alone
    added 14 % of the step).
    """
    c, group = bench.config, bench.stand.group
    t = bench.ticks(c.current_window + 0.002)
    ticks = np.arange(t.size)
    k_step = int(round(0.002 / bench.period))
    hold = bench.holding_current(bench.stand.start_angle())
    step = c.current_step_fraction * group.current_limit
    command = (hold + np.where(ticks >= k_step, step, 0.0))[:, None]
    after = ticks >= k_step
    runs = {}
    for label, feedback in (("sensed", True), ("sensorless", False)):
        gains = bench.with_gains("current", current_feedback=feedback)
        record = bench.diagram("current", {"current_desired": command}, gains=gains,
                               log=("motor_current",)).run(t[-1])
        runs[label] = record["motor_current"][:, 0]
    rise, overshoot = analysis.step_metrics(t[after], runs["sensed"][after], hold,
                                            hold + step)
    period = bench.gains.current.period
    reached = k_step + int(round(period / bench.period)) + (period != bench.period)
    error = runs["sensorless"][ticks >= reached] - (hold + step)
    return Outcome(
        metrics={"current_rise_time_s": rise, "current_overshoot_pct": overshoot,
                 "current_sensorless_rms_error_pct": analysis.rms(error) / step * 100.0},
        traces={"q-axis current [A]": {"command": (t, command[:, 0]),
                                       "sensed loop": (t, runs["sensed"]),
                                       "sensorless": (t, runs["sensorless"])}})


def velocity_tracking(bench: Bench) -> Outcome:
    """A motor-speed sine through Velocity + Current loops, friction feedforward on/off, and
    off on the plant with its friction set to zero (the same noise seeds).

    From rest at the start angle, under gravity, faded in over about `settle` (sin^2
    envelope; measured after it): a series spring with its lightly damped link rings for
    seconds once jolted, and that ringing, not friction, would dominate the speed error. On a
    series-elastic joint the measured spring torque is fed forward as current
    (`StandDiagram`), so what the velocity loop must reject is the motor's own friction.

    The frictionless run's error e0 is what the loop leaves without friction (the one-tick
    delay, the sensor noise it passes); the friction-caused part of a run's error e is
    sqrt(e^2 - e0^2) (independent errors add in square), 0 where e <= e0. The feedforward's
    figure is that part with / without it: a fast velocity loop rejects friction by itself,
    and the plain ratio of e then measures the delay and noise that remain.
    """
    c, group = bench.config, bench.stand.group
    # The fade ends on a zero of the sine, so the command's second derivative is continuous.
    fade_time = np.ceil(2.0 * c.settle * c.velocity_frequency) / (2.0 * c.velocity_frequency)
    t = bench.ticks(fade_time + c.velocity_duration)
    amplitude = c.velocity_amplitude_fraction * group.gear_ratio * group.velocity_limit
    w = 2.0 * np.pi * c.velocity_frequency
    fading = t < fade_time
    fade = np.where(fading, np.sin(0.5 * np.pi * t / fade_time) ** 2, 1.0)
    fade_rate = np.where(fading, 0.5 * np.pi / fade_time * np.sin(np.pi * t / fade_time), 0.0)
    command = amplitude * np.sin(w * t) * fade
    signals = {"motor_velocity_desired": command[:, None],
               "motor_acceleration_desired": (amplitude * (
                   w * np.cos(w * t) * fade + np.sin(w * t) * fade_rate))[:, None]}
    measured = ~fading
    traces = {"motor velocity [rad/s]": {"command": (t, command)},
              "tracking error [rad/s]": {}}
    frictionless = dataclasses.replace(bench, config=dataclasses.replace(c, plant=(
        dataclasses.replace(c.plant, electrics=dataclasses.replace(
            c.plant.electrics, coulomb_friction_scale=0.0, viscous_friction_scale=0.0)))))
    errors = {}
    for label, on, stand in (("with friction ff", True, bench),
                             ("without friction ff", False, bench),
                             ("no plant friction", False, frictionless)):
        gains = bench.with_gains("velocity", friction_feedforward=on)
        record = stand.diagram("velocity", signals, gains=gains).run(t[-1])
        speed = group.gear_ratio * record["state"][:, 2 if bench.stand.series_elastic else 1]
        error = speed - command
        errors[label] = analysis.rms(error[measured])
        traces["motor velocity [rad/s]"][label] = (t, speed)
        traces["tracking error [rad/s]"][label] = (t, error)
    floor = errors["no plant friction"]
    with_ff = analysis.excess_rms(errors["with friction ff"], floor)
    without_ff = analysis.excess_rms(errors["without friction ff"], floor)
    metrics = {
        "velocity_rms_error_with_friction_ff": errors["with friction ff"],
        "velocity_rms_error_without_friction_ff": errors["without friction ff"],
        "velocity_rms_error_without_plant_friction": floor,
        "friction_velocity_error_with_ff": with_ff,
        "friction_velocity_error_without_ff": without_ff,
        "friction_error_ratio": analysis.part_ratio(with_ff, without_ff),
        "friction_feedforward_error_ratio": (errors["with friction ff"]
                                             / errors["without friction ff"])}
    return Outcome(metrics, traces)


def _hold_signals(bench, angle, zeta, *, torque_limit=None, feedforward=(0.0,),
                  stiffness=None):
    k, d = bench.impedance(zeta)
    if stiffness is not None:
        k, d = stiffness, d * np.sqrt(stiffness / k)  # same zeta at the new stiffness
    limit = bench.stand.group.torque_limit if torque_limit is None else torque_limit
    return {"desired_state": np.array([angle, 0.0]), "stiffness": np.array([k]),
            "damping": np.array([d]), "torque_limit": np.array([limit]),
            "torque_feedforward": np.asarray(feedforward, dtype=float)}


def torque_sweep(bench: Bench) -> Outcome:
    """Torque-loop tracking (spring torque / torque command) over an exponential sweep."""
    c, group = bench.config, bench.stand.group
    angle = bench.stand.start_angle()
    t = bench.ticks(c.settle + c.sweep_duration)
    sweep = t >= c.settle
    phase = analysis.exponential_chirp_phase(np.maximum(t - c.settle, 0.0), c.sweep_start,
                                             c.sweep_stop, c.sweep_duration)
    chirp = np.where(sweep, c.sweep_amplitude_fraction * group.torque_limit * np.sin(phase), 0)
    signals = _hold_signals(bench, angle, c.hold_damping_ratio, feedforward=chirp[:, None])
    record = bench.diagram("impedance", signals,
                           log=("torque_desired", "torque_measured")).run(t[-1])
    desired, measured = record["torque_desired"][:, 0], record["torque_measured"][:, 0]
    freqs, gains = analysis.frequency_response(desired[sweep], measured[sweep], bench.period,
                                               c.sweep_start, c.sweep_stop)
    hz, reached = analysis.bandwidth(freqs, gains)
    return Outcome(
        metrics={"torque_bandwidth_hz": hz, "torque_bandwidth_reached": reached},
        traces={"joint torque [N m]": {"desired": (t, desired), "measured": (t, measured)},
                "|measured / desired|": {"gain": (freqs, gains), "-3 dB": (
                    freqs, np.full_like(freqs, 1.0 / np.sqrt(2.0)))}})


def stiffness(bench: Bench) -> Outcome:
    """Static stiffness: the link's deflection under +- an external torque, integrator off."""
    c = bench.config
    angle = bench.stand.start_angle()
    k, _ = bench.impedance(c.hold_damping_ratio)
    load = k * c.stiffness_deflection
    t = bench.ticks(c.settle + 2 * c.stiffness_hold)
    plus = (t >= c.settle) & (t < c.settle + c.stiffness_hold)
    minus = t >= c.settle + c.stiffness_hold
    external = np.where(plus, load, np.where(minus, -load, 0.0))
    signals = _hold_signals(bench, angle, c.hold_damping_ratio)
    signals["external_torque"] = external[:, None]
    gains = bench.with_gains("impedance", integrator_enabled=False)
    record = bench.diagram("impedance", signals, gains=gains).run(t[-1])
    q = bench.link(record)

    def settled(mask):
        return float(np.mean(q[mask & (t >= t[mask][-1] - 0.1)]))

    measured = 2.0 * load / (settled(plus) - settled(minus))
    return Outcome(
        metrics={"stiffness_commanded": k, "stiffness_measured": measured,
                 "stiffness_error_pct": abs(measured - k) / k * 100.0},
        traces={"link angle [rad]": {"measured": (t, q), "reference": (
                    t, np.full_like(t, angle))},
                "external torque [N m]": {"load": (t, external)}})


def _position_step(bench: Bench, size: float, duration: float):
    """(start angle, ticks, mask of the ticks after the step, desired [angle, 0] per tick)
    of a `size` rad step at `config.settle`, held `duration` s: the step tests' one input."""
    angle = bench.stand.start_angle()
    t = bench.ticks(bench.config.settle + duration)
    after = t >= bench.config.settle
    reference = np.where(after, angle + size, angle)
    return angle, t, after, np.stack((reference, np.zeros_like(t)), axis=1)


def damping_step(bench: Bench) -> Outcome:
    """A position step through all four loops; zeta from the overshoot vs commanded zeta."""
    c = bench.config
    angle, t, after, desired = _position_step(bench, c.step_size, c.step_duration)
    reference = desired[:, 0]
    signals = _hold_signals(bench, angle, c.step_damping_ratio)
    signals["desired_state"] = desired
    gains = bench.with_gains("impedance", integrator_enabled=False)
    q = bench.link(bench.diagram("impedance", signals, gains=gains).run(t[-1]))
    rise, overshoot = analysis.step_metrics(t[after], q[after], angle, angle + c.step_size)
    zeta = analysis.damping_ratio_from_overshoot(overshoot)
    return Outcome(
        metrics={"damping_ratio_commanded": c.step_damping_ratio,
                 "damping_ratio_measured": zeta, "impedance_step_rise_time_s": rise,
                 "damping_ratio_error_pct": abs(zeta - c.step_damping_ratio)
                 / c.step_damping_ratio * 100.0},
        traces={"link angle [rad]": {"reference": (t, reference), "measured": (t, q)}})


def limits(bench: Bench) -> Outcome:
    """Driven past the upper limit: feedback torque against its limit, and the hardstop."""
    c, stand = bench.config, bench.stand
    start = stand.upper - c.hardstop_start_offset
    target = stand.upper + c.hardstop_command_offset
    t = bench.ticks(c.hardstop_duration)
    if stand.series_elastic:
        limit = c.limit_torque_fraction * stand.group.torque_limit
        # Stiff enough that the initial error asks for twice the limit: the run saturates.
        stiffness = max(bench.impedance(c.hold_damping_ratio)[0], 2.0 * limit / (target - start))
        signals = _hold_signals(bench, target, c.hold_damping_ratio, torque_limit=limit,
                                stiffness=stiffness)
        record = bench.diagram("impedance", signals, angle=start,
                               log=("feedback_torque",)).run(t[-1])
        feedback = record["feedback_torque"][:, 0]
        ratio = float(np.max(np.abs(feedback)) / limit)
        extra = {"feedback torque [N m]": {"feedback": (t, feedback),
                                           "limit": (t, np.full_like(t, limit))}}
    else:
        record = bench.diagram("position", {"desired_state": np.array([target, 0.0])},
                               angle=start).run(t[-1])
        ratio, extra = None, {}
    q = bench.link(record)
    return Outcome(
        metrics={"max_feedback_torque_ratio": ratio,
                 "hardstop_overshoot_rad": max(0.0, float(np.max(q) - stand.upper)),
                 "hardstop_stop_distance_rad": max(0.0, float(stand.upper - np.max(q)))},
        traces={"link angle [rad]": {"measured": (t, q),
                                     "upper limit": (t, np.full_like(t, stand.upper)),
                                     "command": (t, np.full_like(t, target))}, **extra})


def latency(bench: Bench) -> Outcome:
    """Ticks from the first sample that sees a disturbance to the bridge voltage reacting.

    Two identical runs (same seeds), the second with a one-tick torque impulse on the link
    at tick k_p. From the logs (state and voltage at the same tick): k1 = first tick whose
    plant state differs, k2 = first tick whose bridge voltage differs; latency = k2 - k1 + 1
    plant ticks, so the firmware order (the voltage computed from the sample at t_k is
    applied over [t_k, t_k+1)) gives 1, a latch per loop would give 4. A drive slower than the
    plant (500 Hz) samples every period / T ticks: the impulse, applied at a sample instant,
    acts only after that sample and waits for the next one, 1 + period / T.
    """
    c, stand = bench.config, bench.stand
    angle = stand.start_angle()
    k_p = int(round(0.1 / bench.period))
    t = bench.ticks((k_p + 30) * bench.period)
    impulse = np.where(np.arange(t.size) == k_p,
                       c.latency_impulse_fraction * stand.group.torque_limit, 0.0)
    records = []
    for torque in (np.zeros_like(t), impulse):
        if stand.series_elastic:
            signals = _hold_signals(bench, angle, c.hold_damping_ratio)
            mode = "impedance"
        else:
            signals, mode = {"desired_state": np.array([angle, 0.0])}, "position"
        signals["external_torque"] = torque[:, None]
        records.append(bench.diagram(mode, signals, log=("voltage",)).run(t[-1]))

    def first_difference(name):
        changed = np.nonzero(np.any(np.abs(records[1][name] - records[0][name]) > 0.0,
                                    axis=1))[0]
        return int(changed[0]) if changed.size else None

    k1, k2 = first_difference("state"), first_difference("voltage")
    ticks = None if k1 is None or k2 is None else k2 - k1 + 1
    window = slice(k_p - 2, k_p + 12)
    axis = np.arange(t.size)[window] - (k1 if k1 is not None else k_p)
    return Outcome(
        metrics={"sample_to_voltage_ticks": ticks},
        traces={"bridge voltage [V] (ticks after the sample)": {
            "undisturbed": (axis, records[0]["voltage"][window, 0]),
            "disturbed": (axis, records[1]["voltage"][window, 0])}})


def position_step(bench: Bench) -> Outcome:
    """A rigid joint's position step through Position + Velocity + Current (paper II-C)."""
    c = bench.config
    angle, t, after, desired = _position_step(bench, c.position_step, c.position_duration)
    reference = desired[:, 0]
    signals = {"desired_state": desired}
    q = bench.link(bench.diagram("position", signals).run(t[-1]))
    rise, overshoot = analysis.step_metrics(t[after], q[after], angle, angle + c.position_step)
    return Outcome(
        metrics={"position_step_rise_time_s": rise, "position_step_overshoot_pct": overshoot,
                 "position_step_final_error_rad": abs(float(q[-1] - reference[-1]))},
        traces={"link angle [rad]": {"reference": (t, reference), "measured": (t, q)}})
