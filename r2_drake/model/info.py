"""A plain-data summary of a built R2 plant: what `r2-sim model-info` prints."""

import math

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    ForceElementIndex,
    JointActuatorIndex,
    JointIndex,
    RevoluteSpring,
)

from r2_drake.model.builder import add_r2


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def model_info(*, variant: str = "full", series_elastic: bool = True) -> dict:
    """Joints, actuators, springs, couplers, masses and frames of one R2 variant."""
    plant = MultibodyPlant(time_step=2e-4)
    instance = add_r2(plant, variant=variant, series_elastic=series_elastic)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    joints = []
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if joint.model_instance() != instance:
            continue
        entry = {
            "name": joint.name(), "type": joint.type_name(),
            "parent": joint.parent_body().name(), "child": joint.child_body().name(),
        }
        if joint.num_positions() == 1:
            entry["lower"] = _finite(joint.position_lower_limits()[0])
            entry["upper"] = _finite(joint.position_upper_limits()[0])
            entry["damping"] = joint.default_damping()
        joints.append(entry)
    actuators = []
    for i in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        actuators.append({
            "name": actuator.name(), "joint": actuator.joint().name(),
            "gear_ratio": actuator.default_gear_ratio(),
            "rotor_inertia": actuator.default_rotor_inertia(),
            "reflected_inertia": actuator.default_reflected_inertia(),
        })
    springs = []
    for i in range(plant.num_force_elements()):
        element = plant.get_force_element(ForceElementIndex(i))
        if isinstance(element, RevoluteSpring):
            springs.append(
                {"joint": element.joint().name(), "stiffness": element.default_stiffness()}
            )
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
    return {
        "variant": variant,
        "series_elastic": series_elastic,
        "num_positions": plant.num_positions(),
        "num_actuators": plant.num_actuators(),
        "num_couplers": len(plant.GetConstraintIds()),
        "total_mass_kg": sum(b.get_mass(context) for b in bodies),
        "joints": joints,
        "actuators": actuators,
        "springs": springs,
        "masses": [{"body": b.name(), "mass_kg": b.get_mass(context)} for b in bodies],
        "frames": sorted(
            plant.get_frame(i).name() for i in plant.GetFrameIndices(instance)
        ),
    }
