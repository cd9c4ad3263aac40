"""Expandable occupancy grids, their team merge, and frontier extraction (pure numpy).

This module knows nothing about the domain or the hierarchy; the Drake ``FrontierMap`` system
wraps the same code. Cells are addressed in **world cell coordinates** (row, col) of the world
spec (row 0 north, column 0 west; the robots share the frame through their INS start poses). A
grid does not know the size of the scene: it starts small and grows (doubling, with a margin of
unknown cells) whenever a cell outside it is written, so indices may be negative.

Layers of :class:`OccupancyGrid` (arrays of the grid's shape, index ``[row - row0, col - col0]``):

* ``cls`` (int8): ``UNKNOWN`` (-1) or a :class:`worlds.spec.Terrain` value (OPEN, CLIMBABLE,
  NON_CLIMBABLE, DROP, DOWNHILL, VICTIM);
* ``visited`` (bool): a robot has stood on the cell;
* ``wall`` (bool, last axis = heading id EAST/NORTH/WEST/SOUTH): the cell's edge is a known wall
  (always written on both sides of the edge);
* ``victim_llr`` (float64): accumulated log-likelihood ratio "victim vs decoy" of victim-sensor
  reports about the cell;
* ``victim_state`` (int8): ``VICTIM_NONE``, ``VICTIM_TAGGED`` or ``VICTIM_DISMISSED``.

Merge (:func:`merge_grids`, and incrementally :class:`TeamMap`), cell by cell as map-merge tools
do: the class with the highest :data:`PRECEDENCE` wins (unknown < open < downhill < climbable <
drop < victim < non-climbable), except that a cell some robot has *visited* keeps the class that
robot experienced there (a robot standing on a cell proves it traversable); ``visited``,
``wall`` and the victim states are OR-ed (tagged beats dismissed); the evidence adds up (the
robots' sensor reports are independent).

Frontiers (:func:`frontier_mask`, :func:`frontier_clusters`): unknown cells with a 4-neighbour
that is known traversable (OPEN, CLIMBABLE, DOWNHILL) across an edge not known to be a wall,
grouped into 8-connected clusters.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from worlds.spec import Terrain

UNKNOWN = -1
VICTIM_NONE, VICTIM_TAGGED, VICTIM_DISMISSED = 0, 1, 2
TRAVERSABLE = (int(Terrain.OPEN), int(Terrain.CLIMBABLE), int(Terrain.DOWNHILL))
# Merge precedence of each class (index = class + 1, so UNKNOWN is index 0).
PRECEDENCE = {UNKNOWN: 0, int(Terrain.OPEN): 1, int(Terrain.DOWNHILL): 2,
              int(Terrain.CLIMBABLE): 3, int(Terrain.DROP): 4, int(Terrain.VICTIM): 5,
              int(Terrain.NON_CLIMBABLE): 6}
_STEPS = ((0, 1), (-1, 0), (0, -1), (1, 0))
_TRAV_LUT = np.zeros(8, dtype=bool)  # index cls + 1
for _c in TRAVERSABLE:
    _TRAV_LUT[_c + 1] = True


class OccupancyGrid:
    """An expandable grid of the layers listed in the module docstring.

    Args:
        origin: world (row, col) of array index [0, 0].
        shape: initial array shape (rows, cols).
    """

    def __init__(self, origin: tuple[int, int] = (0, 0), shape: tuple[int, int] = (8, 8)):
        self.row0, self.col0 = int(origin[0]), int(origin[1])
        n, m = int(shape[0]), int(shape[1])
        if n < 1 or m < 1:
            raise ValueError(f"OccupancyGrid shape must be positive, got {shape!r}")
        self.cls = np.full((n, m), UNKNOWN, dtype=np.int8)
        self.visited = np.zeros((n, m), dtype=bool)
        self.wall = np.zeros((n, m, 4), dtype=bool)
        self.victim_llr = np.zeros((n, m), dtype=np.float64)
        self.victim_state = np.zeros((n, m), dtype=np.int8)
        self.version = 0  # incremented by every change, for caches

    def __deepcopy__(self, memo):
        # Drake clones the team map (in the FrontierMap's and the executive's state) at every
        # update: copy the layers directly instead of through the generic object protocol.
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        new.__dict__.update({k: v.copy() if type(v) is np.ndarray and not v.dtype.hasobject
                             else copy.deepcopy(v, memo) for k, v in self.__dict__.items()})
        return new

    @classmethod
    def around(cls, row: int, col: int, half: int = 4) -> "OccupancyGrid":
        """A grid of (2 half + 1)^2 cells centred on world cell (row, col)."""
        return cls((row - half, col - half), (2 * half + 1, 2 * half + 1))

    # ---- geometry ----------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.cls.shape

    @property
    def bounds(self) -> tuple[int, int, int, int]:
        """(row_min, col_min, row_max_exclusive, col_max_exclusive) in world cells."""
        n, m = self.cls.shape
        return self.row0, self.col0, self.row0 + n, self.col0 + m

    def contains(self, row: int, col: int) -> bool:
        n, m = self.cls.shape
        return 0 <= row - self.row0 < n and 0 <= col - self.col0 < m

    def ensure(self, row: int, col: int, margin: int = 1) -> None:
        """Grows the grid (at least doubling the grown side) so that (row, col) and ``margin``
        cells around it are inside."""
        r0, c0, r1, c1 = self.bounds
        lo_r, lo_c, hi_r, hi_c = row - margin, col - margin, row + margin + 1, col + margin + 1
        if lo_r >= r0 and lo_c >= c0 and hi_r <= r1 and hi_c <= c1:
            return
        n, m = self.cls.shape
        add_top = max(0, r0 - lo_r)
        add_left = max(0, c0 - lo_c)
        add_bottom = max(0, hi_r - r1)
        add_right = max(0, hi_c - c1)
        # Grow generously so repeated writes at the border do not reallocate every time.
        if add_top:
            add_top = max(add_top, n // 2)
        if add_bottom:
            add_bottom = max(add_bottom, n // 2)
        if add_left:
            add_left = max(add_left, m // 2)
        if add_right:
            add_right = max(add_right, m // 2)
        pad = ((add_top, add_bottom), (add_left, add_right))
        self.cls = np.pad(self.cls, pad, constant_values=UNKNOWN)
        self.visited = np.pad(self.visited, pad, constant_values=False)
        self.wall = np.pad(self.wall, pad + ((0, 0),), constant_values=False)
        self.victim_llr = np.pad(self.victim_llr, pad, constant_values=0.0)
        self.victim_state = np.pad(self.victim_state, pad, constant_values=VICTIM_NONE)
        self.row0 -= add_top
        self.col0 -= add_left
        self.version += 1

    def index(self, row: int, col: int) -> tuple[int, int]:
        """Array index of a world cell (no bounds check)."""
        return row - self.row0, col - self.col0

    # ---- reads -------------------------------------------------------------------------------
    def class_at(self, row: int, col: int) -> int:
        """The class of a world cell; UNKNOWN outside the grid."""
        if not self.contains(row, col):
            return UNKNOWN
        return int(self.cls[row - self.row0, col - self.col0])

    def is_visited(self, row: int, col: int) -> bool:
        return self.contains(row, col) and bool(self.visited[row - self.row0, col - self.col0])

    def wall_at(self, row: int, col: int, heading: int) -> bool:
        return self.contains(row, col) and bool(self.wall[row - self.row0, col - self.col0,
                                                          heading])

    def known_mask(self) -> np.ndarray:
        return self.cls != UNKNOWN

    def traversable_mask(self) -> np.ndarray:
        return _TRAV_LUT[self.cls.astype(np.int64) + 1]

    def known_cells(self) -> list[tuple[int, int]]:
        """World cells whose class is known."""
        return [(int(i) + self.row0, int(j) + self.col0) for i, j in np.argwhere(self.known_mask())]

    # ---- writes ------------------------------------------------------------------------------
    def set_class(self, row: int, col: int, cls: int) -> None:
        self.ensure(row, col)
        i, j = row - self.row0, col - self.col0
        if self.cls[i, j] != cls:
            self.cls[i, j] = cls
            self.version += 1

    def mark_visited(self, row: int, col: int, cls: int) -> None:
        """A robot stands on the cell; ``cls`` is what it experienced (open/climbable/...)."""
        self.ensure(row, col)
        i, j = row - self.row0, col - self.col0
        if not self.visited[i, j] or self.cls[i, j] != cls:
            self.visited[i, j] = True
            self.cls[i, j] = cls
            self.version += 1

    def set_wall(self, row: int, col: int, heading: int) -> None:
        """Marks the edge on side ``heading`` of (row, col) as a wall, on both sides."""
        dr, dc = _STEPS[heading]
        self.ensure(row, col)
        self.ensure(row + dr, col + dc)
        i, j = row - self.row0, col - self.col0
        if not self.wall[i, j, heading]:
            self.wall[i, j, heading] = True
            self.wall[i + dr, j + dc, (heading + 2) % 4] = True
            self.version += 1

    def clear_wall(self, row: int, col: int, heading: int) -> None:
        """Opens the edge on side ``heading`` of (row, col), on both sides (if in the grid)."""
        dr, dc = _STEPS[heading]
        if not (self.contains(row, col) and self.contains(row + dr, col + dc)):
            return
        i, j = row - self.row0, col - self.col0
        if self.wall[i, j, heading] or self.wall[i + dr, j + dc, (heading + 2) % 4]:
            self.wall[i, j, heading] = False
            self.wall[i + dr, j + dc, (heading + 2) % 4] = False
            self.version += 1

    def add_victim_evidence(self, row: int, col: int, llr: float) -> None:
        self.ensure(row, col)
        self.victim_llr[row - self.row0, col - self.col0] += llr
        self.version += 1

    def set_victim_state(self, row: int, col: int, state: int) -> None:
        if state not in (VICTIM_NONE, VICTIM_TAGGED, VICTIM_DISMISSED):
            raise ValueError(f"victim state must be VICTIM_NONE/TAGGED/DISMISSED (0/1/2), got "
                             f"{state!r}")
        self.ensure(row, col)
        self.victim_state[row - self.row0, col - self.col0] = state
        self.version += 1

    def copy(self) -> "OccupancyGrid":
        g = OccupancyGrid.__new__(OccupancyGrid)
        g.row0, g.col0 = self.row0, self.col0
        g.cls, g.visited, g.wall = self.cls.copy(), self.visited.copy(), self.wall.copy()
        g.victim_llr, g.victim_state = self.victim_llr.copy(), self.victim_state.copy()
        g.version = self.version
        return g


# ---- merge -----------------------------------------------------------------------------------
_RANK = np.zeros(8, dtype=np.int8)  # index cls + 1
for _c, _p in PRECEDENCE.items():
    _RANK[_c + 1] = _p
_BY_RANK = np.array(sorted(PRECEDENCE, key=PRECEDENCE.get), dtype=np.int8)


def merge_cell_classes(classes: np.ndarray, visited: np.ndarray) -> int:
    """The merged class of one cell from the robots' classes and visited bits (1-D arrays)."""
    classes = np.asarray(classes, dtype=np.int64)
    visited = np.asarray(visited, dtype=bool)
    pool = classes[visited] if visited.any() else classes
    return int(_BY_RANK[_RANK[pool + 1].max()])


