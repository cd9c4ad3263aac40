"""The primitive-command encoding shared by the move controller and whoever commands it.

A primitive command is a 2-vector ``[code, seq]`` (floats holding integers):

* ``code``: one of :class:`Primitive` (what to do);
* ``seq``: a sequence number chosen by the commander. The controller starts a new primitive
  whenever ``seq`` differs from the last one it accepted, so the same command twice (e.g. two
  FORWARD moves) is two commands when it carries two sequence numbers. ``seq`` must be an
  integer >= 1; ``[Primitive.NONE, 0]`` is the idle command.

A status is a 3-vector ``[state, seq, elapsed_s]``:

* ``state``: one of :class:`Status`;
* ``seq``: the sequence number of the primitive the state refers to (0 before any command);
* ``elapsed_s``: simulated time spent on that primitive so far (in seconds); for a finished
  SCAN this is the scan's duration.

Headings follow Drake (right-handed, z up): FRONT = yaw 0 (+x, east in a world spec),
LEFT = +pi/2 (north), BACK = pi (west), RIGHT = -pi/2 (south). The thesis (section 3.1.5) lists
RIGHT as +pi/2 and LEFT as -pi/2 because USARSim/Unreal is left-handed (yaw grows clockwise seen
from above); the physical directions are the same, only the sign of yaw flips.
"""

from __future__ import annotations

import enum
import math

import numpy as np


class Primitive(enum.IntEnum):
    """Primitive actions of a robot (the leaves of the MAXQ hierarchy)."""

    NONE = 0  # idle / stop: wheels at rest
    FORWARD = 1  # move to the centre of the next cell ahead (along the current cell heading)
    BACKWARD = 2  # move to the centre of the next cell behind, facing the same way
    ROTATE_FRONT = 3  # rotate in place to yaw 0
    ROTATE_LEFT = 4  # rotate in place to yaw +pi/2
    ROTATE_BACK = 5  # rotate in place to yaw pi
    ROTATE_RIGHT = 6  # rotate in place to yaw -pi/2
    SCAN = 7  # the +-10 deg scanning sweep (see MoveController)
    # Drive to the centre of the current cell (turning to face it, forward or backward, the
    # way that turns less), then turn to the grid heading nearest the yaw it started with.
    # Not a task primitive: the executive re-centres a robot pushed off its cell's centre.
    CENTRE = 8


class Status(enum.IntEnum):
    """State of the primitive currently or last executed."""

    IDLE = 0  # no primitive accepted yet
    BUSY = 1  # executing
    DONE = 2  # reached its target
    STUCK = 3  # no progress within the stuck timeout; wheels stopped


# ``scan_capture`` value the MoveController holds for one update when a SCAN ends (DONE or
# STUCK): the ScanAssembler then finishes the scan with the steps it captured (a sweep stopped
# by a wall or a teammate still reads the cells those steps saw). Capture steps are 0..19 and
# -1 means "no capture now".
SCAN_END = -2

# Absolute target yaw (Drake frame, in radians) of each rotation primitive.
ROTATION_YAW = {
    Primitive.ROTATE_FRONT: 0.0,
    Primitive.ROTATE_LEFT: math.pi / 2,
    Primitive.ROTATE_BACK: math.pi,
    Primitive.ROTATE_RIGHT: -math.pi / 2,
}

COMMAND_SIZE = 2
STATUS_SIZE = 3


def command(code: Primitive | int, seq: int) -> np.ndarray:
    """The command vector ``[code, seq]``; raises ValueError for an unknown code or bad seq."""
    try:
        code = Primitive(int(code))
    except ValueError:
        raise ValueError(f"unknown primitive code {code!r}; expected one of "
                         f"{', '.join(f'{p.name}={p.value}' for p in Primitive)}") from None
    if int(seq) != seq or seq < 0:
        raise ValueError(f"seq must be an integer >= 0, got {seq!r}")
    return np.array([float(code), float(seq)])


def primitive_by_name(name: str) -> Primitive:
    """Looks up a primitive by name (``"FORWARD"``, ``"rotate_left"``, ...)."""
    try:
        return Primitive[name.upper()]
    except KeyError:
        raise ValueError(f"unknown primitive {name!r}; expected one of "
                         f"{', '.join(p.name for p in Primitive)}") from None
