"""The world spec: one YAML/ASCII format for the 3D worlds, the cell-level domain and random scenes.

A spec file is YAML with the keys ``name``, ``cell_size`` (m), ``wall_height`` (m) and ``floor``,
an ASCII plan (see ``DESIGN.md``). The plan of a W x H cell world is 2H+1 lines of 2W+1
characters: characters at odd (row, col) are cells, characters between two cells are the edge
between them, characters at even (row, col) are posts. Any non-space character on an edge or post
is wall; a space there is open. A space at a cell position is void (no floor, outside the scene).
Row 0 is the north (+y) side, column 0 the west (-x).

Frames: the world origin is the plan's south-west corner on the floor; cell (row, col) has its
centre at ``x = (col + 0.5) * cell_size``, ``y = (H - row - 0.5) * cell_size``. Headings follow
Drake: yaw 0 faces +x (FRONT/east), +pi/2 faces +y (LEFT/north).

Limits (``docs/limits.md``): at most :data:`MAX_SIDE` x :data:`MAX_SIDE` cells, at most
:data:`MAX_ROBOTS` robots (the start digits), ``cell_size`` in :data:`CELL_SIZE_RANGE` and
``wall_height`` in :data:`WALL_HEIGHT_RANGE` (finite numbers, in metres); the file is UTF-8 YAML
without anchors or aliases (:mod:`worlds.yaml_nodes`).

Errors are :class:`WorldSpecError` (a :class:`fileio.UserError`) naming ``file:line:column``.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import os
import re
from pathlib import Path

import numpy as np
import yaml

from fileio import UserError, where, write_text
from worlds.grid import Grid
from worlds.headings import HEADINGS
from worlds.yaml_nodes import compose_yaml, construct_yaml

WORLDS_DIR = Path(__file__).resolve().parent
NAMED_WORLDS = ("world1", "world2", "world3", "world4")
MAX_ROBOTS = 9
MAX_SIDE = 64  # cells: the widest and tallest plan (a 64 x 64 mission builds in seconds)
CELL_SIZE_RANGE = (0.05, 3.0)  # m: from fine test scenes (Table 5's wall, 0.1 m cells) to large halls
WALL_HEIGHT_RANGE = (0.1, 5.0)  # m
# A world name is used as an SDF model name and in file names.
NAME_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")


class Terrain(enum.IntEnum):
    """Ground-truth class of a cell (the classes the terrain categorizer and the map use)."""

    OPEN = 0
    CLIMBABLE = 1
    NON_CLIMBABLE = 2
    DROP = 3
    DOWNHILL = 4
    VICTIM = 5


# Cell character -> (kind name, ground-truth class). Digits are handled as open starts.
CELL_KINDS: dict[str, tuple[str, Terrain]] = {
    ".": ("open", Terrain.OPEN),
    "r": ("small_rubble", Terrain.CLIMBABLE),
    "R": ("large_rubble", Terrain.NON_CLIMBABLE),
    "c": ("chair", Terrain.NON_CLIMBABLE),
    "d": ("desk", Terrain.NON_CLIMBABLE),
    "h": ("hole", Terrain.DROP),
    "s": ("ramp", Terrain.DOWNHILL),
    "v": ("victim", Terrain.VICTIM),
    "x": ("decoy", Terrain.NON_CLIMBABLE),
}
VOID = " "
START_CHARS = "123456789"
VALID_CELL_CHARS = "".join(CELL_KINDS) + START_CHARS + VOID

# Headings of the four neighbours, as (d_row, d_col); index = heading id (Drake yaw = id * pi/2).
EAST, NORTH, WEST, SOUTH = 0, 1, 2, 3
NEIGHBOUR_STEPS = ((0, 1), (-1, 0), (0, -1), (1, 0))


class WorldSpecError(UserError):
    """A world spec that cannot be used; the message names ``file:line:column``."""

    def __init__(self, source: str, line: int | None, column: int | None, message: str):
        super().__init__(where(source, line, column), message)
        self.source = source
        self.line = line
        self.column = column


@dataclasses.dataclass(frozen=True)
class WorldSpec:
    """A parsed world: cells, walls and starts. Immutable; build with :func:`parse_world_spec`.

    Attributes:
        name: the world's name.
        cell_size: edge length of one exploration cell (in metres).
        wall_height: height of walls and posts (in metres).
        plan: the ASCII plan rows, as written (2H+1 strings of 2W+1 characters).
        source: the file the spec came from (or a label such as ``<string>``).
    """

    name: str
    cell_size: float
    wall_height: float
    plan: tuple[str, ...]
    source: str = "<string>"

    # ---- shape -------------------------------------------------------------------------------
    @property
    def width(self) -> int:
        """Number of cell columns W."""
        return (len(self.plan[0]) - 1) // 2

    @property
    def height(self) -> int:
        """Number of cell rows H."""
        return (len(self.plan) - 1) // 2

    def char(self, row: int, col: int) -> str:
        """The plan character of cell (row, col)."""
        return self.plan[2 * row + 1][2 * col + 1]

    def in_bounds(self, row: int, col: int) -> bool:
        return 0 <= row < self.height and 0 <= col < self.width

    def is_cell(self, row: int, col: int) -> bool:
        """True for a real (non-void) cell inside the plan."""
        return self.in_bounds(row, col) and self.char(row, col) != VOID

    def cells(self) -> list[tuple[int, int]]:
        """All real cells, row-major."""
        return [(r, c) for r in range(self.height) for c in range(self.width) if self.is_cell(r, c)]

    @property
    def num_cells(self) -> int:
        return len(self.cells())

    def kind(self, row: int, col: int) -> str:
        """Kind name of a real cell: open, small_rubble, ..., start cells are ``open``."""
        ch = self.char(row, col)
        if ch in START_CHARS:
            return "open"
        return CELL_KINDS[ch][0]

    def terrain(self, row: int, col: int) -> Terrain:
        """Ground-truth class of a real cell."""
        ch = self.char(row, col)
        if ch in START_CHARS:
            return Terrain.OPEN
        return CELL_KINDS[ch][1]

    def terrain_grid(self) -> np.ndarray:
        """H x W int array of :class:`Terrain` values; void cells are -1."""
        grid = np.full((self.height, self.width), -1, dtype=np.int8)
        for r, c in self.cells():
            grid[r, c] = self.terrain(r, c)
        return grid

    # ---- walls -------------------------------------------------------------------------------
    def wall_between(self, row: int, col: int, heading: int) -> bool:
        """True when the edge on the side ``heading`` (EAST/NORTH/WEST/SOUTH) of cell (row, col)
        is a wall. Edges on the outside of the plan count as walls."""
        dr, dc = NEIGHBOUR_STEPS[heading]
        pr, pc = 2 * row + 1 + dr, 2 * col + 1 + dc
        return self.plan[pr][pc] != " "

    def neighbour(self, row: int, col: int, heading: int) -> tuple[int, int]:
        dr, dc = NEIGHBOUR_STEPS[heading]
        return row + dr, col + dc

    def wall_edges(self) -> list[tuple[int, int]]:
        """Plan coordinates (plan_row, plan_col) of every wall edge character."""
        out = []
        for pr, line in enumerate(self.plan):
            for pc, ch in enumerate(line):
                if ch != " " and (pr % 2) != (pc % 2):
                    out.append((pr, pc))
        return out

    def posts(self) -> list[tuple[int, int]]:
        """Plan coordinates of every post character that is not a space."""
        return [
            (pr, pc)
            for pr in range(0, len(self.plan), 2)
            for pc in range(0, len(self.plan[0]), 2)
            if self.plan[pr][pc] != " "
        ]

    # ---- things in cells ---------------------------------------------------------------------
    @property
    def starts(self) -> dict[int, tuple[int, int]]:
        """Robot number (1-based) -> start cell (row, col)."""
        out = {}
        for r, c in self.cells():
            ch = self.char(r, c)
            if ch in START_CHARS:
                out[int(ch)] = (r, c)
        return dict(sorted(out.items()))

    def cells_of_kind(self, kind: str) -> list[tuple[int, int]]:
        return [(r, c) for r, c in self.cells() if self.kind(r, c) == kind]

    @property
    def victims(self) -> list[tuple[int, int]]:
        return self.cells_of_kind("victim")

    @property
    def decoys(self) -> list[tuple[int, int]]:
        return self.cells_of_kind("decoy")

    # ---- geometry ----------------------------------------------------------------------------
    @functools.cached_property
    def grid(self) -> Grid:
        """The plan's cell grid (``cell_size``, H rows, W columns, origin at the south-west
        corner): every cell <-> world conversion goes through it."""
        return Grid(self.cell_size, self.height, self.width)

    def cell_center(self, row: int, col: int) -> tuple[float, float]:
        """World (x, y) of a cell centre (in metres)."""
        return self.grid.center(row, col)

    def cell_at(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell containing world point (x, y), or None outside the plan."""
        return self.grid.cell_at(x, y)

    @property
    def extent(self) -> tuple[float, float]:
        """World size (x, y) of the plan's bounding box (in metres)."""
        return self.grid.extent

    # ---- writing -----------------------------------------------------------------------------
    def to_yaml(self) -> str:
        """The spec as YAML text in the canonical format (parses back to an equal spec)."""
        body = "\n".join("  " + line for line in self.plan)
        # A plan whose first line starts with a space (a void north-west corner) needs YAML's
        # indentation indicator, or the block's indentation is taken from that first line.
        block = "|2" if self.plan[0].startswith(" ") else "|"
        return (
            f"name: {self.name}\n"
            f"cell_size: {self.cell_size!r}\n"
            f"wall_height: {self.wall_height!r}\n"
            f"floor: {block}\n{body}\n"
        )

    def with_plan(self, plan) -> "WorldSpec":
        """A copy with another plan (validated like a parsed one)."""
        return make_world_spec(plan, name=self.name, cell_size=self.cell_size,
                               wall_height=self.wall_height, source=self.source)

    def save(self, path: str | os.PathLike) -> None:
        """Write the spec atomically (a temporary file renamed over ``path``)."""
        write_text(path, self.to_yaml())


