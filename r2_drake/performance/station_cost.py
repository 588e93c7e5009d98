"""What the Python systems cost: wall seconds per simulated second of the R2 station against
its plant alone and against the same plant under Drake's own C++ controllers.

Each variant runs on the cost bench's station, `diagrams/bench.yaml` (welded on the stanchion at
`r2/robot_base`, Earth gravity, no obstacle; `legs` at the model's default angles, the variants
with arms in its posture, `cost_bench_config`) and four
diagrams are timed:

- `plant`: the bare series-elastic plant (SAP, 5 kHz), zero actuation.
- `plant_side`: the station's plant side, the plant with the motor electrics
  (`MotorElectrics`, a Python system) at zero bridge voltage.
- `station`: the whole station (plant, electrics, sensors, every Multi-Loop chain, RoboDyn)
  holding its initial posture.
- `drake`: the plant under C++ systems only: a joint PD on every actuated joint
  (a stateless `AffineSystem` u = Kp (q_d - q) - Kd v; `PidController` would add a
  continuous integral state and turn the discrete run into an integrated one) latched by a
  `ZeroOrderHold` at its Multi-Loop chain's period (0.2 ms; 2 ms for wrists and fingers),
  plus the gravity compensation of Drake's `InverseDynamics` held at RoboDyn's 0.02 s.

Every run starts after `Simulator.Initialize()` and a few untimed steps, so the figure is the
steady cost per simulated second; `max_link_drift` (largest |link angle - start| at the end)
shows that the controlled diagrams hold their posture.
"""

import cProfile
import dataclasses
import pstats
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, AffineSystem, MatrixGain, ZeroOrderHold

from r2_drake.errors import ConfigError
from r2_drake.model.actuation import ActuationConfig, load_actuation
from r2_drake.model.posture import series_elastic_joint_names, set_link_angles
from r2_drake.multiloop.config import load_multiloop_gains
from r2_drake.paths import DIAGRAMS_DIR
from r2_drake.plant.drive_index import actuator_names, drive_index
from r2_drake.station import StationConfig, add_station, load_station_config
from r2_drake.station.plant_side import add_multibody_side, add_plant_side

COST_BENCH_STATION = "bench.yaml"  # the cost bench's station (diagrams/), no experiment's
COST_BENCH_VARIANTS = ("legs", "no_hands", "full")  # 16, 34 and 58 actuators
CASES = ("plant", "plant_side", "station", "drake")
SETUP = ("bench.yaml: stanchion, welded at r2/robot_base, Earth gravity, no obstacle; "
         "legs variant at the model's default angles, full in bench.yaml's posture")
WARMUP_STEPS = 10  # plant steps run before the clock starts
PD_BANDWIDTH = 100.0  # rad/s, the baseline PD's natural frequency on the reflected rotor
PD_DAMPING_RATIO = 1.0


@dataclasses.dataclass(frozen=True)
class Measurement:
    """One timed run of one diagram."""

    variant: str
    case: str  # one of CASES
    sim_seconds: float  # s simulated (timed part)
    wall_seconds: float  # s of wall clock for it
    build_seconds: float  # s to build the diagram and its context (not in wall_seconds)
    num_systems: int  # leaf systems in the diagram
    num_python_systems: int  # of them, systems written in Python
    max_link_drift: float  # rad, largest |link angle - start| of an actuated joint at the end

    @property
    def wall_per_sim_second(self) -> float:
        return self.wall_seconds / self.sim_seconds


@dataclasses.dataclass(frozen=True)
class CostBenchRow:
    """One variant's table row: (a) plant, (b) station, (c) their ratio, (d) C++ baseline."""

    variant: str
    num_velocities: int  # plant velocities (with motor and spring coordinates)
    num_actuators: int
    plant: float  # wall s / sim s, bare plant, zero actuation
    plant_side: float  # wall s / sim s, plant + motor electrics, zero bridge voltage
    station: float  # wall s / sim s, the whole station holding its posture
    drake: float  # wall s / sim s, the plant under Drake's C++ PD and gravity compensation
    station_over_plant_side: float  # (c): what the controllers add to the plant side
    station_over_drake: float  # the Python controllers against C++ ones at the same rates
    station_over_plant: float  # the station against the bare plant
    us_per_tick: dict[str, float]  # us of wall time per plant step, each case


