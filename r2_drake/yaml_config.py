"""Typed YAML loading for the project's dataclass configs.

`pydrake.common.yaml.yaml_load_typed` fills a default-constructed schema by assigning its
fields one by one, so the configs are plain (mutable) dataclasses, as in Drake's own Python
configs; nothing changes them after loading (variants are made with `dataclasses.replace`).
Before loading, `load_typed` walks the parsed YAML against the schema, so a wrong type or an
unknown key is reported as `<file>: <field path> = <value>: expected <type>` rather than as
the bare conversion error pydrake would raise; every other error names the file too.
"""

import dataclasses
import math
import re
import types
import typing
from collections.abc import Mapping
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load, yaml_load_typed

from r2_drake.errors import ConfigError


def _type_name(schema) -> str:
    if isinstance(schema, type) and not typing.get_args(schema):
        return schema.__name__
    return re.sub(r"\b\w+\.", "", str(schema))  # drop module prefixes


def _scalar_ok(schema, value) -> bool:
    """What pydrake's loader converts (int -> float, integral float -> int, numeric strings,
    'true'/'false'); bool is never a number here."""
    if type(value) is schema:
        return True
    if schema is float and type(value) is int:
        return True
    if schema is int and type(value) is float:
        return value.is_integer()
    if isinstance(value, str) and schema in (float, int):
        try:
            schema(value)
        except ValueError:
            return False
        return True
    return schema is bool and value in ("true", "false")


def _join(path: str, key) -> str:
    return f"{path}.{key}" if path else str(key)


def field_types(schema) -> dict | None:
    """{field: type} of a config schema: a dataclass, or one of Drake's bound configs
    (`MultibodyPlantConfig`, `SimulatorConfig`: their `__fields__`); None for other types."""
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    if isinstance(schema, type) and hasattr(schema, "__fields__"):
        return {field.name: field.type for field in schema.__fields__}
    return None


def _mismatch(schema, value, path: str) -> str | None:
    """The first place where `value` does not fit `schema`, as a message; None if it fits.
    Types the walk does not know are left to pydrake."""
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    hints = field_types(schema)
    if hints is not None:
        if not isinstance(value, Mapping):
            return f"{path or '<root>'} = {value!r}: expected {_type_name(schema)}"
        for key, item in value.items():
            if key not in hints:
                return (f"{_join(path, key)}: unknown key {key!r}; {schema.__name__} has "
                        f"{list(hints)}")
            found = _mismatch(hints[key], item, _join(path, key))
            if found:
                return found
        return None
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return _mismatch(options[0], value, path)
        if any(_mismatch(a, value, path) is None for a in options):
            return None
    elif origin is list and isinstance(value, list):
        for index, item in enumerate(value):
            found = _mismatch(args[0], item, f"{path}[{index}]")
            if found:
                return found
        return None
    elif origin is dict and isinstance(value, Mapping):
        for key, item in value.items():
            found = _mismatch(args[1], item, _join(path, key))
            if found:
                return found
        return None
    elif schema in (float, int, bool, str):
        if schema is float and _scalar_ok(schema, value) and not math.isfinite(float(value)):
            return f"{path} = {value!r}: expected a finite number"
        if _scalar_ok(schema, value):
            return None
    elif origin not in (list, dict):
        return None  # not a type this walk checks
    return f"{path} = {value!r}: expected {_type_name(schema)}"


def check_fits(schema, value, path: str = "") -> None:
    """ValueError naming the field path unless the parsed YAML `value` fits `schema` (a type
    error or an unknown key), the same check `load_typed` makes before loading."""
    found = _mismatch(schema, value, path)
    if found:
        raise ConfigError(found)


def load_typed(schema, *, filename: str | Path | None = None, data: str | None = None):
    """Load `schema` (a dataclass type) from a YAML file or string; errors name the source,
    and type errors and unknown keys the field path."""
    if (filename is None) == (data is None):
        raise ValueError("load_typed: give exactly one of filename= or data=")
    source = str(filename) if filename is not None else "<yaml string>"
    if filename is not None and not Path(filename).is_file():
        raise ConfigError(f"{source}: no such file")
    try:
        if filename is not None:
            document = yaml_load(filename=str(filename))
        else:
            document = yaml_load(data=data)
        check_fits(schema, document)
        if filename is not None:
            return yaml_load_typed(schema=schema, filename=str(filename))
        return yaml_load_typed(schema=schema, data=data)
    except (RuntimeError, ValueError, TypeError, yaml.YAMLError) as error:
        raise ConfigError(f"{source}: {error}") from error


def load_checked(schema, filename: str | Path):
    """`load_typed`, then the config's own `check()` (ranges the types cannot express), its
    errors prefixed with the file."""
    config = load_typed(schema, filename=filename)
    try:
        config.check()
    except ValueError as error:
        raise ConfigError(f"{filename}: {error}") from error
    return config
