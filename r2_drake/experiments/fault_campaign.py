"""The fault campaign: every fault kind on every signal of a moving leg joint and
a moving arm joint, each against its fault-free twin.

Each case is the cost bench's `no_hands` station (bench.yaml, `cost_bench_config`) with one
`faults:` entry starting at FAULT_START and lasting to the end, while a joint goal moves both joints
by GOAL_OFFSET over GOAL_SECONDS. Per case, from the plant's own state and the windings'
true currents at every 5 kHz tick: whether the drive flagged the joint (joint_fault; for the
command link: its watchdog holding the joint, command_stale) and when, the longest stretch
the true current spent above TRIP_BOUND x its limit, the largest true current over its
limit and true spring torque over the joint's rating, the largest excursion of the limb's
tip (TIPS) from the twin's, for a command-link loss the tip's drift once held, any NaN in
the plant's state, and a crash (any exception, recorded, never ending the campaign).
A load-cell fault is put on the limb's cell (CELLS); no drive reads the cells, so its
detection is the tap rule's (the one safety-relevant reader: a tap resumes motion), fed
the cell's force every RoboDyn period as the interact experiment does: a non-finite sample
is a sensor fault.
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from r2_drake.experiments.tap_rule import TapRule, TapRuleParams
from r2_drake.model.actuation import load_actuation
from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.plant.drive_index import drive_index
from r2_drake.plant.fault_injector import SIGNALS, FaultConfig, kinds_for
from r2_drake.station import add_station
from r2_drake.station.command_sender import add_command_sender
from r2_drake.station.supervisor import Supervisor

JOINTS = ("r2/left_leg/joint3", "r2/left_arm/joint1")
TIPS = ("r2/left_leg/gripper/tip", "r2/left_palm")  # the end of each joint's limb
CELLS = ("r2/left_leg/ati", "r2/left_arm/forearm/jr3")  # each joint's limb's load cell
FAULT_START = 0.1  # s
GOAL_OFFSET = 0.1  # rad, both joints
GOAL_SECONDS = 0.4  # s
RUN_SECONDS = 0.4  # s
TRIP_BOUND = 1.2  # x the current limit: the campaign's bound for the true current ...
TRIP_BOUND_SECONDS = 0.001  # ... held at most this long (s)
LINK_HOLD_SECONDS = 0.1  # a lost command link holds the joint within this (s) ...
LINK_DRIFT_M = 0.01  # ... and its limb's tip then drifts less than this (m)
BRIDGE_TRIP_SECONDS = 0.002  # a bridge fault is detected (the bridge power cut) within this
SENSOR_SIGNALS = tuple(s for s in SIGNALS if s not in ("command_link", "bridge"))
# N for a load cell's offset (its spike 10 x, noise std): about a tap's force (20 N peak)
# A fault's size per signal (offset; a spike is 10 x it, noise its standard deviation).
SIZES = {"motor_velocity": 50.0, "link_position": 0.01, "link_velocity": 1.0,
         "spring_deflection": 0.002, "encoder": 0.0, "phase_current_a": 2.0,
         "phase_current_b": 2.0, "command_link": 0.0, "bridge": 48.0,  # bridge: stuck at [V]
         "load_cell": 5.0}
QUICK = (("spring_deflection", "nan"), ("encoder", "stuck"), ("phase_current_a", "zero"),
         ("motor_velocity", "spike"), ("command_link", "dropout"), ("load_cell", "nan"))


@dataclasses.dataclass(frozen=True)
class CaseResult:
    signal: str
    kind: str
    joint: str
    detected: bool  # the drive latched a joint fault (command link: held the joint)
    detection_time_s: float  # after the fault's start (NaN: not detected)
    max_current_over_limit: float  # largest |true current| / limit of the joint
    time_above_bound_s: float  # longest stretch of |true current| > TRIP_BOUND x limit
    max_torque_over_rating: float  # largest |true spring torque| / the joint's torque limit
    max_position_excursion_m: float  # largest |tip - the twin's tip|
    tip_drift_m: float  # command link: largest tip motion once held (else NaN)
    nan_in_plant: bool
    crashed: str  # "" or the exception


def cases(quick: bool = False) -> list[FaultConfig]:
    pairs = QUICK if quick else [(signal, kind) for signal in SIGNALS
                                 for kind in kinds_for(signal)]
    joints = JOINTS[:1] if quick else JOINTS
    return [FaultConfig(signal, CELLS[JOINTS.index(joint)] if signal == "load_cell" else joint,
                        kind, start=FAULT_START, value=_value(signal, kind))
            for joint in joints for signal, kind in pairs]


def _joint(fault: FaultConfig) -> int:
    """The index in JOINTS of the joint (or the load cell's limb) a fault is on."""
    return CELLS.index(fault.joint) if fault.signal == "load_cell" else JOINTS.index(
        fault.joint)


def _value(signal: str, kind: str) -> float:
    size = SIZES[signal]
    if signal == "bridge":
        return size if kind == "stuck" else 0.0
    return {"offset": size, "spike": 10.0 * size, "noise": size, "gain": 0.5}.get(kind, 0.0)


@dataclasses.dataclass(frozen=True)
class _Run:
    t: np.ndarray
    currents: np.ndarray  # (JOINTS, samples) true winding currents [A]
    torques: np.ndarray  # (JOINTS, samples) true spring torques [N m]
    faults: np.ndarray  # (JOINTS, samples) joint_fault codes
    stale: np.ndarray  # (JOINTS, samples) command_stale (the watchdog's hold)
    tips: np.ndarray  # (JOINTS, samples, 3) tip positions in the world [m]
    cell_forces: np.ndarray  # (CELLS, samples, 3) the load cells' forces as read [N]
    nan: bool
    current_limits: np.ndarray
    torque_ratings: np.ndarray


def _run(fault: FaultConfig | None) -> _Run:
    config = dataclasses.replace(cost_bench_config("no_hands"), faults=[fault] if fault else [])
    builder = DiagramBuilder()
    station = add_station(builder, config)
    sender = add_command_sender(builder, station)
    plant, step = station.plant, config.plant.multibody.time_step
    logs = {key: LogVectorOutput(station.port(port), builder, step)
            for key, port in (("state", "truth_plant_state"), ("current", "truth_motor_current"),
                              ("fault", "joint_fault"), ("stale", "command_stale"),
                              ("cell", "load_cell_wrench"))}
    simulator = station.simulator(builder.Build())
    context = simulator.get_mutable_context()
    Supervisor(station, sender, context).submit_offset_goal(dict.fromkeys(JOINTS, GOAL_OFFSET),
                                                    GOAL_SECONDS)
    simulator.AdvanceTo(RUN_SECONDS)
    data = {k: log.FindLog(context).data() for k, log in logs.items()}
    drives = drive_index(plant, JOINTS, load_actuation(), owner="fault campaign")
    state = data["state"]
    currents = data["current"][[station.columns("truth_motor_current").index(j) for j in JOINTS]]
    faults = data["fault"][[station.columns("joint_fault").index(j) for j in JOINTS]]
    stale = data["stale"][[station.columns("command_stale").index(j) for j in JOINTS]]
    cell_columns = station.columns("load_cell_wrench")
    forces = np.stack([data["cell"][[cell_columns.index(f"{cell}/{axis}")
                                     for axis in ("fx", "fy", "fz")]].T for cell in CELLS])
    nan = not np.isfinite(state).all()
    return _Run(logs["state"].FindLog(context).sample_times(), currents,
                drives.column("spring_stiffness")[:, None] * state[drives.spring_q],
                faults, stale, None if nan else _tips(plant, state), forces, nan,
                drives.column("current_limit"), drives.column("torque_limit"))


def _tips(plant, state) -> np.ndarray:
    context = plant.CreateDefaultContext()
    frames = [plant.GetFrameByName(tip) for tip in TIPS]
    tips = np.empty((len(TIPS), state.shape[1], 3))
    for k in range(state.shape[1]):
        plant.SetPositionsAndVelocities(context, state[:, k])
        for j, frame in enumerate(frames):
            tips[j, k] = frame.CalcPoseInWorld(context).translation()
    return tips


def _tap_rule_fault(run: _Run, j: int, period: float) -> float:
    """When the tap rule, fed cell j's force every `period` (s), saw a sensor fault (NaN:
    never)."""
    rule = TapRule(TapRuleParams(), period)
    rule.arm()
    stride = max(1, round(period / float(run.t[1] - run.t[0])))
    for k in range(0, run.t.size, stride):
        rule.update(float(run.t[k]), run.cell_forces[j, k])
    return rule.sensor_fault_at


def run_case(fault: FaultConfig, twin: _Run) -> CaseResult:
    j = _joint(fault)
    try:
        run = _run(fault)
    except Exception as error:  # a crash is a result of the campaign, not its end
        return CaseResult(fault.signal, fault.kind, fault.joint, False, math.nan, math.nan,
                          math.nan, math.nan, math.nan, math.nan, False,
                          f"{type(error).__name__}: {error}")
    after = run.t >= fault.start
    link = fault.signal == "command_link"
    flagged = np.flatnonzero(after & ((run.stale[j] != 0.0) if link else (run.faults[j] != 0.0)))
    if fault.signal == "load_cell":
        seen = _tap_rule_fault(run, j, cost_bench_config("no_hands").robodyn_period)
        flagged = np.flatnonzero(run.t >= seen) if math.isfinite(seen) else flagged[:0]
    ratio = np.abs(run.currents[j]) / run.current_limits[j]
    above, longest = 0, 0
    for over in ratio > TRIP_BOUND:
        above = above + 1 if over else 0
        longest = max(longest, above)
    excursion = drift = math.nan
    if not run.nan:
        steps = min(run.t.size, twin.t.size)
        excursion = float(np.max(np.linalg.norm(run.tips[j, :steps] - twin.tips[j, :steps],
                                                axis=1)))
        if link and flagged.size:
            held = run.tips[j, flagged[0]:]
            drift = float(np.max(np.linalg.norm(held - held[0], axis=1)))
    return CaseResult(
        fault.signal, fault.kind, fault.joint, bool(flagged.size),
        float(run.t[flagged[0]] - fault.start) if flagged.size else math.nan,
        float(np.nanmax(ratio)) if np.isfinite(ratio).any() else math.nan,
        longest * float(run.t[1] - run.t[0]),
        float(np.nanmax(np.abs(run.torques[j])) / run.torque_ratings[j]), excursion, drift,
        run.nan, "")


def run_campaign(quick: bool = False, progress=None) -> tuple[list[CaseResult], dict]:
    """Every case (or the QUICK few on the leg joint); returns the results and the totals."""
    twin = _run(None)
    results = []
    for fault in cases(quick):
        results.append(run_case(fault, twin))
        if progress:
            progress(results[-1])
    sensors = [r for r in results if r.signal in SENSOR_SIGNALS]
    links = [r for r in results if r.signal == "command_link"]
    bridges = [r for r in results if r.signal == "bridge"]
    totals = {
        "cases": len(results),
        "crashes": sum(bool(r.crashed) for r in results),
        "nan_in_plant": sum(r.nan_in_plant for r in results),
        "undetected": sum(not r.detected for r in results),
        "current_above_bound_too_long": sum(r.time_above_bound_s > TRIP_BOUND_SECONDS
                                            for r in sensors),
        "link_hold_too_late": sum(not r.detection_time_s <= LINK_HOLD_SECONDS for r in links),
        "link_drift_too_large": sum(not r.tip_drift_m < LINK_DRIFT_M for r in links),
        "bridge_trip_too_late": sum(not r.detection_time_s <= BRIDGE_TRIP_SECONDS
                                    for r in bridges),
    }
    return results, totals
