"""Recovery: the drives and corrections the executive makes beside the task's own primitives.

* **Recovery drive** (:meth:`Recovery.recovery_move`): a robot that cannot turn where it stands
  (a rotation finished STUCK twice in a row: a P3AT skid-steering on a ramp or on rubble)
  drives out of its cell, backward and forward in turn (rocking), into a cell its map holds
  traversable, ``recovery_moves`` times at most; the task hears of its rotation from there, as
  failed.
* **Back-off** (:meth:`Recovery.back_off`): a move still blocked after its retries into a cell
  the map holds traversable backs off into the cell on its other side; the task hears of the
  block from there, with no obstacle mapped.
* **Centre** (:meth:`Recovery.off_centre`): a task move or SCAN of a robot pushed off its cell's
  centre (``centre_offset``) is preceded by the move controller's CENTRE.
* **Align** (:func:`yaw_off`): a move of a robot yawed away from the task's heading is preceded
  by a rotation back to it.

Why: ``docs/decisions/recovery-rocking.md``, ``docs/decisions/back-off.md``,
``docs/decisions/centre-before-move.md``.
"""

from __future__ import annotations

import math

import numpy as np

from maxq.domains.usar.interface import Primitive as TaskPrimitive
from maxq.domains.usar.team_map import TRAVERSABLE
from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid, move_target
from systems.executive.outcomes import MOVES
from systems.primitives import Primitive


def yaw_off(ins_yaw: float, heading: int) -> float:
    """How far (rad, 0 to pi) the INS yaw is from the task heading id ``heading``."""
    return abs(math.remainder(ins_yaw - heading * math.pi / 2, 2 * math.pi))


class Recovery:
    """The recovery behaviours with ``config``'s settings on ``grid``, for ``num_robots``."""

    def __init__(self, config: MaxqExecutiveConfig, grid: ExecutiveGrid, num_robots: int):
        self._config, self._grid, self._n = config, grid, num_robots

    def recovery_move(self, s, k: int, pose, attempt: int = 0) -> TaskPrimitive | None:
        """The ``attempt``-th recovery drive from task pose ``pose``: BACKWARD and FORWARD in
        turn, each only into a cell the robot's map holds traversable with no known wall
        between and no teammate in it; None if neither is."""
        ways = self.free_drives(s, k, pose, (Primitive.BACKWARD, Primitive.FORWARD))
        return ways[attempt % len(ways)] if ways else None

    def free_drives(self, s, k: int, pose, primitives) -> list[TaskPrimitive]:
        """Those of the drives ``primitives`` from task pose ``pose`` that go into a cell the
        robot's map holds traversable, with no known wall between and no teammate in it."""
        grid = s.team.map.view(k)
        mates = {s.team.iface.pose(j)[:2] for j in range(self._n) if j != k}
        ways = []
        for primitive in primitives:
            move_h, cell = move_target(pose, primitive)
            if not grid.wall_at(pose[0], pose[1], move_h) and cell not in mates and \
                    grid.class_at(*cell) in TRAVERSABLE:
                ways.append(TaskPrimitive[primitive.name])
        return ways

    def back_off(self, s, k: int, pose, primitive: Primitive) -> TaskPrimitive | None:
        """The drive away from a blocked ``primitive`` (FORWARD <-> BACKWARD) from task pose
        ``pose`` (:meth:`free_drives`); None if there is none."""
        away = Primitive.BACKWARD if primitive == Primitive.FORWARD else Primitive.FORWARD
        ways = self.free_drives(s, k, pose, (away,))
        return ways[0] if ways else None

    @staticmethod
    def ahead_traversable(s, k: int, before, primitive: Primitive) -> bool:
        """The cell robot k's move from task pose ``before`` goes to is traversable in its map,
        with no known wall between."""
        move_h, ahead = move_target(before, primitive)
        grid = s.team.map.view(k)
        return not grid.wall_at(before[0], before[1], move_h) and \
            grid.class_at(*ahead) in TRAVERSABLE

    def off_centre(self, readings, s, k: int, primitive: Primitive) -> bool:
        """Robot k, in its task cell by the INS, stands farther than ``centre_offset`` from the
        line through the cell's centre along the move ``primitive`` would make (a SCAN: from the
        centre)."""
        offset = self._config.centre_offset
        if offset is None or primitive not in MOVES + (Primitive.SCAN,):
            return False
        pose, task = readings.pose(k), s.team.iface.view(k).pose
        if self._grid.snapped(pose)[:2] != tuple(task[:2]):
            return False
        dx, dy = np.asarray(pose[:2]) - self._grid.centre(task[:2])
        if primitive == Primitive.SCAN:
            return math.hypot(dx, dy) > offset
        along = task[2] * math.pi / 2
        return abs(-dx * math.sin(along) + dy * math.cos(along)) > offset


__all__ = ["Recovery", "yaw_off"]
