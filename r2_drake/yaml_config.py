"""Typed YAML loading for the project's frozen-dataclass configs.

`pydrake.common.yaml.yaml_load_typed` fills a default-constructed schema by assigning its
fields one by one, which a frozen dataclass forbids. `load_typed` lets it do so only while
loading (the classes are frozen again before returning), refuses unknown keys, and names the
file in every error, so configs stay immutable everywhere else.
"""

import contextlib
import dataclasses
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed


def _dataclasses_in(schema, found: set) -> set:
    if dataclasses.is_dataclass(schema) and schema not in found:
        found.add(schema)
        for hint in typing.get_type_hints(schema).values():
            _dataclasses_in(hint, found)
    for arg in typing.get_args(schema):
        _dataclasses_in(arg, found)
    return found


@contextlib.contextmanager
def _thawed(schema):
    frozen = [c for c in _dataclasses_in(schema, set()) if c.__dataclass_params__.frozen]
    saved = [(c, c.__dict__.get("__setattr__"), c.__dict__.get("__delattr__")) for c in frozen]
    for cls in frozen:
        cls.__setattr__ = object.__setattr__
        cls.__delattr__ = object.__delattr__
    try:
        yield
    finally:
        for cls, setattr_, delattr_ in saved:
            cls.__setattr__ = setattr_
            cls.__delattr__ = delattr_


def load_typed(schema, *, filename: str | Path | None = None, data: str | None = None):
    """Load `schema` (a dataclass type) from a YAML file or string; errors name the source."""
    if (filename is None) == (data is None):
        raise ValueError("load_typed: give exactly one of filename= or data=")
    source = str(filename) if filename is not None else "<yaml string>"
    try:
        with _thawed(schema):
            if filename is not None:
                return yaml_load_typed(schema=schema, filename=str(filename))
            return yaml_load_typed(schema=schema, data=data)
    except (RuntimeError, ValueError, TypeError) as error:
        raise ValueError(f"{source}: {error}") from error
