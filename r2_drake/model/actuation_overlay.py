"""Actuation overlays: one joint's drive-train figures on top of its actuation group.

An overlay file is `joints: {JOINT: {FIGURE: VALUE, ...}}`, FIGURE any numeric field of
`ActuatorGroup` (a measured or identified drive differs from its group's assumed figures):

    joints:
      r2/left_leg/joint3: {spring_stiffness: 5400.0, coulomb_friction: 0.026}

`plant.actuation_overlay` applies one to the plant alone (the controllers keep their model:
a true robot that differs from it), `robot.actuation_overlay` to the plant and the
controllers (a calibrated robot); `overlaid` gives the two actuation configs.
"""

import dataclasses
import typing
from pathlib import Path

import yaml

from r2_drake.errors import ConfigError
from r2_drake.model.actuation import ActuationConfig, ActuatorGroup, check_group
from r2_drake.model.description import load_r2c6
from r2_drake.yaml_config import load_typed

# The figures an overlay may set: every field but the structural `series_elastic`.
FIGURES = tuple(f.name for f in dataclasses.fields(ActuatorGroup) if f.type is not bool)
_INTEGER_FIGURES = tuple(f.name for f in dataclasses.fields(ActuatorGroup) if f.type is int)


@dataclasses.dataclass
class ActuationOverlay:
    """Per source joint, the figures (ActuatorGroup field -> value, SI units) it replaces."""

    joints: dict[str, dict[str, float]] = dataclasses.field(default_factory=dict)


def source_joints() -> tuple[str, ...]:
    """The R2 description's revolute (source) joints: what an overlay may name."""
    return tuple(j.name for j in load_r2c6().joints if j.type == "revolute")


def load_overlay(filename, actuation: ActuationConfig) -> ActuationOverlay:
    """The overlay of `filename`, checked against `actuation`: ValueError naming the file and
    the field for an unknown joint or figure, a non-integral count, or a value out of range."""
    overlay = load_typed(ActuationOverlay, filename=filename)
    known = source_joints()
    for joint, figures in overlay.joints.items():
        where = f"{filename}: joints.{joint}"
        if joint not in known:
            raise ConfigError(f"{where}: unknown joint {joint!r}; allowed: the R2 source "
                              f"joints, e.g. {list(known[:3])}")
        for figure, value in figures.items():
            if figure not in FIGURES:
                raise ConfigError(f"{where}.{figure}: unknown figure; allowed: {list(FIGURES)}")
            if figure in _INTEGER_FIGURES and not float(value).is_integer():
                raise ConfigError(f"{where}.{figure} = {value}; must be a whole number")
        check_group(_overlaid_group(actuation, joint, figures), where)
    return overlay


def _overlaid_group(actuation: ActuationConfig, joint: str, figures) -> ActuatorGroup:
    hints = typing.get_type_hints(ActuatorGroup)
    return dataclasses.replace(actuation.group_of(joint), **{
        name: hints[name](value) for name, value in figures.items()})


def apply_overlay(actuation: ActuationConfig, overlay: ActuationOverlay) -> ActuationConfig:
    """`actuation` with each overlaid joint's own group (its group's figures, replaced)."""
    joints = dict(actuation.joints)
    for joint, figures in overlay.joints.items():
        joints[joint] = _overlaid_group(actuation, joint, figures)
    return dataclasses.replace(actuation, joints=joints)


def overlaid(actuation: ActuationConfig, *, robot: str = "", plant: str = "",
             robot_field: str = "robot.actuation_overlay",
             plant_field: str = "plant.actuation_overlay"
             ) -> tuple[ActuationConfig, ActuationConfig]:
    """(the plant's, the controllers' actuation): `robot` (a file, "" none) overlaid on both,
    then `plant` on the plant's alone. Without either, `actuation` itself, twice. Errors
    name the config field that gave the file."""

    def on(base, filename, field):
        try:
            return apply_overlay(base, load_overlay(Path(filename), base))
        except ValueError as error:
            raise ConfigError(f"{field} = {filename!r}: {error}") from error

    model = on(actuation, robot, robot_field) if robot else actuation
    truth = on(model, plant, plant_field) if plant else model
    return truth, model


def write_overlay(path, joints: dict[str, dict[str, float]], header: str = "") -> Path:
    """An overlay file of `joints` (joint -> figure -> value), after `header` comment lines."""
    path = Path(path)
    comments = "".join(f"# {line}\n" for line in header.splitlines())
    body = {"joints": {j: {k: float(v) for k, v in f.items()} for j, f in joints.items()}}
    path.write_text(comments + yaml.safe_dump(body, sort_keys=False))
    return path
