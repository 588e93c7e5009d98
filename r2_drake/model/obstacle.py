"""A person's forearm in R2's workspace (paper IV-C) and the person's tap on the robot.

The forearm is a capsule body on a prismatic joint from the world, driven along a schedule
(moves into the arm's path, stays, leaves) by its own stiff position servo (`ObstacleServo`,
on the plant's applied generalized force: every plant actuator is one of R2's drives, see
models/README.md "Interact experiment"). The tap is a short force pulse on an R2 body
(`TapForce`, on the plant's applied spatial force input, merged with any other spatial
forces such as the ARGOS offload). Sizes and gains: models/README.md, "Interact experiment".

Build in two stages around `plant.Finalize()`: `add_obstacle` (here) adds the body, joint and
geometry; `r2_drake.plant.obstacle_drivers.add_obstacle_drivers` adds and connects the servo,
its schedule and the tap.
"""

import dataclasses

import numpy as np
from pydrake.geometry import Capsule
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.trajectories import PiecewisePolynomial

from r2_drake.errors import ConfigError
from r2_drake.model.contact_material import contact_material

SKIN = np.array([0.87, 0.68, 0.55, 1.0])


@dataclasses.dataclass
class TapConfig:
    body: str = "r2/left_palm"  # the R2 body the person taps
    point: list[float] = dataclasses.field(
        default_factory=lambda: [0.05, 0.0, 0.0])  # m, tap point in that body's frame
    force: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, -20.0])  # N, peak force, world frame
    duration: float = 0.1  # s, length of the half-sine pulse


@dataclasses.dataclass
class ObstacleConfig:
    name: str = "person_forearm"  # model instance and body name
    radius: float = 0.04  # m, capsule radius (an adult forearm, 8 cm across)
    length: float = 0.25  # m, cylinder length between the hemispherical ends
    mass: float = 1.5  # kg, forearm and hand
    # World pose [x, y, z (m), roll, pitch, yaw (rad)] of the forearm at joint position 0;
    # the capsule's axis is this frame's z.
    pose: list[float] = dataclasses.field(
        default_factory=lambda: [0.5, 0.32, 1.647, 0.0, 0.0, 0.0])
    axis: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 1.0, 0.0])  # direction of travel, world frame
    # [t (s), position along `axis` (m)] knots, strictly increasing t; smooth (zero-velocity
    # cubic) between knots, held before the first and after the last.
    schedule: list[list[float]] = dataclasses.field(
        default_factory=lambda: [[0.0, 0.4], [0.8, 0.0], [2.0, 0.0], [2.5, 0.4]])
    stiffness: float = 100000.0  # N/m, the servo's position gain
    damping_ratio: float = 1.0  # -, the servo's damping d = 2 zeta sqrt(k m)
    contact_stiffness: float = 40000.0  # N/m, point contact (ISO/TS 15066, lower arm)
    contact_dissipation: float = 2.0  # s/m, Hunt-Crossley dissipation (TAMSI/Similar/Lagged)
    # s, SAP's Kelvin-Voigt dissipation (the station's solver; it ignores the Hunt-Crossley
    # figure): c = k tau = 80 N s/m, that figure's d k x at a 1 mm press. Unset, SceneGraph's
    # 0.1 s made skin a 4000 N s/m damper: a 709 N one-step spike at first touch.
    contact_relaxation_time: float = 0.002
    friction: float = 0.5  # -, static and dynamic Coulomb friction of skin
    tap: TapConfig = dataclasses.field(default_factory=TapConfig)

    def check(self) -> None:
        """ValueError naming the field (`obstacle.<field>`) for a value out of range."""
        for field in ("radius", "length", "mass", "stiffness", "contact_stiffness"):
            _positive(f"obstacle.{field}", getattr(self, field))
        for field in ("damping_ratio", "contact_dissipation", "contact_relaxation_time",
                      "friction"):
            value = getattr(self, field)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(f"obstacle.{field} = {value}; must be finite and >= 0")
        _finite_list("obstacle.pose", self.pose, 6)
        _finite_list("obstacle.axis", self.axis, 3)
        if np.linalg.norm(self.axis) < 1e-9:
            raise ConfigError(f"obstacle.axis = {self.axis}; must be nonzero")
        rows = self.schedule
        if not rows or any(len(r) != 2 or not np.all(np.isfinite(r)) for r in rows):
            raise ConfigError(f"obstacle.schedule = {rows}; expected [[t, position], ...], "
                              "finite, at least one knot")
        times = [r[0] for r in rows]
        if times[0] < 0 or np.any(np.diff(times) <= 0):
            raise ConfigError(f"obstacle.schedule times {times}; must be >= 0 and strictly "
                              "increasing (s)")
        _finite_list("obstacle.tap.point", self.tap.point, 3)
        _finite_list("obstacle.tap.force", self.tap.force, 3)
        _positive("obstacle.tap.duration", self.tap.duration)

    def position(self, t: float) -> float:
        """Scheduled position (m) along `axis` at time t (s)."""
        return float(schedule_trajectory(self.schedule).value(t)[0, 0])

    def present_until(self) -> float:
        """Time (s) of the schedule's last knot: after it the forearm no longer moves."""
        return float(self.schedule[-1][0])


