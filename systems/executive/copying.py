"""Fast deep copies of the executive's small per-robot records.

Drake clones the executive's abstract state, every robot's record included, twice at every
update. A record's fields are numbers, enums, strings, tuples of those, frozen records and small
lists and dicts of them: :func:`copy_fields` copies the containers and shares the immutable
items, which :func:`copy.deepcopy` would copy one by one. The original is only read.
"""

from __future__ import annotations

import copy
import enum

import numpy as np

from systems.primitives import Primitive
from systems.replay_interface import PrimitiveRecord

# Immutable: shared by a copy.
_VALUE_TYPES = frozenset({int, float, bool, str, type(None), np.float64, Primitive,
                          PrimitiveRecord})


def _immutable(value) -> bool:
    return type(value) in _VALUE_TYPES or isinstance(value, enum.Enum)


def copy_value(value, memo):
    """``copy.deepcopy(value, memo)``, fast for containers of immutable items."""
    if _immutable(value):
        return value
    kind = type(value)
    if kind is tuple and all(_immutable(v) for v in value):
        return value
    if kind is list:
        return [v if _immutable(v) else copy_value(v, memo) for v in value]
    if kind is dict:
        return {k: v if _immutable(v) else copy_value(v, memo) for k, v in value.items()}
    return copy.deepcopy(value, memo)


def copy_fields(record, memo):
    """A deep copy of ``record`` (an object with a ``__dict__``) through :func:`copy_value`;
    ``record`` is not changed."""
    new = type(record).__new__(type(record))
    memo[id(record)] = new
    new.__dict__.update({k: copy_value(v, memo) for k, v in record.__dict__.items()})
    return new


__all__ = ["copy_fields", "copy_value"]
