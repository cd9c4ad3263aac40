"""The USARSim Gamebots text protocol (UDK dialect): parsing commands, formatting messages, and
the one conversion between Drake's frame and USARSim's wire frame.

A line is ``COMMAND {Key value} {Key value} ...``; a value may hold spaces (``{Location 1.0,
2.0, 0.1}``). :func:`parse_line` splits it into a :class:`Command` or raises
:class:`ProtocolError` (whose text the server answers as ``ERR {Reason ...}``). Every message the
server sends ends in CRLF (:data:`EOL`) and writes numbers with a dot decimal separator (Python's
``format``, never the locale).

Frames (the only place they are converted):

* Drake world: x east, y north, z up (right-handed); a robot body: x forward, y left, z up;
  Drake's RollPitchYaw, R = Rz(yaw) Ry(pitch) Rx(roll).
* USARSim wire (``RightHand=true``: Unreal's left-handed frame with z negated): x forward / east,
  y right / south, z down; yaw positive from +x towards +y (clockwise seen from above), pitch
  positive nose up, roll positive right side down; metres and radians.

The wire frame is Drake's turned by pi about x, ``P = diag(1, -1, -1)``: a point or a vector maps
as (x, y, z) -> (x, -y, -z) and a rotation as R -> P R P, i.e. (roll, pitch, yaw) ->
(roll, -pitch, -yaw). Both maps are their own inverses; :func:`to_wire_xyz` / :func:`from_wire_xyz`
and :func:`to_wire_rpy` / :func:`from_wire_rpy` name the direction for the reader.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence

EOL = "\r\n"
# Decimals written for lengths (m), angles (rad), times (s) and ranges (m, as USARSim's
# RangeScanner writes them).
LENGTH_DECIMALS = 3
ANGLE_DECIMALS = 4
TIME_DECIMALS = 3
RANGE_DECIMALS = 2


class ProtocolError(ValueError):
    """A line that is not a well-formed command; ``str(error)`` is the reason sent back."""


@dataclasses.dataclass(frozen=True)
class Command:
    """One parsed command line: its upper-cased name and its ``(key, value)`` segments in order
    (keys as sent; :meth:`get` looks them up case-insensitively)."""

    name: str
    args: tuple[tuple[str, str], ...] = ()

    def get(self, key: str, default: str | None = None) -> str | None:
        """The value of the first segment named ``key`` (any case), else ``default``."""
        k = key.lower()
        for name, value in self.args:
            if name.lower() == k:
                return value
        return default

    def require(self, key: str) -> str:
        """The value of ``key``; ProtocolError when the segment is missing or has no value."""
        value = self.get(key)
        if value is None:
            raise ProtocolError(f"{self.name} needs {{{key} ...}}")
        if value == "":
            raise ProtocolError(f"{self.name}: {{{key}}} has no value")
        return value


def parse_line(line: str) -> Command:
    """Parses one line (without its line ending) into a :class:`Command`.

    Raises ProtocolError for an empty line, a command name that is not a word, text outside
    braces, unbalanced or nested braces and empty braces ``{}``. A segment ``{Key}`` without a
    value parses (value ``""``): whether a value is needed is the command's business."""
    text = line.strip()
    if not text:
        raise ProtocolError("empty line")
    n = 0
    while n < len(text) and text[n].isascii() and text[n].isalnum():
        n += 1
    name, rest = text[:n], text[n:].strip()
    if not name:
        raise ProtocolError(f"a command starts with a word, got {text[:40]!r}")
    args, i = [], 0
    while i < len(rest):
        if rest[i].isspace():
            i += 1
            continue
        if rest[i] != "{":
            raise ProtocolError(f"text outside braces at column {i + len(name) + 1}")
        end = rest.find("}", i + 1)
        if end < 0:
            raise ProtocolError("unbalanced braces: a '{' is never closed")
        body = rest[i + 1:end]
        if "{" in body:
            raise ProtocolError("nested braces are not part of the protocol")
        key, _, value = body.strip().partition(" ")
        if not key:
            raise ProtocolError("empty braces {}")
        args.append((key, value.strip()))
        i = end + 1
    if "}" in rest[i:]:
        raise ProtocolError("unbalanced braces: a '}' without its '{'")
    return Command(name=name.upper(), args=tuple(args))


def parse_number(text: str, what: str) -> float:
    """A finite number written with a dot decimal separator; ProtocolError otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise ProtocolError(f"{what}: {text[:40]!r} is not a number") from None
    if not math.isfinite(value):
        raise ProtocolError(f"{what}: {text[:40]!r} is not a finite number")
    return value


def parse_vector(text: str, what: str, size: int = 3) -> tuple[float, ...]:
    """``x,y,z`` (spaces allowed around the commas) as ``size`` finite numbers."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != size:
        raise ProtocolError(f"{what}: expected {size} comma-separated numbers, got "
                            f"{text[:60]!r}")
    return tuple(parse_number(p, what) for p in parts)


