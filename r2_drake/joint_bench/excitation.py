"""The designed excitation of one series-elastic drive on its stand (`joint-bench --excite`).

Three segments, each a run of the stand from rest (values and reasons: `ExcitationConfig`
and models/README.md, "Identification"):

    current   CurrentLoop alone, link free: a multisine current about the holding current
              (winding resistance and inductance: di/dt against the bridge voltage)
    free      Velocity + Current loops, link free: a multisine motor speed (rotor inertia,
              friction, back-EMF constant, spring stiffness and damping)
    locked    Velocity + Current loops, link clamped: a motor-speed sine that winds the spring
              (spring stiffness against the motor torque, friction)

Each returns what the drive senses at every tick (`SENSED_LOGS`), never the plant's state.
"""

import dataclasses
from pathlib import Path

import numpy as np

from r2_drake import layout
from r2_drake.errors import ConfigError
from r2_drake.io.drive_log import write_drive_log
from r2_drake.joint_bench.config import ExcitationConfig, JointBenchConfig
from r2_drake.joint_bench.measurements import Bench, configured_bench
from r2_drake.model.actuation import ActuationConfig
from r2_drake.multiloop import MultiLoopGains

SEGMENTS = ("current", "free", "locked")
SENSED_LOGS = ("sensed", "encoder", "phase_currents", "voltage")


@dataclasses.dataclass(frozen=True)
class Segment:
    """One segment's sensed signals: `time` [s, from the segment's start] and, per name of
    SENSED_LOGS, a (ticks, size) array in its `layout` order."""

    name: str
    mode: str
    locked: bool
    time: np.ndarray
    signals: dict


@dataclasses.dataclass(frozen=True)
class ExcitationRun:
    bench: Bench
    segments: list[Segment]


def multisine(t, frequencies, peak: float, fade: float):
    """(value, derivative) of a Schroeder-phased multisine scaled to peak at `peak`, faded
    in with sin^2 over `fade` [s]; the derivative is the command's rate (a feedforward)."""
    t = np.asarray(t, dtype=float)
    n = len(frequencies)
    phases = [-np.pi * k * (k - 1) / n for k in range(1, n + 1)]
    raw = sum(np.sin(2.0 * np.pi * f * t + p) for f, p in zip(frequencies, phases, strict=True))
    envelope = np.where(t < fade, np.sin(0.5 * np.pi * np.minimum(t, fade) / fade) ** 2, 1.0)
    value = peak / np.max(np.abs(raw)) * raw * envelope
    return value, np.gradient(value, t)


def segment_signals(bench: Bench, name: str, c: ExcitationConfig) -> tuple[np.ndarray, dict]:
    """(ticks [s], the driven signals) of segment `name`, designed on the controllers'
    (nominal) figures: the designer does not know the plant's."""
    group = bench.model_group or bench.stand.group
    if name == "current":
        t = bench.ticks(c.current_duration)
        wave, _ = multisine(t, c.current_frequencies,
                            c.current_peak_fraction * group.current_limit, c.fade)
        hold = bench.holding_current(bench.stand.start_angle())
        return t, {"current_desired": (hold + wave)[:, None]}
    if name == "free":
        t = bench.ticks(c.free_duration)
        speed, rate = multisine(t, c.free_frequencies, c.free_peak_fraction
                                * group.gear_ratio * group.velocity_limit, c.fade)
    else:
        t = bench.ticks(c.locked_duration)
        w = 2.0 * np.pi * c.locked_frequency
        deflection = c.locked_deflection_fraction * group.torque_limit / group.spring_stiffness
        speed, rate = multisine(t, [c.locked_frequency], deflection * group.gear_ratio * w,
                                c.fade)
    return t, {"motor_velocity_desired": speed[:, None],
               "motor_acceleration_desired": rate[:, None]}


