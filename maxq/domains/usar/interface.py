"""The small sensing/acting interface the USAR executive talks to.

Everything above this line (the task hierarchy, the team map, the baselines, the scripted
operator) sees a rescue scene only through :class:`RescueInterface`. The cell-level domain
(:mod:`maxq.domains.usar.domain`) implements it with a few numpy lookups; a Drake adapter of the
3D diagram implements the same methods by commanding ``MoveController_i`` and reading
``TerrainCategorizer_i`` / ``VictimSensor_i``. The names of :class:`Primitive` match
``systems.primitives.Primitive`` member by member, so an adapter maps them by name
(``systems.primitives.primitive_by_name(p.name)``); the integer values differ on purpose (here
``ROTATE_*`` equals the heading id it rotates to, so ``Primitive(h)`` is "rotate to heading h").

Headings are the world-spec ids EAST=0, NORTH=1, WEST=2, SOUTH=3 (Drake yaw = id * pi/2). Drake's
names for the same yaws are FRONT (0), LEFT (+pi/2), BACK (pi), RIGHT (-pi/2); the thesis lists
RIGHT and LEFT the other way round because USARSim is left-handed.

Ground truth is never part of sensing. Two methods are labelled as ground truth because a
training signal or the scripted operator needs it: :meth:`RescueInterface.tag` returns whether
the tag was correct (the reward of Table 2), and :meth:`RescueInterface.ground_truth` gives the
operator model its omniscient map.
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Protocol, runtime_checkable

import numpy as np

from worlds.spec import WorldSpec


class Primitive(enum.IntEnum):
    """Primitive actions of one robot (leaves of the MAXQ graph).

    ``ROTATE_<yaw name>`` rotates in place to the absolute heading with that id; FORWARD/BACKWARD
    move one cell along / against the current heading; SCAN is the +-10 deg depth sweep that
    refreshes the terrain categorizer and the victim sensor (about 10 s in the thesis).
    """

    ROTATE_FRONT = 0  # to heading EAST (yaw 0)
    ROTATE_LEFT = 1  # to heading NORTH (yaw +pi/2)
    ROTATE_BACK = 2  # to heading WEST (yaw pi)
    ROTATE_RIGHT = 3  # to heading SOUTH (yaw -pi/2)
    FORWARD = 4
    BACKWARD = 5
    SCAN = 6


ROTATIONS = (Primitive.ROTATE_FRONT, Primitive.ROTATE_LEFT, Primitive.ROTATE_BACK,
             Primitive.ROTATE_RIGHT)


def rotate_to(heading: int) -> Primitive:
    """The primitive rotating to absolute heading id ``heading`` (0..3)."""
    return Primitive(int(heading) % 4)


class Outcome(enum.IntEnum):
    """What a primitive did (what the robot can tell from its own odometry and bumpers)."""

    ROTATED = 0  # rotation finished (also a rotation to the current heading)
    MOVED = 1  # moved one cell onto flat floor (open or downhill)
    CLIMBED = 2  # moved one cell onto climbable rubble
    BLOCKED = 3  # bumped into a wall, a non-climbable object, a victim or a robot: a collision
    STUCK = 4  # moved onto climbable rubble and got stuck there: cannot go on without help
    FELL = 5  # drove into a drop: incapacitated for the rest of the mission
    DISABLED = 6  # the robot is stuck or fallen; nothing happened
    SCANNED = 7  # the sweep finished; sensors hold fresh readings


MOVE_OUTCOMES = (Outcome.MOVED, Outcome.CLIMBED, Outcome.STUCK, Outcome.FELL)


@dataclasses.dataclass(frozen=True)
class Observation:
    """One sweep of the four scanners at the robot's cell.

    Attributes:
        classes: observed :class:`worlds.spec.Terrain` value of the neighbour cell in each
            heading (index = heading id); a wall reads as NON_CLIMBABLE.
        walls: True where the scanner saw a wall on the cell edge (the obstacle is at half a cell,
            not in the neighbour cell); the neighbour cell behind a wall stays unknown.
        far_walls: True where the scanner saw, across the neighbour cell in that heading, a
            wall on the neighbour's far edge (one and a half cells away).
    """

    classes: tuple[int, int, int, int]
    walls: tuple[bool, bool, bool, bool]
    far_walls: tuple[bool, bool, bool, bool] = (False, False, False, False)


@dataclasses.dataclass(frozen=True)
class Detection:
    """A victim-sensor report: something victim-like in cell (row, col).

    ``high_certainty`` is the sensor's confidence bit (Table 6 "tag with low/high certainty").
    """

    row: int
    col: int
    high_certainty: bool


@runtime_checkable
class RescueInterface(Protocol):
    """The sensing/acting interface of a rescue scene with ``num_robots`` robots (0-based ids).

    Time: every robot has its own mission clock (in seconds); ``clock(robot)`` is the simulated
    time at which that robot finished its last primitive. Robots act in parallel, so the mission
    time is the largest clock.
    """

    num_robots: int

    def pose(self, robot: int) -> tuple[int, int, int]:
        """(row, col, heading id) of the robot (from the INS, snapped to cells)."""

    def clock(self, robot: int) -> float:
        """Simulated time of the robot (in seconds)."""

    def is_disabled(self, robot: int) -> bool:
        """True while the robot is stuck or fallen (it knows from its odometry)."""

    def execute(self, robot: int, primitive: Primitive) -> Outcome:
        """Runs one primitive to completion and reports what happened."""

    def blocked_by_robot(self, robot: int) -> bool:
        """True when the robot's last FORWARD/BACKWARD was BLOCKED by a teammate (the team shares
        its positions), not by the terrain: the map must not learn an obstacle from it."""

    def turn_failed(self, robot: int) -> bool:
        """True when the robot's last rotation could not be made where it stood (a 3D P3AT on
        rubble: the executive drove it off the cell instead, and the rotation's pose is where
        that drive ended); planners then avoid turning there."""

    def observe_neighbours(self, robot: int) -> Observation:
        """Terrain classes of the four neighbour cells, from the last SCAN at this pose."""

    def detect_victims(self, robot: int) -> list[Detection]:
        """Victim-sensor reports of the last SCAN at this pose."""

    def tag(self, robot: int, row: int, col: int) -> bool:
        """Tags a victim at (row, col) in the mission log. GROUND TRUTH: returns whether a victim
        is within one cell (the reward signal; an executive must not use it for decisions)."""

    def teleop_recover(self, robot: int, duration_s: float) -> bool:
        """Teleoperation only (the human operator's joystick): rocks a STUCK robot free within
        ``duration_s`` seconds of its clock. Returns False (and spends the time) for a robot that
        fell into a drop, which nobody can recover."""

    def ground_truth(self) -> WorldSpec:
        """GROUND TRUTH: the world spec (for the scripted operator and the mission monitor)."""

    def spend(self, robot: int, duration_s: float) -> None:
        """Lets ``duration_s`` seconds of the robot's clock pass without acting (a radio
        message, waiting for the operator)."""


def neighbour(row: int, col: int, heading: int) -> tuple[int, int]:
    """The cell one step from (row, col) in heading id ``heading``."""
    dr, dc = HEADING_STEPS[heading % 4]
    return row + dr, col + dc


# (d_row, d_col) of each heading id (same as worlds.spec.NEIGHBOUR_STEPS), as an array too.
HEADING_STEPS = ((0, 1), (-1, 0), (0, -1), (1, 0))
HEADING_STEP_ARRAY = np.array(HEADING_STEPS, dtype=np.int64)
