"""The mission diagram without an executive: P3ATs driven by PrimitiveDriver, their scans
categorized and merged into the team map, the monitor's metrics, the Meshcat map drawing."""

import copy
import json
import math

import numpy as np
import pytest

from diagrams.driver import PrimitiveDriver
from diagrams.mission import LocalMeshcat, MakeMissionDiagram
from diagrams.rescue import MakeRescueDiagram, MakeSimulator, resolve_world
from diagrams.scenario import RobotConfig, Scenario
from maxq.domains.usar.team_map import VICTIM_TAGGED, OccupancyGrid, TeamMap
from systems.depth_scan import DepthScan, ScanConfig
from systems.frontier_map import VictimTag, victim_tag
from systems.map_visualizer import (NOT_DRAWN, TILE_RGBA, MapVisualizer, MapVisualizerConfig, Tile,
                                    tile_codes, world_camera)
from systems.mission_monitor import METRIC_FIELDS, read_timeseries
from systems.primitives import Primitive, Status
from worlds.spec import Terrain, load_world_spec, parse_world_spec

# Robot 1 in the north-west; open floor, small rubble and a large rubble pile; void south-east.
TINY = """name: tiny_mission
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . r .#
  #   #####
  #. R#    
  #####    
"""
TWO = """name: two_robots_mission
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . 2#
  #########
"""


def _scenario(tmp_path_factory, text, robots):
    spec = parse_world_spec(text)
    path = tmp_path_factory.mktemp("worlds") / f"{spec.name}.yaml"
    path.write_text(text)
    return Scenario(world=str(path), robots=robots)


def _walls(grid: OccupancyGrid) -> set:
    return {(int(r) + grid.row0, int(c) + grid.col0, int(h)) for r, c, h in np.argwhere(grid.wall)}


@pytest.fixture(scope="module")
def one_robot(tmp_path_factory):
    return _run_one_robot(tmp_path_factory)


def _run_one_robot(tmp_path_factory):
    """SCAN, FORWARD, SCAN on the tiny world; returns (mission, context, primitive results,
    explored fraction after each, (metrics.json, timeseries.csv))."""
    scenario = _scenario(tmp_path_factory, TINY, [RobotConfig(number=1, heading="east")])
    mission = MakeMissionDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    driver = PrimitiveDriver(simulator, mission, "robot1")
    context = simulator.get_context()
    results, fractions = [], []
    for primitive in (Primitive.SCAN, Primitive.FORWARD, Primitive.SCAN):
        results.append(driver.run(primitive))
        simulator.AdvanceTo(context.get_time() + 0.2)  # one map and one monitor update
        fractions.append(mission.monitor.get_monitor_state(
            mission.monitor_context(context)).explored_fraction)
    out = tmp_path_factory.mktemp("mission")
    paths = mission.write_metrics(context, out, wall_time_s=1.0)
    return mission, context, results, fractions, paths


def test_mission_diagram_reexports_the_rescue_ports(one_robot):
    mission = one_robot[0]
    rescue = mission.rescue.diagram
    for i in range(rescue.num_output_ports()):
        assert mission.diagram.HasOutputPort(rescue.get_output_port(i).get_name())
    for name in ("team_map", "victim_tags", "map_summary", "metrics", "robot1.depth_scan",
                 "robot1.terrain_observations", "robot1.victim_detections"):
        assert mission.diagram.HasOutputPort(name)
    assert mission.diagram.HasInputPort("robot1.command")
    assert mission.diagram.HasInputPort("robot1.victim_tags")


