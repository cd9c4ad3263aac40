"""SDF generation for world specs: floor tiles, walls, rubble, furniture, ramps, victims, decoys.

:func:`WorldSdf` turns a :class:`~worlds.spec.WorldSpec` into the text of an SDF ``<world>``;
:func:`write_world_sdf` writes it atomically; :func:`world_sdf_path` finds (or generates) the SDF
file of a named world, a spec file or a spec; :func:`AddWorld` parses it into a
``MultibodyPlant``. The text is deterministic for a given spec and seed (every number is printed
with a fixed number of decimals), so the checked-in ``worlds/world*.sdf`` can be compared with a
fresh generation (``scripts/generate_worlds.py`` regenerates them).

Everything is static (welded to the world), with collision and visual geometry of the same shape
and a diffuse material, so RenderEngineVtk (range scanner, camera) sees what the wheels touch.

Model instances and bodies (geometry names are ``<model>::<geometry>`` in SceneGraph):

* ``<world name>``, the structure, with body ``floor`` (tiles, ramp slabs, pit bottom) and body
  ``walls`` (walls and posts).
* one model instance per object cell, whose single body has the same name,
  ``<kind>_r<row>_c<col>``: ``small_rubble_r2_c5``, ``large_rubble_r0_c3``, ``chair_r4_c4``,
  ``desk_r1_c7``, ``victim_r3_c4``, ``decoy_r5_c1`` (kinds as in :data:`worlds.spec.CELL_KINDS`;
  :func:`parse_object_name` inverts it). Victims and decoys are told apart by this name.

Frames: world origin at the plan's south-west corner on the floor (z = 0 is the top of the floor),
cell (row, col) centred at :meth:`WorldSpec.cell_center`. ``s`` below is
``cell_size / 0.6`` (horizontal sizes of in-cell objects scale with the cell; heights do not).

=================  =========================================================================
cell kind          geometry (metres; heights above the floor top z = 0)
=================  =========================================================================
floor (every real  visual: one tile per cell, ``cell_size`` square, top at 0, 0.40 thick
non-hole cell)     (two greys in a checkerboard); collision: the tiles of each maximal
                   rectangle of floor cells merged into one box (no seams to bump over).
                   mu = 1.0. Under the whole plan a pit bottom, top at -0.40.
wall edge ``#``    box 0.03 thick from post face to post face (past the corner where a post is
                   a space), from -0.40 (seals the pits) to ``wall_height``; mu = 0.1.
                   Plaster white.
post ``#``         box 0.03 x 0.03 (flush with the walls, nothing for a wheel to catch on),
                   same heights. A door is an open edge between two posts: clear width
                   ``cell_size - 0.03`` (0.57 m for 0.6 m cells; the P3AT is 0.497 m wide).
``h`` hole         no tile: a 0.40 m deep pit (neighbour tile sides or walls, pit bottom).
``s`` ramp         the tile is replaced by a 0.05 m thick slab whose top descends linearly
                   from 0 at its upper edge to -0.15 at its lower edge (14.0 deg for 0.6 m
                   cells) across the whole cell; mu = 1.0. It descends towards a walled side
                   whose opposite side is open (see :func:`ramp_heading`).
``r`` small        6-8 boxes 0.10-0.22 x 0.08-0.18 (x s) x 0.02-0.04 m, tilted up to 20 deg
rubble             in roll and pitch, any yaw, centres within +-0.14 s of the cell centre,
                   sunk 0.01 into the floor; highest point <= 0.06 m. mu = 1.0. Concrete
                   greys. Climbable by the P3AT (0.10 m chassis clearance, 0.11 m wheels).
``R`` large        a core block 0.30-0.40 (x s) square, 0.32-0.45 m high, tilted <= 8 deg,
rubble             plus 4-5 chunks 0.10-0.16 x 0.08-0.14 (x s), 0.16-0.28 m high, tilted
                   <= 10 deg, 0.12-0.16 s from the centre, all sunk 0.02; highest point
                   0.30-0.50 m. mu = 0.1. Non-climbable: faces taller than a wheel radius.
``c`` chair        office chair, random yaw: five-leg star base of radius 0.25 s (legs
                   0.04 wide at 0.09-0.15 on upright caster cylinders radius 0.03, 0.09
                   high), column radius 0.025 from 0.15 to 0.42, round seat radius 0.22 s,
                   0.07 thick
                   (0.42-0.49), backrest 0.05 x 0.34 s x 0.40 (0.52-0.92), 0.18 s behind
                   the column. mu = 0.1. Black / blue.
``d`` desk         collapsed desk, yaw a multiple of 90 deg: drawer pedestal 0.20 s x 0.50 s
                   x 0.70 on one side, a fallen drawer unit 0.25 s x 0.50 s x 0.16 on the
                   other, and the broken desktop (0.03 thick, 0.50 s wide) leaning from the
                   pedestal top (0.72) down onto the drawers (0.19), about 46 deg.
                   mu = 0.1. Wood browns.
``v`` victim       a person lying on the back, scaled to the cell, yaw a multiple of 90 deg:
                   0.53 s long, 0.33 s wide, 0.16 high. Head an upright cylinder radius
                   0.075, 0.15 high (a sphere would be a wedge under a chassis), torso box
                   0.24 s x 0.22 s x 0.16, two leg boxes 0.16 s x 0.09 s x 0.12, two arm
                   boxes 0.20 s x 0.055 s x 0.08 with hand spheres radius 0.035. mu = 0.1.
                   Skin, orange shirt, blue trousers.
``x`` decoy        victim-sized, not a person, yaw a multiple of 90 deg: a rolled carpet
                   (cylinder radius 0.09, 0.36 s long, lying) and a cardboard crate
                   0.16 s x 0.24 s x 0.20 at its end: 0.53 s long, 0.24 s wide, 0.20 high.
                   mu = 0.1. Dark red, cardboard brown.
=================  =========================================================================

Friction: Drake combines two surfaces' mu as 2 mu_a mu_b / (mu_a + mu_b); against the P3AT's
wheels (mu = 1) the floor, ramps and small rubble give 1.0 and the walls and non-climbable
objects 0.18. Non-climbable surfaces are slippery on purpose: with grip on a vertical face a
wheel pressed against it by the drive climbs it and the robot goes over backwards.

Randomness: every object cell draws from its own ``numpy.random.default_rng([seed, row, col,
kind])``, so editing one cell of a plan does not change the others.

The shapes, their text and the objects' geometry are in :mod:`worlds.sdf_shapes`; this module
lays out the floor, the ramps and the walls, places the objects and writes the SDF.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.tree import ModelInstanceIndex

from fileio import write_text
from models import PACKAGE_XML
from worlds.cache import FileCache
from worlds.sdf_shapes import (
    FLOOR_MU,
    WALL_MU,
    Shape,
    box,
    fmt_float,
    fmt_rgba,
    fmt_vector,
    object_shapes,
)
from worlds.spec import (
    CELL_KINDS,
    EAST,
    NAMED_WORLDS,
    NORTH,
    SOUTH,
    WEST,
    WORLDS_DIR,
    WorldSpec,
    load_world_spec,
    world_path,
)

#: Version of the generated SDF layout; bump it when the geometry changes (the cache key and the
#: header comment carry it).
SDF_FORMAT_VERSION = 1

# ---- geometry constants (the table in the module docstring) ----------------------------------
REFERENCE_CELL = 0.6  # m; horizontal object sizes scale with cell_size / REFERENCE_CELL
TILE_THICKNESS = 0.40  # m; also the depth of a hole's pit
PIT_BOTTOM_THICKNESS = 0.05  # m
WALL_THICKNESS = 0.03  # m
POST_SIZE = 0.03  # m; flush with the walls, so a wheel sliding along a wall cannot catch on a post
RAMP_DROP = 0.15  # m; height difference across a ramp cell
RAMP_THICKNESS = 0.05  # m

# ---- colours (RGBA) of the structure -------------------------------------------------------
_TILE_RGBA = ((0.62, 0.60, 0.56, 1.0), (0.55, 0.53, 0.50, 1.0))
_PIT_RGBA = (0.20, 0.18, 0.16, 1.0)
_RAMP_RGBA = (0.48, 0.46, 0.42, 1.0)
_WALL_RGBA = (0.90, 0.89, 0.85, 1.0)
_POST_RGBA = (0.70, 0.69, 0.66, 1.0)

# Object kinds that become their own model instance (cell character -> kind name).
OBJECT_KINDS = ("small_rubble", "large_rubble", "chair", "desk", "victim", "decoy")
_KIND_IDS = {kind: i for i, kind in enumerate(k for k, _ in CELL_KINDS.values())}
_OBJECT_NAME = re.compile(r"^(?P<kind>[a-z_]+)_r(?P<row>\d+)_c(?P<col>\d+)$")


def object_model_name(kind: str, row: int, col: int) -> str:
    """Model-instance (and body) name of the object in cell (row, col), e.g. ``victim_r3_c4``."""
    if kind not in OBJECT_KINDS:
        raise ValueError(f"unknown object kind {kind!r}; expected one of {', '.join(OBJECT_KINDS)}")
    return f"{kind}_r{row}_c{col}"


def parse_object_name(name: str) -> tuple[str, int, int] | None:
    """Inverse of :func:`object_model_name`: ``(kind, row, col)``, or None for other names.
    Accepts a scoped SceneGraph name (``victim_r3_c4::head``) too."""
    m = _OBJECT_NAME.match(name.split("::")[0])
    if m is None or m["kind"] not in OBJECT_KINDS:
        return None
    return m["kind"], int(m["row"]), int(m["col"])


def _shape_xml(s: Shape, indent: str) -> list[str]:
    out = []
    pose = f"<pose>{fmt_vector(*s.pose)}</pose>"
    if s.collision:
        out += [
            f'{indent}<collision name="{s.name}">',
            f"{indent}  {pose}",
            f"{indent}  <geometry>{s.geometry}</geometry>",
            f"{indent}  <drake:proximity_properties><drake:mu_dynamic>{fmt_float(s.mu)}</drake:mu_dynamic>"
            f"<drake:mu_static>{fmt_float(s.mu)}</drake:mu_static></drake:proximity_properties>",
            f"{indent}</collision>",
        ]
    if s.visual:
        out += [
            f'{indent}<visual name="{s.name}">',
            f"{indent}  {pose}",
            f"{indent}  <geometry>{s.geometry}</geometry>",
            f"{indent}  <material><diffuse>{fmt_rgba(s.rgba)}</diffuse></material>",
            f"{indent}</visual>",
        ]
    return out


def _model_xml(name: str, links: dict[str, list[Shape]], pose=(0, 0, 0, 0, 0, 0)) -> list[str]:
    out = [f'  <model name="{name}">', "    <static>true</static>", f"    <pose>{fmt_vector(*pose)}</pose>"]
    for link, shapes in links.items():
        out.append(f'    <link name="{link}">')
        for s in shapes:
            out += _shape_xml(s, "      ")
        out.append("    </link>")
    out.append("  </model>")
    return out


# ---- ramps ------------------------------------------------------------------------------------
def ramp_heading(spec: WorldSpec, row: int, col: int) -> int:
    """Heading (EAST/NORTH/WEST/SOUTH) towards which the ramp in cell (row, col) descends.

    The first heading, in the order E, N, W, S, whose edge is a wall while the opposite edge is
    open onto a real cell (so the robot enters at the top and drives down to the wall); else the
    first walled heading; else EAST."""
    walled = [h for h in (EAST, NORTH, WEST, SOUTH) if spec.wall_between(row, col, h)]
    for h in walled:
        back = (h + 2) % 4
        if not spec.wall_between(row, col, back) and spec.is_cell(*spec.neighbour(row, col, back)):
            return h
    return walled[0] if walled else EAST


def _ramp_shape(spec: WorldSpec, row: int, col: int) -> Shape:
    cs = spec.cell_size
    x, y = spec.cell_center(row, col)
    heading = ramp_heading(spec, row, col)
    angle = math.atan2(RAMP_DROP, cs)
    length = math.hypot(cs, RAMP_DROP)
    # Slab centre: the middle of the top surface (at -drop/2), moved down by half the thickness
    # along the slab normal. Built descending towards +x, then yawed to the heading.
    yaw = heading * math.pi / 2
    n_horizontal = -math.sin(angle) * RAMP_THICKNESS / 2  # normal's horizontal part (backwards)
    cz = -RAMP_DROP / 2 - math.cos(angle) * RAMP_THICKNESS / 2
    cx = x + n_horizontal * math.cos(yaw)
    cy = y + n_horizontal * math.sin(yaw)
    return box(f"ramp_r{row}_c{col}", (length, cs, RAMP_THICKNESS), (cx, cy, cz, 0, angle, yaw),
                _RAMP_RGBA, FLOOR_MU)


# ---- floor and walls --------------------------------------------------------------------------
def _floor_rectangles(solid: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Greedy cover of the True cells by rectangles (r0, r1, c0, c1), half-open, row-major."""
    used = np.zeros_like(solid)
    out = []
    H, W = solid.shape
    for r in range(H):
        c = 0
        while c < W:
            if not solid[r, c] or used[r, c]:
                c += 1
                continue
            c1 = c
            while c1 < W and solid[r, c1] and not used[r, c1]:
                c1 += 1
            r1 = r + 1
            while r1 < H and solid[r1, c:c1].all() and not used[r1, c:c1].any():
                r1 += 1
            used[r:r1, c:c1] = True
            out.append((r, r1, c, c1))
            c = c1
    return out


