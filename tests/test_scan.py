"""The rotating scan: 20 x 100 images per direction, capture poses, and a SCAN through physics."""

import dataclasses
import importlib.util
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import diagrams.static_geometry as SG
from diagrams.driver import PrimitiveDriver
from diagrams.rescue import MakeRescueDiagram, MakeSimulator
from diagrams.scenario import load_scenario
from models.p3at import SCANNER_DIRECTIONS
from systems.depth_scan import DepthScan, ScanConfig, scan_step_yaws
from systems.kinematic_scan import KinematicScanRig, PoseError
from systems.move_controller_config import SCAN_CAPTURES, MoveControllerConfig
from systems.observations import decode_observations
from systems.primitives import SCAN_END, Primitive, Status
from systems.scan_assembler import ScanAssembler
from systems.terrain_categorizer import (
    CategorizerConfig,
    TerrainCategorizer,
    TerrainThresholds,
    categorize_scan,
)
from worlds.spec import Terrain, parse_world_spec

ROOM = parse_world_spec("""name: room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #. . .#
  #     #
  #. 1 .#
  #     #
  #. . .#
  #######
""")


@pytest.fixture(scope="module")
def rig():
    return KinematicScanRig(ROOM, seed=11)


def test_step_yaws_are_the_centres_of_the_twenty_one_degree_bins():
    yaws = scan_step_yaws()
    assert yaws.shape == (20,)
    np.testing.assert_allclose(np.rad2deg(yaws), np.arange(-9.5, 10.0, 1.0))
    np.testing.assert_allclose(yaws, -yaws[::-1])  # symmetric about the heading
    # The same offsets as the move controller's SCAN targets.
    assert SCAN_CAPTURES == MoveControllerConfig().scan_captures == ScanConfig().num_steps == 20


def test_kinematic_scan_shape_poses_and_serial(rig):
    before = int(rig.assembler.GetOutputPort("scan_count").Eval(rig.assembler_context)[0])
    scan = rig.scan((1, 1), heading=math.pi / 2, error=PoseError(dx=0.01, dyaw=0.02))
    assert isinstance(scan, DepthScan)
    assert scan.ranges.shape == (4, 20, 100)
    assert scan.complete and scan.serial == before + 1
    for d in SCANNER_DIRECTIONS:
        assert scan.depth_image(d).shape == (100, 20)
    x, y = ROOM.cell_center(1, 1)
    np.testing.assert_allclose(scan.poses[:, 0], x + 0.01)
    np.testing.assert_allclose(scan.poses[:, 1], y)
    np.testing.assert_allclose(scan.poses[:, 5], math.pi / 2 + scan_step_yaws() + 0.02,
                               atol=1e-12)
    # The floor is seen by every scanner at every step: the lowest ray is finite everywhere.
    assert np.all(np.isfinite(scan.ranges[:, :, -1]))
    assert scan.duration == pytest.approx(19 * 0.5)
    with pytest.raises(ValueError, match="front, left, back, right"):
        scan.depth_image("up")


def test_scans_are_deterministic_under_a_seed():
    a = KinematicScanRig(ROOM, seed=5).scan((1, 1))
    b = KinematicScanRig(ROOM, seed=5).scan((1, 1))
    c = KinematicScanRig(ROOM, seed=6).scan((1, 1))
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert not np.array_equal(a.ranges[np.isfinite(a.ranges)], c.ranges[np.isfinite(c.ranges)])


def test_capture_step_out_of_range_is_a_clear_error(rig):
    port = rig.assembler.GetInputPort("scan_capture")
    port.FixValue(rig.assembler_context, [25.0])
    with pytest.raises(ValueError, match="num_steps = 20"):
        rig.assembler.ExecuteForcedEvents(rig.assembler_context)
    port.FixValue(rig.assembler_context, [-1.0])
    rig.assembler.ExecuteForcedEvents(rig.assembler_context)


def test_config_validation():
    with pytest.raises(ValueError, match="num_steps"):
        ScanConfig(num_steps=0).validate()
    with pytest.raises(ValueError, match="poll_period"):
        ScanConfig(poll_period=0.0).validate()