def parse_bool(text: str, what: str) -> bool:
    """``true`` / ``false`` (any case) as Unreal writes them; ProtocolError otherwise."""
    value = text.strip().lower()
    if value not in ("true", "false"):
        raise ProtocolError(f"{what}: expected true or false, got {text[:40]!r}")
    return value == "true"


# ---- the frame conversion (the only one) -----------------------------------------------------

def _turn_about_x(v: Sequence[float]) -> tuple[float, float, float]:
    """``P v`` with ``P = diag(1, -1, -1)``: Drake <-> wire for points and vectors (the map is
    its own inverse)."""
    x, y, z = (float(c) for c in v)
    return x, -y, -z


def to_wire_xyz(xyz: Sequence[float]) -> tuple[float, float, float]:
    """A Drake point or vector (world or robot body frame, in m) in USARSim's wire frame."""
    return _turn_about_x(xyz)


def from_wire_xyz(xyz: Sequence[float]) -> tuple[float, float, float]:
    """A wire-frame point or vector (in m) in Drake's frame (the inverse of
    :func:`to_wire_xyz`)."""
    return _turn_about_x(xyz)


def to_wire_rpy(rpy: Sequence[float]) -> tuple[float, float, float]:
    """Drake RollPitchYaw angles (in rad) as USARSim's roll, pitch, yaw (in rad): the angles of
    ``P R P``, i.e. (roll, -pitch, -yaw)."""
    return _turn_about_x(rpy)


def from_wire_rpy(rpy: Sequence[float]) -> tuple[float, float, float]:
    """USARSim roll, pitch, yaw (in rad) as Drake RollPitchYaw angles (the inverse of
    :func:`to_wire_rpy`)."""
    return _turn_about_x(rpy)


# ---- formatting ------------------------------------------------------------------------------

def fmt(value: float, decimals: int) -> str:
    """``value`` with ``decimals`` digits after a dot (never ``-0.000``)."""
    text = f"{float(value):.{decimals}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def fmt_vector(values: Iterable[float], decimals: int, sep: str = ",") -> str:
    return sep.join(fmt(v, decimals) for v in values)


def message(kind: str, segments: Iterable[tuple[str, str]]) -> str:
    """``KIND {Key value} ...`` followed by CRLF."""
    body = " ".join(f"{{{k} {v}}}" for k, v in segments)
    return f"{kind} {body}{EOL}" if body else f"{kind}{EOL}"


def pose_segments(xyz_drake, rpy_drake) -> list[tuple[str, str]]:
    """``{Location x,y,z} {Orientation r,p,y}`` of a Drake pose, in the wire frame."""
    return [("Location", fmt_vector(to_wire_xyz(xyz_drake), LENGTH_DECIMALS)),
            ("Orientation", fmt_vector(to_wire_rpy(rpy_drake), ANGLE_DECIMALS))]


def error_message(reason: str, command: str | None = None) -> str:
    """The server's answer to a line it cannot act on: ``ERR {Command C} {Reason ...}``. Braces
    in the reason are replaced so that the answer itself parses."""
    reason = reason.replace("{", "(").replace("}", ")").replace("\r", " ").replace("\n", " ")
    segments = ([("Command", command)] if command else []) + [("Reason", reason)]
    return message("ERR", segments)


def greeting(level: str, time_limit: float = 0) -> str:
    """The ``NFO`` sent on connect."""
    return message("NFO", [("Gametype", "BotDeathMatch"), ("Level", level),
                           ("TimeLimit", fmt(time_limit, 0))])


def start_poses(poses: Sequence[tuple[str, Sequence[float], Sequence[float]]]) -> str:
    """``NFO {StartPoses N} {Tag1 x,y,z r,p,y Tag2 ...}`` from (tag, Drake xyz, Drake rpy)."""
    items = [f"{tag} {fmt_vector(to_wire_xyz(xyz), LENGTH_DECIMALS)} "
             f"{fmt_vector(to_wire_rpy(rpy), ANGLE_DECIMALS)}" for tag, xyz, rpy in poses]
    head = f"NFO {{StartPoses {len(items)}}}"
    return f"{head} {{{' '.join(items)}}}{EOL}" if items else f"{head}{EOL}"


def range_values(ranges: Iterable[float], *, min_range: float, max_range: float) -> str:
    """USARSim's ``{Range d1,d2,...}`` value: no return (+inf) reads ``max_range`` as USARSim's
    trace does, a return nearer than the minimum (-inf) reads ``min_range``."""
    out = []
    for r in ranges:
        r = float(r)
        if math.isnan(r) or r == math.inf or r > max_range:
            r = max_range
        elif r == -math.inf or r < min_range:
            r = min_range
        out.append(fmt(r, RANGE_DECIMALS))
    return ",".join(out)


__all__ = ["Command", "EOL", "ProtocolError", "error_message", "fmt", "fmt_vector",
           "from_wire_rpy", "from_wire_xyz", "greeting", "message", "parse_bool", "parse_line",
           "parse_number", "parse_vector", "pose_segments", "range_values", "start_poses",
           "to_wire_rpy", "to_wire_xyz"]