def test_scans_put_the_categorized_cells_in_the_team_map(one_robot):
    mission, context, results, _, _ = one_robot
    assert [r.status for r in results] == [Status.DONE] * 3
    spec = mission.spec
    state = mission.map_state(context)
    assert state.scans_merged == 2
    merged = state.team.merged
    # Visits: the start and the cell FORWARD reached (from the INS).
    visited = {c for c in merged.known_cells() if merged.is_visited(*c)}
    assert visited == {(0, 0), (0, 1)}
    # The two scans saw the four neighbours of the two cells that are real and not behind a
    # wall: (1, 0) open, (0, 2) small rubble, (1, 1) large rubble; each as the world has it.
    known = set(merged.known_cells())
    assert known == {(0, 0), (0, 1), (1, 0), (0, 2), (1, 1)}
    for cell in known:
        assert merged.class_at(*cell) == int(spec.terrain(*cell)), cell
    # The blocked edges became walls, exactly the world's walls around the scanned cells, and
    # so did the walls on the far side of the open and rubble neighbours (the large rubble at
    # (1, 1) hides its far edge).
    expected = set()
    steps = ((0, 1), (-1, 0), (0, -1), (1, 0))

    def wall(r, c, h):
        dr, dc = steps[h]
        return {(r, c, h), (r + dr, c + dc, (h + 2) % 4)}

    for r, c in ((0, 0), (0, 1)):
        for h in range(4):
            dr, dc = steps[h]
            if spec.wall_between(r, c, h):
                expected |= wall(r, c, h)
            elif (r + dr, c + dc) in {(1, 0), (0, 2)} and spec.wall_between(r + dr, c + dc, h):
                expected |= wall(r + dr, c + dc, h)
    assert (1, 0, 3) in expected  # the boundary south of (1, 0), seen from the start
    assert _walls(merged) == expected


def test_explored_fraction_rises_and_metrics_are_written(one_robot):
    mission, context, results, fractions, (metrics_path, series_path) = one_robot
    n = mission.spec.num_cells
    assert n == 6
    # After the first scan: the start and its two real neighbours; after the move: the same;
    # after the second scan: + small and large rubble.
    assert fractions == [pytest.approx(3 / n), pytest.approx(3 / n), pytest.approx(5 / n)]
    data = json.loads(metrics_path.read_text())
    assert data["explored_fraction"] == pytest.approx(5 / n)
    assert data["collisions"] == 0 and data["incapacitations"] == 0
    assert data["victims_total"] == 0 and data["wall_time_s"] == 1.0
    assert data["sim_time_s"] == pytest.approx(context.get_time())
    series = read_timeseries(series_path)
    t, f = series["time_s"], series["explored_fraction"]
    np.testing.assert_allclose(np.diff(t), 1.0)
    assert len(t) == int(context.get_time()) + 1
    assert np.all(np.diff(f) >= 0) and f[-1] == pytest.approx(5 / n)
    # Only the start cell is known until the first scan's cells arrive, during that SCAN.
    first = np.flatnonzero(f > 1.5 / n)[0]
    np.testing.assert_allclose(f[1:first], 1 / n)
    assert results[0].start_time < t[first] <= results[0].end_time + 1.0
    # The ground-truth and INS tracks are logged side by side and agree to a few cm here.
    dx = series["robot1.truth_x"] - series["robot1.ins_x"]
    assert np.max(np.abs(dx)) < 0.05
    assert series["robot1.truth_x"][-1] == pytest.approx(0.9, abs=0.03)


def test_same_seed_same_metrics_and_time_series(one_robot, tmp_path_factory):
    *_, (metrics_path, series_path) = one_robot
    *_, (metrics_again, series_again) = _run_one_robot(tmp_path_factory)
    first, again = json.loads(metrics_path.read_text()), json.loads(metrics_again.read_text())
    assert first == again
    assert series_path.read_text() == series_again.read_text()


