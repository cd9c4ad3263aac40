"""The scripted human operator of Human Control (semi-autonomous missions in batch).

The operator knows the ground-truth map (a teleoperator sees the camera image and is not fooled
by the terrain categorizer). On a request it answers after ``delay_s`` seconds of the robot's
clock, rocks a stuck robot free (``recover_s``), then drives the robot for at most ``max_steps``
cells along the ground-truth shortest path towards the nearest cell that the team map does not
know yet but that is observable from a drivable cell (:mod:`worlds.reachability`), scanning at
every cell as the robot does, and hands control back. An unnecessary request is answered (the
delay passes) and handed straight back.

A request is *necessary* when no autonomous progress is possible: the robot is stuck, or its map
has no reachable frontier left while the ground truth still has observable cells the team map
does not know.

The operator reads and writes the team through
:class:`~maxq.domains.usar.team_contract.TeamAccess` (its map, interface, states, sense and
spend), so it does not depend on the team's module.
"""

from __future__ import annotations

import dataclasses
from collections import deque

from maxq.domains.usar.interface import HEADING_STEPS, Outcome, Primitive, rotate_to
from maxq.domains.usar.team_contract import TeamAccess
from maxq.domains.usar.team_map import UNKNOWN
from worlds.reachability import PASSABLE, observable_cells, reachable_cells
from worlds.spec import Terrain


@dataclasses.dataclass
class ScriptedOperator:
    """Args: delay_s answer delay (s); max_steps cells driven per request; recover_s time to
    rock a stuck robot free (s)."""

    delay_s: float = 30.0
    max_steps: int = 6
    recover_s: float = 20.0

    def __post_init__(self):
        if self.delay_s < 0 or self.recover_s < 0 or self.max_steps < 0:
            raise ValueError("ScriptedOperator: delay_s, recover_s and max_steps must be >= 0")

    def unknown_observable(self, team: TeamAccess, robot: int) -> set[tuple[int, int]]:
        spec = team.spec
        r, c, _ = team.iface.pose(robot)
        seen = observable_cells(spec, reachable_cells(spec, (r, c)))
        grid = team.map.view(robot)
        return {cell for cell in seen if grid.class_at(*cell) == UNKNOWN}

    def is_necessary(self, team: TeamAccess, robot: int) -> bool:
        iface = team.iface
        if iface.is_disabled(robot):
            return not getattr(iface, "fallen", [False] * team.num_robots)[robot]
        state = team.states[robot] or team.refresh_state(robot)
        return state.frontier_cells == 0 and bool(self.unknown_observable(team, robot))

    def take_control(self, team: TeamAccess, robot: int) -> int:
        """Serves one request; returns the number of cells driven. An unnecessary request
        costs the answer delay and nothing else: the operator sees that the robot can go on
        and hands it straight back."""
        iface = team.iface
        necessary = self.is_necessary(team, robot)
        team.spend(robot, self.delay_s)  # waiting for the operator to answer
        if not necessary:
            return 0
        if iface.is_disabled(robot) and not iface.teleop_recover(robot, self.recover_s):
            return 0  # fell into a drop: nobody can help
        goal_cells = self.unknown_observable(team, robot)
        path = self._path_to_view(team, robot, goal_cells)
        driven = 0
        for heading in path[: self.max_steps]:
            iface.execute(robot, rotate_to(heading))
            r, c, _ = iface.pose(robot)
            out = iface.execute(robot, Primitive.FORWARD)
            if out == Outcome.BLOCKED:
                break
            if out == Outcome.STUCK:  # the operator rocks it free at once
                iface.teleop_recover(robot, self.recover_s)
            driven += 1
            dr, dc = HEADING_STEPS[heading]
            felt = Terrain.CLIMBABLE if out in (Outcome.CLIMBED, Outcome.STUCK) else Terrain.OPEN
            team.map.record_visit(robot, r + dr, c + dc, int(felt))
            if iface.is_disabled(robot):
                break  # fell: the operator cannot help
            team.sense(robot)
        return driven

    @classmethod
    def _path_to_view(cls, team: TeamAccess, robot: int,
                      goal_cells: set[tuple[int, int]]) -> list[int]:
        """Headings of the ground-truth shortest drive to a cell next to a goal cell, over
        open floor if possible, else also over climbable rubble."""
        return (cls._bfs(team, robot, goal_cells, frozenset({Terrain.OPEN}))
                or cls._bfs(team, robot, goal_cells, PASSABLE))

    @staticmethod
    def _bfs(team: TeamAccess, robot: int, goal_cells: set[tuple[int, int]],
             drivable) -> list[int]:
        spec = team.spec
        grid = spec.terrain_grid()
        start = team.iface.pose(robot)[:2]
        others = {team.iface.pose(k)[:2] for k in range(team.num_robots) if k != robot}
        parent = {start: None}
        queue = deque([start])
        while queue:
            cell = queue.popleft()
            r, c = cell
            if cell != start and any(
                    (r + dr, c + dc) in goal_cells and not spec.wall_between(r, c, h)
                    for h, (dr, dc) in enumerate(HEADING_STEPS)):
                out = []
                while parent[cell] is not None:
                    prev, h = parent[cell]
                    out.append(h)
                    cell = prev
                return out[::-1]
            if cell != start and grid[r, c] not in drivable:
                continue
            for h, (dr, dc) in enumerate(HEADING_STEPS):
                q = (r + dr, c + dc)
                if q in parent or spec.wall_between(r, c, h) or q in others:
                    continue
                if grid[q] in drivable:
                    parent[q] = (cell, h)
                    queue.append(q)
        return []
