"""RangeScanner: ranges against geometry with known answers, out-of-range reporting, noise."""

import math

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    AddMultibodyPlantSceneGraph,
    MultibodyPlantConfig,
)
from pydrake.systems.framework import DiagramBuilder

from diagrams.robot import AddP3at, AddRobotSystems
from diagrams.senses import AddRobotSenses
from models import PACKAGE_XML
from systems.ins import InsConfig
from systems.kinematic_scan import KinematicScanRig
from systems.move_controller_config import MoveControllerConfig
from systems.range_scanner import (
    AddRangeScanners,
    AddSensorRenderers,
    RangeScannerConfig,
    depth_to_range,
    ray_directions,
    ray_elevations,
)
from systems.wheel_sensors import WheelSensorsConfig
from worlds.sdf import AddWorld
from worlds.spec import parse_world_spec

# Robot 1 in the west cell of a 3 x 1 corridor: the east wall's face is at x = 1.8 - 0.015.
CORRIDOR = parse_world_spec("""name: corridor
cell_size: 0.6
wall_height: 1.0
floor: |
  #######
  #1 . .#
  #######
""")
WALL_FACE_X = 1.8 - 0.015
SCANNER_Z = 0.30


@pytest.fixture(scope="module")
def rig():
    return KinematicScanRig(CORRIDOR, seed=3)


def _front_ranges(rig, x, yaw=0.0, t=1.0):
    rig.context.SetTime(t)
    rig.place(x, 0.3, yaw)
    scanner = rig.scanners[0]
    return np.array(scanner.get_output_port(0).Eval(scanner.GetMyContextFromRoot(rig.context)))


def _expected(x_robot, config):
    """Range of each front ray to the floor or the east wall face (inf above the wall)."""
    el = ray_elevations(config)
    out = np.full(el.shape, np.inf)
    d = WALL_FACE_X - x_robot
    for i, e in enumerate(el):
        z_at_wall = SCANNER_Z + d * math.tan(e)
        if z_at_wall < 0:
            out[i] = SCANNER_Z / math.sin(-e)
        elif z_at_wall <= CORRIDOR.wall_height:
            out[i] = d / math.cos(e)
    return out


def test_elevations_span_the_field_of_view_and_lowest_ray_meets_floor_at_017():
    cfg = RangeScannerConfig()
    el = ray_elevations(cfg)
    assert el.shape == (100,)
    assert el[0] == pytest.approx(math.pi / 3, abs=1e-12)
    assert el[-1] == pytest.approx(-math.pi / 3, abs=1e-12)
    assert np.all(np.diff(el) < 0)
    assert SCANNER_Z / math.tan(-el[-1]) == pytest.approx(0.173, abs=0.001)
    np.testing.assert_allclose(np.linalg.norm(ray_directions(cfg), axis=1), 1.0)


def test_ranges_match_floor_and_wall_geometry(rig):
    x = CORRIDOR.cell_center(0, 0)[0]
    measured = _front_ranges(rig, x)
    expected = _expected(x, RangeScannerConfig())
    finite = np.isfinite(expected)
    # Rays within a pixel of the wall's foot or top edge may hit either surface.
    el = ray_elevations(RangeScannerConfig())
    d = WALL_FACE_X - x
    foot, top = math.atan(-SCANNER_Z / d), math.atan((CORRIDOR.wall_height - SCANNER_Z) / d)
    clear = (np.abs(el - foot) > 0.04) & (np.abs(el - top) > 0.04)
    np.testing.assert_allclose(measured[finite & clear], expected[finite & clear], rtol=0.006)
    assert np.all(np.isposinf(measured[~finite & clear]))
    assert not np.any(measured == 0.0)
    # The lowest ray sees the floor 0.17 m ahead, not the robot's own top plate.
    assert measured[-1] * math.cos(el[-1]) == pytest.approx(0.173, abs=0.002)


def test_wall_at_known_distance_along_the_horizontal_rays(rig):
    for x in (0.3, 0.6, 0.9):
        r = _front_ranges(rig, x)
        horizontal = np.argsort(np.abs(ray_elevations(RangeScannerConfig())))[:2]
        expected = (WALL_FACE_X - x) / np.cos(ray_elevations(RangeScannerConfig())[horizontal])
        np.testing.assert_allclose(r[horizontal], expected, rtol=0.005)


def test_out_of_range_is_inf_never_zero():
    short = KinematicScanRig(CORRIDOR, scanner=RangeScannerConfig(max_range=1.0))
    r = _front_ranges(short, 0.3)
    el = ray_elevations(RangeScannerConfig())
    # The wall (1.485 m) is beyond 1.0 m: the near-horizontal rays report +inf.
    assert np.all(np.isposinf(r[np.abs(el) < 0.2]))
    assert np.all(r[np.isfinite(r)] <= 1.0)
    assert not np.any(r == 0.0)


def test_depth_conversion_marks_too_close_and_too_far():
    cfg = RangeScannerConfig(max_range=2.0, min_range=0.05)
    depth = np.full(100, 1.0)
    depth[0], depth[1], depth[2] = np.inf, 0.0, 0.01
    r = depth_to_range(depth, cfg)
    assert np.isposinf(r[0]) and np.isneginf(r[1]) and np.isneginf(r[2])
    # The other rays: range = z-depth / cos(elevation), all below max_range.
    np.testing.assert_allclose(r[3:], 1.0 / np.cos(ray_elevations(cfg)[3:]))


