"""Shortest paths over an occupancy grid (Dijkstra over known traversable cells).

Moves are the four headings; an edge known to be a wall is impassable; entering climbable rubble
or a ramp (downhill) costs ``climb_cost`` (rubble: its stuck risk and slower drive; a ramp: the
P3AT cannot turn on its slope, a rotation on World 4's 14 deg ramp stalls after 16-18 deg, so a
robot that drives onto one must leave it straight), open floor costs 1. Cells in
``blocked`` (e.g. teammates' cells) are impassable. Distances are in these cost units; with
``climb_cost=1`` they are cell counts.

Turn-aware planning (``turn_cost`` > 0 with the robot's ``heading``): a skid-steered P3AT drives
backward as fast as forward, so what costs time is changing the *axis* of travel (a quarter
turn, ``Durations.rotate_90_s``), not reversing along it. The search then runs over (cell, axis
of the last move) states, the start state having the robot's axis, and a move perpendicular to
the current axis costs ``turn_cost`` more; among equally long routes it picks the one with the
fewest quarter turns. A turn at a cell of ``hard_turns`` (a cell where a 3D robot's rotation
failed: rubble that catches a wheel or the chassis) costs ``hard_turn_cost`` more, so a route
through it arrives along the axis it leaves on.
"""

from __future__ import annotations

import dataclasses
import heapq

import numpy as np

from maxq.domains.usar.team_map import OccupancyGrid
from worlds.spec import Terrain

_STEPS = ((0, 1), (-1, 0), (0, -1), (1, 0))


def _cell_costs(climb_cost: float) -> dict[int, float]:
    """Cost of entering each traversable class."""
    return {int(Terrain.OPEN): 1.0, int(Terrain.CLIMBABLE): float(climb_cost),
            int(Terrain.DOWNHILL): float(climb_cost)}


@dataclasses.dataclass
class DistanceMap:
    """Result of :func:`distance_map`: costs from ``start`` to every reachable cell.

    Attributes:
        grid: the grid it was computed on (row0/col0 give the world offset).
        start: the world start cell.
        dist: float array (grid shape), inf where unreachable.
        parent: int8 array (grid shape), the heading id of the last move into each cell, -1 at
            the start and for unreachable cells (None for a turn-aware map).
        turns: a turn-aware map's search, read by :meth:`path_to`: the padded row width and,
            per (cell, axis) state (``2 * padded cell + axis``, :func:`_entry_costs`), its cost,
            the heading of the last move into it and the axis of the state it came from (-1
            where unreached); None for other maps.
    """

    grid: OccupancyGrid
    start: tuple[int, int]
    dist: np.ndarray
    parent: np.ndarray | None
    turns: tuple[int, list, list, list] | None = None

    def distance(self, row: int, col: int) -> float:
        g = self.grid
        if not g.contains(row, col):
            return float("inf")
        return float(self.dist[row - g.row0, col - g.col0])

    def path_to(self, row: int, col: int) -> list[tuple[int, int]]:
        """World cells from the start (excluded) to (row, col) (included); [] if unreachable or
        the start itself."""
        g = self.grid
        if not np.isfinite(self.distance(row, col)):
            return []
        out = []
        i, j = row - g.row0, col - g.col0
        if self.turns is not None:
            width, cost, heading, prev_axis = self.turns
            k = 2 * ((i + 1) * width + j + 1)
            k += 0 if cost[k] <= cost[k + 1] else 1  # the cell's best state (lower axis on ties)
            while heading[k] >= 0:
                out.append((i + g.row0, j + g.col0))
                dr, dc = _STEPS[heading[k]]
                i, j = i - dr, j - dc
                k = 2 * ((i + 1) * width + j + 1) + prev_axis[k]
            out.reverse()
            return out
        while self.parent[i, j] >= 0:
            out.append((i + g.row0, j + g.col0))
            dr, dc = _STEPS[self.parent[i, j]]
            i, j = i - dr, j - dc
        out.reverse()
        return out

    def first_heading(self, row: int, col: int) -> int:
        """Heading id of the first move on the path to (row, col), -1 if none."""
        path = self.path_to(row, col)
        if not path:
            return -1
        dr, dc = path[0][0] - self.start[0], path[0][1] - self.start[1]
        return _STEPS.index((dr, dc))