@dataclasses.dataclass(frozen=True)
class Crossings:
    """Python crossings per 5 kHz tick of a station run (from cProfile's call counts)."""

    variant: str
    callbacks_per_tick: float  # Python functions called from C++ (outputs, updates, events)
    evals_per_tick: float  # port and cache Evals made from Python


@dataclasses.dataclass(frozen=True)
class ProfileEntry:
    """cProfile of a station run: one source file's (or function's) own time."""

    name: str
    tottime: float  # s, time spent in it excluding callees
    calls: int


def cost_bench_config(variant: str) -> StationConfig:
    """The cost bench's station for `variant`: bench.yaml's posture (the arms down, elbows
    bent) on the variants with arms, the model's default angles on `legs`. `full` at its
    default angles holds its arms out level, which its elbow drives cannot under Earth gravity
    with the hands on (over-current trips within 0.02 s, measured)."""
    config = load_station_config(COST_BENCH_STATION)
    robot = config.robot
    if variant != robot.variant:
        robot = dataclasses.replace(robot, variant=variant, initial_posture={} if
                                    variant == "legs" else robot.initial_posture)
    return dataclasses.replace(config, name=f"bench_{variant}", robot=robot)


def _add_drake_controllers(builder, plant, config: StationConfig, actuation: ActuationConfig,
                           q_start: np.ndarray) -> None:
    """C++ joint PD per Multi-Loop rate group, each behind its ZOH, + held gravity comp."""
    names = actuator_names(plant)
    drives = drive_index(plant, names, actuation, owner="cost bench")
    gains = load_multiloop_gains(DIAGRAMS_DIR / config.multiloop_gains)
    elastic = set(series_elastic_joint_names(plant))
    period = np.array([
        config.plant.multibody.time_step if name in elastic
        else gains.for_groups([actuation.group_name_of(name)])[0].position.period
        for name in names])
    inertia = drives.column("rotor_inertia") * drives.column("gear_ratio") ** 2  # kg m^2
    kp = inertia * PD_BANDWIDTH**2
    kd = 2.0 * PD_DAMPING_RATIO * inertia * PD_BANDWIDTH
    nx, nu = plant.num_multibody_states(), plant.num_actuators()
    adder = builder.AddNamedSystem("actuation_sum", Adder(len(set(period)) + 1, nu))
    for i, T in enumerate(sorted(set(period))):
        rows = np.isclose(period, T)
        D = np.zeros((nu, nx))
        D[rows, drives.motor_q[rows]] = -kp[rows]
        D[rows, drives.motor_v[rows]] = -kd[rows]
        y0 = np.where(rows, kp * q_start[drives.motor_q], 0.0)
        pd = builder.AddNamedSystem(f"pd_{round(1.0 / T)}hz", AffineSystem(
            np.zeros((0, 0)), np.zeros((0, nx)), np.zeros(0), np.zeros((nu, 0)), D, y0))
        hold = builder.AddNamedSystem(f"pd_{round(1.0 / T)}hz_hold", ZeroOrderHold(T, nu))
        builder.Connect(plant.get_state_output_port(), pd.get_input_port())
        builder.Connect(pd.get_output_port(), hold.get_input_port())
        builder.Connect(hold.get_output_port(), adder.get_input_port(i))
    gravity = builder.AddNamedSystem("gravity_compensation", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    to_actuators = builder.AddNamedSystem("gravity_to_actuators",
                                          MatrixGain(plant.MakeActuationMatrix().T))
    hold = builder.AddNamedSystem("gravity_hold", ZeroOrderHold(config.robodyn_period, nu))
    builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(), to_actuators.get_input_port())
    builder.Connect(to_actuators.get_output_port(), hold.get_input_port())
    builder.Connect(hold.get_output_port(), adder.get_input_port(len(set(period))))
    builder.Connect(adder.get_output_port(), plant.get_actuation_input_port())


