"""Render R2 standing in its default pose among the handrails to a Meshcat HTML file."""


from pydrake.geometry import MeshcatVisualizer
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from r2_drake.commands.common import add_out_argument, add_variant_argument
from r2_drake.io.meshcat_recording import frame_camera, headless_meshcat, write_html
from r2_drake.model import add_r2
from r2_drake.model.builder import X_WORLD_ROBOT_BASE
from r2_drake.model.world import add_world


def configure(parser) -> None:
    add_variant_argument(parser)
    add_out_argument(parser, "render")


def run(args) -> int:
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=2e-4)
    add_world(plant)
    # Lift the stanchion so the gripper tips (1.361 m below r2/robot_base) touch the handrails.
    X_WB = RigidTransform([0.0, 0.0, 1.42]) @ X_WORLD_ROBOT_BASE
    add_r2(plant, variant=args.variant, X_WB=X_WB)
    plant.Finalize()
    meshcat = headless_meshcat()
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.ForcedPublish(context)
    pelvis = plant.GetBodyByName("r2/pelvis").EvalPoseInWorld(plant.GetMyContextFromRoot(context))
    frame_camera(meshcat, pelvis.translation() + [0.0, 0.0, 0.3])
    path = write_html(meshcat, args.out / f"r2_{args.variant}.html",
                      title=f"R2 {args.variant}")
    print(f"wrote {path} (open it in a browser; it needs no network)")
    return 0