def _validate_plan(rows: list[str], source: str, line0: int, col0: int) -> None:
    """Raises WorldSpecError for a malformed plan. ``line0``/``col0``: file line (1-based) of
    plan row 0 and file column (1-based) of plan column 0."""

    def err(pr: int | None, pc: int | None, msg: str) -> WorldSpecError:
        return WorldSpecError(
            source,
            None if pr is None else line0 + pr,
            None if pc is None else col0 + pc,
            msg,
        )

    if len(rows) < 3 or len(rows) % 2 == 0:
        raise err(None, None, f"the floor plan has {len(rows)} lines; expected an odd number >= 3 "
                              "(2H+1 lines for H cell rows)")
    width = len(rows[0])
    if width < 3 or width % 2 == 0:
        raise err(0, None, f"the first plan line has {width} characters; expected an odd number "
                           ">= 3 (2W+1 characters for W cell columns)")
    for pr, line in enumerate(rows):
        if len(line) != width:
            raise err(pr, min(len(line), width),
                      f"ragged plan: this line has {len(line)} characters, the first has {width} "
                      "(every line needs 2W+1 characters; keep trailing spaces, or close the "
                      "scene with '#')")
    H, W = (len(rows) - 1) // 2, (width - 1) // 2
    if H > MAX_SIDE or W > MAX_SIDE:
        raise err(None, None, f"the plan is {W} x {H} cells; at most {MAX_SIDE} x {MAX_SIDE} "
                              "cells are supported")

    def is_real(r: int, c: int) -> bool:
        return 0 <= r < H and 0 <= c < W and rows[2 * r + 1][2 * c + 1] != VOID

    starts: dict[str, tuple[int, int]] = {}
    for r in range(H):
        for c in range(W):
            pr, pc = 2 * r + 1, 2 * c + 1
            ch = rows[pr][pc]
            if ch not in VALID_CELL_CHARS:
                raise err(pr, pc, f"bad cell character {ch!r}; expected one of "
                                  f"{''.join(CELL_KINDS)!r}, a robot start '1'-'9' or a space "
                                  "(void)")
            if ch in START_CHARS:
                if ch in starts:
                    r0, c0 = starts[ch]
                    raise err(pr, pc, f"robot {ch} has two starts: here and at line "
                                      f"{line0 + 2 * r0 + 1}, column {col0 + 2 * c0 + 1}; "
                                      "each robot needs exactly one start cell")
                starts[ch] = (r, c)
            if ch == VOID:
                continue
            for heading, (dr, dc) in enumerate(NEIGHBOUR_STEPS):
                if rows[pr + dr][pc + dc] == " " and not is_real(r + dr, c + dc):
                    side = HEADINGS[heading]
                    raise err(pr + dr, pc + dc,
                              f"missing border: the {side} edge of cell (row {r}, col {c}) is open "
                              "to the outside of the scene; expected a wall ('#')")
    if not starts:
        raise err(None, None, "no robot start: put '1' on the open cell where robot 1 starts")
    numbers = sorted(int(k) for k in starts)
    expected = list(range(1, len(numbers) + 1))
    if numbers != expected:
        missing = sorted(set(expected) - set(numbers))[0]
        raise err(None, None, f"robot starts must be numbered 1..K without gaps; found "
                              f"{numbers}, missing {missing}")


