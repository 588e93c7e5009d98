"""The world around R2: a mounting panel with a run of ISS-style handrails, a seat-track
segment and a whiteboard, each welded to the world. Sizes: models/README.md, "World"."""

import dataclasses

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant

from r2_drake.errors import ConfigError, within
from r2_drake.paths import MODELS_DIR

PACKAGE_XML = MODELS_DIR / "package.xml"
PACKAGE_URI = "package://r2_drake_models/world"


@dataclasses.dataclass
class WorldConfig:
    # Handrail origins on the panel as [x, y, z (m), yaw (rad)]; yaw 0: bar along world y.
    handrails: list[list[float]] = dataclasses.field(
        default_factory=lambda: [[0.0, 0.0, 0.0, 0.0], [0.6, 0.0, 0.0, 0.0], [1.2, 0.0, 0.0, 0.0]]
    )
    seat_track: list[float] = dataclasses.field(
        default_factory=lambda: [0.6, 0.6, 0.0, 0.0]
    )  # [x, y, z (m), yaw (rad)]; empty: none
    # Whiteboard face pose [x, y, z (m), roll, pitch, yaw (rad)]; empty: none
    whiteboard: list[float] = dataclasses.field(default_factory=list)
    panel_size: list[float] = dataclasses.field(
        default_factory=lambda: [3.0, 2.0]
    )  # m, the mounting panel under the handrails (z = 0 surface); empty: none

    def check(self) -> None:
        """ConfigError naming the field (`handrails[2]`), so a bad pose is refused at load
        rather than when the plant is built."""
        for i, pose in enumerate(self.handrails):
            _check_pose(pose, f"handrails[{i}]", 4, "[x, y, z, yaw]")
        if self.seat_track:
            _check_pose(self.seat_track, "seat_track", 4, "[x, y, z, yaw]")
        if self.whiteboard:
            _check_pose(self.whiteboard, "whiteboard", 6, "[x, y, z, r, p, y]")
        if self.panel_size and (len(self.panel_size) != 2 or not min(self.panel_size) > 0):
            raise ConfigError(f"panel_size = {self.panel_size}; expected [length, width] > 0 "
                              "(m)")

    def grasp_targets(self) -> list[str]:
        """The grasp target names `add_world` gives the configured objects."""
        names = [f"handrail_{i}" for i in range(len(self.handrails))]
        return names + (["seat_track"] if self.seat_track else [])


def _check_pose(values, field: str, size: int, layout: str) -> None:
    if len(values) != size or not np.all(np.isfinite(values)):
        raise ConfigError(f"{field} = {values}; expected {layout}, finite")


@dataclasses.dataclass(frozen=True)
class World:
    """The world objects added to the plant, by model instance; grasp targets by name."""

    grasp_targets: dict[str, str]  # target name -> model instance name holding a `grasp` frame
    whiteboard: str | None  # model instance name of the whiteboard (frame `face`), if any


def _pose4(values) -> RigidTransform:
    return RigidTransform(RollPitchYaw(0.0, 0.0, values[3]), values[:3])


def add_world(plant, config: WorldConfig | None = None) -> World:
    """Add the configured world objects to an unfinalized plant."""
    config = config or WorldConfig()
    within("world", config.check)
    targets = {}
    for i, pose in enumerate(config.handrails):
        name = f"handrail_{i}"
        _add_fixed_model(plant, "handrail", name, _pose4(pose))
        targets[name] = f"{name}::handrail"
    if config.seat_track:
        _add_fixed_model(plant, "seat_track", "seat_track", _pose4(config.seat_track))
        targets["seat_track"] = "seat_track::seat_track"
    whiteboard = None
    if config.whiteboard:
        values = config.whiteboard
        X = RigidTransform(RollPitchYaw(values[3:]), values[:3])
        _add_fixed_model(plant, "whiteboard", "whiteboard", X)
        whiteboard = "whiteboard::whiteboard"
    if config.panel_size:
        _add_panel(plant, config.panel_size)
    return World(grasp_targets=targets, whiteboard=whiteboard)


def grasp_map(config: WorldConfig) -> dict[str, RigidTransform]:
    """X_WG of every grasp target's `grasp` frame as the config lays them out: the map an
    operator gives the robot (the design's geometry, not a measurement)."""
    plant, context, world = _laid_out(config)
    return {name: plant.GetFrameByName("grasp", plant.GetModelInstanceByName(instance))
            .CalcPoseInWorld(context) for name, instance in world.grasp_targets.items()}


def whiteboard_face(config: WorldConfig) -> RigidTransform:
    """X_WF of the whiteboard's writing face as the config lays it out (its design pose);
    ValueError if the world has no whiteboard."""
    plant, context, world = _laid_out(config)
    if world.whiteboard is None:
        raise ConfigError("world.whiteboard is empty; there is no board face")
    return plant.GetFrameByName("face", plant.GetModelInstanceByName(world.whiteboard)) \
        .CalcPoseInWorld(context)


def _laid_out(config: WorldConfig):
    """A plant of the world alone (no robot), finalized, with its default context."""
    plant = MultibodyPlant(0.0)
    world = add_world(plant, config)
    plant.Finalize()
    return plant, plant.CreateDefaultContext(), world


def _add_fixed_model(plant, kind: str, name: str, X_WM: RigidTransform) -> None:
    parser = Parser(plant, name)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    (instance,) = parser.AddModels(url=f"{PACKAGE_URI}/{kind}.sdf")
    body = plant.GetBodyByName(kind, instance)
    plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WM)


def _add_panel(plant, size) -> None:
    thickness = 0.02
    X = RigidTransform([size[0] / 2 - 0.5, 0.0, -thickness / 2])
    shape = Box(size[0], size[1], thickness)
    world = plant.world_body()
    if plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(world, X, shape, "panel", [0.75, 0.78, 0.80, 1.0])
        plant.RegisterCollisionGeometry(world, X, shape, "panel", CoulombFriction(0.6, 0.5))