def _structure_links(spec: WorldSpec) -> dict[str, list[Shape]]:
    cs, grid = spec.cell_size, spec.grid
    floor: list[Shape] = []
    solid = np.zeros((spec.height, spec.width), dtype=bool)
    for r, c in spec.cells():
        kind = spec.kind(r, c)
        if kind == "ramp":
            floor.append(_ramp_shape(spec, r, c))
        elif kind != "hole":
            solid[r, c] = True
            x, y = spec.cell_center(r, c)
            floor.append(box(f"tile_r{r}_c{c}", (cs, cs, TILE_THICKNESS),
                              (x, y, -TILE_THICKNESS / 2, 0, 0, 0), _TILE_RGBA[(r + c) % 2],
                              FLOOR_MU, collision=False))
    for r0, r1, c0, c1 in _floor_rectangles(solid):
        size = ((c1 - c0) * cs, (r1 - r0) * cs, TILE_THICKNESS)
        centre = (*grid.plan_point(r0 + r1, c0 + c1), -TILE_THICKNESS / 2)
        floor.append(box(f"floor_r{r0}-{r1 - 1}_c{c0}-{c1 - 1}", size, (*centre, 0, 0, 0),
                          _TILE_RGBA[0], FLOOR_MU, visual=False))
    ex, ey = spec.extent
    floor.append(box("pit_bottom", (ex, ey, PIT_BOTTOM_THICKNESS),
                      (ex / 2, ey / 2, -TILE_THICKNESS - PIT_BOTTOM_THICKNESS / 2, 0, 0, 0),
                      _PIT_RGBA, FLOOR_MU))

    walls: list[Shape] = []
    z_bottom, z_top = -TILE_THICKNESS, spec.wall_height
    zc, zh = (z_bottom + z_top) / 2, z_top - z_bottom
    def touches_scene(pr: int, pc: int) -> bool:  # a real cell at a corner/side of this point
        return any(spec.is_cell((pr + dr - 1) // 2, (pc + dc - 1) // 2)
                   for dr in (-1, 1) for dc in (-1, 1))

    for pr, pc in spec.wall_edges():
        if not touches_scene(pr, pc):
            continue  # between void cells: nobody sees or touches it
        x, y = grid.plan_point(pr, pc)
        # Each end stops at its post's face, or reaches past the corner when there is no post.
        vertical = pr % 2 == 1  # between two cells of one row: a wall of constant x
        ends = ((pr - 1, pc), (pr + 1, pc)) if vertical else ((pr, pc - 1), (pr, pc + 1))
        inset = [POST_SIZE / 2 if spec.plan[er][ec] != " " else -WALL_THICKNESS / 2
                 for er, ec in ends]
        length = cs - inset[0] - inset[1]
        shift = (inset[0] - inset[1]) / 2  # towards the second end (south or east)
        if vertical:
            size, centre = (WALL_THICKNESS, length, zh), (x, y - shift)
        else:
            size, centre = (length, WALL_THICKNESS, zh), (x + shift, y)
        walls.append(box(f"wall_p{pr}_{pc}", size, (*centre, zc, 0, 0, 0), _WALL_RGBA, WALL_MU))
    for pr, pc in spec.posts():
        if not touches_scene(pr, pc):
            continue
        x, y = grid.plan_point(pr, pc)
        walls.append(box(f"post_p{pr}_{pc}", (POST_SIZE, POST_SIZE, zh), (x, y, zc, 0, 0, 0),
                          _POST_RGBA, WALL_MU))
    return {"floor": floor, "walls": walls}


# ---- objects ----------------------------------------------------------------------------------
def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def WorldSdf(spec: WorldSpec, *, seed: int = 0) -> str:
    """The SDF text of a world (deterministic for a given spec and seed)."""
    seed = _check_seed(seed)
    s = spec.cell_size / REFERENCE_CELL
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by worlds/sdf.py (format {SDF_FORMAT_VERSION}) from world spec "
        f"'{spec.name}', seed {seed}; regenerate with scripts/generate_worlds.py, do not edit. -->",
        '<sdf version="1.9" xmlns:drake="http://drake.mit.edu">',
        f'<world name="{spec.name}">',
    ]
    lines += _model_xml(spec.name, _structure_links(spec))
    for r, c in spec.cells():
        kind = spec.kind(r, c)
        if kind not in OBJECT_KINDS:
            continue
        rng = np.random.default_rng([seed, r, c, _KIND_IDS[kind]])
        shapes, yaw = object_shapes(kind, rng, s)
        name = object_model_name(kind, r, c)
        x, y = spec.cell_center(r, c)
        lines += _model_xml(name, {name: shapes}, pose=(x, y, 0, 0, 0, yaw))
    lines += ["</world>", "</sdf>", ""]
    return "\n".join(lines)