def make_world_spec(plan, *, name: str, cell_size: float = 0.6, wall_height: float = 1.0,
                    source: str = "<generated>") -> WorldSpec:
    """Builds a validated spec from plan rows (as for a parsed file; plan row 0 is reported as
    line 1, column 1)."""
    rows = list(plan)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise WorldSpecError(source, None, None, f"bad world name {name!r}; expected a letter "
                                                 "followed by letters, digits, '_' or '-'")
    for key, value in (("cell_size", cell_size), ("wall_height", wall_height)):
        check_length(key, value, source)
    _validate_plan(rows, source, 1, 1)
    return WorldSpec(name=name, cell_size=float(cell_size), wall_height=float(wall_height),
                     plan=tuple(rows), source=source)


_LIMITS = {"cell_size": CELL_SIZE_RANGE, "wall_height": WALL_HEIGHT_RANGE}


def check_length(key: str, value, source: str, line: int | None = None,
                 column: int | None = None) -> float:
    """``value`` of ``cell_size`` or ``wall_height`` as a float, when it is a finite number in
    its range (:data:`CELL_SIZE_RANGE`, :data:`WALL_HEIGHT_RANGE`); else WorldSpecError."""
    low, high = _LIMITS[key]
    number = not isinstance(value, bool) and isinstance(value, (int, float))
    if not number or not math.isfinite(value) or not low <= value <= high:
        raise WorldSpecError(source, line, column, f"{key} must be a finite number in "
                                                   f"{low:g}..{high:g} (in metres), got {value!r}")
    return float(value)