def _depth_profile_module():
    path = Path(__file__).resolve().parents[1] / "scripts" / "depth_profile.py"
    spec = importlib.util.spec_from_file_location("depth_profile", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_scan_primitive_through_the_physics():
    """The move controller's SCAN drives the P3AT through the 20 steps; the assembler captures
    each one with the INS pose, and the categorizer classifies the neighbours."""
    spec = parse_world_spec("""name: scan_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #. . .#
  #     #
  #h 1 r#
  #     #
  #. . .#
  #######
""")
    depth_profile = _depth_profile_module()
    diagram, handles = depth_profile.MakeScanDiagram(spec=spec, heading_yaw=0.0, seed=1)
    scan, status, _ = depth_profile.RunScan(diagram, handles)
    assert scan.complete and scan.serial == 1
    assert scan.ranges.shape == (4, 20, 100)
    # Capture poses step by about 1 degree from -9.5 to +9.5 degrees around the start heading.
    np.testing.assert_allclose(np.rad2deg(scan.poses[:, 5]), np.arange(-9.5, 10.0, 1.0),
                               atol=0.5)
    x, y = spec.cell_center(1, 1)
    np.testing.assert_allclose(scan.poses[:, :2], np.tile([x, y], (20, 1)), atol=0.03)
    assert np.all(np.diff(scan.poses[:, 5]) > 0)
    # The thesis measured about 10 s for a scan (stop-and-go); the primitive here (turn to -10
    # deg, sweep at 10 deg/s capturing on the fly, back to the heading) takes 3.2 s, its 20
    # captures 1.9 s (19 deg at 10 deg/s).
    print(f"simulated SCAN sweep {scan.duration:.2f} s, primitive {status[2]:.2f} s")
    assert 2.5 < status[2] < 4.5 and 1.7 < scan.duration < 2.2
    cell, features = categorize_scan(scan, handles["mounts"],
                                     CategorizerConfig(cell_size=0.6, num_rows=spec.height),
                                     TerrainThresholds())
    assert cell == (1, 1)
    assert [f.terrain for f in features] == [Terrain.CLIMBABLE, Terrain.OPEN, Terrain.DROP,
                                             Terrain.OPEN]


def test_depth_profile_script_writes_figure_11(tmp_path):
    depth_profile = _depth_profile_module()
    assert depth_profile.main(["--out", str(tmp_path)]) == 0
    image = np.loadtxt(tmp_path / "depth_image.csv", delimiter=",")
    assert image.shape == (100, 20)
    assert (tmp_path / "depth_image.png").stat().st_size > 1000
    # The pillar (1.2 m ahead, 0.2 m wide) is nearer than the room's far wall beside it.
    horizon = 49
    pillar, beside = image[horizon, 10], image[horizon, 0]
    assert pillar == pytest.approx(1.2 - 0.1 - 0.015, abs=0.03)
    assert beside > 2.0 * pillar
    assert np.all(np.isposinf(image[:5]))  # above the walls: no return, never 0
    cloud = np.genfromtxt(tmp_path / "point_cloud.csv", delimiter=",", names=True,
                          dtype=None, encoding=None)
    assert len(cloud) > 4000 and np.min(cloud["z"]) > -0.05


def test_rays_ending_on_a_teammate_are_not_terrain():
    """Robot 2 stands in robot 1's east neighbour cell. Robot 1's scan sees it; with the
    teammate's INS poses the categorizer drops those rays (the cell is open floor or unseen,
    never an obstacle or a wall), without them the same scan reads an obstacle."""
    text = """name: teammate_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #. . . .#
  #       #
  #. 1 2 .#
  #       #
  #. . . .#
  #########
"""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "teammate_room.yaml"
        path.write_text(text)
        scenario = load_scenario(scenario_text=f"{{world: {path}, senses: true, "
                                               "robots: [{number: 1}, {number: 2}]}")
        rescue = MakeRescueDiagram(scenario=scenario)
        simulator = MakeSimulator(rescue=rescue, scenario=scenario)
        driver = PrimitiveDriver(simulator, rescue, "robot1")
        assert driver.run(Primitive.SCAN).status == Status.DONE
        senses = rescue.senses["robot1"]
        assembler = senses.assembler
        scan = assembler.GetOutputPort("depth_scan").Eval(
            assembler.GetMyContextFromRoot(simulator.get_context()))
    assert scan.complete and scan.teammates.shape == (20, 1, 6)
    categorizer = senses.categorizer
    config, thresholds = categorizer.config, TerrainThresholds()
    cell, with_mates = categorize_scan(scan, categorizer._mounts, config, thresholds)
    _, blind = categorize_scan(dataclasses.replace(scan, teammates=np.zeros((20, 0, 6))),
                               categorizer._mounts, config, thresholds)
    assert cell == (1, 1)
    east_blind, east = blind[0], with_mates[0]
    assert east_blind.terrain == Terrain.NON_CLIMBABLE or east_blind.blocked
    assert not east.blocked and east.terrain in (Terrain.OPEN, -1)
    assert east.n_points < east_blind.n_points
    # The other neighbours (open floor) read the same either way.
    assert [f.terrain for f in with_mates[1:]] == [f.terrain for f in blind[1:]]


def _step_assembler(assembler, context, k, t):
    assembler.GetInputPort("scan_capture").FixValue(context, [float(k)])
    context.SetTime(t)
    assembler.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())


