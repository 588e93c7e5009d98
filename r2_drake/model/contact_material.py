"""The proximity properties of a collision shape: point-contact stiffness, Hunt-Crossley
dissipation, Coulomb friction and SAP's relaxation time (the station's solver reads the
last; the Hunt-Crossley dissipation serves the other discrete solvers). R2's own shapes, the
pen and the obstacle get theirs here, so that every shape names all four."""

from pydrake.geometry import AddContactMaterial, ProximityProperties
from pydrake.multibody.plant import CoulombFriction


def contact_material(*, stiffness: float, dissipation: float, friction: CoulombFriction,
                     relaxation_time: float) -> ProximityProperties:
    """`stiffness` [N/m], `dissipation` [s/m], `relaxation_time` [s]."""
    props = ProximityProperties()
    AddContactMaterial(dissipation=dissipation, point_stiffness=stiffness, friction=friction,
                       properties=props)
    props.AddProperty("material", "relaxation_time", relaxation_time)
    return props
