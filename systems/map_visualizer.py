"""MapVisualizer: the team map as coloured floor tiles in Meshcat, with the robots' tracks and
the victim tags.

Every plan cell gets one thin tile just above the floor, coloured by its state in the merged
team map (:func:`tile_codes`): unknown, frontier (an unknown cell the team could explore next,
:func:`maxq.domains.usar.team_map.frontier_mask`), visited, or the known class (open, climbable,
non-climbable, drop, downhill, victim). Per robot, the INS track (orange) is drawn beside the
ground-truth track (green), and every victim tag is a red marker over its cell. Optionally
(``scanner_mounts`` given) each robot's latest complete depth scan is drawn as a point cloud,
its rays placed through the INS poses of the captures as the terrain categorizer places them
(:func:`systems.scan_points.scan_points`).

Only what changed is sent: the system's abstract state records the colour code of every tile
drawn, the track points and the number of tags drawn, so an update sends the tiles whose code
changed, the tracks that grew and the new tags. The record lives in the Context (a fresh context
redraws everything). Drawing happens in a periodic unrestricted update (the only way to keep that
record in the Context); the map state is not modified.

Replays: each tile is created once (``SetObject``) and recoloured in the browsers with
``SetProperty(path, "color", rgba)`` and in Meshcat's recording by keying its material's colour
and opacity at the update's time (``get_mutable_recording()``: a replay animates the
``<object>``'s ``material.color``, not the path's ``color``), and a tag marker is made visible
at its time (``SetProperty(path, "visible", ..., time_in_recording=t)``), so a Meshcat recording
(``StartRecording`` / ``PublishRecording``) animates the map and the tags. The tracks are lines
(``SetLine``), which a recording does not animate: a replay shows them whole.

What a person sees first: on the first drawing of a context the camera is pointed at the whole
world from the south and above (:func:`world_camera`; ``MapVisualizerConfig.camera_elevation_deg``)
and a legend is laid out south of the world, one swatch per tile colour, each named
``"<code> <colour> = <meaning>"`` in Meshcat's scene tree under ``<prefix>/legend``
(:func:`legend_names`).

The world spec is used only for the drawing's extent (which cells exist and where they are).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import Box, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.perception import PointCloud
from pydrake.systems.framework import BasicVector, LeafSystem

from maxq.domains.usar.map_tiles import NOT_DRAWN, TILE_MEANING, Tile, tile_codes
from models.p3at import POSE_SIZE
from systems.depth_scan import DepthScan, ScanConfig
from systems.scan_points import scan_points
from worlds.spec import WorldSpec


TILE_RGBA = {
    Tile.UNKNOWN: (0.25, 0.25, 0.25, 0.35),
    Tile.FRONTIER: (1.00, 0.85, 0.10, 0.85),
    Tile.OPEN: (0.75, 0.90, 1.00, 0.80),
    Tile.CLIMBABLE: (0.70, 0.55, 0.30, 0.85),
    Tile.NON_CLIMBABLE: (0.35, 0.10, 0.10, 0.90),
    Tile.DROP: (0.05, 0.05, 0.05, 0.95),
    Tile.DOWNHILL: (0.55, 0.35, 0.75, 0.85),
    Tile.VICTIM: (0.95, 0.15, 0.15, 0.90),
    Tile.VISITED: (0.35, 0.80, 0.40, 0.80),
}
# The colour of each code in words (the legend's names).
TILE_COLOUR_NAMES = {
    Tile.UNKNOWN: "grey", Tile.FRONTIER: "yellow", Tile.OPEN: "light blue",
    Tile.CLIMBABLE: "tan", Tile.NON_CLIMBABLE: "dark red", Tile.DROP: "black",
    Tile.DOWNHILL: "purple", Tile.VICTIM: "red", Tile.VISITED: "green",
}


def legend_names() -> list[str]:
    """One name per :class:`Tile` code, saying its colour and meaning, ordered by code (the
    legend swatches' Meshcat path names)."""
    return [f"{int(t)} {TILE_COLOUR_NAMES[t]} = {TILE_MEANING[t]}" for t in Tile]


def world_camera(spec: WorldSpec, *, elevation: float, field_of_view: float,
                 margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) in the world frame (in metres) that frames the whole plan,
    extended ``margin`` metres south, from the south at ``elevation`` above the horizontal (in
    radians): the target is the centre of that area on the floor, and the camera is far enough
    for a ``field_of_view`` (in radians) to hold the circle around it."""
    width, height = spec.width * spec.cell_size, spec.height * spec.cell_size
    target = np.array([width / 2, (height - margin) / 2, 0.0])
    radius = 0.5 * np.hypot(width, height + margin)
    distance = radius / np.sin(field_of_view / 2)
    camera = target + distance * np.array([0.0, -np.cos(elevation), np.sin(elevation)])
    return camera, target


@dataclasses.dataclass
class MapVisualizerConfig:
    """Drawing rate and geometry of the map drawing."""

    # Period of the drawing update (in seconds).
    period: float = 0.5
    # Meshcat path of the drawing.
    prefix: str = "/team_map"
    # Tile edge as a fraction of the cell edge (a gap shows the grid).
    tile_fraction: float = 0.92
    # Height of the tiles' top above the floor (in metres) and their thickness.
    tile_height: float = 0.006
    tile_thickness: float = 0.004
    # A track point is added when the robot moved this far since the last one (in metres).
    track_step: float = 0.05
    # Height of the tracks above the floor (in metres).
    track_height: float = 0.02
    # Line width of the tracks (in pixels, as Meshcat draws lines).
    track_width: float = 3.0
    # Size of the depth-scan points (in metres), when point clouds are drawn.
    point_size: float = 0.01
    # On the first drawing of a context, point Meshcat's camera at the whole world from the
    # south, this high above the horizontal (in degrees); None leaves the camera alone.
    camera_elevation_deg: float | None = 65.0
    # The vertical field of view the camera framing allows for (in degrees; Meshcat's is 75).
    camera_field_of_view_deg: float = 75.0
    # Draw the legend: one swatch per tile colour in a row south of the world, each named
    # "<code> <colour> = <meaning>" under <prefix>/legend in Meshcat's scene tree.
    legend: bool = True

    def validate(self) -> None:
        for name in ("period", "tile_height", "tile_thickness", "track_step", "track_width",
                     "point_size", "camera_field_of_view_deg"):
            if not getattr(self, name) > 0:
                raise ValueError(f"MapVisualizerConfig.{name} must be > 0, "
                                 f"got {getattr(self, name)!r}")
        if not 0 < self.tile_fraction <= 1:
            raise ValueError(f"MapVisualizerConfig.tile_fraction must be in (0, 1], "
                             f"got {self.tile_fraction!r}")
        if self.camera_elevation_deg is not None and not 0 < self.camera_elevation_deg <= 90:
            raise ValueError(f"MapVisualizerConfig.camera_elevation_deg must be in (0, 90] or "
                             f"None, got {self.camera_elevation_deg!r}")
        if not self.prefix.startswith("/"):
            raise ValueError(f"MapVisualizerConfig.prefix must be an absolute Meshcat path "
                             f"(starting with '/'), got {self.prefix!r}")


@dataclasses.dataclass
class DrawnState:
    """What has been sent to Meshcat (the MapVisualizer's abstract state)."""

    codes: np.ndarray  # (height, width) Tile code drawn per cell, NOT_DRAWN before the first
    tracks: dict  # robot -> {"truth": [(x, y)], "ins": [(x, y)]}
    tags_drawn: int = 0
    tiles_sent: int = 0  # tiles sent over all updates
    tiles_last: int = 0  # tiles sent by the last update
    scan_serials: dict = dataclasses.field(default_factory=dict)  # robot -> scan drawn
    framed: bool = False  # the camera and the legend are set

    def __deepcopy__(self, memo):
        return DrawnState(codes=self.codes.copy(), framed=self.framed,
                          tracks={r: {k: list(v) for k, v in t.items()}
                                  for r, t in self.tracks.items()},
                          tags_drawn=self.tags_drawn, tiles_sent=self.tiles_sent,
                          tiles_last=self.tiles_last, scan_serials=dict(self.scan_serials))


class MapVisualizer(LeafSystem):
    """Draws the team map, the INS and ground-truth tracks and the victim tags in Meshcat.

    .. pydrake_system::

        name: MapVisualizer
        input_ports:
        - team_map
        - victim_tags
        - robot1.ground_truth_pose
        - robot1.ins_pose
        - robot1.depth_scan (with scanner_mounts)
        - ...
        output_ports:
        - drawn

    ``team_map``: the FrontierMap's TeamMap (abstract). ``victim_tags``: its tuple of VictimTag
    (abstract). Per robot ``<name>.ground_truth_pose`` / ``<name>.ins_pose``: [x, y, z (m),
    roll, pitch, yaw (rad)]. ``<name>.depth_scan`` (only with ``scanner_mounts``): the
    ScanAssembler's DepthScan (abstract). ``drawn``: [tiles sent in total, tiles sent by the
    last update, tags drawn].

    Args:
        meshcat: the Meshcat to draw in.
        spec: the world spec (the extent of the drawing).
        robots: the robots' names (port prefixes).
        config: rate and geometry.
        scanner_mounts: robot name -> its (4, 4, 4) scanner poses in the INS body frame
            (:func:`systems.range_scanner.scanner_mounts`) to draw the depth scans as point
            clouds; None: no point clouds.
    """

    def __init__(self, meshcat: Meshcat, spec: WorldSpec, robots,
                 config: MapVisualizerConfig | None = None, *, scanner_mounts=None):
        super().__init__()
        self._config = config = dataclasses.replace(config) if config else MapVisualizerConfig()
        config.validate()
        self._meshcat, self._spec = meshcat, spec
        self._robots = [str(r) for r in robots]
        initial = DrawnState(codes=np.full((spec.height, spec.width), NOT_DRAWN, dtype=np.int64),
                             tracks={r: {"truth": [], "ins": []} for r in self._robots})
        self._state_index = self.DeclareAbstractState(Value[object](initial))
        self._map_input = self.DeclareAbstractInputPort("team_map", Value[object](None))
        self._tags_input = self.DeclareAbstractInputPort("victim_tags", Value[object](()))
        self._pose_inputs = {
            (name, src): self.DeclareVectorInputPort(f"{name}.{port}", POSE_SIZE)
            for name in self._robots
            for src, port in (("truth", "ground_truth_pose"), ("ins", "ins_pose"))}
        self._mounts, self._scan_inputs = {}, {}
        if scanner_mounts is not None:
            missing = [r for r in self._robots if r not in scanner_mounts]
            if missing:
                raise ValueError(f"MapVisualizer: scanner_mounts has no entry for {missing}")
            for name in self._robots:
                self._mounts[name] = np.asarray(scanner_mounts[name], dtype=float)
                self._scan_inputs[name] = self.DeclareAbstractInputPort(
                    f"{name}.depth_scan", Value[object](DepthScan.empty(ScanConfig())))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.period, 0.0, self._draw)
        self.DeclareForcedUnrestrictedUpdateEvent(self._draw)
        self.DeclareVectorOutputPort(
            "drawn", BasicVector(3), self._calc_drawn,
            prerequisites_of_calc={self.abstract_state_ticket(self._state_index)})

    @property
    def config(self) -> MapVisualizerConfig:
        return dataclasses.replace(self._config)

    def get_drawn_state(self, context) -> DrawnState:
        return context.get_abstract_state(self._state_index).get_value()

    def tile_path(self, row: int, col: int) -> str:
        return f"{self._config.prefix}/tiles/r{row}_c{col}"

    def track_path(self, robot: str, source: str) -> str:
        """Meshcat path of a robot's track; ``source`` is ``truth`` or ``ins``."""
        return f"{self._config.prefix}/tracks/{robot}/{source}"

    def tag_path(self, index: int) -> str:
        return f"{self._config.prefix}/tags/{index}"

    def cloud_path(self, robot: str) -> str:
        return f"{self._config.prefix}/depth/{robot}"

    def legend_path(self, code: Tile) -> str:
        return f"{self._config.prefix}/legend/{legend_names()[int(code)]}"

    def _draw(self, context, state):
        s: DrawnState = state.get_mutable_abstract_state(self._state_index).get_value()
        if not s.framed:
            self._frame_and_label()
            s.framed = True
        team = self._map_input.Eval(context)
        s.tiles_last = 0
        if team is not None:
            s.tiles_last = self._draw_tiles(s, tile_codes(team.merged, self._spec),
                                            float(context.get_time()))
            s.tiles_sent += s.tiles_last
        for name in self._robots:
            for source, rgba in (("truth", (0.1, 0.7, 0.2, 1.0)), ("ins", (1.0, 0.55, 0.0, 1.0))):
                pose = np.asarray(self._pose_inputs[(name, source)].Eval(context), dtype=float)
                self._extend_track(s, name, source, pose, rgba)
        for name, port in self._scan_inputs.items():
            self._draw_scan(s, name, port.Eval(context))
        tags = self._tags_input.Eval(context)
        t = float(context.get_time())
        for index in range(s.tags_drawn, len(tags)):
            tag = tags[index]
            x, y = self._spec.cell_center(tag.row, tag.col)
            path = self.tag_path(index)
            self._meshcat.SetObject(path, Sphere(0.08), Rgba(0.95, 0.1, 0.1, 1.0))
            self._meshcat.SetTransform(path, RigidTransform([x, y, 0.6]))
            self._meshcat.SetProperty(path, "visible", False, time_in_recording=0.0)
            self._meshcat.SetProperty(path, "visible", True, time_in_recording=t)
        s.tags_drawn = len(tags)

    def _frame_and_label(self) -> None:
        """Points the camera at the whole world and its legend, and draws the legend."""
        cfg, cs = self._config, self._spec.cell_size
        margin = 2 * cs if cfg.legend else 0.0
        if cfg.camera_elevation_deg is not None:
            camera, target = world_camera(
                self._spec, elevation=np.radians(cfg.camera_elevation_deg),
                field_of_view=np.radians(cfg.camera_field_of_view_deg), margin=margin)
            self._meshcat.SetCameraPose(camera, target)
        if not cfg.legend:
            return
        step = self._spec.width * cs / len(Tile)
        edge = min(step, cs) * 0.6
        for code in Tile:
            path = self.legend_path(code)
            self._meshcat.SetObject(path, Box(edge, edge, cfg.tile_thickness),
                                    Rgba(*TILE_RGBA[code][:3], 1.0))
            self._meshcat.SetTransform(path, RigidTransform(
                [(int(code) + 0.5) * step, -1.2 * cs, cfg.tile_height]))

    def _draw_tiles(self, s: DrawnState, codes: np.ndarray, t: float) -> int:
        cfg, cs = self._config, self._spec.cell_size
        changed = np.argwhere((codes != s.codes) & (codes != NOT_DRAWN))
        edge = cs * cfg.tile_fraction
        for r, c in changed:
            path = self.tile_path(int(r), int(c))
            rgba = list(TILE_RGBA[Tile(int(codes[r, c]))])
            if s.codes[r, c] == NOT_DRAWN:
                self._meshcat.SetObject(path, Box(edge, edge, cfg.tile_thickness), Rgba(*rgba))
                x, y = self._spec.cell_center(int(r), int(c))
                self._meshcat.SetTransform(path, RigidTransform(
                    [x, y, cfg.tile_height - cfg.tile_thickness / 2]))
            self._set_colour(path, rgba, t)
        s.codes = np.where(codes != NOT_DRAWN, codes, s.codes)
        return len(changed)

    def _set_colour(self, path: str, rgba: list, t: float) -> None:
        """Recolours the object at ``path`` in the browsers now, and at time ``t`` in Meshcat's
        recording. A replay animates an object's own properties only, so the recording keys the
        material of the ``<object>`` under ``path`` (keys set while no recording runs stay in
        Meshcat's animation, which only a PublishRecording sends)."""
        self._meshcat.SetProperty(path, "color", rgba)
        recording = self._meshcat.get_mutable_recording()
        frame = recording.frame(t)
        recording.SetProperty(frame, f"{path}/<object>", "material.color", rgba[:3])
        recording.SetProperty(frame, f"{path}/<object>", "material.opacity", rgba[3])

    def _draw_scan(self, s: DrawnState, robot: str, scan) -> None:
        if scan.serial <= s.scan_serials.get(robot, 0):  # (0 while a scan is captured)
            return
        points = scan_points(scan, self._mounts[robot]).points
        points = points[np.all(np.isfinite(points), axis=1)]
        cloud = PointCloud(len(points))
        cloud.mutable_xyzs()[:] = points.T
        self._meshcat.SetObject(self.cloud_path(robot), cloud, self._config.point_size,
                                Rgba(0.2, 0.6, 1.0, 1.0))
        s.scan_serials[robot] = scan.serial

    def _extend_track(self, s: DrawnState, robot: str, source: str, pose, rgba) -> None:
        points = s.tracks[robot][source]
        xy = (float(pose[0]), float(pose[1]))
        if points and np.hypot(xy[0] - points[-1][0], xy[1] - points[-1][1]) < \
                self._config.track_step:
            return
        points.append(xy)
        if len(points) < 2:
            return
        vertices = np.vstack([np.array(points).T,
                              np.full((1, len(points)), self._config.track_height)])
        self._meshcat.SetLine(self.track_path(robot, source), vertices,
                              self._config.track_width, Rgba(*rgba))

    def _calc_drawn(self, context, output):
        s = self.get_drawn_state(context)
        output.SetFromVector([s.tiles_sent, s.tiles_last, s.tags_drawn])


__all__ = ["DrawnState", "MapVisualizer", "MapVisualizerConfig", "TILE_COLOUR_NAMES",
           "TILE_RGBA", "Tile", "legend_names", "tile_codes", "world_camera"]
