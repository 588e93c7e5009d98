"""RoboDyn's internal model of the robot: one rigid MultibodyPlant per possible base.

Drake roots a tree at the body welded to the world when the plant is finalized, so "the model
rooted at the current base" is one plant per base, built once: the same rigid robot
(`series_elastic=False`, source joint names) welded at the base frame with X_WB = identity.
Each plant's world frame IS its base frame, so a gravity vector set on it is expressed in the
base frame. A joint's coordinate means the same in every plant (Drake reverses the tree, not
the joint), but its index does not, so every plant is addressed through joint names.

Order of the joints (public, documented): `joint_names()` is every one-degree-of-freedom joint
of the first plant in JointIndex order, i.e. the source description's order;
`series_elastic_joint_names()` is the subset the actuation config marks series-elastic, in
the same order.
"""

from collections.abc import Sequence

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from r2_drake.model import add_r2
from r2_drake.model.actuation import ActuationConfig, load_actuation

R2_BASES = ("r2/robot_base", "r2/left_leg/gripper/tip", "r2/right_leg/gripper/tip")


class _RootedPlant:
    """One plant with its own context and the index maps from the public joint order."""

    def __init__(self, plant: MultibodyPlant, base: str, joint_names, series_elastic):
        self.plant = plant
        self.base_frame = plant.GetFrameByName(base)
        self.context = plant.CreateDefaultContext()
        if not plant.CalcRelativeTransform(
            self.context, plant.world_frame(), self.base_frame
        ).IsExactlyIdentity():
            raise ValueError(f"base {base!r} must be welded to the world at X_WB = identity")
        joints = [plant.GetJointByName(name) for name in joint_names]
        self.q_index = np.array([j.position_start() for j in joints])
        self.v_series_elastic = np.array(
            [plant.GetJointByName(name).velocity_start() for name in series_elastic]
        )
        self.num_positions = plant.num_positions()
        self.forces = MultibodyForces(plant)  # all zero: CalcInverseDynamics leaves gravity out


class RigidModels:
    """The rooted plants (finalized, one per base, same joints) and the public joint order."""

    def __init__(
        self,
        plants: Sequence[MultibodyPlant],
        bases: Sequence[str],
        series_elastic_joint_names: Sequence[str],
    ):
        if len(plants) != len(bases) or not plants:
            raise ValueError(f"give one plant per base: {len(plants)} plants, bases {bases}")
        first = plants[0]
        self._joint_names = tuple(
            first.get_joint(i).name()
            for i in first.GetJointIndices()
            if first.get_joint(i).num_velocities() > 0
        )
        for plant, base in zip(plants, bases, strict=True):
            names = {plant.get_joint(i).name() for i in plant.GetJointIndices()
                     if plant.get_joint(i).num_velocities() > 0}
            if names != set(self._joint_names) or plant.num_velocities() != len(names):
                raise ValueError(
                    f"the plant rooted at {base!r} must have the same one-degree-of-freedom "
                    "joints as the first plant and no others"
                )
        unknown = sorted(set(series_elastic_joint_names) - set(self._joint_names))
        if unknown:
            raise ValueError(f"series_elastic_joint_names {unknown} are not joints of the model")
        self._series_elastic = tuple(n for n in self._joint_names
                                     if n in set(series_elastic_joint_names))
        if not self._series_elastic:
            raise ValueError("series_elastic_joint_names is empty")
        self._bases = tuple(bases)
        self._rooted = [
            _RootedPlant(plant, base, self._joint_names, self._series_elastic)
            for plant, base in zip(plants, bases, strict=True)
        ]
        self.series_elastic_input_index = np.array(
            [self._joint_names.index(n) for n in self._series_elastic]
        )

    def joint_names(self) -> tuple[str, ...]:
        """Order of `desired_state` (q then v) and `desired_acceleration`."""
        return self._joint_names

    def series_elastic_joint_names(self) -> tuple[str, ...]:
        """Order of every per-joint output (torques, effective inertia)."""
        return self._series_elastic

    def bases(self) -> tuple[str, ...]:
        """The base frames; a base is selected by its index in this tuple."""
        return self._bases

    def rooted(self, base_index: int) -> _RootedPlant:
        return self._rooted[base_index]


def build_r2_rigid_plant(variant: str, base: str, actuation: ActuationConfig | None = None):
    """R2's rigid model (source joints, continuous plant) welded at `base` with X_WB = I."""
    plant = MultibodyPlant(0.0)
    add_r2(plant, variant=variant, series_elastic=False, base_frame=base,
           X_WB=RigidTransform(), actuation=actuation)
    plant.Finalize()
    return plant


def build_r2_rigid_models(
    variant: str = "legs",
    bases: Sequence[str] = R2_BASES,
    actuation: ActuationConfig | None = None,
) -> RigidModels:
    """RoboDyn's models of R2 (`variant` of `r2_drake.model.add_r2`), one per base."""
    actuation = actuation or load_actuation()
    plants = [build_r2_rigid_plant(variant, base, actuation) for base in bases]
    names = [plants[0].get_joint(i).name() for i in plants[0].GetJointIndices()]
    series_elastic = [
        n for n in names
        if plants[0].GetJointByName(n).num_velocities() > 0 and actuation.group_of(n).series_elastic
    ]
    return RigidModels(plants, bases, series_elastic)