def run_segment(bench: Bench, name: str) -> Segment:
    if name not in SEGMENTS:
        raise ConfigError(f"segment {name!r} unknown; allowed: {list(SEGMENTS)}")
    t, signals = segment_signals(bench, name, bench.config.excitation)
    mode, locked = ("current", False) if name == "current" else ("velocity", name == "locked")
    diagram = bench.diagram(mode, signals, log=SENSED_LOGS, locked=locked)
    record = diagram.run(t[-1])
    return Segment(name=name, mode=mode, locked=locked, time=record.time,
                   signals={k: record[k] for k in SENSED_LOGS})


def excitation_bench(joint: str, *, config: JointBenchConfig | None = None,
                     actuation: ActuationConfig | None = None,
                     gains: MultiLoopGains | None = None) -> Bench:
    """The stand of `joint` with the plant's figures (the overlays on top of `actuation`) and
    the controllers' (`Bench.model_group`); ValueError for a joint without a series spring."""
    bench = configured_bench(joint, config, actuation, gains)
    if not bench.stand.series_elastic:
        raise ConfigError(f"joint {joint!r} has no series spring: the excitation identifies a "
                          "series-elastic drive (leg, waist, arm joint0-4)")
    return bench


def run_excitation(joint: str, **kwargs) -> ExcitationRun:
    """Every segment of the excitation on `joint`'s stand (arguments: `excitation_bench`)."""
    bench = excitation_bench(joint, **kwargs)
    return ExcitationRun(bench, [run_segment(bench, name) for name in SEGMENTS])


def sensed_columns(segment: Segment) -> dict[str, np.ndarray]:
    """The segment's sensed signals by column name (the log's columns, README "Drive log")."""
    sensed = layout.sensed(1, series_elastic=True)
    encoder, phases = layout.encoder(1), layout.phase_currents(1)
    s = segment.signals
    columns = {name: sensed.get(s["sensed"].T, name)[0] for name in (
        "motor_velocity", "spring_deflection")}
    columns["link_position"] = sensed.get(s["sensed"].T, "position")[0]
    columns["link_velocity"] = sensed.get(s["sensed"].T, "velocity")[0]
    for name in ("motor_position", "electrical_angle", "counts"):
        columns[name] = encoder.get(s["encoder"].T, name)[0]
    for name in ("phase_current_a", "phase_current_b"):
        columns[name] = phases.get(s["phase_currents"].T, name)[0]
    columns["bridge_voltage"] = s["voltage"][:, 0]
    return columns


def description(run: ExcitationRun) -> dict:
    """The log's description: the stand and the drive's known figures, the controllers'
    nominal ones (what the excitation was designed on), the sensors and the excitation; not
    the plant's own figures (an identification must not read them)."""
    bench = run.bench
    stand, model = bench.stand, bench.model_group
    return {
        "joint": stand.name, "group": stand.group_name, "period": bench.period,
        **{f: getattr(model, f) for f in ("gear_ratio", "torque_constant", "pole_pairs",
                                          "bus_voltage", "encoder_counts_per_rev")},
        "flange_inertia": bench.actuation.flange_inertia, "link_inertia": stand.link_inertia,
        "link_mass": stand.mass,
        "nominal": {f: getattr(model, f) for f in NOMINAL_FIGURES},
        "sensors": dataclasses.asdict(bench.config.plant.sensors),
        "excitation": dataclasses.asdict(bench.config.excitation),
    }


NOMINAL_FIGURES = ("spring_stiffness", "spring_damping", "rotor_inertia", "coulomb_friction",
                   "viscous_friction", "resistance", "inductance", "back_emf_constant")


def write_excitation_log(run: ExcitationRun, out_dir) -> Path:
    """DIR/excitation.mcap: the drive log (`r2_drake.io.drive_log`) of the run."""
    segments = [(s.name, s.mode, "locked" if s.locked else "free", sensed_columns(s))
                for s in run.segments]
    return write_drive_log(Path(out_dir) / "excitation.mcap", description(run), segments)
