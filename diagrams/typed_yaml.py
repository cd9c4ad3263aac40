"""``yaml_load_typed`` for any dataclass: the loader behind :func:`diagrams.scenario.load_scenario`.

Drake's :func:`pydrake.common.yaml.yaml_load_typed` reads a dataclass's field types from
``dataclasses.fields`` and writes fields with ``setattr``. Two kinds of the project's config
classes defeat that: those of modules with ``from __future__ import annotations`` (the field
types are strings) and frozen ones (``TaskConfig``, ``Rewards``: ``setattr`` raises). Here a
plain mirror class is derived once per dataclass (same field names, resolved types, not frozen,
nested dataclasses mirrored too); :func:`load_typed` copies the defaults into mirrors, lets
``yaml_load_typed`` merge the YAML into them, and builds the real classes back from the result.
Other types (Drake's bound configs such as ``SimulatorConfig``, scalars, lists) pass through.

    config = load_typed(TaskConfig(), data="{reclaim_margin: null}")
    scenario = load_typed(Scenario(), filename="diagrams/scenarios.yaml", child_name="Fig13")

Reads YAML text or a file; writes nothing.
"""

import dataclasses
import functools
import types
import typing

from pydrake.common.yaml import yaml_load_typed

_REAL = "_typed_yaml_real_class"


@functools.cache
def mirror_class(cls: type) -> type:
    """The loadable mirror of dataclass ``cls`` (cached: one mirror per class)."""
    hints = typing.get_type_hints(cls)
    fields = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = (f.default_factory if f.default_factory is not dataclasses.MISSING
                   else functools.partial(_same, f.default))
        fields.append((f.name, _mirror_type(hints[f.name]),
                       dataclasses.field(default_factory=functools.partial(_mirrored, default))))
    mirror = dataclasses.make_dataclass(f"{cls.__name__}Yaml", fields)
    setattr(mirror, _REAL, cls)
    return mirror


def _same(value):
    return value


def _mirrored(factory):
    return to_mirror(factory())


def _mirror_type(t):
    if dataclasses.is_dataclass(t):
        return mirror_class(t)
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin is None or not args:
        return t
    mirrored = tuple(_mirror_type(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return typing.Union[mirrored]
    if origin is list:
        return typing.List[mirrored[0]]
    if origin is dict:
        return typing.Dict[mirrored]
    return t


def to_mirror(value):
    """``value`` with every dataclass in it (nested, in lists or dicts) replaced by its mirror."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if hasattr(type(value), _REAL):
            return value
        mirror = mirror_class(type(value))
        return mirror(**{f.name: to_mirror(getattr(value, f.name))
                         for f in dataclasses.fields(value) if f.init})
    if isinstance(value, list):
        return [to_mirror(v) for v in value]
    if isinstance(value, dict):
        return {k: to_mirror(v) for k, v in value.items()}
    return value


def from_mirror(value):
    """The inverse of :func:`to_mirror`: the real classes built from their mirrors."""
    real = getattr(type(value), _REAL, None)
    if real is not None:
        return real(**{f.name: from_mirror(getattr(value, f.name))
                       for f in dataclasses.fields(value)})
    if isinstance(value, list):
        return [from_mirror(v) for v in value]
    if isinstance(value, dict):
        return {k: from_mirror(v) for k, v in value.items()}
    return value


def load_typed(defaults, **kwargs):
    """``yaml_load_typed(defaults=defaults, **kwargs)`` for the dataclass instance ``defaults``
    (which is not modified), returning an instance of the same class. ``kwargs``: ``data`` or
    ``filename``, and optionally ``child_name``, as for ``yaml_load_typed``."""
    mirror = yaml_load_typed(schema=mirror_class(type(defaults)), defaults=to_mirror(defaults),
                             **kwargs)
    return from_mirror(mirror)


__all__ = ["from_mirror", "load_typed", "mirror_class", "to_mirror"]