def write_world_sdf(spec: WorldSpec, path: str | os.PathLike, *, seed: int = 0) -> Path:
    """Writes :func:`WorldSdf` atomically (temporary file renamed over ``path``)."""
    return write_text(path, WorldSdf(spec, seed=seed))


def checked_in_sdf_path(name: str) -> Path:
    """Path of the checked-in SDF of a named world (``world1``..``world4``)."""
    if name not in NAMED_WORLDS:
        raise ValueError(f"unknown world {name!r}: expected one of {', '.join(NAMED_WORLDS)}")
    return WORLDS_DIR / f"{name}.sdf"


# The cache key includes the generator's text (this file and its shapes), so an edited generator
# never serves a stale file.
_GENERATOR_HASH = hashlib.sha256(Path(__file__).read_bytes() + Path(__file__).with_name(
    "sdf_shapes.py").read_bytes()).hexdigest()
SDF_CACHE = FileCache("worlds", suffix=".sdf")  # generated SDF files (see worlds.cache)


def cache_dir() -> Path:
    """Where generated SDF files go: ``worlds`` under :func:`worlds.cache.cache_root`
    (``$USAR_CACHE_DIR``, ``$XDG_CACHE_HOME/usar-maxq`` or ``~/.cache/usar-maxq``)."""
    return SDF_CACHE.folder