def test_tags_reach_the_map_and_the_monitor(one_robot):
    mission, context, *_ = one_robot
    # The world has no victim: a tag is a false tag.
    mission.diagram.GetInputPort("robot1.victim_tags").FixValue(context, victim_tag(1, 1, 0))
    mission.frontier_map.ExecuteForcedEvents(mission.frontier_map.GetMyMutableContextFromRoot(
        context))
    state = mission.map_state(context)
    assert [(t.robot, t.row, t.col) for t in state.tags] == [("robot1", 1, 0)]
    assert state.team.merged.victim_state[state.team.merged.index(1, 0)] == VICTIM_TAGGED
    monitor = mission.monitor
    tags = monitor.GetInputPort("victim_tags").Eval(mission.monitor_context(context))
    assert len(tags) == 1


@pytest.fixture(scope="module")
def two_robots(tmp_path_factory):
    scenario = _scenario(tmp_path_factory, TWO, [RobotConfig(number=1, heading="east"),
                                                 RobotConfig(number=2, heading="west")])
    mission = MakeMissionDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    drivers = [PrimitiveDriver(simulator, mission, name) for name in ("robot1", "robot2")]
    context = simulator.get_context()
    for d in drivers:
        d.start(Primitive.SCAN)  # both scan at the same time
    results = [d.wait() for d in drivers]
    simulator.AdvanceTo(context.get_time() + 0.2)
    after_scans = copy.deepcopy(mission.map_state(context))
    # Then robot 1 drives east twice, next to robot 2, and a third time into it.
    drives = [drivers[0].run(Primitive.FORWARD, timeout=20.0) for _ in range(3)]
    simulator.AdvanceTo(context.get_time() + 0.2)
    return mission, context, results, after_scans, drives


def test_two_robots_team_map_merges_both_robots_cells(two_robots):
    mission, context, results, state, _ = two_robots
    assert [r.status for r in results] == [Status.DONE, Status.DONE]
    own1, own2 = state.team.robots
    assert set(own1.known_cells()) == {(0, 0), (0, 1)}
    assert set(own2.known_cells()) == {(0, 2), (0, 3)}
    merged = state.team.merged
    assert set(merged.known_cells()) == {(0, 0), (0, 1), (0, 2), (0, 3)}
    assert all(merged.class_at(0, c) == int(Terrain.OPEN) for c in range(4))
    assert {c for c in merged.known_cells() if merged.is_visited(*c)} == {(0, 0), (0, 3)}
    metrics = dict(zip(METRIC_FIELDS, mission.diagram.GetOutputPort("metrics").Eval(context)))
    assert metrics["explored_fraction"] == 1.0  # neither robot alone knows more than half


def test_robot_driving_into_another_robot_is_a_collision(two_robots):
    mission, context, _, _, drives = two_robots
    assert [d.status for d in drives[:2]] == [Status.DONE, Status.DONE]
    assert drives[2].status == Status.STUCK  # robot 2 stands on the next cell
    s = mission.monitor.get_monitor_state(mission.monitor_context(context))
    assert [(a, b) for _, a, b in s.collisions] == [("robot1", "robot2")]
    assert drives[2].start_time <= s.collisions[0][0] <= drives[2].end_time
    # The map: robot 1 visited the cells it drove through (its INS over them).
    own1 = mission.map_state(context).team.robots[0]
    assert {(0, 0), (0, 1), (0, 2)} <= {c for c in own1.known_cells() if own1.is_visited(*c)}
    # At the defaults the pushing P3AT rears up robot 2 and lands on its back (measured: pitch
    # past 85 deg, then roll = pi): the monitor's incapacitations follow the final pose.
    pose = drives[2].ground_truth_pose
    tilt = math.degrees(math.acos(math.cos(pose[3]) * math.cos(pose[4])))
    assert [why for _, _, why in s.incapacitations] == (["flipped"] if tilt > 60 else [])


