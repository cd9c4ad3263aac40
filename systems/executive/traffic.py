"""TrafficRules: how the robots of a team share the floor (the teammates' INS poses are shared).

* **Yield.** A move blocked with a teammate within ``teammate_yield_distance`` of its target
  cell's centre, or within ``teammate_contact_distance`` of the robot, was blocked by the
  teammate (:meth:`TrafficRules.teammate_blocking`): the robot yields and tries again.
* **Turning clearance.** A robot does not start a rotation, a SCAN or a CENTRE while a teammate
  within ``rotation_clearance`` turns or sweeps, or has waited for clearance longer (first come,
  first served): :meth:`TrafficRules.rotation_blocked`.
* **Cell reservation.** A robot does not start a FORWARD/BACKWARD into the cell a teammate's move
  under way (or waiting longer) goes to: :meth:`TrafficRules.move_contested`.
* **Block memory.** The same way blocked by a robot again within ``robot_block_memory`` is an
  ordinary block (:meth:`TrafficRules.first_block`), so the planner goes around.
* **Standby.** A robot with nothing reachable left waits while a teammate still explores
  (:meth:`TrafficRules.stands_by`).

Why: ``docs/decisions/cell-reservation.md`` and ``docs/decisions/turning-clearance-for-sweeps.md``.
"""

from __future__ import annotations

import math

import numpy as np

from systems.executive.config import MaxqExecutiveConfig
from systems.executive.geometry import ExecutiveGrid, move_target
from systems.executive.outcomes import MOVES
from systems.executive.run import Phase
from systems.primitives import Primitive

# Primitives that turn the robot in place (a SCAN sweeps +-10 deg; a CENTRE turns to face its
# cell's centre and back): the clearance rule.
TURNING = (Primitive.ROTATE_FRONT, Primitive.ROTATE_LEFT, Primitive.ROTATE_BACK,
           Primitive.ROTATE_RIGHT, Primitive.SCAN, Primitive.CENTRE)
ROTATIONS = TURNING[:4]


class TrafficRules:
    """The team's traffic rules with ``config``'s distances on ``grid``, for ``num_robots``."""

    def __init__(self, config: MaxqExecutiveConfig, grid: ExecutiveGrid, num_robots: int):
        self._config, self._grid, self._n = config, grid, num_robots

    def teammate_within(self, readings, k: int, xy, distance: float) -> bool:
        """A teammate of robot k (by its INS position) is within ``distance`` (m) of ``xy``."""
        return any(math.hypot(*(readings.pose(j)[:2] - np.asarray(xy))) <= distance
                   for j in range(self._n) if j != k)

    def teammate_blocking(self, readings, k: int, before, primitive: Primitive) -> bool:
        """A teammate is within ``teammate_yield_distance`` of the centre of the cell robot
        k's move from task pose ``before`` goes to, or within ``teammate_contact_distance`` of
        robot k."""
        cfg = self._config
        target = self._grid.centre(move_target(before, primitive)[1])
        return self.teammate_within(readings, k, target, cfg.teammate_yield_distance) or \
            self.teammate_within(readings, k, readings.pose(k)[:2],
                                 cfg.teammate_contact_distance)

    def pinned_by_teammate(self, readings, k: int, before, primitive: Primitive) -> bool:
        """A move's way is blocked by a teammate (:meth:`teammate_blocking`), or a teammate is
        within ``rotation_clearance`` of a robot turning or sweeping."""
        if primitive in MOVES:
            return self.teammate_blocking(readings, k, before, primitive)
        return self.teammate_within(readings, k, readings.pose(k)[:2],
                                    self._config.rotation_clearance)

    def rotation_blocked(self, readings, runs, k: int, t: float) -> bool:
        """A teammate within ``rotation_clearance`` of robot k is turning or scanning, or has
        waited for clearance longer than robot k (first come, first served: the middle one of
        three robots side by side would otherwise wait for ever while its neighbours take
        turns)."""
        here = readings.pose(k)
        mine = (runs[k].started if runs[k].phase == Phase.CLEARANCE else t, k)
        return any((run.phase == Phase.PRIMITIVE and run.primitive in TURNING or
                    run.phase == Phase.CLEARANCE and (run.started, j) < mine) and
                   math.hypot(*(readings.pose(j)[:2] - here[:2])) <
                   self._config.rotation_clearance
                   for j, run in enumerate(runs) if j != k and not run.done)

    @staticmethod
    def move_contested(s, k: int, t: float) -> bool:
        """Robot k's FORWARD/BACKWARD goes to the cell that a teammate's move under way (or
        yielding) goes to, or that a teammate waiting longer for clearance wants to move
        into."""
        run = s.runs[k]
        target = move_target(s.team.iface.view(k).pose, run.primitive)[1]
        mine = (run.started if run.phase == Phase.CLEARANCE else t, k)
        for j, other in enumerate(s.runs):
            if j == k or other.done or other.primitive not in MOVES:
                continue
            if other.phase in (Phase.PRIMITIVE, Phase.YIELD) or (
                    other.phase == Phase.CLEARANCE and (other.started, j) < mine):
                if move_target(s.team.iface.view(j).pose, other.primitive)[1] == target:
                    return True
        return False

    def must_wait(self, readings, s, k: int, t: float) -> bool:
        """Robot k's commanded primitive waits: :meth:`rotation_blocked` for a turn or a sweep,
        :meth:`move_contested` for a move."""
        primitive = s.runs[k].primitive
        if primitive in TURNING:
            return self.rotation_blocked(readings, s.runs, k, t)
        return primitive in MOVES and self.move_contested(s, k, t)

    def first_block(self, run, target, t: float) -> bool:
        """Records that a teammate (or a post the robot backed off from) blocked the way into
        ``target`` at ``t``; False if one did within ``robot_block_memory`` before (then the
        block is told as an ordinary one)."""
        last = run.robot_blocks.get(tuple(target), -math.inf)
        run.robot_blocks[tuple(target)] = t
        return t - last >= self._config.robot_block_memory

    @staticmethod
    def stands_by(s, k: int) -> bool:
        """Robot k, able to go on but with nothing reachable left in its map, stands by while a
        teammate still explores: the cells the teammates stand in are not passable now, and the
        map they grow may open frontier again. (A robot that fell or is stuck does not.)"""
        state = s.team.states[k]
        if state.fallen or state.disabled:
            return False
        return any(not run.done and run.phase != Phase.STANDBY
                   for j, run in enumerate(s.runs) if j != k)


__all__ = ["ROTATIONS", "TURNING", "TrafficRules"]
