"""The physical side of the station: R2's series-elastic plant in its world, the ARGOS
offload, every motor's electrics (the drivers' sensors: `plant.driver_sensors`)."""

import dataclasses

from pydrake.multibody.plant import AddMultibodyPlant

from r2_drake.errors import ConfigError
from r2_drake.model import add_r2
from r2_drake.model.actuation import ActuationConfig
from r2_drake.model.geometry import exclude_self_collisions
from r2_drake.model.grasp import GRIPPERS, GraspWelds, add_grasp_welds
from r2_drake.model.gravity import set_gravity_mode
from r2_drake.model.obstacle import add_obstacle
from r2_drake.model.payload import add_payload
from r2_drake.model.pen import add_pen
from r2_drake.model.world import World, add_world
from r2_drake.plant.argos_offload import ArgosOffload
from r2_drake.plant.end_effector_camera import EndEffectorCamera
from r2_drake.plant.grasp_latch import GraspLatch
from r2_drake.plant.motor_electrics import MotorElectrics
from r2_drake.plant.obstacle_drivers import Obstacle, add_obstacle_drivers
from r2_drake.station.config import StationConfig


@dataclasses.dataclass(frozen=True)
class MultibodySide:
    """The multibody side alone: R2 in its world, its grasp welds, the ARGOS offload and the
    obstacle (the cost bench runs it without electrics)."""

    plant: object
    scene_graph: object
    r2: object  # ModelInstanceIndex
    world: World
    welds: GraspWelds
    offload: ArgosOffload | None
    obstacle: Obstacle | None


@dataclasses.dataclass(frozen=True)
class PlantSide(MultibodySide):
    """`MultibodySide` with every motor's electrics between the bridges and the actuation
    port, and the leg grippers' end-effector cameras and grasp latch (None: no grasp target
    in the world)."""

    electrics: MotorElectrics
    camera: EndEffectorCamera | None
    latch: GraspLatch | None


def add_plant_side(builder, config: StationConfig, actuation: ActuationConfig) -> PlantSide:
    parts = add_multibody_side(builder, config, actuation)
    plant = parts.plant
    electrics = builder.AddNamedSystem(
        "motor_electrics",
        MotorElectrics(plant, actuation=actuation, config=config.plant.electrics))
    builder.Connect(plant.get_state_output_port(), electrics.get_state_input_port())
    builder.Connect(electrics.get_actuation_output_port(), plant.get_actuation_input_port())
    camera, latch = _add_gripper_systems(builder, parts, config)
    return PlantSide(**{f.name: getattr(parts, f.name) for f in dataclasses.fields(parts)},
                     electrics=electrics, camera=camera, latch=latch)


def _add_gripper_systems(builder, parts: MultibodySide, config: StationConfig):
    """The leg grippers' cameras and grasp latch, (None, None) without grippers or rails."""
    plant, r2 = parts.plant, parts.r2
    tips = {tip: plant.GetBodyByName(tip, r2) for tip in GRIPPERS if plant.HasBodyNamed(tip, r2)}
    if not tips or not parts.world.grasp_targets:
        return None, None
    targets = []
    for instance in parts.world.grasp_targets.values():
        frame = plant.GetFrameByName("grasp", plant.GetModelInstanceByName(instance))
        targets.append((frame.body(), frame.GetFixedPoseInBodyFrame()))
    camera = builder.AddNamedSystem("end_effector_camera", EndEffectorCamera(
        plant, tips, targets, config.plant.camera,
        seed=config.plant.sensors.seed + config.plant.camera.seed))
    builder.Connect(plant.get_body_poses_output_port(), camera.get_input_port())
    jaws = {tip: (body, plant.GetJointByName(tip.replace("/tip", "/jawLeft"), r2))
            for tip, body in tips.items()}
    latch = builder.AddNamedSystem("grasp_latch", GraspLatch(
        plant, jaws, targets, config.plant.grasp, config.robodyn_period))
    builder.Connect(plant.get_state_output_port(), latch.GetInputPort("state"))
    builder.Connect(plant.get_body_poses_output_port(), latch.GetInputPort("body_poses"))
    return camera, latch


def add_multibody_side(builder, config: StationConfig,
                       actuation: ActuationConfig) -> MultibodySide:
    plant, scene_graph = AddMultibodyPlant(config.plant.multibody, builder)
    world = add_world(plant, config.world)
    robot = config.robot
    X_WB = None if robot.floating else robot.stanchion_transform()
    r2 = add_r2(plant, variant=robot.variant, series_elastic=True,
                base_frame=None if robot.floating else robot.base_frame, X_WB=X_WB,
                actuation=actuation)
    if robot.pen_gripper:
        if not plant.HasFrameNamed(robot.pen_gripper, r2):
            tips = [f"r2/{side}_leg/gripper/tip" for side in ("left", "right")
                    if plant.HasFrameNamed(f"r2/{side}_leg/gripper/tip", r2)]
            raise ConfigError(f"robot.pen_gripper = {robot.pen_gripper!r} is not a frame of "
                              f"the {robot.variant} robot; the gripper tips are {tips}")
        add_pen(plant, plant.GetFrameByName(robot.pen_gripper, r2))
    if robot.payload is not None:
        add_payload(plant, r2, robot.payload)
    welds = add_grasp_welds(plant, r2, world.grasp_targets)
    exclude_self_collisions(plant, scene_graph, r2)
    set_gravity_mode(plant, robot.gravity)
    obstacle = add_obstacle(plant, config.obstacle)  # None unless config.obstacle
    plant.Finalize()
    offload = None
    if robot.gravity == "argos":
        offload = builder.AddNamedSystem("argos_offload", ArgosOffload(plant, r2))
        builder.Connect(plant.get_state_output_port(), offload.get_state_input_port())
    # The obstacle's servo and tap; connects the offload's and the tap's spatial forces.
    obstacle = add_obstacle_drivers(builder, plant, obstacle, r2,
                                    [offload.get_spatial_forces_output_port()] if offload else [])
    return MultibodySide(plant, scene_graph, r2, world, welds, offload, obstacle)