def test_tile_codes():
    spec = parse_world_spec(TINY)
    grid = OccupancyGrid.around(0, 0, 2)
    grid.mark_visited(0, 0, int(Terrain.OPEN))
    grid.set_class(0, 1, int(Terrain.CLIMBABLE))
    grid.set_class(1, 1, int(Terrain.NON_CLIMBABLE))
    grid.set_class(1, 0, int(Terrain.VICTIM))
    grid.set_wall(0, 1, 0)  # east of (0, 1): (0, 2) is no frontier through it
    codes = tile_codes(grid, spec)
    assert codes[0, 0] == Tile.VISITED and codes[0, 1] == Tile.CLIMBABLE
    assert codes[1, 1] == Tile.NON_CLIMBABLE and codes[1, 0] == Tile.VICTIM
    assert codes[0, 2] == Tile.UNKNOWN and codes[0, 3] == Tile.UNKNOWN
    assert codes[1, 2] == NOT_DRAWN and codes[1, 3] == NOT_DRAWN  # void cells
    grid2 = OccupancyGrid.around(0, 0, 2)
    grid2.set_class(0, 2, int(Terrain.OPEN))
    codes2 = tile_codes(grid2, spec)
    assert codes2[0, 2] == Tile.OPEN and codes2[0, 3] == Tile.FRONTIER
    assert codes2[0, 1] == Tile.FRONTIER and codes2[0, 0] == Tile.UNKNOWN


def test_meshcat_draws_the_map_and_updates_only_changed_tiles(tmp_path_factory):
    scenario = _scenario(tmp_path_factory, TWO, [RobotConfig(number=1, heading="east"),
                                                 RobotConfig(number=2, heading="west")])
    meshcat = LocalMeshcat()
    assert meshcat.web_url().startswith(("http://localhost", "http://127.0.0.1"))
    scenario.point_clouds = True
    mission = MakeMissionDiagram(scenario=scenario, meshcat=meshcat)
    assert mission.visualizer is not None and mission.meshcat is meshcat
    assert mission.visualizer.HasInputPort("robot2.depth_scan")
    simulator = MakeSimulator(rescue=mission, scenario=scenario)
    driver = PrimitiveDriver(simulator, mission, "robot1")
    PrimitiveDriver(simulator, mission, "robot2")
    context = simulator.get_context()
    vis = mission.visualizer
    vis_context = vis.GetMyMutableContextFromRoot(context)
    simulator.AdvanceTo(1.2)  # updates at t = 0, 0.5, 1.0
    drawn = vis.GetOutputPort("drawn").Eval(vis_context)
    # The update at t = 0 drew the four cells unknown (it sees the map's initial state); the
    # next one the visited start cells and the frontiers between them; then nothing changed.
    assert drawn[0] == 8
    assert drawn[1] == 0  # nothing changed, nothing sent
    for c in range(4):
        assert meshcat.HasPath(vis.tile_path(0, c))
    assert vis.get_drawn_state(vis_context).codes[0].tolist() == [
        Tile.VISITED, Tile.FRONTIER, Tile.FRONTIER, Tile.VISITED]
    driver.run(Primitive.FORWARD)
    simulator.AdvanceTo(context.get_time() + 0.6)
    state = vis.get_drawn_state(vis_context)
    assert state.codes[0].tolist() == [Tile.VISITED, Tile.VISITED, Tile.FRONTIER, Tile.VISITED]
    assert state.tiles_sent == 9  # + the one cell that changed
    # Tracks: the robot moved 0.6 m; both its tracks are drawn, the INS one beside the truth.
    truth = state.tracks["robot1"]["truth"]
    ins = state.tracks["robot1"]["ins"]
    # (one point per update, 0.5 s, once the robot moved track_step = 5 cm; the last one is
    # within track_step of where the robot stopped)
    assert len(truth) >= 4 and truth[-1][0] == pytest.approx(0.9, abs=0.05)
    assert truth[0] == pytest.approx((0.3, 0.3))
    assert np.hypot(ins[-1][0] - truth[-1][0], ins[-1][1] - truth[-1][1]) < 0.05
    assert meshcat.HasPath(vis.track_path("robot1", "truth"))
    assert meshcat.HasPath(vis.track_path("robot1", "ins"))
    # A tag is drawn once.
    mission.diagram.GetInputPort("robot2.victim_tags").FixValue(context, victim_tag(1, 0, 2))
    simulator.AdvanceTo(context.get_time() + 1.0)
    assert vis.get_drawn_state(vis_context).tags_drawn == 1
    assert meshcat.HasPath(vis.tag_path(0))
    assert vis.get_drawn_state(vis_context).codes[0, 2] == Tile.VICTIM
    assert not meshcat.HasPath(vis.cloud_path("robot1"))  # no scan yet, no point cloud