def merge_grids(grids: list[OccupancyGrid]) -> OccupancyGrid:
    """The team map of several robots' grids (see module docstring for the cell-wise rules)."""
    if not grids:
        raise ValueError("merge_grids needs at least one grid")
    r0 = min(g.row0 for g in grids)
    c0 = min(g.col0 for g in grids)
    r1 = max(g.bounds[2] for g in grids)
    c1 = max(g.bounds[3] for g in grids)
    out = OccupancyGrid((r0, c0), (r1 - r0, c1 - c0))
    rank_any = np.zeros(out.shape, dtype=np.int8)
    rank_visited = np.zeros(out.shape, dtype=np.int8)
    for g in grids:
        n, m = g.shape
        sl = (slice(g.row0 - r0, g.row0 - r0 + n), slice(g.col0 - c0, g.col0 - c0 + m))
        rank = _RANK[g.cls.astype(np.int64) + 1]
        rank_any[sl] = np.maximum(rank_any[sl], rank)
        rank_visited[sl] = np.maximum(rank_visited[sl], np.where(g.visited, rank, 0))
        out.visited[sl] |= g.visited
        out.wall[sl] |= g.wall
        out.victim_llr[sl] += g.victim_llr
        out.victim_state[sl] = np.where(
            (out.victim_state[sl] == VICTIM_TAGGED) | (g.victim_state == VICTIM_TAGGED),
            VICTIM_TAGGED, np.maximum(out.victim_state[sl], g.victim_state))
    out.cls = _BY_RANK[np.where(out.visited, rank_visited, rank_any)]
    return out


