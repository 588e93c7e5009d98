"""A payload R2 carries: a solid box (or a point mass) welded to one of its links, in the
plant only.

The controllers' rigid models (r2_drake/robodyn/rigid_models.py) are built without it, so the
payload is a model mismatch, as a real unknown load is. Its body joins R2's model instance,
so the ARGOS offload, which carries the weight of R2's bodies through their centre of mass,
carries the payload's too (ARGOS holds whatever hangs from it). It has no geometry: a mass
to carry, not a shape to collide with.
"""

import dataclasses
import math

from pydrake.math import RigidTransform
from pydrake.multibody.tree import SpatialInertia, WeldJoint

from r2_drake.errors import ConfigError
from r2_drake.model import variants
from r2_drake.model.description import load_r2c6

PAYLOAD_BODY = "r2/payload"


@dataclasses.dataclass
class PayloadConfig:
    frame: str = ""  # link of R2 it is welded to, e.g. r2/pelvis
    mass: float = 0.0  # kg; 0: no payload body
    offset: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.0])  # m, the box centre in `frame`
    size: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.0])  # m, box edges along frame x, y, z; 0: point

    def check(self, variant: str, field: str = "robot.payload") -> None:
        """ValueError naming the field; `frame` must be a link of the robot `variant`."""
        links = variants.links_of(load_r2c6(), variant)
        if self.frame not in links:
            raise ConfigError(f"{field}.frame = {self.frame!r} is not a link of the {variant} "
                              f"robot; allowed: {sorted(links)}")
        if not (math.isfinite(self.mass) and self.mass >= 0):
            raise ConfigError(f"{field}.mass = {self.mass}; must be finite and >= 0 (kg)")
        if len(self.offset) != 3 or not all(math.isfinite(v) for v in self.offset):
            raise ConfigError(f"{field}.offset = {self.offset}; expected [x, y, z] (m), finite")
        point = list(self.size) == [0.0, 0.0, 0.0]
        if len(self.size) != 3 or not (point or all(math.isfinite(v) and v > 0
                                                     for v in self.size)):
            raise ConfigError(f"{field}.size = {self.size}; expected [x, y, z] (m), each > 0, "
                              "or [0, 0, 0] (a point mass)")


def add_payload(plant, r2_instance, config: PayloadConfig) -> None:
    """Weld the payload to its link of an unfinalized plant (nothing for a zero mass)."""
    if config.mass == 0:
        return
    if list(config.size) == [0.0, 0.0, 0.0]:
        M_BBo = SpatialInertia.PointMass(config.mass, [0.0, 0.0, 0.0])
    else:
        M_BBo = SpatialInertia.SolidBoxWithMass(config.mass, *config.size)
    body = plant.AddRigidBody(PAYLOAD_BODY, r2_instance, M_BBo)
    link = plant.GetBodyByName(config.frame, r2_instance)
    plant.AddJoint(WeldJoint(f"{PAYLOAD_BODY}/weld", link.body_frame(), body.body_frame(),
                             RigidTransform(config.offset)))