def _as_spec(spec_or_name: WorldSpec | str | os.PathLike) -> WorldSpec:
    if isinstance(spec_or_name, WorldSpec):
        return spec_or_name
    return load_world_spec(spec_or_name)


def world_sdf_path(spec_or_name: WorldSpec | str | os.PathLike, *, seed: int = 0) -> Path:
    """The SDF file of a world: the checked-in file of a named world with seed 0, else a file
    generated into :func:`cache_dir` (once per process, spec text, seed and generator; a file
    there is used only if its bytes are the generated ones: :class:`worlds.cache.FileCache`)."""
    seed = _check_seed(seed)
    if isinstance(spec_or_name, (str, os.PathLike)) and str(spec_or_name) in NAMED_WORLDS \
            and seed == 0:
        return checked_in_sdf_path(str(spec_or_name))
    if not isinstance(spec_or_name, WorldSpec):
        world_path(spec_or_name)  # raises the ValueError listing the valid names
    spec = _as_spec(spec_or_name)
    key = hashlib.sha256(f"{_GENERATOR_HASH}\n{seed}\n{spec.to_yaml()}".encode()).hexdigest()
    return SDF_CACHE.path_made(spec.name, key, lambda: WorldSdf(spec, seed=seed))


@dataclasses.dataclass(frozen=True)
class WorldModels:
    """What :func:`AddWorld` added to a plant.

    Attributes:
        spec: the world spec.
        sdf_path: the SDF file that was parsed.
        structure: the model instance holding the floor (body ``floor``) and the walls (``walls``).
        objects: cell (row, col) -> model instance of the object in that cell (rubble, furniture,
            victim, decoy); the instance and its body are named ``<kind>_r<row>_c<col>``.
    """

    spec: WorldSpec
    sdf_path: Path
    structure: ModelInstanceIndex
    objects: dict[tuple[int, int], ModelInstanceIndex]

    def objects_of_kind(self, kind: str) -> dict[tuple[int, int], ModelInstanceIndex]:
        if kind not in OBJECT_KINDS:
            raise ValueError(f"unknown object kind {kind!r}; expected one of "
                             f"{', '.join(OBJECT_KINDS)}")
        return {cell: m for cell, m in self.objects.items() if self.spec.kind(*cell) == kind}

    @property
    def victims(self) -> dict[tuple[int, int], ModelInstanceIndex]:
        return self.objects_of_kind("victim")

    @property
    def decoys(self) -> dict[tuple[int, int], ModelInstanceIndex]:
        return self.objects_of_kind("decoy")


