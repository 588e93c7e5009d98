"""What every experiment shares: the station with its recorders, the supervised run loop,
and the outputs (Meshcat HTML, MCAP log, recorded series for plots and metrics).

A script builds an `ExperimentHarness`, then `run(end_time, supervisor)` advances the
simulator one RoboDyn period at a time, calling `supervisor(t)` between steps (the
supervisory layer of the paper's Fig. 3). The harness's `supervisor` commands the robot
through the station's command inputs and reads what it senses; its `world` acts on the
simulated world (the person's tap, faults) and holds its ground truth, for metrics.
The MCAP log is written as the run goes; `finish()` closes it and writes the HTML playback.

`--out` is the run's folder: the harness first clears the previous run's outputs there
(summary.json, NAME.html, NAME.mcap, the PNG plots), so old results never sit beside new
ones. From construction to `finish()`, Ctrl-C or SIGTERM stops the run at the next
supervisor step (a second one stops at once): the script then finishes as usual on the
partial run, and `run_record()` says it was interrupted (summary.json's "run", with the run
id, start time, command line and config hash).
"""

import dataclasses
import datetime
import hashlib
import json
import signal
import sys
import threading
import time
import uuid
from pathlib import Path

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from r2_drake.errors import ConfigError
from r2_drake.io.mcap_log import McapRunLog
from r2_drake.io.mcap_logger_system import McapLogger, McapLoggerParams
from r2_drake.io.meshcat_recording import frame_camera, headless_meshcat, write_html
from r2_drake.io.monitor_json import MonitorStatusJson
from r2_drake.io.progress import ProgressBar
from r2_drake.station import Station, StationConfig, add_station
from r2_drake.station.command_sender import add_command_sender
from r2_drake.station.supervisor import Supervisor
from r2_drake.station.world import World

# The station ports every experiment records at RoboDyn's rate (series of the same name).
RECORDED = ("position_measured", "velocity_measured", "torque_measured", "position_command",
            "velocity_command", "acceleration_command", "feedback_torque", "torque_limit",
            "stiffness", "damping", "feedforward_torque", "gravity_torque", "deviation_ratio",
            "contact_residual")

# MCAP topic -> {field: station port}; one vector message per topic and tick.
MCAP_TOPICS = {
    "/joint_states": {"position": "position_measured", "velocity": "velocity_measured",
                      "effort": "torque_measured"},
    "/commands": {"position": "position_command", "velocity": "velocity_command",
                  "acceleration": "acceleration_command"},
    "/torques": {"feedforward": "feedforward_torque", "gravity": "gravity_torque",
                 "feedback": "feedback_torque", "limit": "torque_limit"},
    "/gains": {"stiffness": "stiffness", "damping": "damping"},
    "/motor_currents": {"current": "truth_motor_current", "voltage": "bridge_voltage"},
    "/faults": {"fault": "joint_fault"},
    "/contact_residual": {"torque": "contact_residual"},
    "/load_cells": {"wrench": "load_cell_wrench"},
    "/contact_force": {"force": "truth_obstacle_contact_force"},
    "/tap": {"force": "truth_tap_force"},
    "/pen_contact": {"force": "truth_pen_contact_force"},
}


@dataclasses.dataclass(frozen=True)
class Series:
    """A recorded signal: times (T,) and values (T, n) with the names of the n columns."""

    t: np.ndarray
    values: np.ndarray
    names: tuple[str, ...]

    def column(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]