def test_a_scan_that_ends_early_is_finished_with_the_steps_it_captured():
    assembler = ScanAssembler(ScanConfig())
    context = assembler.CreateDefaultContext()
    assembler.GetInputPort("ins_pose").FixValue(context, np.zeros(6))
    for d in SCANNER_DIRECTIONS:
        assembler.ranges_input(d).FixValue(context, np.full(100, 2.0))
    t = 0.0
    for k in (0, -1, 1, -1, 2, 3, 4, -1):  # a sweep that stops after step 4 (stuck) ...
        _step_assembler(assembler, context, k, t)
        t += 0.1
    scan = assembler.GetOutputPort("depth_scan").Eval(context)
    assert scan.serial == 0  # ... is still being captured
    _step_assembler(assembler, context, SCAN_END, t)  # ... until the controller ends the SCAN
    scan = assembler.GetOutputPort("depth_scan").Eval(context)
    assert scan.serial == 1 and not scan.complete
    assert np.flatnonzero(scan.captured).tolist() == [0, 1, 2, 3, 4]
    assert assembler.GetOutputPort("scan_count").Eval(context)[0] == 1
    _step_assembler(assembler, context, SCAN_END, t + 0.1)  # a second end changes nothing
    assert assembler.GetOutputPort("depth_scan").Eval(context).serial == 1
    # The next SCAN starts a new scan; one that ends before any capture adds no scan.
    _step_assembler(assembler, context, 0, t + 0.2)
    assert assembler.GetOutputPort("depth_scan").Eval(context).serial == 0
    fresh = ScanAssembler(ScanConfig())
    fresh_context = fresh.CreateDefaultContext()
    _step_assembler(fresh, fresh_context, SCAN_END, 0.0)
    assert fresh.GetOutputPort("scan_count").Eval(fresh_context)[0] == 0


def test_the_categorizer_reads_a_scan_cut_short_if_it_has_enough_steps(rig):
    full = rig.scan((1, 1), heading=0.0)
    for steps, read in ((6, True), (3, False)):
        partial = DepthScan(ranges=full.ranges.copy(), poses=full.poses.copy(),
                            captured=np.arange(20) < steps, serial=7, t_start=full.t_start,
                            t_end=full.t_end)
        partial.ranges[:, steps:] = np.nan
        partial.poses[steps:] = np.nan
        categorizer = TerrainCategorizer(rig.mounts, CategorizerConfig(num_rows=ROOM.height))
        context = categorizer.CreateDefaultContext()
        categorizer.GetInputPort("depth_scan").FixValue(context, partial)
        categorizer.CalcForcedDiscreteVariableUpdate(context, context.get_mutable_discrete_state())
        serial, cell, cells = decode_observations(
            categorizer.GetOutputPort("observations").Eval(context))
        assert (serial == 7) == read
        if read:
            assert cell == (1, 1)
            assert [c["terrain"] for c in cells] == [0, 0, 0, 0]  # open floor all round


def test_merged_perception_boxes_render_the_same_depth_images(monkeypatch):
    """The anchored boxes' perception role is one mesh (diagrams.static_geometry): a scan next
    to rubble, a chair and a victim reads the same ranges as with every box on its own."""
    spec = parse_world_spec("""name: merge_room
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #r . v#
  #     #
  #. 1 c#
  #     #
  #. . R#
  #######
""")
    depth_profile = _depth_profile_module()
    scans = {}
    anchor = SG.AnchorStaticGeometry
    for merge in (True, False):
        monkeypatch.setattr(SG, "AnchorStaticGeometry",
                            lambda *a, merge=merge, **k: anchor(*a, merge_perception=merge))
        diagram, handles = depth_profile.MakeScanDiagram(spec=spec, heading_yaw=0.0, seed=1)
        scans[merge], _, _ = depth_profile.RunScan(diagram, handles)
    a, b = scans[True].ranges, scans[False].ranges
    assert np.array_equal(np.isfinite(a), np.isfinite(b)) and np.isfinite(a).sum() > 1000
    finite = np.isfinite(a)
    np.testing.assert_allclose(a[finite], b[finite], atol=1e-4)