def parse_world_spec(text: str, source: str = "<string>") -> WorldSpec:
    """Parses spec YAML text. ``source`` names the file in error messages."""
    try:
        node = compose_yaml(text, source)
    except UserError as e:
        raise WorldSpecError(e.location, None, None, e.message) from None
    if not isinstance(node, yaml.MappingNode):
        raise WorldSpecError(source, 1, None, "expected a YAML mapping with keys name, "
                                              "cell_size, wall_height, floor")
    fields: dict[str, yaml.Node] = {}
    for key_node, value_node in node.value:
        key = key_node.value
        if key not in ("name", "cell_size", "wall_height", "floor"):
            raise WorldSpecError(source, key_node.start_mark.line + 1,
                                 key_node.start_mark.column + 1,
                                 f"unknown key {key!r}; expected name, cell_size, wall_height, "
                                 "floor")
        if key in fields:
            raise WorldSpecError(source, key_node.start_mark.line + 1,
                                 key_node.start_mark.column + 1,
                                 f"duplicate key {key!r} (first at line "
                                 f"{fields[key].start_mark.line + 1})")
        fields[key] = value_node
    for key in ("name", "floor"):
        if key not in fields:
            raise WorldSpecError(source, None, None, f"missing key {key!r}")
    data = construct_yaml(node)

    def number(key: str, default: float) -> float:
        if key not in fields:
            return default
        mark = fields[key].start_mark
        return check_length(key, data[key], source, mark.line + 1, mark.column + 1)

    name = data["name"]
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        mark = fields["name"].start_mark
        raise WorldSpecError(source, mark.line + 1, mark.column + 1,
                             f"bad world name {name!r}; expected a letter followed by letters, "
                             "digits, '_' or '-' (it names the SDF model and files)")
    cell_size = number("cell_size", 0.6)
    wall_height = number("wall_height", 1.0)
    floor_node = fields["floor"]
    if not isinstance(data["floor"], str):
        mark = floor_node.start_mark
        raise WorldSpecError(source, mark.line + 1, mark.column + 1,
                             "floor must be a literal block (floor: |) holding the ASCII plan")
    rows = data["floor"].rstrip("\n").split("\n")
    # File position of the plan: a literal block's content starts on the line after '|'.
    text_lines = text.split("\n")
    if getattr(floor_node, "style", None) == "|":
        line0 = floor_node.start_mark.line + 2
        first = text_lines[line0 - 1] if line0 - 1 < len(text_lines) else ""
        col0 = len(first) - len(rows[0]) + 1
        # PyYAML silently ends a literal block at a line indented less than its first line.
        for j in range(line0 - 1 + len(rows), len(text_lines)):
            line = text_lines[j]
            if not line.startswith(" "):
                break
            if line.strip():
                raise WorldSpecError(
                    source, j + 1, 1,
                    "this plan line is indented less than the first one, which ends YAML's "
                    "literal block; indent all plan lines alike, and when the first plan line "
                    "starts with spaces (a void north-west corner) write 'floor: |2'")
    else:
        line0, col0 = floor_node.start_mark.line + 1, floor_node.start_mark.column + 1
    _validate_plan(rows, source, line0, col0)
    return WorldSpec(name=name, cell_size=cell_size, wall_height=wall_height,
                     plan=tuple(rows), source=source)