def test_senses_hook_in_the_rescue_diagram(tmp_path_factory):
    scenario = _scenario(tmp_path_factory, TWO, [RobotConfig(number=1)])
    plain = MakeRescueDiagram(scenario=scenario)
    assert plain.senses == {}
    assert not plain.diagram.HasOutputPort("robot1.terrain_observations")
    scenario.senses = True
    with_senses = MakeRescueDiagram(scenario=scenario)
    assert list(with_senses.senses) == ["robot1"]
    assert with_senses.diagram.HasOutputPort("robot1.terrain_observations")
    assert with_senses.diagram.HasInputPort("robot1.terrain_thresholds_command")
    # MakeMissionDiagram turns senses on in a copy: the caller's scenario is not modified.
    scenario.senses = False
    MakeMissionDiagram(scenario=scenario)
    assert scenario.senses is False and scenario.meshcat is False


class _FakeMeshcat:
    """Records the Meshcat calls of a MapVisualizer (its recording's keys as ``"Key"`` calls
    ``(frame, path, property, value)``, at 64 frames per second)."""

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        if name not in ("SetObject", "SetTransform", "SetProperty", "SetLine", "SetCameraPose"):
            raise AttributeError(name)
        return lambda *args, **kwargs: self.calls.append((name, args, kwargs))

    def get_mutable_recording(self):
        return _FakeRecording(self)

    def take(self):
        calls, self.calls = self.calls, []
        return calls


class _FakeRecording:
    """A MeshcatAnimation at 64 frames per second keying into its fake Meshcat's calls."""

    def __init__(self, meshcat: _FakeMeshcat):
        self._meshcat = meshcat

    def frame(self, t: float) -> int:
        return int(np.floor(t * 64))

    def SetProperty(self, *args):
        self._meshcat.calls.append(("Key", args, {}))


