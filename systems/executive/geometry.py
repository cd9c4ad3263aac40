"""ExecutiveGrid: the world spec's cell grid as the executive reads the INS on it.

Cells are (row, col), row 0 the north (+y) side; a task pose is (row, col, heading id), the
heading id counting quarter turns from +x (:mod:`maxq.domains.usar.interface`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from maxq.domains.usar.interface import neighbour
from systems.primitives import Primitive
from systems.replay_interface import snap_pose
from worlds.grid import Grid


@dataclasses.dataclass(frozen=True)
class ExecutiveGrid(Grid):
    """The spec's :class:`~worlds.grid.Grid` (``cell_size`` in m, ``num_rows``) with the two
    conversions the executive makes: a cell's centre as an array, and an INS pose's task pose."""

    def centre(self, cell) -> np.ndarray:
        """World (x, y) of the centre of ``cell`` = (row, col) (in metres)."""
        return np.array(self.center(cell[0], cell[1]))

    def snapped(self, pose) -> tuple[int, int, int]:
        """The task pose under an INS pose [x, y, z, roll, pitch, yaw]."""
        return snap_pose(pose[0], pose[1], pose[5], grid=self)


def move_target(before, primitive: Primitive) -> tuple[int, tuple[int, int]]:
    """(heading id, cell) a FORWARD/BACKWARD from task pose ``before`` goes to."""
    move_h = before[2] if primitive == Primitive.FORWARD else (before[2] + 2) % 4
    return move_h, neighbour(before[0], before[1], move_h)


__all__ = ["ExecutiveGrid", "move_target"]
