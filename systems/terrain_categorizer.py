"""TerrainCategorizer: classify the scanned neighbour cells (thesis section 4.1, Figure 14).

From a complete rotating scan (:class:`~systems.depth_scan.DepthScan`) the categorizer

1. turns every finite range into a point in the world frame through the *INS* pose of its capture
   (so INS error shows up exactly as it would on the robot; :func:`scan_points`);
2. takes the robot's cell (from the INS position at the middle step) and its four grid neighbours
   E, N, W, S; for each neighbour it keeps the points inside the cell square shrunk by
   ``edge_margin`` (so the walls and posts standing on the cell's edges are not counted as
   terrain of the cell);
3. downsamples the cell's points to a voxel grid (``voxel_size`` cubes, one point per occupied
   voxel: the centroid of its points; :func:`voxel_downsample`) and fits the plane of
   Equation (6), ``z = A x + B y + C``, to the voxels in a cell frame whose origin is the cell
   centre and whose ``y`` axis points from the robot into the cell (so ``B`` is the slope seen
   by the robot, the thesis's "slope" parameter, independent of the world heading); Equation (7),
   the roughness ``R``, sums the voxels' distances to that plane (:func:`fit_plane`).
   It also reports the plane's tilt ``atan(sqrt(A^2 + B^2))`` (``B`` alone depends on
   orientation) and the mean residual ``R / n`` over the ``n`` voxels;
   Rays that end on a teammate (a hit point inside a teammate's footprint box, by the
   teammate's INS pose at that capture, shared over the team's radio: ``DepthScan.teammates``)
   are dropped first, as a multi-robot laser filter drops the robots it knows of: a teammate is
   not terrain, and a neighbour cell it stands in reads as what the rays around it show (or
   unknown), never as a wall or an obstacle that would stay in the team map after it has left
   (:func:`drop_teammate_rays`);
4. counts the *floor rays* of the cell: the downward rays whose intersection with the robot's
   floor plane (0.30 m below the scanners, along the robot's z axis) lies inside the cell. A floor
   ray is *drop evidence* when it returns nothing (+inf) or reaches more than ``drop_depth`` below
   the floor;
5. classifies (:func:`classify`, the logic of Figure 14 made explicit):

   ========================  =====================================================================
   test (in order)           class
   ========================  =====================================================================
   drop evidence on at       DROP: rays reach far below the floor or return nothing where floor
   least ``drop_fraction``   is expected (a hole, a stair down, the edge of a pit)
   of the floor rays
   fewer than ``min_points`` NON_CLIMBABLE if ``blocked`` (a tall surface on the shared edge and
   points                    nothing seen beyond it: a wall, or furniture flush with the edge;
                             impassable from here either way, the map knows which edges are
                             walls), else UNKNOWN (-1): the cell was not seen
   top height (95th pct)     NON_CLIMBABLE: something taller than the robot can climb
   > ``climb_height`` or
   tilt > ``climb_tilt``
   median height below       DOWNHILL: a descending plane (ramp): the surface is below the floor,
   -``downhill_depth``, tilt smooth, and tilted within [downhill_tilt_min, climb_tilt]
   >= ``downhill_tilt_min``,
   mean residual <=
   ``downhill_residual``
   tilt <= ``open_tilt``,    OPEN: a flat, smooth floor
   mean residual <=
   ``open_residual``, top
   height <= ``open_height``
   otherwise                 CLIMBABLE: low and uneven (small rubble)
   ========================  =====================================================================

6. flags a *far wall* (``far_wall``) of an open, climbable, downhill or drop neighbour across
   an unblocked edge: at least 3 points higher than ``blocked_height`` on the neighbour's far
   edge (the band of ``edge_margin`` around it, corners left out, as the shared
   edge's ``blocked``) and fewer than ``min_points`` points in the cell beyond it (a 1 m wall
   hides that cell from scanners 0.3 m above the floor; a low object does not). The map then
   knows that edge from here, so the cell beyond is no frontier across the neighbour, and a robot
   need not stand in every cell along a wall to learn it is one (the boundary of a building
   above all: cells beyond it are never real).

Why a voxel grid, and why the plane is solved in the points' principal axes:

* The thesis extracted "the heights of the points in the voxel grid" before fitting. A sum over
  raw points (Equation 7) grows with the scanner's ray density, which is far from uniform: a wall
  face 0.6 m ahead is hit every 1.3 cm, the floor of a neighbour cell every 1.5 cm at its near
  edge and every 6 cm at its far edge (1.2 deg between rays, 0.30 m above the floor). One point
  per occupied voxel makes every surface count by its area, so R compares terrains, not ray
  densities. ``voxel_size`` = 0.04 m is of the size of the small rubble's chunks (0.02-0.04 m
  thick), so the rubble's unevenness survives the grid and a flat floor stays flat.
* Equation (6) as written regresses the height on the horizontal position, so it is the
  least-squares plane only of a *height field*. A wall face, the side of a block or a chair's
  backrest is not one: many heights share one (x, y), the normal equations are nearly singular,
  and the residuals measure the failure of the regression, not the surface (measured on the
  Table 5 scenes with the raw points, ``scripts/terrain_table.py --seeds 0-4 --compare-fits``: a
  wall standing in the cell gave R = 359 m, 0.24 m per point, a small rubble pile 3.8 m; the
  principal-axes plane of the voxel grid gives 0.17 m and 0.82 m). :func:`fit_plane` solves
  the same least-squares problem in the points' principal-axes frame (total least squares: the
  plane through the centroid whose normal is the direction of least variance, minimizing the
  squared distances to the plane).
  For points on a plane it is the same plane as Equation (6), and for near-horizontal surfaces
  (floors, ramps, small rubble) nearly the same; for a vertical surface it is well-posed and
  finds the face. The plane is reported in Equation (6)'s form ``z = A x + B y + C`` (``B`` is
  bounded at :data:`systems.plane_fit.MAX_SLOPE` for an exactly vertical plane) and ``R`` sums
  the distances ``|n . (p_i - centroid)|`` to it, which is Equation (7)'s
  ``|z_i - (A x_i + B y_i + C)|`` for a horizontal plane. So a wall has a high slope and a low roughness, as in the thesis's
  Table 5 (``scripts/terrain_table.py`` compares the numbers).

The thresholds are *state* (a discrete state vector, :class:`TerrainThresholds` layout) so that
the MAXQ Navigate subtask can adapt them online from climb outcomes (section 4.1, last paragraph):
connect its output to the optional ``thresholds`` input (NaN entries keep the current value), or
set the state in the context. Their defaults come from ``scripts/calibrate_terrain.py``, which
scans every terrain kind of the world spec and puts each threshold between the classes.

The pieces live in modules of their own: the points of a scan in :mod:`systems.scan_points`, the
plane fits and the voxel grid in :mod:`systems.plane_fit`, and the ``observations`` vector's
codec (which the FrontierMap and the executive read) in :mod:`systems.observations`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from models.p3at import SCANNER_HEIGHT
from systems.depth_scan import DepthScan, ScanConfig
from systems.observations import OBS_SIZE, UNKNOWN, encode_observations
from systems.plane_fit import PLANE_FITS, PlaneFit, fit_plane, voxel_downsample
from systems.range_scanner import RangeScannerConfig
from systems.scan_points import ScanPoints, drop_teammate_rays, scan_points
from worlds.grid import Grid
from worlds.spec import NEIGHBOUR_STEPS, Terrain

HEADING_NAMES = ("east", "north", "west", "south")


@dataclasses.dataclass
class TerrainThresholds:
    """Classification thresholds (the categorizer's adaptable state). Units in the comments.

    Defaults from ``python scripts/calibrate_terrain.py --out DIR --seeds 0-4`` (midpoints between
    the classes' feature ranges over 360 calibration cells of every terrain kind, rounded);
    ``min_points``, ``drop_depth``, ``climb_tilt`` and ``blocked_height`` are set by geometry,
    not calibrated."""

    # Minimum number of points in a cell to classify it from its plane fit.
    min_points: float = 12.0
    # A floor ray reaching more than this below the floor is drop evidence (in metres); between
    # the ramp's 0.15 m descent and the hole's 0.40 m pit (worlds/sdf.py).
    drop_depth: float = 0.25
    # Fraction of a cell's floor rays with drop evidence that makes it a DROP.
    drop_fraction: float = 0.194
    # Top (95th percentile) height above the floor the robot can still climb (in metres).
    climb_height: float = 0.107
    # Steepest plane tilt the robot can still drive (in radians; 25 deg, not calibrated).
    climb_tilt: float = 0.436
    # Median height below the floor that marks a descending surface (in metres).
    downhill_depth: float = 0.024
    # Least tilt of a downhill plane (in radians).
    downhill_tilt_min: float = 0.123
    # Largest mean residual of a downhill plane (in metres).
    downhill_residual: float = 0.0041
    # Largest tilt of an open floor (in radians).
    open_tilt: float = 0.123
    # Largest mean residual of an open floor (in metres).
    open_residual: float = 0.0041
    # Largest top height of an open floor (in metres).
    open_height: float = 0.024
    # Points this high above the floor on the shared edge mean the edge is blocked (in metres;
    # above every climbable or open surface, below the 1 m walls).
    blocked_height: float = 0.25

    @staticmethod
    def names() -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(TerrainThresholds))

    def to_vector(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in self.names()], dtype=float)

    @staticmethod
    def from_vector(v) -> "TerrainThresholds":
        v = np.asarray(v, dtype=float).reshape(-1)
        names = TerrainThresholds.names()
        if v.size != len(names):
            raise ValueError(f"a TerrainThresholds vector has {len(names)} entries "
                             f"({', '.join(names)}), got {v.size}")
        return TerrainThresholds(**{n: float(x) for n, x in zip(names, v)})

    def validate(self) -> None:
        for name in self.names():
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"TerrainThresholds.{name} must be a finite number >= 0, "
                                 f"got {value!r}")
        if not 0 < self.drop_fraction <= 1:
            raise ValueError(f"TerrainThresholds.drop_fraction must be in (0, 1], "
                             f"got {self.drop_fraction!r}")


@dataclasses.dataclass
class CategorizerConfig:
    """Geometry of the exploration grid and of the scanners, as the robot knows it."""

    # Edge length of an exploration cell (in metres); the grid origin is the world origin.
    cell_size: float = 0.6
    # Number of cell rows of the plan (row 0 is the north side, as in the world spec).
    num_rows: int = 1
    # Points closer than this to a cell edge are not terrain of the cell (walls, posts; in m).
    edge_margin: float = 0.06
    # Edge of the voxel grid the plane is fitted to (in metres; one point per occupied voxel;
    # 0 fits the raw points, for comparison).
    voxel_size: float = 0.04
    # How Equation (6) is solved (see PLANE_FITS): "principal" (total least squares, the
    # default) or "height" (the normal equations as printed, for comparison).
    plane_fit: str = "principal"
    # Height of the scanner frames above the robot's floor (in metres).
    scanner_height: float = SCANNER_HEIGHT
    # Period at which a new finished scan is looked for (in seconds).
    poll_period: float = 0.05
    # A scan that ended early (the sweep stopped: see systems.scan_assembler) is categorized
    # from the steps it captured when it has at least this many (of 20).
    min_scan_steps: int = 5
    # A teammate's footprint box around its INS pose: half length and half width (in metres;
    # the P3AT's FOOTPRINT (models.p3at) with 5 cm for INS error, rounded) and the box's
    # bottom and top relative to the INS z (in metres; the floor is CHASSIS_HEIGHT = 0.11 m
    # below it, the scanner cap 0.22 m above).
    teammate_half_extents: tuple[float, float] = (0.31, 0.30)
    teammate_z_range: tuple[float, float] = (-0.2, 0.35)

    @property
    def grid(self) -> Grid:
        """The exploration grid (``cell_size``, ``num_rows``)."""
        return Grid(self.cell_size, self.num_rows)

    def validate(self) -> None:
        if not self.cell_size > 0:
            raise ValueError(f"CategorizerConfig.cell_size must be > 0 (in metres), "
                             f"got {self.cell_size!r}")
        if int(self.min_scan_steps) != self.min_scan_steps or self.min_scan_steps < 1:
            raise ValueError(f"CategorizerConfig.min_scan_steps must be a positive integer, "
                             f"got {self.min_scan_steps!r}")
        if int(self.num_rows) != self.num_rows or self.num_rows < 1:
            raise ValueError(f"CategorizerConfig.num_rows must be a positive integer, "
                             f"got {self.num_rows!r}")
        if not 0 <= self.edge_margin < self.cell_size / 2:
            raise ValueError(f"CategorizerConfig.edge_margin must be in [0, cell_size / 2), "
                             f"got {self.edge_margin!r}")
        if not self.voxel_size >= 0:
            raise ValueError(f"CategorizerConfig.voxel_size must be >= 0 (in metres), "
                             f"got {self.voxel_size!r}")
        if self.plane_fit not in PLANE_FITS:
            raise ValueError(f"unknown CategorizerConfig.plane_fit {self.plane_fit!r}; expected "
                             f"one of {', '.join(PLANE_FITS)}")
        if not self.poll_period > 0:
            raise ValueError(f"CategorizerConfig.poll_period must be > 0 (in seconds), "
                             f"got {self.poll_period!r}")
        hl, hw = self.teammate_half_extents
        lo, hi = self.teammate_z_range
        if not (hl > 0 and hw > 0 and lo < hi):
            raise ValueError("CategorizerConfig.teammate_half_extents must be two lengths > 0 "
                             f"and teammate_z_range (lo, hi) with lo < hi, got "
                             f"{self.teammate_half_extents!r} and {self.teammate_z_range!r}")


# ---- pure geometry ---------------------------------------------------------------------------

@dataclasses.dataclass
class CellFeatures:
    """What the categorizer measured in one neighbour cell."""

    row: int
    col: int
    heading: int  # from the robot's cell: 0..3 = E, N, W, S
    n_points: int
    slope_B: float  # Eq. (6) B, the slope along the viewing direction (dimensionless)
    slope_A: float  # Eq. (6) A, the lateral slope (dimensionless)
    tilt: float  # plane tilt (in radians)
    roughness: float  # Eq. (7) R (in metres)
    mean_residual: float  # R / n_voxels (in metres)
    height_top: float  # 95th percentile height above the floor (in metres)
    height_median: float  # median height above the floor (in metres)
    n_floor_rays: int  # downward rays whose floor intersection is in the cell
    drop_fraction: float  # fraction of those with drop evidence
    blocked: bool  # a tall surface stands on the shared edge (a wall between the two cells)
    # a tall surface stands on the cell's far edge and nothing is seen in the cell beyond it (a
    # wall there: the cell beyond is not a frontier reached across this one)
    far_wall: bool = False
    terrain: int = UNKNOWN  # the class (Terrain value or UNKNOWN)
    n_voxels: int = 0  # occupied voxels the plane was fitted to


def neighbour_features(pts: ScanPoints, robot_cell: tuple[int, int], heading: int,
                       config: CategorizerConfig, thresholds: TerrainThresholds) -> CellFeatures:
    """Features of the neighbour of ``robot_cell`` on side ``heading`` (0..3 = E, N, W, S)."""
    cs, m, grid = config.cell_size, config.edge_margin, config.grid
    dr, dc = NEIGHBOUR_STEPS[heading]
    row, col = robot_cell[0] + dr, robot_cell[1] + dc
    x0, x1, y0, y1 = grid.bounds(row, col)
    P = pts.points
    finite = pts.finite
    inside = finite & (P[:, 0] > x0 + m) & (P[:, 0] < x1 - m) & (P[:, 1] > y0 + m) \
        & (P[:, 1] < y1 - m)
    floor = float(np.median(pts.floor_z)) if len(pts.floor_z) else 0.0
    F = pts.floor_hits
    with np.errstate(invalid="ignore"):
        floor_rays = (F[:, 0] > x0 + m) & (F[:, 0] < x1 - m) & (F[:, 1] > y0 + m) \
            & (F[:, 1] < y1 - m)
    n_floor = int(floor_rays.sum())
    no_return = np.isposinf(pts.ranges)
    with np.errstate(invalid="ignore"):
        deep = finite & (P[:, 2] < pts.floor_z - thresholds.drop_depth)
    drop_fraction = float((floor_rays & (no_return | deep)).sum() / n_floor) if n_floor else 0.0
    # The shared edge: a band of +-margin around it, tall points there mean a wall. The far
    # edge likewise, when nothing is seen in the cell beyond it (a 1 m wall hides that cell).
    blocked = _tall_on_edge(P, finite, (x0, x1, y0, y1), -1, dr, dc, cs, m,
                            floor + thresholds.blocked_height)
    far_wall = _tall_on_edge(P, finite, (x0, x1, y0, y1), 1, dr, dc, cs, m,
                             floor + thresholds.blocked_height)
    if far_wall:
        bx0, bx1, by0, by1 = grid.bounds(row + dr, col + dc)
        beyond = finite & (P[:, 0] > bx0 + m) & (P[:, 0] < bx1 - m) & (P[:, 1] > by0 + m) \
            & (P[:, 1] < by1 - m)
        far_wall = int(beyond.sum()) < thresholds.min_points
    Q = P[inside]
    n = len(Q)
    heights = Q[:, 2] - floor if n else np.zeros(0)
    # Cell frame: origin at the cell centre, y along the viewing direction, x to its right.
    fwd = np.array([dc, -dr], dtype=float)
    right = np.array([fwd[1], -fwd[0]])
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    local = np.stack([(Q[:, 0] - cx) * right[0] + (Q[:, 1] - cy) * right[1],
                      (Q[:, 0] - cx) * fwd[0] + (Q[:, 1] - cy) * fwd[1], heights], axis=1) \
        if n else np.zeros((0, 3))
    voxels = voxel_downsample(local, config.voxel_size)
    nan = float("nan")
    fit = fit_plane(voxels, config.plane_fit) if n >= 3 else PlaneFit(nan, nan, nan, nan,
                                                                      len(voxels))
    return CellFeatures(
        row=row, col=col, heading=heading, n_points=n, n_voxels=len(voxels), slope_B=fit.B,
        slope_A=fit.A, tilt=fit.tilt if n >= 3 else float("nan"), roughness=fit.roughness,
        mean_residual=fit.mean_residual,
        height_top=float(np.percentile(heights, 95)) if n else float("nan"),
        height_median=float(np.median(heights)) if n else float("nan"),
        n_floor_rays=n_floor, drop_fraction=drop_fraction, blocked=blocked, far_wall=far_wall)


def _tall_on_edge(P, finite, bounds, side: int, dr: int, dc: int, cs: float, m: float,
                  height: float) -> bool:
    """At least 3 finite points higher than ``height`` (m) within ``m`` of an edge of the cell
    ``bounds`` (x0, x1, y0, y1) crossing the viewing direction (dr, dc): the near edge (``side``
    -1, shared with the robot's cell) or the far one (+1), away from the cell's corners."""
    x0, x1, y0, y1 = bounds
    if dc != 0:
        ex = (x0 + x1) / 2 + side * dc * cs / 2
        band = finite & (np.abs(P[:, 0] - ex) <= m) & (P[:, 1] > y0 + m) & (P[:, 1] < y1 - m)
    else:
        ey = (y0 + y1) / 2 - side * dr * cs / 2
        band = finite & (np.abs(P[:, 1] - ey) <= m) & (P[:, 0] > x0 + m) & (P[:, 0] < x1 - m)
    return bool((P[band, 2] > height).sum() >= 3)


def classify(f: CellFeatures, t: TerrainThresholds) -> int:
    """The class of a cell from its features (the table in the module docstring)."""
    if f.n_floor_rays > 0 and f.drop_fraction >= t.drop_fraction:
        return int(Terrain.DROP)
    if f.n_points < t.min_points or f.n_points < 3:
        return int(Terrain.NON_CLIMBABLE) if f.blocked else UNKNOWN
    if f.height_top > t.climb_height or f.tilt > t.climb_tilt:
        return int(Terrain.NON_CLIMBABLE)
    if (f.height_median < -t.downhill_depth and f.tilt >= t.downhill_tilt_min
            and f.mean_residual <= t.downhill_residual):
        return int(Terrain.DOWNHILL)
    if f.tilt <= t.open_tilt and f.mean_residual <= t.open_residual and \
            f.height_top <= t.open_height:
        return int(Terrain.OPEN)
    return int(Terrain.CLIMBABLE)


_SEE_ACROSS = (int(Terrain.OPEN), int(Terrain.CLIMBABLE), int(Terrain.DOWNHILL),
               int(Terrain.DROP))


def categorize_scan(scan: DepthScan, mounts: np.ndarray, config: CategorizerConfig,
                    thresholds: TerrainThresholds, *,
                    scanner: RangeScannerConfig | None = None
                    ) -> tuple[tuple[int, int], list[CellFeatures]]:
    """The robot's cell and the classified features of its four neighbours (E, N, W, S); rays
    ending on a teammate (``scan.teammates``) are left out (:func:`drop_teammate_rays`)."""
    pts = scan_points(scan, mounts, scanner=scanner, scanner_height=config.scanner_height)
    pts = drop_teammate_rays(pts, scan.teammates, half_extents=config.teammate_half_extents,
                             z_range=config.teammate_z_range)
    captured = np.flatnonzero(scan.captured)
    if captured.size == 0:
        raise ValueError("the scan has no captured step")
    mid = captured[len(captured) // 2]
    robot_cell = config.grid.cell_of(scan.poses[mid][0], scan.poses[mid][1])
    out = []
    for heading in range(4):
        f = neighbour_features(pts, robot_cell, heading, config, thresholds)
        f.terrain = classify(f, thresholds)
        # Only across a cell the rays cross low: tall rubble or furniture filling the
        # neighbour up to its far edge is no wall there.
        f.far_wall = f.far_wall and not f.blocked and f.terrain in _SEE_ACROSS
        out.append(f)
    return robot_cell, out


class TerrainCategorizer(LeafSystem):
    """Classifies the four neighbour cells of every finished rotating scan (complete, or ended
    early with at least ``CategorizerConfig.min_scan_steps`` steps).

    .. pydrake_system::

        name: TerrainCategorizer
        input_ports:
        - depth_scan
        - thresholds (optional)
        output_ports:
        - observations
        - thresholds

    ``depth_scan``: the :class:`ScanAssembler`'s :class:`DepthScan` (abstract).
    ``thresholds`` (input, optional): a :class:`TerrainThresholds` vector; finite entries replace
    the state's at the next poll (how the Navigate subtask adapts them).
    ``observations``: [serial, robot row, robot col] then, for the neighbours E, N, W, S,
    :data:`OBS_FIELDS` (row, col, terrain class (:class:`Terrain` value, -1 unknown), slope B,
    tilt (rad), roughness R (m), mean residual (m), points, drop fraction, top and median height
    above the floor (m), blocked flag, far-wall flag); serial 0 = no scan categorized yet.
    Decode it with :func:`systems.observations.decode_observations`. ``thresholds`` (output):
    the current thresholds.

    State (discrete): the observation vector and the threshold vector. A periodic update every
    ``poll_period`` s categorizes a scan whose serial is new.

    Args:
        mounts: (4, 4, 4) scanner poses in the INS body frame
            (:func:`systems.range_scanner.scanner_mounts`).
        config: grid and scanner geometry.
        thresholds: initial thresholds (defaults: the calibrated ones).
        scanner: the RangeScanner config (ray geometry).
        scan: the ScanAssembler config (image shape).
    """

    def __init__(self, mounts: np.ndarray, config: CategorizerConfig | None = None, *,
                 thresholds: TerrainThresholds | None = None,
                 scanner: RangeScannerConfig | None = None, scan: ScanConfig | None = None):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else CategorizerConfig()
        config.validate()
        thresholds = dataclasses.replace(thresholds) if thresholds else TerrainThresholds()
        thresholds.validate()
        self._mounts = np.array(mounts, dtype=float).reshape(4, 4, 4)
        self._scanner = dataclasses.replace(scanner) if scanner else RangeScannerConfig()
        scan = scan or ScanConfig()
        n_thr = len(TerrainThresholds.names())
        self._obs_index = self.DeclareDiscreteState(np.zeros(OBS_SIZE))
        self._thr_index = self.DeclareDiscreteState(thresholds.to_vector())
        self._scan_input = self.DeclareAbstractInputPort(
            "depth_scan", Value[object](DepthScan.empty(scan)))
        self._thr_input = self.DeclareVectorInputPort("thresholds", n_thr)
        self.DeclarePeriodicDiscreteUpdateEvent(config.poll_period, 0.0, self._poll)
        self.DeclareForcedDiscreteUpdateEvent(self._poll)
        self.DeclareStateOutputPort("observations", self._obs_index)
        self.DeclareStateOutputPort("thresholds", self._thr_index)

    @property
    def config(self) -> CategorizerConfig:
        return dataclasses.replace(self._config)

    def get_thresholds(self, context) -> TerrainThresholds:
        vector = context.get_discrete_state(self._thr_index).get_value()
        return TerrainThresholds.from_vector(vector)

    def set_thresholds(self, context, thresholds: TerrainThresholds) -> None:
        thresholds.validate()
        context.get_mutable_discrete_state(self._thr_index).SetFromVector(thresholds.to_vector())

    def _poll(self, context, discrete_state):
        thr = context.get_discrete_state(self._thr_index).get_value().copy()
        if self._thr_input.HasValue(context):
            new = np.asarray(self._thr_input.Eval(context), dtype=float)
            keep = ~np.isfinite(new)
            candidate = np.where(keep, thr, new)
            TerrainThresholds.from_vector(candidate).validate()
            thr = candidate
            discrete_state.get_mutable_vector(self._thr_index).SetFromVector(thr)
        obs = context.get_discrete_state(self._obs_index).get_value()
        scan = self._scan_input.Eval(context)
        if scan.serial <= int(obs[0]) or \
                int(np.count_nonzero(scan.captured)) < self._config.min_scan_steps:
            return
        robot_cell, features = categorize_scan(
            scan, self._mounts, self._config, TerrainThresholds.from_vector(thr),
            scanner=self._scanner)
        discrete_state.get_mutable_vector(self._obs_index).SetFromVector(
            encode_observations(scan.serial, robot_cell, features))
