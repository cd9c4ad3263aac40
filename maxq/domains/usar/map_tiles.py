"""What a person is shown of a team map: one :class:`Tile` code per plan cell, its meaning, and
the map drawn as text (pure numpy, no Drake).

:func:`tile_codes` gives the code of every cell of a world spec's plan in an
:class:`~maxq.domains.usar.team_map.OccupancyGrid` (usually the merged team map): unknown,
frontier (an unknown cell the team could explore next), visited, or the known class. Two views
read it: the Meshcat drawing (:class:`systems.map_visualizer.MapVisualizer` colours a floor tile
per code and lays out a legend from :data:`TILE_MEANING`) and the text drawing
:func:`map_text` (the Gymnasium env's ``"ansi"`` render), which writes the map in the world
spec's plan layout: a cell at odd (row, col) of the text, a known wall edge as ``#`` between two
cells, a robot as its number. Characters: :data:`TILE_CHARS` (named in one line by
:data:`TEXT_LEGEND`).
"""

from __future__ import annotations

import enum

import numpy as np

from maxq.domains.usar.team_map import UNKNOWN, VICTIM_TAGGED, OccupancyGrid, frontier_mask
from worlds.spec import NEIGHBOUR_STEPS, Terrain, WorldSpec


class Tile(enum.IntEnum):
    """Display codes of the map cells."""

    UNKNOWN = 0
    FRONTIER = 1
    OPEN = 2
    CLIMBABLE = 3
    NON_CLIMBABLE = 4
    DROP = 5
    DOWNHILL = 6
    VICTIM = 7
    VISITED = 8


# What each code means, as a legend says it.
TILE_MEANING = {
    Tile.UNKNOWN: "unknown",
    Tile.FRONTIER: "frontier (unknown, next to explore)",
    Tile.OPEN: "open floor",
    Tile.CLIMBABLE: "climbable (small rubble)",
    Tile.NON_CLIMBABLE: "non-climbable (obstacle)",
    Tile.DROP: "drop (hole)",
    Tile.DOWNHILL: "downhill (ramp)",
    Tile.VICTIM: "victim (candidate or tagged)",
    Tile.VISITED: "visited (a robot stood there)",
}
# The text drawing's character per code (a robot is drawn as its number over its cell).
TILE_CHARS = {
    Tile.UNKNOWN: "~", Tile.FRONTIER: "?", Tile.OPEN: ".", Tile.CLIMBABLE: "r",
    Tile.NON_CLIMBABLE: "X", Tile.DROP: "h", Tile.DOWNHILL: "s", Tile.VICTIM: "v",
    Tile.VISITED: ":",
}
# One line naming the text drawing's characters.
TEXT_LEGEND = "  ".join(f"{TILE_CHARS[t]} {TILE_MEANING[t].split(' (')[0]}" for t in Tile) + \
    "  # wall  1 robot"
NOT_DRAWN = -1  # the code of a void cell (outside the plan)
_CLASS_TILE = {int(Terrain.OPEN): Tile.OPEN, int(Terrain.CLIMBABLE): Tile.CLIMBABLE,
               int(Terrain.NON_CLIMBABLE): Tile.NON_CLIMBABLE, int(Terrain.DROP): Tile.DROP,
               int(Terrain.DOWNHILL): Tile.DOWNHILL, int(Terrain.VICTIM): Tile.VICTIM}


def tile_codes(grid: OccupancyGrid, spec: WorldSpec) -> np.ndarray:
    """(spec.height, spec.width) int array of :class:`Tile` codes of ``grid`` over the plan
    (void cells: :data:`NOT_DRAWN`). A tagged victim cell is VICTIM, a visited cell VISITED,
    an unknown cell FRONTIER when it is one, else the class's code."""
    out = np.full((spec.height, spec.width), NOT_DRAWN, dtype=np.int64)
    frontier = frontier_mask(grid)
    for r, c in spec.cells():
        if not grid.contains(r, c):
            out[r, c] = Tile.UNKNOWN
            continue
        i, j = grid.index(r, c)
        cls = int(grid.cls[i, j])
        if grid.victim_state[i, j] == VICTIM_TAGGED or cls == int(Terrain.VICTIM):
            code = Tile.VICTIM
        elif grid.visited[i, j]:
            code = Tile.VISITED
        elif cls == UNKNOWN:
            code = Tile.FRONTIER if frontier[i, j] else Tile.UNKNOWN
        else:
            code = _CLASS_TILE[cls]
        out[r, c] = code
    return out


def map_text(grid: OccupancyGrid, spec: WorldSpec, robots=()) -> str:
    """The map as text in the plan layout (module docstring), ``2 * spec.height + 1`` lines of
    ``2 * spec.width + 1`` characters. ``robots``: (row, col) of each robot, drawn as 1, 2, ..."""
    codes = tile_codes(grid, spec)
    rows = [[" "] * (2 * spec.width + 1) for _ in range(2 * spec.height + 1)]
    for r, c in spec.cells():
        rows[2 * r + 1][2 * c + 1] = TILE_CHARS[Tile(int(codes[r, c]))]
        for heading, (dr, dc) in enumerate(NEIGHBOUR_STEPS):
            if grid.wall_at(r, c, heading):
                rows[2 * r + 1 + dr][2 * c + 1 + dc] = "#"
    for k, (r, c) in enumerate(robots):
        if spec.in_bounds(r, c):
            rows[2 * r + 1][2 * c + 1] = str(k + 1)[-1]
    return "\n".join("".join(line).rstrip() for line in rows)


__all__ = ["NOT_DRAWN", "TEXT_LEGEND", "TILE_CHARS", "TILE_MEANING", "Tile", "map_text", "tile_codes"]
