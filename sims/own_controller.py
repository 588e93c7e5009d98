"""Your own controller on R2's drives: a 50 Hz joint-space controller instead of RoboDyn.

The legs station of `climb_legs.yaml` is built with `drive_commands: external`: it holds no
RoboDyn, and its inputs are the drives' 50 Hz packet (breadcrumbs, impedance, feedforward).
`JointSpaceController` below (a LeafSystem of a few dozen lines) sends the breadcrumbs and,
as its gravity torque, the spring torques it measured at the start (they hold the posture's
load), and Drake's own `ConstantVectorSource`s the impedance: it holds the start posture for
`--hold` seconds, then moves one joint of the free right leg by `--offset` rad over `--move`
seconds.
Prints the tracking error and writes DIR/own_controller.html (a Meshcat playback).

    .venv/bin/python sims/own_controller.py --out out_own
"""

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from r2_drake.io.meshcat_recording import frame_camera, headless_meshcat, write_html
from r2_drake.station import add_station, load_station_config

MOVED_JOINT = "r2/right_leg/joint3"
STIFFNESS = 800.0  # N m/rad: wn 20 rad/s on the free leg's ~2 kg m^2 (RoboDyn's climb)
DAMPING = 100.0  # N m s/rad: zeta ~1.2 on the same inertia
TORQUE_LIMIT = 100.0  # N m, the feedback limit of every series-elastic joint


class JointSpaceController(LeafSystem):
    """Breadcrumbs (q, v) for every joint at 50 Hz: the measured start posture, and from
    `hold` s on a cosine step of `offset` rad on joint `moved` lasting `move` s; the gravity
    torque: the spring torques measured at the start."""

    def __init__(self, joints, elastic, moved: str, offset: float, hold: float, move: float,
                 period: float = 0.02):
        super().__init__()
        self._n, self._moved = len(joints), list(joints).index(moved)
        self._offset, self._hold, self._move = offset, hold, move
        # The station senses the series-elastic joints; the others (the jaws) start at 0.
        self._measured = np.array([list(joints).index(name) for name in elastic])
        self._measured_port = self.DeclareVectorInputPort("position_measured", len(elastic))
        self._torque_port = self.DeclareVectorInputPort("torque_measured", len(elastic))
        self._start = self.DeclareDiscreteState(self._n)
        self._holding = self.DeclareDiscreteState(len(elastic))
        self._crumb = self.DeclareDiscreteState(2 * self._n)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort("position_command", self._n,
                                     lambda c, o: o.SetFromVector(self._crumbs(c)[:self._n]))
        self.DeclareVectorOutputPort("velocity_command", self._n,
                                     lambda c, o: o.SetFromVector(self._crumbs(c)[self._n:]))
        self.DeclareStateOutputPort("gravity_torque", self._holding)

    def _crumbs(self, context):
        return context.get_discrete_state(self._crumb).get_value()

    def _initialize(self, context, state):
        start = np.zeros(self._n)
        start[self._measured] = self._measured_port.Eval(context)
        state.set_value(self._start, start)
        state.set_value(self._holding, self._torque_port.Eval(context))
        state.set_value(self._crumb, np.concatenate([start, np.zeros(self._n)]))

    def _update(self, context, state):
        s = min(max((context.get_time() - self._hold) / self._move, 0.0), 1.0)
        q = context.get_discrete_state(self._start).get_value().copy()
        v = np.zeros(self._n)
        q[self._moved] += self._offset * (1.0 - math.cos(math.pi * s)) / 2.0
        if 0.0 < s < 1.0:
            v[self._moved] = self._offset * math.pi / (2.0 * self._move) * math.sin(math.pi * s)
        state.set_value(self._crumb, np.concatenate([q, v]))


@dataclasses.dataclass(frozen=True)
class Outcome:
    moved_rad: float  # q_measured of the moved joint at the end minus at the start
    moved_error_rad: float  # |q_command - q_measured| of the moved joint at the end
    max_move_error_rad: float  # largest |q_command - q_measured| of it while moving
    max_hold_drift_rad: float  # largest |q_measured - start| of every joint while holding
    max_drift_rad: float  # largest |q_measured - start| of the other joints, whole run
    joint_faults: int  # drives that latched a fault
    html: Path | None