def world_path(name_or_file: str | os.PathLike) -> Path:
    """Resolves a named world (``world1``..``world4``) or a spec file path."""
    s = str(name_or_file)
    if s in NAMED_WORLDS:
        return WORLDS_DIR / f"{s}.yaml"
    path = Path(s)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return path
    raise UserError(s, f"unknown world {s!r}: expected one of {', '.join(NAMED_WORLDS)} or the "
                     "path of an existing .yaml spec file")


def load_world_spec(name_or_file: str | os.PathLike) -> WorldSpec:
    """Loads a named world or a spec file (UTF-8 text; an unreadable file or bytes that are
    not UTF-8 are a WorldSpecError naming the file and the position)."""
    path = world_path(name_or_file)
    return parse_world_spec(read_user_text(path), source=str(path))


def read_user_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of a user's file; a UserError naming ``path`` (with the line and column of
    the first byte that is not UTF-8) when it cannot be read or decoded."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise UserError(str(path), f"cannot read the file ({e.strerror or e})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        head = data[:e.start]
        line = head.count(b"\n") + 1
        column = e.start - (head.rfind(b"\n") + 1) + 1
        raise UserError(where(path, line, column), f"byte 0x{data[e.start]:02x} is not UTF-8 "
                                                   "text; expected a UTF-8 YAML file") from None