def distance_map(grid: OccupancyGrid, start: tuple[int, int], *, climb_cost: float = 3.0,
                 blocked: frozenset[tuple[int, int]] | set = frozenset(),
                 turn_cost: float = 0.0, heading: int | None = None,
                 hard_turns: frozenset[tuple[int, int]] | set = frozenset(),
                 hard_turn_cost: float = 0.0) -> DistanceMap:
    """Dijkstra from world cell ``start`` over the known traversable cells of ``grid``.

    The start cell itself need not be traversable in the map (a robot may stand on a cell it
    misread). With ``turn_cost`` > 0 and the robot's ``heading`` (0..3), the search is
    turn-aware, and a turn at a cell of ``hard_turns`` costs ``hard_turn_cost`` more (module
    docstring)."""
    if turn_cost > 0 and heading is not None:
        return _turn_aware(grid, start, climb_cost, blocked, float(turn_cost), int(heading) % 2,
                           hard_turns, float(hard_turn_cost))
    n, m = grid.shape
    dist = np.full((n, m), np.inf)
    parent = np.full((n, m), -1, dtype=np.int8)
    si, sj = start[0] - grid.row0, start[1] - grid.col0
    if not (0 <= si < n and 0 <= sj < m):
        return DistanceMap(grid, start, dist, parent)
    cost_of = _cell_costs(climb_cost)
    cls = grid.cls.tolist()
    wall = grid.wall
    blocked_idx = {(r - grid.row0, c - grid.col0) for r, c in blocked}
    dist_l = [[float("inf")] * m for _ in range(n)]
    dist_l[si][sj] = 0.0
    heap = [(0.0, si, sj)]
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > dist_l[i][j]:
            continue
        wij = wall[i, j]
        for h in range(4):
            if wij[h]:
                continue
            dr, dc = _STEPS[h]
            a, b = i + dr, j + dc
            if not (0 <= a < n and 0 <= b < m):
                continue
            step = cost_of.get(cls[a][b])
            if step is None or (a, b) in blocked_idx:
                continue
            nd = d + step
            if nd < dist_l[a][b]:
                dist_l[a][b] = nd
                parent[a, b] = h
                heapq.heappush(heap, (nd, a, b))
    dist[:] = dist_l
    return DistanceMap(grid, start, dist, parent)


def _entry_costs(grid: OccupancyGrid, climb_cost: float, blocked) -> tuple[list, int]:
    """The grid with a one-cell border, flattened row-major for the turn-aware search: per cell
    and heading h (index ``4 * cell + h``) the cost of the move from the cell on heading h, NaN
    where a wall, the border, a blocked or an untraversable cell stops it (a NaN cost never
    improves a distance, so the search needs no separate test); and the padded row width."""
    n, m = grid.shape
    width = m + 2
    lut = np.full(256, np.nan)  # by class; UNKNOWN (-1) reads the last entry
    for cls, cost in _cell_costs(climb_cost).items():
        lut[cls] = cost
    cost = np.full((n + 2, width), np.nan)
    cost[1:-1, 1:-1] = lut[grid.cls]
    for r, c in blocked:
        i, j = r - grid.row0, c - grid.col0
        if 0 <= i < n and 0 <= j < m:
            cost[i + 1, j + 1] = np.nan
    moves = np.full((n + 2, width, 4), np.nan)
    inner = moves[1:-1, 1:-1]
    for h, (dr, dc) in enumerate(_STEPS):
        inner[..., h] = cost[1 + dr:n + 1 + dr, 1 + dc:m + 1 + dc]
    inner[grid.wall] = np.nan
    return moves.ravel().tolist(), width


def _turn_aware(grid: OccupancyGrid, start, climb_cost, blocked, turn_cost: float,
                axis0: int, hard_turns=frozenset(), hard_turn_cost: float = 0.0) -> DistanceMap:
    """Dijkstra over (cell, axis) states; axis 0 = east-west, 1 = north-south.

    States are numbered ``2 * padded cell + axis`` (:func:`_entry_costs`), which orders them as
    (row, col, axis) do: the heap pops states in the same order as a search over those tuples,
    so ties resolve the same way."""
    n, m = grid.shape
    si, sj = start[0] - grid.row0, start[1] - grid.col0
    if not (0 <= si < n and 0 <= sj < m):
        return DistanceMap(grid, start, np.full((n, m), np.inf), None, (m + 2, [], [], []))
    moves, width = _entry_costs(grid, climb_cost, blocked)
    hard = {(r - grid.row0 + 1) * width + c - grid.col0 + 1 for r, c in hard_turns}
    # Per heading h: h, the state-number offset of the neighbour reached on the axis h & 1,
    # and that axis.
    headings = tuple((h, 2 * (dr * width + dc) + (h & 1), h & 1)
                     for h, (dr, dc) in enumerate(_STEPS))
    size = len(moves) // 2
    d_l = [float("inf")] * size
    sp_l = [-1] * size
    spa_l = [-1] * size
    k0 = 2 * ((si + 1) * width + sj + 1) + axis0
    d_l[k0] = 0.0
    heap = [(0.0, k0)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        d, k = pop(heap)
        if d > d_l[k]:
            continue
        ax = k & 1
        k2 = k - ax  # 2 * cell
        turn = turn_cost + (hard_turn_cost if k2 >> 1 in hard else 0.0)
        for h, offset, nax in headings:
            nd = d + moves[2 * k2 + h] + (turn if nax != ax else 0.0)
            kk = k2 + offset
            if nd < d_l[kk]:
                d_l[kk] = nd
                sp_l[kk] = h
                spa_l[kk] = ax
                push(heap, (nd, kk))
    dist = np.array(d_l).reshape(n + 2, width, 2)[1:-1, 1:-1].min(axis=2)
    return DistanceMap(grid, start, dist, None, (width, d_l, sp_l, spa_l))
