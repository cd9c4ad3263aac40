"""Grid: the exploration grid's cell <-> world conversions, in one place.

The world spec's convention (``worlds/spec.py``): the grid's origin is the plan's south-west
corner on the floor (the world origin unless ``origin`` says otherwise), cells are squares of
``cell_size`` metres, row 0 is the north (+y) side and column 0 the west (-x) side, so cell
(row, col) spans ``x`` in [col, col + 1) * cell_size and ``y`` in
[num_rows - row - 1, num_rows - row) * cell_size.

Every module that maps a point to its cell or a cell to its centre uses this type (the world
spec, the categorizer, the frontier map, the monitor, the teleop, the SDF writer, ...), so the
formula is written once. The arithmetic is written in one fixed order, so every user gets the
same floating-point result as before to the last bit.

Use::

    grid = spec.grid                     # or Grid(cell_size=0.6, num_rows=4, num_cols=7)
    row, col = grid.cell_of(x, y)        # the cell of a point (no bounds check)
    grid.cell_at(x, y)                   # the same, or None outside the grid
    x, y = grid.center(row, col)         # a cell's centre
    x0, x1, y0, y1 = grid.bounds(row, col)
    grid.snap(x, y)                      # the centre of the cell holding (x, y)

Drake-free (pure Python and ``math``); reads and writes nothing.
"""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Grid:
    """A grid of square cells, rows counted from the north.

    Attributes:
        cell_size: edge length of a cell (in metres), > 0.
        num_rows: number of cell rows (>= 1); fixes where row 0 lies.
        num_cols: number of cell columns, or None for a grid unbounded to the east (then
            :meth:`in_bounds` checks the rows and col >= 0 only, and :attr:`extent` is unknown).
        origin: world (x, y) of the grid's south-west corner (in metres).
    """

    cell_size: float
    num_rows: int
    num_cols: int | None = None
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        if not self.cell_size > 0:
            raise ValueError(f"Grid: cell_size must be > 0 (in metres), got {self.cell_size!r}")
        if int(self.num_rows) != self.num_rows or self.num_rows < 1:
            raise ValueError(f"Grid: num_rows must be a positive integer, got {self.num_rows!r}")
        if self.num_cols is not None and (int(self.num_cols) != self.num_cols
                                          or self.num_cols < 1):
            raise ValueError(f"Grid: num_cols must be a positive integer or None, "
                             f"got {self.num_cols!r}")
        object.__setattr__(self, "cell_size", float(self.cell_size))
        object.__setattr__(self, "num_rows", int(self.num_rows))
        if self.num_cols is not None:
            object.__setattr__(self, "num_cols", int(self.num_cols))
        ox, oy = self.origin
        object.__setattr__(self, "origin", (float(ox), float(oy)))

    # ---- point -> cell ---------------------------------------------------------------------
    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the cell holding world point (x, y) (in metres), in or out of bounds:
        ``row = floor(num_rows - y / cell_size)``, ``col = floor(x / cell_size)``. A point on
        an edge between two cells belongs to the cell east of it, or south of it."""
        ox, oy = self.origin
        cs = self.cell_size
        return int(math.floor(self.num_rows - (y - oy) / cs)), int(math.floor((x - ox) / cs))

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell holding (x, y), or None when it lies outside the grid."""
        cell = self.cell_of(x, y)
        return cell if self.in_bounds(*cell) else None

    def in_bounds(self, row: int, col: int) -> bool:
        """True for a cell of the grid."""
        return 0 <= row < self.num_rows and 0 <= col and \
            (self.num_cols is None or col < self.num_cols)

    def cell_near_center(self, x: float, y: float, fraction: float) -> tuple[int, int] | None:
        """The cell of (x, y) when the point lies within ``fraction`` of the half cell of its
        centre along both axes (a square around the centre), else None."""
        row, col = self.cell_of(x, y)
        cx, cy = self.center(row, col)
        if max(abs(x - cx), abs(y - cy)) > fraction * self.cell_size / 2:
            return None
        return row, col

    # ---- cell -> world ---------------------------------------------------------------------
    def center(self, row: int, col: int) -> tuple[float, float]:
        """World (x, y) of a cell's centre (in metres)."""
        ox, oy = self.origin
        cs = self.cell_size
        return ((col + 0.5) * cs + ox, (self.num_rows - row - 0.5) * cs + oy)

    def bounds(self, row: int, col: int) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of a cell (in metres): its west, east, south and north edges."""
        ox, oy = self.origin
        cs, n = self.cell_size, self.num_rows
        return (col * cs + ox, (col + 1) * cs + ox, (n - row - 1) * cs + oy,
                (n - row) * cs + oy)

    def plan_point(self, plan_row: int, plan_col: int) -> tuple[float, float]:
        """World (x, y) of a point of the ASCII plan (see ``worlds/spec.py``): plan row / column
        ``2 * row + 1`` / ``2 * col + 1`` is a cell's centre, even ones are its edges and posts.
        The centre of a block of cells rows r0..r1 - 1, columns c0..c1 - 1 is
        ``plan_point(r0 + r1, c0 + c1)``."""
        ox, oy = self.origin
        cs = self.cell_size
        return (plan_col / 2 * cs + ox, (2 * self.num_rows - plan_row) / 2 * cs + oy)

    def snap(self, x: float, y: float) -> tuple[float, float]:
        """The centre of the cell holding (x, y), computed along the world axes
        (``(floor(x / cell_size) + 0.5) * cell_size``, likewise for y): cell centres sit at odd
        multiples of half a cell. Equal to ``center(*cell_of(x, y))`` except for points on (or
        within a rounding error of) an edge between two rows, which this puts in the row north
        of it."""
        ox, oy = self.origin
        cs = self.cell_size
        return ((math.floor((x - ox) / cs) + 0.5) * cs + ox,
                (math.floor((y - oy) / cs) + 0.5) * cs + oy)

    @property
    def extent(self) -> tuple[float, float]:
        """World size (x, y) of the grid (in metres); needs ``num_cols``."""
        if self.num_cols is None:
            raise ValueError("Grid.extent: the grid has no num_cols")
        return (self.num_cols * self.cell_size, self.num_rows * self.cell_size)