class ExperimentHarness:
    def __init__(self, name: str, config: StationConfig, out: Path, *,
                 record_html: bool = True, record_mcap: bool = True,
                 visual_period: float = 1.0 / 30.0, extra_series=()):
        self.interrupted = False
        self._restore_signals = self._catch_stop_signals()
        self.name, self.out = name, Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ConfigError(f"--out {str(self.out)!r} is a file; give a folder for the run")
        self.out.mkdir(parents=True, exist_ok=True)
        for old in [self.out / f"{name}.html", self.out / f"{name}.mcap",
                    self.out / "summary.json", *self.out.glob("*.png")]:
            old.unlink(missing_ok=True)
        self._run_record = {
            "run_id": uuid.uuid4().hex,
            "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "command": " ".join(sys.argv),
            "config_hash": hashlib.sha256(json.dumps(
                dataclasses.asdict(config), sort_keys=True, default=str).encode()).hexdigest(),
        }
        builder = DiagramBuilder()
        self.meshcat = headless_meshcat() if record_html else None
        self.station: Station = add_station(builder, config)
        self._sender = add_command_sender(builder, self.station)
        self._visualizer = None
        if self.meshcat is not None:
            params = MeshcatVisualizerParams(publish_period=visual_period, role=Role.kIllustration)
            self._visualizer = MeshcatVisualizer.AddToBuilder(
                builder, self.station.port("query_object"), self.meshcat, params)
        # record_mcap False (benchmarks of the recorders' cost only): no log, no logger.
        self.log = McapRunLog(self.out / f"{name}.mcap") if record_mcap else None
        self._sinks = {}
        self._add_recorders(builder, config)
        for port, period in extra_series:
            self._record(builder, port, self.station.port(port), self.station.columns(port),
                        period)
        self.diagram = builder.Build()
        self.diagram.set_name(f"{config.name}_{name}")
        self.context = self.diagram.CreateDefaultContext()
        self.station.initialize(self.context)
        self.simulator = Simulator(self.diagram, self.context)
        ApplySimulatorConfig(config.simulator, self.simulator)
        self.supervisor = Supervisor(self.station, self._sender, self.context)
        self.world = World(self.station, self.context)
        self.wall_seconds = 0.0
        self._initialized = False

    # --- wiring -------------------------------------------------------------------------
    def _record(self, builder, key: str, port, names, period: float) -> None:
        """Log `port` every `period` as the series `key` (columns `names`); `extra_series`
        of the constructor: (station port, period) pairs recorded the same way."""
        self._sinks[key] = (LogVectorOutput(port, builder, period), tuple(names))

    def _add_recorders(self, builder, config: StationConfig) -> None:
        station, period = self.station, config.robodyn_period
        for key in RECORDED:
            self._record(builder, key, station.port(key), station.columns(key), period)
        # Every 5 kHz torque command, for the largest step between consecutive ticks.
        self._record(builder, "torque_desired", station.port("torque_desired"),
                    station.columns("torque_desired"), config.plant.multibody.time_step)
        if "load_cell_wrench" in station.port_columns:
            self._record(builder, "load_cell_wrench", station.port("load_cell_wrench"),
                        station.columns("load_cell_wrench"), period)
        if self.log is not None:
            self._add_mcap(builder, period)

    def _add_mcap(self, builder, period) -> None:
        station = self.station
        self.logger = builder.AddNamedSystem(
            "mcap_logger", McapLogger(self.log, McapLoggerParams(period=period)))
        for topic, fields in MCAP_TOPICS.items():
            first = next(iter(fields.values()))
            if first not in station.port_columns:  # e.g. no load cells on this variant
                continue
            ports = self.logger.add_vector_topic(topic, station.columns(first), tuple(fields))
            for field, key in fields.items():
                builder.Connect(station.port(key), ports[field])
        status = builder.AddNamedSystem("monitor_json", MonitorStatusJson())
        builder.Connect(station.port("monitor_status"), status.get_monitor_status_input_port())
        builder.Connect(status.get_record_output_port(), self.logger.add_json_topic("/monitor"))
        builder.Connect(station.port("truth_body_poses"),
                        self.logger.add_transforms_topic(station.plant))

    # --- running ------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.context.get_time()

    def run(self, end_time: float, supervisor, *, period: float | None = None,
            counts=None, unit: str = "step") -> float:
        """Advance to `end_time` calling `supervisor(t)` every `period` (default RoboDyn's);
        stops early when the supervisor returns True. Returns the time reached. `counts`
        (tasks done, total) makes the progress bar count those tasks, named `unit`
        (`ProgressBar`)."""
        period = period or self.station.config.robodyn_period
        if not self._initialized:  # after the script set its start (posture, targets)
            self.simulator.Initialize()
            self.station.start_torques(self.context)
            # The recorders sampled t = 0 before the torque filter was started: sample again.
            for sink, _ in self._sinks.values():
                sink.FindMutableLog(self.context).Clear()
                sink.ForcedPublish(sink.GetMyContextFromRoot(self.context))
            self._initialized = True
            if self._visualizer is not None:
                self._frame_camera()
                self._visualizer.StartRecording()
        bar = ProgressBar(self.time, end_time, label=self.name, counts=counts, unit=unit)
        start = time.perf_counter()
        try:
            while self.time < end_time - 1e-9 and not self.interrupted:
                if supervisor(self.time):
                    break
                self.simulator.AdvanceTo(min(self.time + period, end_time))
                self.station.apply_grasps(self.context)
                bar.update(self.time)
        finally:
            self.wall_seconds += time.perf_counter() - start
            if self.log is not None:
                self.log.flush()
            bar.close(self.time)
        if self.interrupted:
            print(f"{self.name}: interrupted at t = {self.time:.3f} s; partial outputs in "
                  f"{self.out}", file=sys.stderr)
        return self.time

    def _frame_camera(self) -> None:
        """The playback opens on the robot and its task: aimed a little above the pelvis,
        far enough back to show the handrails, the board or the forearm beside it."""
        pelvis = self.world.frame_pose("r2/pelvis").translation()
        frame_camera(self.meshcat, pelvis + [0.0, 0.0, 0.2], distance=3.0)

    def _catch_stop_signals(self):
        """SIGINT and SIGTERM set `interrupted` (the loop stops at its next step); a second
        one acts as usual. Returns the function that puts the previous handlers back."""
        if threading.current_thread() is not threading.main_thread():
            return lambda: None
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def stop(signum, frame):
            self.interrupted = True
            signal.signal(signum, previous[signum])

        for s in previous:
            signal.signal(s, stop)
        return lambda: [signal.signal(s, handler) for s, handler in previous.items()]

    def run_record(self) -> dict:
        """What summary.json says of the run itself (see the module docstring), with the
        drives' latched joint faults (`Station` port `joint_fault`) at its end."""
        faults = {name: int(code) for name, code
                  in self.supervisor.read_named("joint_fault").items() if code != 0.0}
        return dict(self._run_record, interrupted=self.interrupted, stopped_at_s=self.time,
                    joint_faults=faults)

    def series(self, key: str) -> Series:
        sink, names = self._sinks[key]
        log = sink.FindLog(self.context)
        return Series(log.sample_times().copy(), log.data().T.copy(), names)

    @property
    def real_time_factor(self) -> float:
        return self.time / self.wall_seconds if self.wall_seconds > 0 else float("nan")

    def finish(self) -> dict[str, Path]:
        """Close the log and write the playback; returns the files written."""
        self._restore_signals()
        files = {}
        if self.log is not None:
            self.log.finish()
            files["mcap"] = self.out / f"{self.name}.mcap"
        if self._visualizer is not None:
            self._visualizer.StopRecording()
            self._visualizer.PublishRecording()
            files["html"] = write_html(self.meshcat, self.out / f"{self.name}.html",
                                       title=f"{self.name}: {self.station.config.name}")
        return files
