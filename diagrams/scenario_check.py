"""Checks scenario YAML against the Scenario's schema before Drake's loader reads it.

Drake's ``yaml_load_typed`` reports an unknown field as ``The fields ['robotz'] were unknown to
the schema`` and a wrong type as ``invalid literal for int()``, naming no file or line, and it
expands YAML aliases without bound. :func:`check_scenario_yaml` walks the YAML nodes
(:func:`worlds.yaml_nodes.compose_yaml`: aliases refused) against the field types of the
dataclass (and of Drake's bound configs, through their ``__fields__``) and raises a
:class:`fileio.UserError` at ``file:line:column`` for:

* a field the class does not have (with the close matches);
* a value of the wrong kind: a mapping for a config, a list for ``List[...]``, an integer for
  ``int``, a finite number for ``float``, ``true``/``false`` for ``bool``, a scalar for ``str``;
* a missing required field: a class lists them in a class attribute ``YAML_REQUIRED``
  (``RobotConfig.YAML_REQUIRED = ("number",)``: a robot without its number is refused).

Use::

    check_scenario_yaml(text, "my.yaml", Scenario, child_name="Mission")
    check_scenario_yaml("{robotz: 1}", "--scenario-text", Scenario)   # UserError at 1:2

Reads only the text it is given.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing

import yaml

from fileio import UserError, where
from worlds.yaml_nodes import compose_yaml, construct_yaml, mark_of

_TAG = "tag:yaml.org,2002:"


def field_types(cls: type) -> dict[str, object] | None:
    """Field name -> type of a dataclass or a Drake bound config (``__fields__``); None for
    a type that is neither (a scalar, a list ...)."""
    if dataclasses.is_dataclass(cls):
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}
    fields = getattr(cls, "__fields__", None)
    if isinstance(fields, tuple) and all(hasattr(f, "name") for f in fields):
        return {f.name: f.type for f in fields}
    return None


def check_scenario_yaml(text: str, source: str, cls: type, *,
                        child_name: str | None = None) -> None:
    """Raises UserError at ``source:line:column`` where ``text`` (its top-level key
    ``child_name`` when given) does not fit ``cls`` (see the module docstring)."""
    node = compose_yaml(text, source)
    if child_name is not None:
        if not isinstance(node, yaml.MappingNode):
            raise UserError(where(source, 1), f"expected a mapping of scenario names, holding "
                                              f"{child_name!r}")
        found = [v for k, v in node.value if k.value == child_name]
        if not found:
            raise UserError(source, f"no scenario named {child_name!r}")
        node = found[0]
    if node is None:
        return
    _check(node, cls, source, cls.__name__)


def _kind_error(node, source: str, path: str, expected: str):
    value = construct_yaml(node) if isinstance(node, yaml.ScalarNode) else type(node).__name__
    return UserError(where(source, *mark_of(node)), f"{path}: expected {expected}, got "
                                                    f"{value!r}")


def _check(node, t, source: str, path: str) -> None:
    """Checks one node against type ``t`` (``path``: the dotted field name, for messages)."""
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin in (typing.Union, types.UnionType):
        if isinstance(node, yaml.ScalarNode) and node.tag == _TAG + "null" \
                and type(None) in args:
            return
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            _check(node, rest[0], source, path)
        return
    if origin in (list, tuple) and args:
        if not isinstance(node, yaml.SequenceNode):
            raise _kind_error(node, source, path, "a list")
        for i, item in enumerate(node.value):
            _check(item, args[0], source, f"{path}[{i}]")
        return
    fields = field_types(t) if isinstance(t, type) else None
    if fields is not None:
        _check_mapping(node, t, fields, source, path)
    elif t in (bool, int, float, str):
        _check_scalar(node, t, source, path)


def _check_mapping(node, cls: type, fields: dict, source: str, path: str) -> None:
    if not isinstance(node, yaml.MappingNode):
        raise _kind_error(node, source, path, f"a mapping of {cls.__name__} fields")
    seen = set()
    for key, value in node.value:
        name = key.value
        if name not in fields:
            close = difflib.get_close_matches(str(name), list(fields), n=3)
            hint = (f"did you mean {' or '.join(close)}?" if close
                    else f"expected one of {', '.join(fields)}")
            owner = path if path == cls.__name__ else f"{path} ({cls.__name__})"
            raise UserError(where(source, *mark_of(key)),
                            f"unknown field {name!r} of {owner}; {hint}")
        seen.add(name)
        _check(value, fields[name], source, f"{path}.{name}")
    missing = [f for f in getattr(cls, "YAML_REQUIRED", ()) if f not in seen]
    if missing:
        raise UserError(where(source, *mark_of(node)),
                        f"{path}: the field {missing[0]!r} is required")


_SCALARS = {bool: ("bool",), int: ("int",), float: ("int", "float")}
_NAMES = {bool: "true or false", int: "an integer", float: "a finite number", str: "a text"}


def _check_scalar(node, t: type, source: str, path: str) -> None:
    if not isinstance(node, yaml.ScalarNode):
        raise _kind_error(node, source, path, _NAMES[t])
    if t is str:
        if node.tag == _TAG + "null":
            raise _kind_error(node, source, path, _NAMES[t])
        return
    if node.tag.removeprefix(_TAG) not in _SCALARS[t]:
        raise _kind_error(node, source, path, _NAMES[t])
    if t is float and not math.isfinite(construct_yaml(node)):
        raise _kind_error(node, source, path, _NAMES[t])


__all__ = ["check_scenario_yaml", "field_types"]
