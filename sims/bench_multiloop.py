"""Microseconds per update of each Multi-Loop loop for 25 joints, and of the four-loop chain.

One "update" = evaluating the loop's main output at the tick, then the periodic discrete
update (`EvalUniquePeriodicDiscreteUpdate`) from the same context and writing it back: what
one 5 kHz tick costs in a simulation (the simulator pulls the chain's outputs from the
pre-update context, then computes every update from that same context). Inputs are fixed
random values (seeded). The chain row times one simulated tick of impedance -> torque ->
velocity -> current (latched), i.e. 1/5000 s of AdvanceTo. Each figure is the fastest of
`--repeats` runs: the machine is shared, and the minimum is the least disturbed.

    PYTHONPATH=. .venv/bin/python sims/bench_multiloop.py [--updates 2000] [--repeats 5]
"""

import argparse
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.multiloop import (
    ActuatorModel,
    CurrentLoop,
    ImpedanceLoop,
    PositionLoop,
    TorqueLoop,
    VelocityLoop,
    load_multiloop_gains,
)
from r2_drake.multiloop.wiring import add_series_elastic_loops

# R2's 25 series-elastic joints: 2 legs x 7, waist, 2 arms x (2 shoulder + 3 elbow).
GROUPS = ["leg"] * 14 + ["waist"] + (["arm_shoulder"] * 2 + ["arm_elbow"] * 3) * 2
N = len(GROUPS)


def actuators() -> ActuatorModel:
    """Representative figures (the bench measures cost, not behaviour)."""
    ones = np.ones(N)
    return ActuatorModel(
        gear_ratio=160 * ones, rotor_inertia=3e-5 * ones, torque_constant=0.07 * ones,
        back_emf_constant=0.07 * ones, resistance=0.5 * ones, inductance=4e-4 * ones,
        bus_voltage=48 * ones, coulomb_friction=0.01 * ones, viscous_friction=1e-4 * ones,
        current_limit=15 * ones, velocity_limit=2 * ones, spring_stiffness=3000 * ones,
        position_lower=-2 * ones, position_upper=2 * ones)


def loops(gains, model):
    rigid = [gains.neck] * N
    return {
        "ImpedanceLoop": (ImpedanceLoop([g.impedance for g in gains.for_groups(GROUPS)]),
                          "torque_desired"),
        "TorqueLoop": (TorqueLoop([g.torque for g in gains.for_groups(GROUPS)], model),
                       "motor_velocity_desired"),
        "VelocityLoop": (VelocityLoop([g.velocity for g in gains.for_groups(GROUPS)], model),
                         "current_desired"),
        "CurrentLoop": (CurrentLoop([g.current for g in gains.for_groups(GROUPS)], model),
                        "voltage"),
        "PositionLoop": (PositionLoop([g.position for g in rigid], model),
                         "motor_velocity_desired"),
    }


def time_loop(system, output_name, updates, rng):
    context = system.CreateDefaultContext()
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        port.FixValue(context, np.abs(rng.normal(0.0, 0.1, port.size())))
    output = system.GetOutputPort(output_name)
    period = system.period
    start = time.perf_counter()
    for k in range(updates):
        context.SetTime(k * period)
        output.Eval(context)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return (time.perf_counter() - start) / updates * 1e6


def time_chain(gains, model, updates, rng):
    builder = DiagramBuilder()
    chain = add_series_elastic_loops(builder, gains.for_groups(GROUPS), model, latch=True)
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    for system in (chain.impedance, chain.torque, chain.velocity, chain.current):
        context = system.GetMyMutableContextFromRoot(root)
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            if not port.HasValue(context):
                port.FixValue(context, np.abs(rng.normal(0.0, 0.1, port.size())))
    simulator.AdvanceTo(10 * chain.current.period)  # warm up
    start = time.perf_counter()
    simulator.AdvanceTo(root.get_time() + updates * chain.current.period)
    return (time.perf_counter() - start) / updates * 1e6


def fastest(repeats, timer, *args):
    return min(timer(*args) for _ in range(repeats))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=2000, help="updates timed per loop")
    parser.add_argument("--repeats", type=int, default=5, help="runs per row (fastest kept)")
    args = parser.parse_args()
    gains, model, rng = load_multiloop_gains(), actuators(), np.random.default_rng(0)
    rows = [(name, system.period,
             fastest(args.repeats, time_loop, system, output, args.updates, rng))
            for name, (system, output) in loops(gains, model).items()]
    rows.append(("chain (4 loops + hold), per tick", gains.leg.current.period,
                 fastest(args.repeats, time_chain, gains, model, args.updates, rng)))
    print(f"Multi-Loop microbenchmark, {N} joints per loop, {args.updates} updates each, "
          f"fastest of {args.repeats}")
    print(f"{'system':<34} {'period [ms]':>11} {'us/update':>10} {'cost/period':>12}")
    for name, period, micros in rows:
        print(f"{name:<34} {period * 1e3:>11.1f} {micros:>10.1f} "
              f"{micros * 1e-6 / period:>12.2f}")


if __name__ == "__main__":
    main()
