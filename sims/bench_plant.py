"""Wall seconds per simulated second of the bare R2 plant at a 5 kHz step (SAP), and what
it is made of: the plant is most of each station tick, the floor under the station's cost.

Each variant, welded on the stanchion and floating under ARGOS offload, with zero actuation
and the default posture, is timed as built and with every proximity pair filtered out (what
contact detection costs when nothing touches); the table also counts what the SAP problem
holds every step: the SAP constraints (couplers, grasp welds), the joints with finite limits
(each a limit constraint), the proximity geometries. Interleaved rounds, each figure the
fastest; compare ratios within one run.

`--options` times instead what Drake's own plant options do to the floating plant's cost per
tick (the climbs' plant), each against SAP with the model's limits in the same rounds:
TAMSI (refused where a coupler constraint needs SAP), the `lagged` and `similar` convex
approximations, SAP's near-rigid threshold, and the joint-limit constraints dropped on the
series-elastic motor joints, on the rigid joints (neck, wrists, fingers, grippers), or on
both. SAP's convergence tolerances are not reachable from pydrake (`SapSolverParameters`
is not bound), so they are not in the table. A cost is not the physics: an option is worth
adopting only where the golden trace stays within 1e-9 (tests/system/test_golden_trace.py).
Usage: python sims/bench_plant.py [--sim-seconds 0.3] [--rounds 3] [--options]
"""

import argparse
import time

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JointIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from r2_drake.model import add_r2
from r2_drake.model.geometry import exclude_self_collisions
from r2_drake.model.variants import VARIANTS
from r2_drake.plant.argos_offload import add_argos_offload

TIME_STEP = 2e-4  # s


# option name: (MultibodyPlantConfig fields, joints whose limits are dropped)
OPTIONS = {
    "sap": ({}, ()),
    "tamsi": ({"discrete_contact_approximation": "tamsi"}, ()),
    "lagged": ({"discrete_contact_approximation": "lagged"}, ()),
    "similar": ({"discrete_contact_approximation": "similar"}, ()),
    "near_rigid 0": ({"sap_near_rigid_threshold": 0.0}, ()),
    "near_rigid 10": ({"sap_near_rigid_threshold": 10.0}, ()),
    "no motor limits": ({}, ("motor",)),
    "no rigid limits": ({}, ("rigid",)),
    "no limits": ({}, ("motor", "rigid")),
}


def _drop_limits(plant, instance, kinds) -> None:
    """Infinite position limits (no SAP limit constraint) on the series-elastic motor joints
    (`NAME/motor`) and/or the rigid joints (revolute, neither motor nor spring)."""
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.num_positions() != 1 or joint.name().endswith("/spring"):
            continue
        kind = "motor" if joint.name().endswith("/motor") else "rigid"
        if kind in kinds:
            joint.set_position_limits([-np.inf], [np.inf])


def _build(variant: str, floating: bool, no_pairs: bool, option: str = "sap"):
    fields, dropped = OPTIONS[option]
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="sap")
    for field, value in fields.items():
        setattr(config, field, value)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    instance = add_r2(plant, variant=variant, base_frame=None if floating else "r2/robot_base")
    _drop_limits(plant, instance, dropped)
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
                        sim_seconds: float, option: str = "sap") -> tuple[float, tuple]:
    simulator, counts = _build(variant, floating, no_pairs, option)
    start = time.perf_counter()
    simulator.AdvanceTo(sim_seconds)
    return (time.perf_counter() - start) / sim_seconds, counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim-seconds", type=float, default=0.3)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--options", action="store_true",
                        help="time Drake's plant options instead (floating plant)")
    args = parser.parse_args()
    if args.options:
        return compare_options(args.sim_seconds, args.rounds)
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


def compare_options(sim_seconds: float, rounds: int) -> None:
    """us per tick of the floating plant per variant and option, fastest of `rounds`
    interleaved rounds; an option the plant refuses is shown with Drake's reason."""
    best, refused, limits = {}, {}, {}
    for _ in range(rounds):
        for variant in VARIANTS:
            for option in OPTIONS:
                if (variant, option) in refused:
                    continue
                try:
                    ratio, counts = wall_per_sim_second(variant, True, False, sim_seconds,
                                                        option)
                except RuntimeError as error:
                    refused[variant, option] = str(error).splitlines()[0][:60]
                    continue
                limits[variant, option] = counts[2]
                key = (variant, option)
                best[key] = min(best.get(key, ratio), ratio)
    print(f"{'option':16s}" + "".join(f"{v:>22s}" for v in VARIANTS))
    print(f"{'':16s}" + "".join(f"{'us/tick  vs sap  lim':>22s}" for _ in VARIANTS))
    for option in OPTIONS:
        cells = []
        for variant in VARIANTS:
            if (variant, option) in refused:
                cells.append(f"{'refused':>22s}")
                continue
            us = 1e6 * TIME_STEP * best[variant, option]
            ratio = best[variant, option] / best[variant, "sap"]
            cells.append(f"{us:10.0f} {ratio:7.2f} {limits[variant, option]:3d}")
        print(f"{option:16s}" + "".join(cells))
    for (variant, option), reason in refused.items():
        print(f"refused, {variant} {option}: {reason}")


if __name__ == "__main__":
    main()
