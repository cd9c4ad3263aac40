"""JSON that is always valid: non-finite numbers (``inf``, ``nan``) are written as ``null``.

``json.dumps`` writes ``Infinity`` and ``NaN`` by default, which JSON does not have (other tools
refuse the file). :func:`finite_json` replaces them (in nested dicts, lists and tuples; numpy
scalars become Python numbers) and :func:`write_json` writes the result atomically with
``allow_nan=False``::

    write_json(out / "summary.json", summary)    # {"time_to_90_s": null, ...}

Writes only the target file (through :mod:`fileio.atomic`).
"""

from __future__ import annotations

import json
import math
import numbers
import os
from pathlib import Path

from fileio.atomic import write_text


def finite_json(value):
    """``value`` with every non-finite float replaced by None (dicts, lists and tuples walked;
    numbers that are not int or float, such as numpy scalars, converted to them)."""
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def write_json(path: str | os.PathLike, data, *, indent: int = 2) -> Path:
    """Writes ``finite_json(data)`` to ``path`` atomically (valid JSON, a final newline)."""
    return write_text(path, json.dumps(finite_json(data), indent=indent, allow_nan=False) + "\n")


__all__ = ["finite_json", "write_json"]
