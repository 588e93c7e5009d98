"""Wall seconds per simulated second of the bare R2 plant at a 5 kHz step (SAP).

Each variant, welded on the stanchion and floating under ARGOS offload, with zero actuation
and the default posture; one run, so the ratios between rows are what to compare.
Usage: python sims/bench_plant.py [--sim-seconds 0.5]
"""

import argparse
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.model import add_r2
from r2_drake.model.geometry import exclude_self_collisions
from r2_drake.model.variants import VARIANTS
from r2_drake.plant.argos_offload import add_argos_offload

TIME_STEP = 2e-4  # s


def wall_per_sim_second(variant: str, floating: bool, sim_seconds: float) -> tuple[float, int]:
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    instance = add_r2(plant, variant=variant, base_frame=None if floating else "r2/robot_base")
    exclude_self_collisions(plant, scene_graph, instance)
    plant.Finalize()
    if floating:
        add_argos_offload(builder, plant, instance)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    plant.get_actuation_input_port().FixValue(plant_context, np.zeros(plant.num_actuators()))
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(sim_seconds)
    return (time.perf_counter() - start) / sim_seconds, plant.num_velocities()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=0.5)
    args = parser.parse_args()
    print(f"{'variant':10s} {'base':9s} {'dofs':>5s} {'wall s / sim s':>15s}")
    for variant in VARIANTS:
        for floating in (False, True):
            ratio, dofs = wall_per_sim_second(variant, floating, args.sim_seconds)
            base = "floating" if floating else "welded"
            print(f"{variant:10s} {base:9s} {dofs:5d} {ratio:15.2f}", flush=True)


if __name__ == "__main__":
    main()