# ---- frontiers -------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Frontier:
    """An 8-connected cluster of frontier cells (world coordinates)."""

    cells: tuple[tuple[int, int], ...]

    @property
    def size(self) -> int:
        return len(self.cells)

    @property
    def centroid(self) -> tuple[float, float]:
        a = np.asarray(self.cells, dtype=float)
        return float(a[:, 0].mean()), float(a[:, 1].mean())


def frontier_mask(grid: OccupancyGrid) -> np.ndarray:
    """Bool array (grid shape): unknown cells next to a known traversable cell through an edge
    not known to be a wall."""
    unknown = grid.cls == UNKNOWN
    trav = grid.traversable_mask()
    out = np.zeros_like(unknown)
    # Cell u is a frontier if its neighbour t = u + step(h) is traversable and t's edge facing u
    # (heading h + 2) is no wall.
    open_from = trav[..., None] & ~grid.wall  # t can see through its edge h'
    for h, (dr, dc) in enumerate(_STEPS):
        back = (h + 2) % 4
        src = open_from[..., back]  # t looks back along -step(h) towards u
        shifted = np.zeros_like(src)
        n, m = src.shape
        # shifted[u] = src[u + step]
        ri = slice(max(0, -dr), n - max(0, dr))
        ci = slice(max(0, -dc), m - max(0, dc))
        ro = slice(max(0, dr), n - max(0, -dr))
        co = slice(max(0, dc), m - max(0, -dc))
        shifted[ri, ci] = src[ro, co]
        out |= shifted
    return out & unknown


