"""Dotted config paths (`plant.electrics.coulomb_friction_scale`): checked against a config
schema so a bad path or value names the field, and set in a parsed YAML document; a sweep's
grid and the commands' `--set PATH=VALUE` overrides both go through here.

A part after a dataclass is one of its fields; a part after a `dict[str, X]` is any key (joint
names contain '/', never '.'), so `robot.initial_posture.r2/left_leg/joint3` is a path.
"""

import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load

from r2_drake.errors import ConfigError
from r2_drake.yaml_config import check_fits, field_types, load_typed


def _unwrap_optional(schema):
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(schema) if a is not type(None)]
        if len(options) == 1:
            return options[0]
    return schema


def field_schema(schema, path: str):
    """The type of the field at `path` in `schema`; ValueError naming the first bad part."""
    current, walked = schema, []
    for part in path.split("."):
        current = _unwrap_optional(current)
        where = ".".join([*walked, part])
        hints = field_types(current)
        if hints is not None:
            if part not in hints:
                raise ConfigError(f"{where}: unknown key {part!r}; {current.__name__} has "
                                  f"{list(hints)}")
            current = hints[part]
        elif typing.get_origin(current) is dict and part:
            current = typing.get_args(current)[1]
        else:
            raise ConfigError(f"{where}: {'.'.join(walked) or '<root>'} has no fields to set")
        walked.append(part)
    return current


def check_value(schema, path: str, value) -> None:
    """ValueError naming the path unless `value` fits the field's type."""
    check_fits(field_schema(schema, path), value, path)


def set_path(document: dict, path: str, value) -> None:
    """Set `path` in a parsed YAML document, creating the mappings on the way."""
    *parents, last = path.split(".")
    node = document
    for part in parents:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[last] = value


def load_with_overrides(schema, filename: str | Path, overrides=()):
    """The config of `filename` with each "PATH=VALUE" of `overrides` set on top (VALUE is
    YAML: 0.01, true, [1, 2], name), typed and checked like the file itself; errors name the
    override or the file."""
    document = yaml_load(filename=str(filename)) or {}
    for item in overrides:
        path, sep, text = item.partition("=")
        if not sep or not path:
            raise ConfigError(f"--set {item!r}: expected PATH=VALUE, e.g. robodyn_period=0.01")
        try:
            value = yaml.safe_load(text)
            check_value(schema, path, value)
        except (ValueError, yaml.YAMLError) as error:
            raise ConfigError(f"--set {item!r}: {error}") from error
        set_path(document, path, value)
    source = f"{filename} with --set {' '.join(overrides)}"
    try:
        config = load_typed(schema, data=yaml.safe_dump(document, sort_keys=False))
        config.check()
    except ValueError as error:
        raise ConfigError(f"{source}: {str(error).removeprefix('<yaml string>: ')}") from error
    return config
