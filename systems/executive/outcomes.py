"""OutcomeReader: a finished primitive's outcome, and the task cell it leaves the robot in, from
the robot's own sensors (the INS and the terrain categorizer; never ground truth).

* :meth:`OutcomeReader.outcome_of`: a FORWARD/BACKWARD that ends with the INS in a new cell is
  MOVED, or CLIMBED if the chassis tilted more than ``climb_tilt`` on the way; one that ends in
  its start cell is BLOCKED; a robot whose INS height fell by more than ``fall_drop`` or that
  tilted past ``flip_tilt`` FELL. A rotation is ROTATED, a SCAN SCANNED.
* :meth:`OutcomeReader.task_pose`: the (row, col, heading) the task continues from.
* :meth:`OutcomeReader.observation_of` / :meth:`OutcomeReader.new_observation`: the task's
  :class:`~maxq.domains.usar.interface.Observation` of the categorizer's output.
"""

from __future__ import annotations

import math

import numpy as np

from maxq.domains.usar.interface import Observation, Outcome
from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid, move_target
from systems.primitives import Primitive
from systems.observations import decode_observations

MOVES = (Primitive.FORWARD, Primitive.BACKWARD)


class OutcomeReader:
    """Reads outcomes with ``config``'s thresholds on ``grid``."""

    def __init__(self, config: MaxqExecutiveConfig, grid: ExecutiveGrid):
        self._config, self._grid = config, grid

    def outcome_of(self, primitive: Primitive, start_pose, end_pose, max_tilt: float,
                   moved: bool) -> Outcome:
        """The outcome of a finished ``primitive`` from the INS poses at its start and end and
        the largest tilt (rad) on the way; ``moved``: a move ended in the next cell
        (:meth:`task_pose`)."""
        cfg = self._config
        fell = (end_pose[2] < start_pose[2] - cfg.fall_drop or
                max(abs(end_pose[3]), abs(end_pose[4])) > cfg.flip_tilt)
        if primitive in MOVES:
            if fell:
                return Outcome.FELL
            if not moved:
                return Outcome.BLOCKED
            return Outcome.CLIMBED if max_tilt > cfg.climb_tilt else Outcome.MOVED
        if fell:
            return Outcome.FELL
        return Outcome.SCANNED if primitive == Primitive.SCAN else Outcome.ROTATED

    def task_pose(self, before, pose, primitive: Primitive):
        """The (row, col, heading) the task continues from after ``primitive`` from task pose
        ``before``, the INS at ``pose``. The task reasons in cells: a rotation or a scan leaves
        the robot in its cell (whatever the INS drifted over an edge), a move ends in the cell
        ahead (or behind) or in its start cell, whichever the INS position is nearer to. But a
        robot whose INS is well inside another cell (``relocalize_depth`` past its edges:
        pushed there by a teammate, or slid off rubble) is in that cell."""
        grid = self._grid
        snapped = grid.snapped(pose)
        heading, ins_cell = snapped[2], snapped[:2]
        cx, cy = grid.centre(ins_cell)
        well_inside = max(abs(pose[0] - cx), abs(pose[1] - cy)) <= \
            grid.cell_size / 2 - self._config.relocalize_depth
        if primitive not in MOVES:
            cell = ins_cell if well_inside else before[:2]
            return cell[0], cell[1], heading
        _, ahead = move_target(before, primitive)

        def dist(cell):
            return math.hypot(*(np.asarray(pose[:2]) - grid.centre(cell)))

        cell = ahead if dist(ahead) <= dist(before[:2]) else before[:2]
        if well_inside and ins_cell not in (ahead, tuple(before[:2])):
            cell = ins_cell
        return cell[0], cell[1], heading

    def observation_of(self, obs_vector) -> Observation:
        """The task's Observation of a categorizer ``observations`` vector: a blocked edge is a
        wall (the cell behind stays unknown unless enough points were seen over it, as the
        FrontierMap reads it); otherwise the neighbour's class (-1 unknown), and a wall on the
        neighbour's far edge where the categorizer saw one across it."""
        _, _, cells = decode_observations(obs_vector)
        classes, walls, far = [], [], []
        for cell in cells:
            blocked = bool(cell["blocked"])
            beyond = cell["n_points"] >= self._config.min_points_beyond_edge
            walls.append(blocked and not beyond)
            far.append(cell["far_wall"] and not blocked)
            classes.append(int(cell["terrain"]) if (not blocked or beyond) else -1)
        return Observation(classes=tuple(classes), walls=tuple(walls), far_walls=tuple(far))

    def new_observation(self, run, obs_vector, cell=None) -> Observation | None:
        """The observation in ``obs_vector`` if its serial is newer than ``run.obs_serial``
        (which it advances), else None. With ``cell``, one made from another cell (the
        categorizer's, from the INS) is dropped: its E/N/W/S neighbours are not ``cell``'s."""
        obs = np.asarray(obs_vector, dtype=float)
        if int(obs[0]) <= run.obs_serial:
            return None
        run.obs_serial = int(obs[0])
        if cell is not None and (int(obs[1]), int(obs[2])) != tuple(cell):
            return None
        return self.observation_of(obs)


__all__ = ["MOVES", "OutcomeReader"]