def label_clusters(mask: np.ndarray) -> list[list[tuple[int, int]]]:
    """8-connected components of a bool array, as lists of array indices (row-major order of
    each component's first cell)."""
    cells = {(int(i), int(j)) for i, j in np.argwhere(mask)}
    clusters = []
    for start in sorted(cells):
        if start not in cells:
            continue
        cells.discard(start)
        stack, comp = [start], []
        while stack:
            i, j = stack.pop()
            comp.append((i, j))
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    q = (i + di, j + dj)
                    if q in cells:
                        cells.discard(q)
                        stack.append(q)
        clusters.append(sorted(comp))
    return clusters


def frontier_clusters(grid: OccupancyGrid) -> list[Frontier]:
    """The frontier clusters of a grid, in world coordinates."""
    return [Frontier(tuple((i + grid.row0, j + grid.col0) for i, j in comp))
            for comp in label_clusters(frontier_mask(grid))]


def observation_spots(grid: OccupancyGrid, frontier: Frontier) -> list[tuple[int, int]]:
    """Known traversable cells from which a SCAN would observe some cell of ``frontier``."""
    spots = set()
    for r, c in frontier.cells:
        for h, (dr, dc) in enumerate(_STEPS):
            t = (r + dr, c + dc)
            if grid.class_at(*t) in TRAVERSABLE and not grid.wall_at(t[0], t[1], (h + 2) % 4):
                spots.add(t)
    return sorted(spots)