def AddWorld(plant, spec_or_name: WorldSpec | str | os.PathLike, *, seed: int = 0,
             parser=None) -> WorldModels:
    """Parses a world into ``plant`` (not yet finalized) and returns what was added.

    Args:
        plant: a ``MultibodyPlant``.
        spec_or_name: a named world (``world1``..``world4``), a spec file path or a WorldSpec.
        seed: the seed of the rubble and object layout (0 = the checked-in SDF of named worlds).
        parser: an optional ``pydrake.multibody.parsing.Parser`` for ``plant``; by default a new
            one with the ``usar`` package (``models/package.xml``) registered.
    """
    spec = _as_spec(spec_or_name)
    path = world_sdf_path(spec_or_name, seed=seed)
    if parser is None:
        parser = Parser(plant)
        parser.package_map().AddPackageXml(str(PACKAGE_XML))
    instances = parser.AddModels(str(path))
    by_name = {plant.GetModelInstanceName(m): m for m in instances}
    objects = {}
    for r, c in spec.cells():
        kind = spec.kind(r, c)
        if kind in OBJECT_KINDS:
            objects[(r, c)] = by_name[object_model_name(kind, r, c)]
    return WorldModels(spec=spec, sdf_path=path, structure=by_name[spec.name], objects=objects)


__all__ = [
    "AddWorld",
    "OBJECT_KINDS",
    "SDF_FORMAT_VERSION",
    "WorldModels",
    "WorldSdf",
    "cache_dir",
    "checked_in_sdf_path",
    "object_model_name",
    "parse_object_name",
    "ramp_heading",
    "world_sdf_path",
    "write_world_sdf",
]