def run(out: Path | None, *, hold: float = 2.0, move: float = 1.0, settle: float = 1.0,
        offset: float = 0.3) -> Outcome:
    """Build, simulate and measure; `out` None: no playback written."""
    config = dataclasses.replace(load_station_config("climb_legs.yaml"),
                                 drive_commands="external")
    builder = DiagramBuilder()
    station = add_station(builder, config)
    joints, elastic = station.columns("position_command"), station.columns("stiffness")
    controller = builder.AddNamedSystem("my_controller", JointSpaceController(
        joints, elastic, MOVED_JOINT, offset, hold, move, config.robodyn_period))
    for name in ("position_measured", "torque_measured"):
        builder.Connect(station.port(name), controller.GetInputPort(name))
    for name in ("position_command", "velocity_command", "gravity_torque"):
        station.connect_input(builder, controller.GetOutputPort(name), name)
    for name, value in (("stiffness", STIFFNESS), ("damping", DAMPING),
                        ("torque_limit", TORQUE_LIMIT), ("feedforward_torque", 0.0)):
        source = builder.AddNamedSystem(name, ConstantVectorSource(np.full(len(elastic), value)))
        station.connect_input(builder, source.get_output_port(), name)
    log = LogVectorOutput(station.port("position_measured"), builder, config.robodyn_period)
    command = LogVectorOutput(controller.GetOutputPort("position_command"), builder,
                              config.robodyn_period)
    meshcat = headless_meshcat() if out is not None else None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, station.port("query_object"), meshcat,
            MeshcatVisualizerParams(publish_period=1.0 / 30.0, role=Role.kIllustration))
    simulator = station.simulator(builder.Build())
    context = simulator.get_mutable_context()
    if meshcat is not None:
        frame_camera(meshcat, [0.3, 0.0, 1.2], distance=3.0)
        visualizer.StartRecording()
    simulator.AdvanceTo(hold + move + settle)
    q = log.FindLog(context).data().T
    t = log.FindLog(context).sample_times()
    q_cmd = command.FindLog(context).data().T[:, [joints.index(n) for n in elastic]]
    i = list(elastic).index(MOVED_JOINT)
    moving = (t > hold) & (t <= hold + move)
    others = [k for k in range(len(elastic)) if k != i]
    html = None
    if meshcat is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
        html = write_html(meshcat, Path(out) / "own_controller.html",
                          title="own controller: r2_climb_legs, drive_commands external")
    faults = station.read(context, "joint_fault")
    holding = t <= hold
    return Outcome(float(q[-1, i] - q[0, i]), float(abs(q_cmd[-1, i] - q[-1, i])),
                   float(np.abs(q_cmd[moving, i] - q[moving, i]).max()),
                   float(np.abs(q[holding] - q[0]).max()),
                   float(np.abs(q[:, others] - q[0, others]).max()),
                   int(np.count_nonzero(faults)), html)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out_own"))
    parser.add_argument("--hold", type=float, default=2.0, help="s holding the start posture")
    parser.add_argument("--move", type=float, default=1.0, help="s of the joint's move")
    parser.add_argument("--offset", type=float, default=0.3, help="rad the joint moves")
    args = parser.parse_args()
    outcome = run(args.out, hold=args.hold, move=args.move, offset=args.offset)
    print(f"{MOVED_JOINT}: moved {args.offset} rad; tracking error at the end "
          f"{outcome.moved_error_rad * 1e3:.2f} mrad, largest while moving "
          f"{outcome.max_move_error_rad * 1e3:.2f} mrad")
    print(f"holding: largest drift from the start {outcome.max_hold_drift_rad * 1e3:.3f} mrad;"
          f" the other joints over the run {outcome.max_drift_rad * 1e3:.2f} mrad; drives "
          f"with a latched fault: {outcome.joint_faults}")
    print(f"playback: {outcome.html}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
