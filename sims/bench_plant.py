"""Wall seconds per simulated second of the bare R2 plant at a 5 kHz step (SAP), and what
it is made of: the plant is most of each station tick, the floor under the station's cost.

Each variant, welded on the stanchion and floating under ARGOS offload, with zero actuation
and the default posture, is timed as built and with every proximity pair filtered out (what
contact detection costs when nothing touches); the table also counts what the SAP problem
holds every step: the SAP constraints (couplers, grasp welds), the joints with finite limits
(each a limit constraint), the proximity geometries. Interleaved rounds, each figure the
fastest; compare ratios within one run.
Usage: python sims/bench_plant.py [--sim-seconds 0.3] [--rounds 3]
"""

import argparse
import time

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, DiscreteContactApproximation
from pydrake.multibody.tree import JointIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.model import add_r2
from r2_drake.model.geometry import exclude_self_collisions
from r2_drake.model.variants import VARIANTS
from r2_drake.plant.argos_offload import add_argos_offload

TIME_STEP = 2e-4  # s


def _build(variant: str, floating: bool, no_pairs: bool):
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
    geometries = scene_graph.model_inspector().GetAllGeometryIds(Role.kProximity)
    if no_pairs:
        scene_graph.collision_filter_manager(
            scene_graph.GetMyMutableContextFromRoot(context)).Apply(
            CollisionFilterDeclaration().ExcludeWithin(GeometrySet(geometries)))
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    limited = sum(
        np.isfinite(plant.get_joint(JointIndex(i)).position_lower_limits()).any()
        for i in range(plant.num_joints()))
    counts = (plant.num_velocities(), plant.num_constraints(), int(limited), len(geometries))
    return simulator, counts


def wall_per_sim_second(variant: str, floating: bool, no_pairs: bool,
                        sim_seconds: float) -> tuple[float, tuple]:
    simulator, counts = _build(variant, floating, no_pairs)
    start = time.perf_counter()
    simulator.AdvanceTo(sim_seconds)
    return (time.perf_counter() - start) / sim_seconds, counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=0.3)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    cases = [(v, f) for v in VARIANTS for f in (False, True)]
    best, counts = {}, {}
    for _ in range(args.rounds):
        for variant, floating in cases:
            for no_pairs in (False, True):
                ratio, counts[variant, floating] = wall_per_sim_second(
                    variant, floating, no_pairs, args.sim_seconds)
                key = (variant, floating, no_pairs)
                best[key] = min(best.get(key, ratio), ratio)
    print(f"{'variant':9s} {'base':9s} {'dofs':>4s} {'constr':>6s} {'limits':>6s} "
          f"{'geoms':>5s} {'us/tick':>8s} {'no pairs':>8s}")
    for variant, floating in cases:
        dofs, constraints, limits, geometries = counts[variant, floating]
        us = [1e6 * TIME_STEP * best[variant, floating, p] for p in (False, True)]
        print(f"{variant:9s} {'floating' if floating else 'welded':9s} {dofs:4d} "
              f"{constraints:6d} {limits:6d} {geometries:5d} {us[0]:8.0f} {us[1]:8.0f}")


if __name__ == "__main__":
    main()