def test_noise_is_seeded_and_relative(rig):
    x = 0.3
    a = _front_ranges(rig, x, t=2.0)
    b = _front_ranges(rig, x, t=2.0)
    c = _front_ranges(rig, x, t=2.5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[np.isfinite(a)], c[np.isfinite(c)])
    exact = KinematicScanRig(CORRIDOR, scanner=RangeScannerConfig(range_noise=0.0))
    e = _front_ranges(exact, x, t=2.0)
    finite = np.isfinite(e) & np.isfinite(a)
    rel = np.concatenate([(_front_ranges(rig, x, t=t)[finite] / e[finite] - 1.0)
                          for t in np.arange(3.0, 8.0, 0.5)])
    assert np.std(rel) == pytest.approx(0.001, rel=0.25)
    assert abs(np.mean(rel)) < 3e-4
    other_seed = KinematicScanRig(CORRIDOR, seed=4)
    assert not np.array_equal(_front_ranges(other_seed, x, t=2.0)[finite], a[finite])


@pytest.mark.parametrize("field, value", [("fov", 0.0), ("num_rays", 1), ("min_range", -1.0),
                                          ("max_range", 0.01), ("range_noise", -0.1)])
def test_config_errors_name_the_field(field, value):
    cfg = RangeScannerConfig(**{field: value})
    with pytest.raises(ValueError, match=field.split("_")[0]):
        cfg.validate()


def test_missing_scanner_frame_lists_the_frames():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    (robot,) = parser.AddModels(url="package://usar/p3at.sdf")
    plant.Finalize()
    (renderer,) = AddSensorRenderers(plant=plant, scene_graph=scene_graph, robots=[robot])
    with pytest.raises(ValueError, match="no frame 'lidar_front'.*scanner_front"):
        AddRangeScanners(builder=builder, plant=plant, scene_graph=scene_graph,
                         model_instance=robot, renderer_name=renderer, frame_prefix="lidar_")
    with pytest.raises(ValueError, match="AddSensorRenderers"):
        AddRangeScanners(builder=builder, plant=plant, scene_graph=scene_graph,
                         model_instance=robot, renderer_name="nope")


# ---- two robots in one mission diagram (AddSensorRenderers + AddRobotSenses) ----------------
TWO_ROBOTS = parse_world_spec("""name: two_robots
cell_size: 0.6
wall_height: 1.0
floor: |
  #########
  #1 . . 2#
  #########
""")


@pytest.fixture(scope="module")
def two_robots():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.005, discrete_contact_approximation="lagged"), builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    AddWorld(plant, TWO_ROBOTS, parser=parser)
    instances = {}
    for number, yaw in ((1, 0.0), (2, math.pi)):
        x, y = TWO_ROBOTS.cell_center(*TWO_ROBOTS.starts[number])
        instances[number] = AddP3at(plant, name=f"robot{number}", x=x, y=y, yaw=yaw,
                                    parser=parser)
    plant.Finalize()
    renderers = AddSensorRenderers(plant=plant, scene_graph=scene_graph,
                                   robots=list(instances.values()))
    senses = {}
    for (number, instance), renderer in zip(instances.items(), renderers):
        robot = AddRobotSystems(builder, plant, name=f"robot{number}", model_instance=instance,
                                cell_size=TWO_ROBOTS.cell_size, seed=0, stream=number,
                                ins_config=InsConfig(),
                                wheel_sensors_config=WheelSensorsConfig(),
                                move_config=MoveControllerConfig())
        senses[number] = AddRobotSenses(
            builder=builder, plant=plant, scene_graph=scene_graph, name=f"robot{number}",
            model_instance=instance, renderer_name=renderer,
            scan_capture_port=robot.move_controller.GetOutputPort("scan_capture"),
            ins_pose_port=robot.ins.GetOutputPort("ins_pose"), cell_size=TWO_ROBOTS.cell_size,
            num_rows=TWO_ROBOTS.height, seed=0, stream=number)
    diagram = builder.Build()
    return diagram, senses, renderers


def _front(diagram, senses, context):
    scanner = senses.scanners[0][1]
    return np.asarray(scanner.get_output_port(0).Eval(scanner.GetMyContextFromRoot(context)))


def test_each_robot_sees_the_other_not_itself(two_robots):
    diagram, senses, renderers = two_robots
    assert renderers == ["senses:robot1", "senses:robot2"]
    context = diagram.CreateDefaultContext()
    r1 = _front(diagram, senses[1], context)
    # Robot 2 (1.8 m ahead, top plate below the 0.30 m scanners) blocks robot 1's first ray
    # below the horizon, which would otherwise meet the floor 16 m away; the first ray above
    # the horizon passes over it to the east wall (1.8 + 0.285 m ahead).
    below, above = 50, 49
    assert 1.8 - 0.3 < r1[below] < 1.8
    assert r1[above] == pytest.approx(1.8 + 0.285, rel=0.01)
    # Its own top plate is invisible: the lowest ray meets the floor 0.17 m ahead.
    assert r1[-1] * math.cos(math.pi / 3) == pytest.approx(0.173, abs=0.003)
    r2 = _front(diagram, senses[2], context)
    assert 1.8 - 0.3 < r2[below] < 1.8
    assert r2[-1] * math.cos(math.pi / 3) == pytest.approx(0.173, abs=0.003)


def test_senses_ports_are_exported(two_robots):
    diagram, _, _ = two_robots
    for number in (1, 2):
        for signal in ("depth_scan", "scan_count", "terrain_observations", "terrain_thresholds",
                       "victim_detections", "ground_truth_victim_sources"):
            assert diagram.HasOutputPort(f"robot{number}.{signal}")
        assert diagram.HasInputPort(f"robot{number}.terrain_thresholds_command")