def _build(variant: str, case: str):
    """(diagram, plant, root context) of `case`, at its start posture, not yet simulated."""
    if case not in CASES:
        raise ConfigError(f"case = {case!r}; allowed: {list(CASES)}")
    config = cost_bench_config(variant)
    actuation = load_actuation()
    builder = DiagramBuilder()
    station = None
    if case == "station":
        station = add_station(builder, config)
        plant = station.plant
    elif case == "plant_side":
        side = add_plant_side(builder, config, actuation)
        plant, r2, welds = side.plant, side.r2, side.welds
    else:
        bare = add_multibody_side(builder, config, actuation)
        plant, r2, welds = bare.plant, bare.r2, bare.welds
    if case == "drake":
        start = plant.CreateDefaultContext()
        set_link_angles(plant, start, config.robot.initial_posture, r2)
        _add_drake_controllers(builder, plant, config, actuation,
                               plant.GetPositionsAndVelocities(start))
    diagram = builder.Build()
    if station is not None:
        return diagram, plant, station.simulator(diagram), actuation
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    set_link_angles(plant, plant_context, config.robot.initial_posture, r2)
    welds.release_all(plant, plant_context)
    if case == "plant":
        plant.get_actuation_input_port().FixValue(plant_context, np.zeros(plant.num_actuators()))
    elif case == "plant_side":
        side.electrics.get_bridge_voltage_input_port().FixValue(
            side.electrics.GetMyContextFromRoot(context), np.zeros(plant.num_actuators()))
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    return diagram, plant, simulator, actuation


def _link_positions(plant, context, actuation) -> np.ndarray:
    drives = drive_index(plant, actuator_names(plant), actuation, owner="cost bench")
    return drives.link_position(plant.GetPositionsAndVelocities(
        plant.GetMyContextFromRoot(context)))


def _leaf_systems(diagram) -> list:
    """Every leaf system, nested diagrams (the station) opened."""
    leaves = []
    for system in diagram.GetSystems():
        leaves += _leaf_systems(system) if hasattr(system, "GetSystems") else [system]
    return leaves


def _is_python(system) -> bool:
    return not type(system).__module__.startswith("pydrake")


def measure(variant: str, case: str, sim_seconds: float) -> Measurement:
    """Build `case` for `variant` and time `sim_seconds` of simulation."""
    if not sim_seconds > 0:
        raise ConfigError(f"sim_seconds = {sim_seconds}; must be > 0 (s)")
    start = time.perf_counter()
    diagram, plant, simulator, actuation = _build(variant, case)
    context = simulator.get_context()
    simulator.AdvanceTo(WARMUP_STEPS * plant.time_step())
    build_seconds = time.perf_counter() - start
    q0 = _link_positions(plant, context, actuation)
    t0 = context.get_time()
    start = time.perf_counter()
    simulator.AdvanceTo(t0 + sim_seconds)
    wall = time.perf_counter() - start
    drift = float(np.max(np.abs(_link_positions(plant, context, actuation) - q0)))
    leaves = _leaf_systems(diagram)
    return Measurement(variant, case, sim_seconds, wall, build_seconds, len(leaves),
                       sum(_is_python(s) for s in leaves), drift)


def measure_all(variants=COST_BENCH_VARIANTS, sim_seconds: float = 0.3,
                repeats: int = 3) -> list[Measurement]:
    """Every case of every variant, `repeats` rounds in turn (so a load change on the machine
    hits all diagrams alike); each (variant, case) keeps its fastest round."""
    if repeats < 1:
        raise ConfigError(f"repeats = {repeats}; must be >= 1")
    best: dict[tuple[str, str], Measurement] = {}
    for _ in range(repeats):
        for variant in variants:
            for case in CASES:
                m = measure(variant, case, sim_seconds)
                key = (variant, case)
                if key not in best or m.wall_seconds < best[key].wall_seconds:
                    best[key] = m
    return [best[(v, c)] for v in variants for c in CASES]


