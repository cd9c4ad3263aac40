"""The four start headings of a robot on a world's grid: their names and Drake yaws.

A Scenario's ``RobotConfig.heading`` and the scripts' ``--heading`` option take one of
:data:`HEADINGS`; :func:`heading_yaw` gives its yaw (Drake, right-handed, z up: east = +x = 0,
north = +y = pi/2, as in :mod:`worlds.spec`). Reads and writes nothing.
"""

import math

# Start headings of a robot (Drake yaw = index * pi/2).
HEADINGS = ("east", "north", "west", "south")


def heading_yaw(heading: str) -> float:
    """Drake yaw (in rad, in [-pi, pi)) of a start heading name (east, north, west, south)."""
    if heading not in HEADINGS:
        raise ValueError(f"unknown heading {heading!r}; expected one of {', '.join(HEADINGS)}")
    return float(-((-HEADINGS.index(heading) * math.pi / 2 + math.pi) % (2 * math.pi) - math.pi))