# ---- the team --------------------------------------------------------------------------------
class TeamMap:
    """Per-robot grids plus their merge, kept up to date cell by cell.

    Every write goes to the writing robot's own grid and then re-merges only the touched cell
    into ``merged`` (same rules as :func:`merge_grids`, which a test checks against). With
    ``share=False`` robot k plans on its own grid only (:meth:`view`).
    """

    def __init__(self, num_robots: int, starts: list[tuple[int, int]], *, share: bool = True,
                 half: int = 4):
        if num_robots < 1 or len(starts) != num_robots:
            raise ValueError(f"TeamMap needs one start per robot, got {num_robots} robots and "
                             f"{len(starts)} starts")
        self.share = share
        self.robots = [OccupancyGrid.around(r, c, half) for r, c in starts]
        r0 = min(r for r, _ in starts) - half
        c0 = min(c for _, c in starts) - half
        r1 = max(r for r, _ in starts) + half + 1
        c1 = max(c for _, c in starts) + half + 1
        self.merged = OccupancyGrid((r0, c0), (r1 - r0, c1 - c0))

    def __deepcopy__(self, memo):
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        new.__dict__.update({k: copy.deepcopy(v, memo) for k, v in self.__dict__.items()})
        return new

    @property
    def num_robots(self) -> int:
        return len(self.robots)

    def view(self, robot: int) -> OccupancyGrid:
        """The grid robot ``robot`` plans on: the merged map when sharing, else its own."""
        return self.merged if self.share else self.robots[robot]

    def _remerge(self, row: int, col: int) -> None:
        m = self.merged
        m.ensure(row, col)
        classes = np.array([g.class_at(row, col) for g in self.robots])
        visited = np.array([g.is_visited(row, col) for g in self.robots])
        i, j = m.index(row, col)
        cls = merge_cell_classes(classes, visited)
        if m.cls[i, j] != cls or m.visited[i, j] != visited.any():
            m.cls[i, j] = cls
            m.visited[i, j] = visited.any()
            m.version += 1

    def record_class(self, robot: int, row: int, col: int, cls: int) -> None:
        """Robot ``robot`` observed class ``cls`` in cell (row, col) (its latest reading wins in
        its own grid, unless it has stood there)."""
        g = self.robots[robot]
        if g.is_visited(row, col):
            return
        g.set_class(row, col, cls)
        self._remerge(row, col)

    def record_visit(self, robot: int, row: int, col: int, cls: int) -> None:
        self.robots[robot].mark_visited(row, col, cls)
        self._remerge(row, col)

    def record_wall(self, robot: int, row: int, col: int, heading: int) -> None:
        self.robots[robot].set_wall(row, col, heading)
        self.merged.set_wall(row, col, heading)

    def known_cells(self) -> int:
        """Cells of the merged map whose class is known."""
        return int((self.merged.cls != UNKNOWN).sum())

    def forget_wall(self, row: int, col: int, heading: int) -> None:
        """Opens an edge in every robot's grid and the merged one (a wall that only a blocked
        move put there: see ``UsarTeam.bumps``)."""
        for g in (*self.robots, self.merged):
            g.clear_wall(row, col, heading)

    def record_victim_evidence(self, robot: int, row: int, col: int, llr: float) -> None:
        self.robots[robot].add_victim_evidence(row, col, llr)
        self.merged.add_victim_evidence(row, col, llr)

    def record_victim_state(self, robot: int, row: int, col: int, state: int) -> None:
        self.robots[robot].set_victim_state(row, col, state)
        m = self.merged
        m.ensure(row, col)
        current = m.victim_state[m.index(row, col)]
        if current != VICTIM_TAGGED:
            m.set_victim_state(row, col, state)