def _positive(field, value) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ConfigError(f"{field} = {value}; must be finite and > 0")


def _finite_list(field, values, n) -> None:
    if len(values) != n or not np.all(np.isfinite(values)):
        raise ConfigError(f"{field} = {values}; expected {n} finite numbers")


def schedule_trajectory(schedule) -> PiecewisePolynomial:
    """Position along the axis: cubic with zero velocity at each knot, held outside."""
    rows = np.asarray(schedule, dtype=float)
    if len(rows) == 1:
        return PiecewisePolynomial(rows[:1, 1:].T)
    t, s = rows[:, 0], rows[:, 1:].T
    return PiecewisePolynomial.CubicHermite(t, s, np.zeros_like(s))


@dataclasses.dataclass(frozen=True)
class ObstacleModel:
    """What `add_obstacle` put in the plant."""

    config: ObstacleConfig
    instance: object  # ModelInstanceIndex
    body: object  # RigidBody
    joint: PrismaticJoint


def add_obstacle(plant, config: ObstacleConfig | None) -> ObstacleModel | None:
    """Adds the forearm (body, prismatic joint, capsule) to an unfinalized plant; None: none."""
    if config is None:
        return None
    config.check()
    instance = plant.AddModelInstance(config.name)
    inertia = UnitInertia.SolidCapsule(config.radius, config.length, [0.0, 0.0, 1.0])
    body = plant.AddRigidBody(config.name, instance, SpatialInertia(
        config.mass, np.zeros(3), inertia))
    pose = config.pose
    X_WF = RigidTransform(RollPitchYaw(pose[3:]), pose[:3])
    frame = plant.AddFrame(FixedOffsetFrame(f"{config.name}/rest", plant.world_frame(), X_WF,
                                            instance))
    axis_F = X_WF.rotation().inverse() @ np.asarray(config.axis, dtype=float)
    joint = plant.AddJoint(PrismaticJoint(f"{config.name}/slide", frame, body.body_frame(),
                                          axis_F / np.linalg.norm(axis_F)))
    joint.set_default_translation(config.position(0.0))
    shape = Capsule(config.radius, config.length)
    if plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(body, RigidTransform(), shape, f"{config.name}/visual",
                                     SKIN)
        material = contact_material(
            stiffness=config.contact_stiffness, dissipation=config.contact_dissipation,
            friction=CoulombFriction(config.friction, config.friction),
            relaxation_time=config.contact_relaxation_time)
        plant.RegisterCollisionGeometry(body, RigidTransform(), shape, config.name, material)
    return ObstacleModel(config, instance, body, joint)
