"""A perturbed "true drive" to identify: figures drawn about the nominal ones from a seed, and
the accuracy each identified figure must reach (models/README.md, "Identification").

The plant's friction is its overlay's times the joint bench's `coulomb_friction_scale` and
`viscous_friction_scale` (ElectricsConfig: the plant's own friction mismatch), so
`plant_figures` gives what the identification must find.
"""

import zlib

import numpy as np

from r2_drake.model.actuation import ActuatorGroup
from r2_drake.plant.config import ElectricsConfig

# figure -> half-width of the uniform draw about nominal, as a fraction
SPREAD = {"spring_stiffness": 0.2, "rotor_inertia": 0.2, "coulomb_friction": 0.3,
          "viscous_friction": 0.3, "resistance": 0.1, "back_emf_constant": 0.1,
          "inductance": 0.2}
# figure -> largest |estimate / truth - 1| accepted
TOLERANCE = {"spring_stiffness": 0.02, "resistance": 0.02, "back_emf_constant": 0.02,
             "rotor_inertia": 0.05, "inductance": 0.05, "coulomb_friction": 0.10,
             "viscous_friction": 0.10}


def draw_truth(group: ActuatorGroup, joint: str, seed: int) -> dict[str, float]:
    """Each figure of SPREAD drawn uniformly within its spread of `group`'s (an overlay's
    figures); the same seed and joint always draw the same values."""
    rng = np.random.default_rng([seed, zlib.crc32(joint.encode())])
    return {f: getattr(group, f) * (1.0 + rng.uniform(-s, s)) for f, s in SPREAD.items()}


def plant_figures(overlay: dict[str, float], group: ActuatorGroup,
                  electrics: ElectricsConfig) -> dict[str, float]:
    """What the plant then has: the overlay on `group`, friction scaled by `electrics`."""
    figures = {f: overlay.get(f, getattr(group, f)) for f in (*SPREAD, "spring_damping")}
    figures["coulomb_friction"] *= electrics.coulomb_friction_scale
    figures["viscous_friction"] *= electrics.viscous_friction_scale
    return figures