def cost_bench_row(measurements: list[Measurement], num_velocities: int,
                   num_actuators: int) -> CostBenchRow:
    """Combine one variant's four measurements into its table row."""
    by_case = {m.case: m.wall_per_sim_second for m in measurements}
    missing = [c for c in CASES if c not in by_case]
    if missing or len({m.variant for m in measurements}) != 1:
        raise ConfigError(f"measurements of cases {sorted(by_case)} for variants "
                          f"{sorted({m.variant for m in measurements})}: need {list(CASES)} "
                          "of one variant")
    step = cost_bench_config(measurements[0].variant).plant.multibody.time_step
    ticks_per_second = 1.0 / step
    return CostBenchRow(measurements[0].variant, num_velocities, num_actuators,
                        by_case["plant"], by_case["plant_side"], by_case["station"],
                        by_case["drake"], by_case["station"] / by_case["plant_side"],
                        by_case["station"] / by_case["drake"],
                        by_case["station"] / by_case["plant"],
                        {c: 1e6 * by_case[c] / ticks_per_second for c in CASES})


def plant_size(variant: str) -> tuple[int, int]:
    """(velocities, actuators) of the variant's cost-bench plant."""
    plant = add_multibody_side(DiagramBuilder(), cost_bench_config(variant),
                               load_actuation()).plant
    return plant.num_velocities(), plant.num_actuators()


def _profiled_station_run(variant: str, sim_seconds: float) -> dict:
    """pstats of `sim_seconds` of the station: (file, line, function) -> (cc, nc, tt, ct,
    callers)."""
    _, plant, simulator, _ = _build(variant, "station")
    simulator.AdvanceTo(WARMUP_STEPS * plant.time_step())  # compiled kernels loaded
    end = simulator.get_context().get_time() + sim_seconds
    profiler = cProfile.Profile()
    # Through a lambda, so that AdvanceTo is a profiled builtin: the caller of the
    # callbacks it makes (updates, events).
    profiler.runcall(lambda: simulator.AdvanceTo(end))
    return pstats.Stats(profiler).stats


def count_crossings(variant: str, sim_seconds: float) -> Crossings:
    """Callbacks (Python functions entered from C++: their profiled caller is a builtin,
    the simulator's AdvanceTo or an Eval) and Evals per tick of a station run."""
    stats = _profiled_station_run(variant, sim_seconds)
    callbacks = evals = 0
    for (filename, _, function), (_, calls, _, _, callers) in stats.items():
        if filename == "~":
            if function.endswith(".Eval>"):
                evals += calls
            continue
        callbacks += sum(c[1] for key, c in callers.items()
                         if key[0] == "~" and "pydrake" in key[2])
    ticks = sim_seconds / cost_bench_config(variant).plant.multibody.time_step
    return Crossings(variant, callbacks / ticks, evals / ticks)


def profile_station(variant: str, sim_seconds: float, top: int = 10):
    """cProfile of a station run: (total tottime s, by source file, by function), each list
    the `top` tottimes. C++ time shows under the builtin that ran it ("~")."""
    stats = _profiled_station_run(variant, sim_seconds)
    by_file: dict[str, list[float]] = {}
    by_function = []
    for (filename, line, function), (_, calls, tottime, _, _) in stats.items():
        short = _short_path(filename)
        entry = by_file.setdefault(short, [0.0, 0])
        entry[0] += tottime
        entry[1] += calls
        by_function.append(ProfileEntry(f"{short}:{line}({function})", tottime, calls))
    files = [ProfileEntry(name, tt, int(n)) for name, (tt, n) in by_file.items()]
    key = lambda e: -e.tottime  # noqa: E731
    total = sum(e.tottime for e in files)
    return total, sorted(files, key=key)[:top], sorted(by_function, key=key)[:top]


def _short_path(filename: str) -> str:
    for marker in ("/r2_drake/", "/pydrake/", "/numpy/"):
        if marker in filename:
            return marker.strip("/") + "/" + filename.split(marker, 1)[1]
    return filename  # "~" for builtins (the C++ calls: AdvanceTo, Eval, ...)