def test_visualizer_sends_only_changes_and_animates_colours():
    spec = parse_world_spec(TWO)
    fake = _FakeMeshcat()
    vis = MapVisualizer(fake, spec, ["robot1"])
    context = vis.CreateDefaultContext()
    team = TeamMap(1, [(0, 0)])
    team.record_visit(0, 0, 0, int(Terrain.OPEN))
    vis.GetInputPort("team_map").FixValue(context, team)
    vis.GetInputPort("victim_tags").FixValue(context, ())
    for port in ("robot1.ground_truth_pose", "robot1.ins_pose"):
        vis.GetInputPort(port).FixValue(context, np.array([0.3, 0.3, 0.11, 0, 0, 0]))
    context.SetTime(1.0)
    vis.ExecuteForcedEvents(context)
    calls = fake.take()
    objects = [c for c in calls if c[0] == "SetObject" and "/tiles/" in c[1][0]]
    colours = {c[1][0]: c[1][2] for c in calls if c[0] == "SetProperty" and c[1][1] == "color"}
    keys = {(c[1][1], c[1][2]): (c[1][3], c[1][0]) for c in calls if c[0] == "Key"}
    assert len(objects) == 4 and len(colours) == 4 and len(keys) == 8
    assert colours[vis.tile_path(0, 0)] == list(TILE_RGBA[Tile.VISITED])
    assert colours[vis.tile_path(0, 1)] == list(TILE_RGBA[Tile.FRONTIER])
    # The recording keys the tile's material (what a replay animates) at the update's frame.
    visited = vis.tile_path(0, 0) + "/<object>"
    assert keys[(visited, "material.color")] == (list(TILE_RGBA[Tile.VISITED][:3]), 64)
    assert keys[(visited, "material.opacity")] == (TILE_RGBA[Tile.VISITED][3], 64)
    # The first drawing frames the world and lays out the legend, once.
    (camera_call,) = [c for c in calls if c[0] == "SetCameraPose"]
    expected = world_camera(spec, elevation=math.radians(65), field_of_view=math.radians(75),
                            margin=2 * spec.cell_size)
    for got, want in zip(camera_call[1], expected):
        np.testing.assert_allclose(got, want)
    legend = [c[1][0] for c in calls if c[0] == "SetObject" and "/legend/" in c[1][0]]
    assert legend == [vis.legend_path(code) for code in Tile]
    assert legend[1] == "/team_map/legend/1 yellow = frontier (unknown, next to explore)"
    # Nothing changed: no tile is sent again (and a one-point track draws no line).
    context.SetTime(1.5)
    vis.ExecuteForcedEvents(context)
    assert fake.take() == []
    # One cell becomes climbable (and its east neighbour a frontier): two recolourings at the
    # update's time, no new object.
    team.record_class(0, 0, 1, int(Terrain.CLIMBABLE))
    vis.GetInputPort("team_map").FixValue(context, team)
    vis.GetInputPort("victim_tags").FixValue(
        context, (VictimTag(time=1.9, robot="robot1", row=0, col=3),))
    context.SetTime(2.0)
    vis.ExecuteForcedEvents(context)
    calls = fake.take()
    tile_calls = [c for c in calls if c[0] != "Key" and c[1][0].startswith("/team_map/tiles/")]
    assert tile_calls == [
        ("SetProperty", (vis.tile_path(0, 1), "color", list(TILE_RGBA[Tile.CLIMBABLE])), {}),
        ("SetProperty", (vis.tile_path(0, 2), "color", list(TILE_RGBA[Tile.FRONTIER])), {})]
    assert [c[1][:3] for c in calls if c[0] == "Key"] == [
        (128, vis.tile_path(r, c) + "/<object>", prop) for r, c in ((0, 1), (0, 2))
        for prop in ("material.color", "material.opacity")]
    # The tag: created once, hidden at the start of a replay, shown from its update on.
    tag_calls = [c for c in calls if c[1][0] == vis.tag_path(0)]
    assert [c[0] for c in tag_calls] == ["SetObject", "SetTransform", "SetProperty",
                                         "SetProperty"]
    assert [(c[1][2], c[2]["time_in_recording"]) for c in tag_calls[2:]] == [
        (False, 0.0), (True, 2.0)]


@pytest.mark.parametrize("world", ["world1", "world3", "world4"])
def test_the_camera_sees_every_corner_of_the_world_and_its_legend(world):
    spec = load_world_spec(resolve_world(world))
    fov, margin = math.radians(75), 2 * spec.cell_size
    camera, target = world_camera(spec, elevation=math.radians(65), field_of_view=fov,
                                  margin=margin)
    w, h = spec.width * spec.cell_size, spec.height * spec.cell_size
    assert target[2] == 0 and camera[1] < target[1] and camera[2] > 0  # from the south, above
    axis = (target - camera) / np.linalg.norm(target - camera)
    for corner in ([0, -margin, 0], [w, -margin, 0], [0, h, 1.0], [w, h, 1.0]):
        ray = (np.array(corner) - camera) / np.linalg.norm(np.array(corner) - camera)
        assert math.acos(float(axis @ ray)) < fov / 2, corner


def test_map_visualizer_config_rejects_a_camera_below_the_horizon():
    with pytest.raises(ValueError, match="camera_elevation_deg"):
        MapVisualizerConfig(camera_elevation_deg=-10).validate()
    MapVisualizerConfig(camera_elevation_deg=None).validate()


