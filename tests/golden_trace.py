"""The golden trace: every 5 kHz sample of a moving station, to pin the hot path's results.

Two runs, both on the cost bench's station (`diagrams/bench.yaml`, `cost_bench_config`):

- `legs`, 0.5 s: the experiments' sensors (quantised encoders, no noise); at t = 0 RoboDyn
  is sent a 0.4 s joint goal on three joints of each leg, so the breadcrumbs, the impedance,
  torque, velocity and current loops and Inverse Dynamics all move.
- `no_hands`, 0.2 s: the joint bench's noisy, quantised sensors (every noise stream and
  quantiser runs) and a 0.15 s goal on the arms, the waist, the neck and the wrists (the 500
  Hz rigid chain and the 5 kHz neck chain move too).

Recorded per sample (a C++ `VectorLogSink` at the plant step): the plant's state (link,
motor and spring angles and rates: the spring torques are k times the spring angles), every
motor current and every bridge voltage. Record anew with `python -m tests.golden_trace`;
`tests/system/test_golden_trace.py` reproduces both to 1e-9 relative.
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from r2_drake.model.actuation import load_actuation
from r2_drake.performance.station_cost import cost_bench_config
from r2_drake.plant.config import SensorConfig
from r2_drake.robodyn.kinematics.goals import JointGoal
from r2_drake.station import add_station
from r2_drake.station.brainstem import (
    ROBODYN_SENSING,
    add_robodyn,
    build_models,
    connect_robodyn,
)
from r2_drake.station.command_sender import CommandSender
from r2_drake.station.drive_packet import PACKET

DATA_DIR = Path(__file__).parent / "data"
SIGNALS = ("state", "motor_current", "bridge_voltage")

NOISY_SENSORS = SensorConfig(  # diagrams/joint_bench.yaml's figures, seed 7
    seed=7, motor_velocity_noise=0.02, link_position_resolution=2.4e-5,
    link_velocity_noise=1.0e-3, deflection_resolution=1.2e-5, deflection_noise=1.0e-5,
    phase_current_resolution=0.01, phase_current_noise=0.02)


@dataclasses.dataclass(frozen=True)
class Case:
    variant: str
    sim_seconds: float
    goal: dict[str, float]  # link angle offsets from the start posture [rad]
    goal_seconds: float
    sensors: SensorConfig

    @property
    def path(self) -> Path:
        return DATA_DIR / f"golden_{self.variant}.npz"


CASES = (
    Case("legs", 0.5, {f"r2/{side}_leg/joint{j}": 0.08 * sign
                       for side, sign in (("left", 1.0), ("right", -1.0)) for j in (1, 3, 5)},
         0.4, SensorConfig()),
    Case("no_hands", 0.2, {"r2/left_arm/joint1": -0.1, "r2/right_arm/joint3": 0.1,
                           "r2/waist/joint0": 0.05, "r2/neck/joint0": 0.1,
                           "r2/left_arm/wrist/pitch": 0.1, "r2/right_arm/wrist/yaw": -0.1},
         0.15, NOISY_SENSORS),
)


def run(case: Case, robodyn_outside: bool = False,
        multiloop_gains: str | None = None) -> dict[str, np.ndarray]:
    """Simulate `case`; returns the sample times, each of SIGNALS as (samples, n), the
    drives' latched `joint_fault` codes at the end (not recorded: a fault-free run has none)
    and the actuator names of the motor_current columns. `robodyn_outside`: the station is
    built with `drive_commands: external` and RoboDyn is wired outside it (`connect_robodyn`
    onto the station's ports), as a user's own controller would be. `multiloop_gains`: a
    gains file in place of the station's (the same move with other drive gains)."""
    config = cost_bench_config(case.variant)
    config = dataclasses.replace(
        config, plant=dataclasses.replace(config.plant, sensors=case.sensors),
        drive_commands="external" if robodyn_outside else "robodyn",
        multiloop_gains=multiloop_gains or config.multiloop_gains)
    builder = DiagramBuilder()
    station = add_station(builder, config)
    robodyn = station.robodyn
    if robodyn_outside:
        robodyn = add_robodyn(builder, config, build_models(config, load_actuation()),
                              station.columns("joint_fault"))
        connect_robodyn(builder, robodyn,
                        {name: station.port(name) for name in ROBODYN_SENSING},
                        {name: station.input(name) for name in PACKET})
    sender = builder.AddSystem(CommandSender(config.robodyn_period))
    builder.Connect(sender.GetOutputPort("monitor_command"),
                    robodyn.diagram.GetInputPort("monitor_command") if robodyn_outside
                    else station.input("monitor_command"))
    step = config.plant.multibody.time_step
    sinks = {
        key: LogVectorOutput(station.port(port), builder, step)
        for key, port in (("state", "truth_plant_state"), ("motor_current", "truth_motor_current"),
                          ("bridge_voltage", "bridge_voltage"))
    }
    simulator = station.simulator(builder.Build(), robodyn=robodyn)
    context = simulator.get_mutable_context()
    start = robodyn.diagram.GetOutputPort("position_command").Eval(
        robodyn.diagram.GetMyContextFromRoot(context))
    names = robodyn.manager.joint_names()
    goal = JointGoal({name: start[names.index(name)] + offset
                      for name, offset in case.goal.items()}, case.goal_seconds)
    sender.send_monitor(sender.GetMyMutableContextFromRoot(context), goal)
    simulator.AdvanceTo(case.sim_seconds)
    logs = {key: sink.FindLog(context) for key, sink in sinks.items()}
    result = {"t": logs["state"].sample_times().copy()}
    result.update({key: log.data().T.copy() for key, log in logs.items()})
    result["joint_fault"] = station.port("joint_fault").Eval(
        station.diagram.GetMyContextFromRoot(context)).copy()
    result["actuators"] = station.columns("truth_motor_current")
    return result


def record() -> None:
    DATA_DIR.mkdir(exist_ok=True)
    for case in CASES:
        trace = run(case)
        np.savez_compressed(case.path, t=trace["t"], **{k: trace[k] for k in SIGNALS})
        print(f"{case.path}: {trace['t'].size} samples, "
              + ", ".join(f"{k} {trace[k].shape[1]}" for k in SIGNALS))


if __name__ == "__main__":
    sys.exit(record())
