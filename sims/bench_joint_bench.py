"""Real-time factor of the joint bench (simulated seconds per wall second), per joint.

Runs `r2-sim joint-bench`'s tests for a leg, an arm and a rigid joint and prints, per test,
the simulated time, the wall time and their ratio; the stand plant alone at the same step
is the floor the Multi-Loop, electrics and sensors add to. One run each: compare rows.
Usage: PYTHONPATH=. python sims/bench_joint_bench.py [--joints NAME ...]
"""

import argparse
import time

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from r2_drake.joint_bench import measurements
from r2_drake.joint_bench.config import load_joint_bench_config
from r2_drake.joint_bench.run import TESTS, applicable_tests
from r2_drake.joint_bench.stand import add_stand, stand_joint
from r2_drake.model.actuation import load_actuation
from r2_drake.multiloop import load_multiloop_gains

DEFAULT_JOINTS = ("r2/left_leg/joint3", "r2/left_arm/joint2", "r2/neck/joint0")


def bare_stand_factor(stand, actuation, period, seconds=1.0) -> float:
    plant = MultibodyPlant(period)
    add_stand(plant, stand, actuation)
    plant.Finalize()
    simulator = Simulator(plant)
    plant.get_actuation_input_port().FixValue(simulator.get_mutable_context(), np.zeros(1))
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(seconds)
    return seconds / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--joints", nargs="+", default=list(DEFAULT_JOINTS))
    args = parser.parse_args()
    config, actuation, gains = load_joint_bench_config(), load_actuation(), load_multiloop_gains()
    print(f"{'joint':22s} {'test':10s} {'sim s':>7s} {'wall s':>7s} {'RTF':>7s}")
    for joint in args.joints:
        stand = stand_joint(joint, actuation=actuation)
        bench = measurements.Bench(stand, gains.for_groups([stand.group_name])[0], actuation,
                                  config)
        total_sim = total_wall = 0.0
        for name in applicable_tests(stand.series_elastic):
            before = bench.simulated_time()
            start = time.perf_counter()
            TESTS[name](bench)
            wall = time.perf_counter() - start
            sim = bench.simulated_time() - before
            total_sim, total_wall = total_sim + sim, total_wall + wall
            print(f"{joint:22s} {name:10s} {sim:7.2f} {wall:7.2f} {sim / wall:7.3f}")
        print(f"{joint:22s} {'all':10s} {total_sim:7.2f} {total_wall:7.2f} "
              f"{total_sim / total_wall:7.3f}")
        factor = bare_stand_factor(stand, actuation, config.plant.electrics.period)
        print(f"{joint:22s} {'bare stand':10s} {'':7s} {'':7s} {factor:7.1f}")


if __name__ == "__main__":
    main()