def test_meshcat_made_by_the_builders_listens_on_localhost(tmp_path_factory):
    scenario = _scenario(tmp_path_factory, TWO, [RobotConfig(number=1)])
    scenario.meshcat = True
    rescue = MakeRescueDiagram(scenario=scenario)
    mission = MakeMissionDiagram(scenario=scenario)
    for meshcat in (rescue.meshcat, mission.meshcat):
        assert meshcat.web_url().startswith("http://localhost:")
    assert mission.visualizer is not None


def test_visualizer_draws_each_new_depth_scan_once():
    spec = parse_world_spec(TWO)
    fake = _FakeMeshcat()
    mounts = np.tile(np.eye(4), (4, 1, 1))
    for d, yaw in enumerate((0.0, np.pi / 2, np.pi, -np.pi / 2)):
        mounts[d, :2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        mounts[d, 2, 3] = 0.19
    vis = MapVisualizer(fake, spec, ["robot1"], scanner_mounts={"robot1": mounts})
    context = vis.CreateDefaultContext()
    vis.GetInputPort("team_map").FixValue(context, None)
    vis.GetInputPort("victim_tags").FixValue(context, ())
    for port in ("robot1.ground_truth_pose", "robot1.ins_pose"):
        vis.GetInputPort(port).FixValue(context, np.array([0.3, 0.3, 0.11, 0, 0, 0]))
    scan = DepthScan.empty(ScanConfig())
    scan.ranges[:] = 1.0
    scan.ranges[0, :, :10] = np.inf  # no return: no point
    scan.poses[:] = [0.3, 0.3, 0.11, 0.0, 0.0, 0.0]
    scan.captured[:] = True
    scan.serial = 1
    port = vis.GetInputPort("robot1.depth_scan")
    port.FixValue(context, scan)
    vis.ExecuteForcedEvents(context)
    clouds = [c for c in fake.take() if c[0] == "SetObject" and c[1][0] == vis.cloud_path("robot1")]
    assert len(clouds) == 1
    xyz = np.asarray(clouds[0][1][1].xyzs())
    assert xyz.shape == (3, 4 * 20 * 100 - 20 * 10)
    # Every point is 1 m from its scanner, 0.30 m above the floor.
    origin = np.array([[0.3], [0.3], [0.30]])
    np.testing.assert_allclose(np.linalg.norm(xyz - origin, axis=0), 1.0, atol=1e-9)
    vis.ExecuteForcedEvents(context)  # the same scan: not sent again
    assert not [c for c in fake.take() if c[1][0] == vis.cloud_path("robot1")]
    scan.serial = 2
    port.FixValue(context, scan)
    vis.ExecuteForcedEvents(context)
    assert len([c for c in fake.take() if c[1][0] == vis.cloud_path("robot1")]) == 1
    with pytest.raises(ValueError, match="scanner_mounts.*robot2"):
        MapVisualizer(fake, spec, ["robot1", "robot2"], scanner_mounts={"robot1": mounts})


def test_the_driver_reads_the_ground_truth_pose_a_primitive_ended_at(tmp_path_factory):
    scenario = _scenario(tmp_path_factory, TINY, [RobotConfig(number=1, heading="east")])
    rescue = MakeRescueDiagram(scenario=scenario)
    driver = PrimitiveDriver(MakeSimulator(rescue=rescue, scenario=scenario), rescue, "robot1")
    assert driver.robot == "robot1"
    start = driver.ground_truth_pose()
    result = driver.run(Primitive.FORWARD)
    assert result.status == Status.DONE
    np.testing.assert_array_equal(driver.ground_truth_pose(), result.ground_truth_pose)
    cell = rescue.spec.cell_size
    assert result.ground_truth_pose[0] - start[0] == pytest.approx(cell, abs=0.02)
