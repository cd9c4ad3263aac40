"""Scenario loading, MakeRescueDiagram (systems, connections, ports, worlds), draw_diagram."""

import importlib.util
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.systems.framework import DiagramBuilder

from diagrams.rescue import AddRescuePlant, MakeRescueDiagram, MakeSimulator
from diagrams.robot import EXPORTED_INPUTS, EXPORTED_OUTPUTS
from diagrams.scenario import Scenario, load_scenario
from diagrams.static_geometry import ANCHORED_PREFIX
from scripts.benchmarks.mission import plant_only_real_time_factor
from scripts.benchmarks.physics import WORLD3_ROUTE, expected_cells
from worlds.spec import NAMED_WORLDS, load_world_spec

REPO = Path(__file__).resolve().parents[1]
ROBOT_SYSTEMS = ("ground_truth", "ins", "wheel_sensors", "wheel_drive", "move_controller")


def test_one_of_everything_sets_every_field():
    default = Scenario()
    scenario = load_scenario(scenario_name="OneOfEverything")
    for field in ("world", "world_seed", "robots", "random_seed", "simulation_duration", "ins",
                  "wheel_sensors", "move", "max_wheel_speed"):
        assert getattr(scenario, field) != getattr(default, field), field
    assert scenario.plant_config.discrete_contact_approximation == "sap"
    assert scenario.move.speeds().forward == 0.5


def test_loading_does_not_share_state_between_scenarios():
    a = load_scenario(scenario_text="{ins: {sigma_angle: 0.5}}")
    b = load_scenario()
    assert a.ins.sigma_angle == 0.5 and b.ins.sigma_angle == Scenario().ins.sigma_angle


@pytest.fixture(scope="module")
def two_robots():
    scenario = load_scenario(scenario_text="{world: world3, robots: [{number: 1}, "
                                           "{number: 3, heading: north}]}")
    rescue = MakeRescueDiagram(scenario=scenario)
    return scenario, rescue


def test_diagram_contains_every_system_with_its_connections(two_robots):
    _, rescue = two_robots
    diagram, plant = rescue.diagram, rescue.plant
    names = {s.get_name() for s in diagram.GetSystems()}
    for robot in ("robot1", "robot3"):
        for system in ROBOT_SYSTEMS:
            assert f"{robot}.{system}" in names
    # connection_map: (input system, input port index) -> (output system, output port index)
    edges = set()
    for (in_sys, in_port), (out_sys, out_port) in diagram.connection_map().items():
        edges.add((out_sys.get_name(), out_sys.get_output_port(out_port).get_name(),
                   in_sys.get_name(), in_sys.get_input_port(in_port).get_name()))
    for robot in ("robot1", "robot3"):
        expected = {
            ("plant", f"{robot}_state", f"{robot}.ground_truth", "robot_state"),
            (f"{robot}.ground_truth", "ground_truth_pose", f"{robot}.ins", "ground_truth_pose"),
            ("plant", "state", f"{robot}.wheel_sensors", "plant_state"),
            ("plant", f"{robot}_net_actuation", f"{robot}.wheel_sensors", "net_actuation"),
            (f"{robot}.ins", "ins_pose", f"{robot}.move_controller", "ins_pose"),
            (f"{robot}.move_controller", "drive", f"{robot}.wheel_drive", "drive"),
            (f"{robot}.wheel_sensors", "battery", f"{robot}.wheel_drive", "battery"),
            (f"{robot}.wheel_drive", "desired_state", "plant", f"{robot}_desired_state"),
        }
        assert expected <= edges, expected - edges
    # No controller reads the ground truth.
    assert not any(src.endswith("ground_truth") and dst.endswith("move_controller")
                   for src, _, dst, _ in edges)
    for robot in ("robot1", "robot3"):
        for signal in EXPORTED_INPUTS:
            assert diagram.HasInputPort(f"{robot}.{signal}")
        for signal in EXPORTED_OUTPUTS:
            assert diagram.HasOutputPort(f"{robot}.{signal}")
    for port in ("query_object", "contact_results", "plant_state"):
        assert diagram.HasOutputPort(port)
    assert plant.GetModelInstanceName(rescue.robots["robot3"].model_instance) == "robot3"


def test_robots_start_on_their_start_cells_with_their_headings(two_robots):
    scenario, rescue = two_robots
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    simulator.Initialize()
    context = simulator.get_context()
    for robot, yaw in (("robot1", 0.0), ("robot3", math.pi / 2)):
        pose = rescue.diagram.GetOutputPort(f"{robot}.ground_truth_pose").Eval(context)
        number = int(robot[-1])
        np.testing.assert_allclose(pose[:2], rescue.spec.cell_center(*rescue.spec.starts[number]),
                                   atol=1e-9)
        assert pose[5] == pytest.approx(yaw)
        np.testing.assert_array_equal(
            rescue.diagram.GetOutputPort(f"{robot}.ins_pose").Eval(context), pose)


def test_static_world_geometry_is_anchored_and_traceable(two_robots):
    _, rescue = two_robots
    inspector = rescue.scene_graph.model_inspector()
    world_frame = inspector.world_frame_id()
    proximity = inspector.GetAllGeometryIds(Role.kProximity)
    anchored = [g for g in proximity if inspector.GetFrameId(g) == world_frame]
    assert set(anchored) == set(rescue.anchored_geometry_bodies)
    structure_bodies = {rescue.plant.get_body(b).name()
                        for b in rescue.anchored_geometry_bodies.values()}
    assert {"floor", "walls"} <= structure_bodies
    assert any(name.startswith("small_rubble_r") for name in structure_bodies)
    for g in anchored:
        assert inspector.GetName(g).startswith(ANCHORED_PREFIX)
    # Only the robots' chassis and wheels remain on moving frames.
    moving = [g for g in proximity if inspector.GetFrameId(g) != world_frame]
    assert len(moving) == 5 * len(rescue.robots)
    wheel = next(g for g in moving if "wheel" in inspector.GetName(g))
    assert "wheel" in rescue.body_of_geometry(wheel).name()
    wall = next(g for g in anchored if rescue.body_of_geometry(g).name() == "walls")
    assert inspector.GetProximityProperties(wall).GetProperty("material", "coulomb_friction")


@pytest.mark.parametrize("world", NAMED_WORLDS)
def test_every_named_world_loads_with_all_its_robots(world):
    starts = load_world_spec(world).starts
    robots = ", ".join(f"{{number: {k}}}" for k in starts)
    scenario = load_scenario(scenario_text=f"{{world: {world}, robots: [{robots}]}}")
    rescue = MakeRescueDiagram(scenario=scenario)
    simulator = MakeSimulator(rescue=rescue, scenario=scenario)
    simulator.AdvanceTo(0.3)
    context = simulator.get_context()
    for k, cell in starts.items():
        pose = rescue.diagram.GetOutputPort(f"robot{k}.ground_truth_pose").Eval(context)
        assert rescue.spec.cell_at(pose[0], pose[1]) == cell
        assert abs(pose[2] - 0.11) < 0.005  # resting on the floor


@pytest.mark.parametrize("text,match", [
    ("{world: world9}", "unknown world 'world9'.*world1"),
    ("{world: world1, robots: [{number: 5}]}", "robot 5 has no start cell"),
    ("{robots: [{number: 1, heading: up}]}", "heading 'up'; expected one of east"),
    ("{robots: []}", "robots is empty"),
    ("{robots: [{number: 1}, {number: 1}]}", "repeated robot number"),
    ("{move: {speed_profile: warp}}", "unknown speed_profile 'warp'"),
    ("{plant_config: {discrete_contact_approximation: tamsi}}", "'lagged' or 'sap'"),
    ("{plant_config: {time_step: 0.0}}", "discrete plant"),
    ("{meshcat_publish_period: 0}", "meshcat_publish_period must be > 0"),
    ("{ins: {sigma_position: -1.0}}", "InsConfig.sigma_position"),
])
def test_bad_scenario_fields_are_clear_value_errors(text, match):
    with pytest.raises(ValueError, match=match):
        MakeRescueDiagram(scenario=load_scenario(scenario_text=text))


def test_unknown_scenario_name_lists_the_valid_ones():
    with pytest.raises(ValueError, match="Defaults, OneOfEverything"):
        load_scenario(scenario_name="Nope")


def test_draw_diagram_writes_svg_and_png(tmp_path):
    assert shutil.which("dot"), "Graphviz dot is needed (bash scripts/install_system_deps.sh)"
    spec = importlib.util.spec_from_file_location("draw_diagram",
                                                  REPO / "scripts" / "draw_diagram.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path), "--max-depth", "1"]) == 0
    svg = (tmp_path / "diagram.svg").read_text()
    assert "robot1.move_controller" in svg and "robot1.ins_pose" in svg
    assert (tmp_path / "diagram.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _draw_diagram_module():
    spec = importlib.util.spec_from_file_location("draw_diagram",
                                                  REPO / "scripts" / "draw_diagram.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_draw_diagram_mission_shows_every_box_of_the_mission_at_depth_one(tmp_path):
    assert shutil.which("dot"), "Graphviz dot is needed (bash scripts/install_system_deps.sh)"
    assert _draw_diagram_module().main(["--out", str(tmp_path), "--mission"]) == 0
    svg = (tmp_path / "diagram.svg").read_text()
    for box in ("name=rescue", "name=maxq_executive", "name=frontier_map", "name=mission_monitor",
                "name=robot1.command_arbiter", "name=human_operator"):
        assert box in svg, box
    assert "(split)" in svg and "output ports" not in svg  # rescue split; exports left out
    assert (tmp_path / "diagram.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_diagram_teleop_shows_the_teleop_and_the_arbiter(tmp_path):
    assert _draw_diagram_module().main(["--out", str(tmp_path), "--teleop"]) == 0
    svg = (tmp_path / "diagram.svg").read_text()
    assert "name=teleop" in svg and "name=robot1.command_arbiter" in svg
    assert "name=mission" in svg


def test_draw_diagram_without_dot_says_so_in_one_line(tmp_path):
    done = subprocess.run([sys.executable, str(REPO / "scripts" / "draw_diagram.py"), "--out",
                           str(tmp_path), "--mission"], capture_output=True, text=True,
                          env={"PATH": str(tmp_path), "PYTHONPATH": str(REPO)}, timeout=120)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [_draw_diagram_module().NO_DOT]
    assert not list(tmp_path.iterdir())


def test_meshcat_flag_adds_a_visualizer():
    scenario = load_scenario(scenario_text="{meshcat: true}")
    rescue = MakeRescueDiagram(scenario=scenario)
    assert rescue.meshcat is not None
    assert any("MeshcatVisualizer" in type(s).__name__ for s in rescue.diagram.GetSystems())
    assert MakeRescueDiagram(scenario=load_scenario()).meshcat is None


def test_physics_benchmark_route_is_grid_consistent():
    spec = load_world_spec("world3")
    cells = expected_cells(spec, spec.starts[1], 0.0, WORLD3_ROUTE)
    # Every cell of the route is a real, traversable cell and consecutive cells are neighbours
    # without a wall between them.
    previous = spec.starts[1]
    for cell in cells:
        assert spec.is_cell(*cell) and spec.kind(*cell) in ("open", "small_rubble")
        if cell != previous:
            (dr, dc) = (cell[0] - previous[0], cell[1] - previous[1])
            heading = {(0, 1): 0, (-1, 0): 1, (0, -1): 2, (1, 0): 3}[(dr, dc)]
            assert not spec.wall_between(*previous, heading)
        previous = cell
    assert sum(spec.kind(*c) == "small_rubble" for c in set(cells)) >= 2


def test_the_benchmarks_plant_alone_is_the_missions_plant():
    # scripts/benchmarks/mission.py times this plant (AddRescuePlant, wheel servos holding the
    # robots still) as the ceiling the physics sets on a mission's real-time factor: it must be
    # the mission's plant, world and robots.
    scenario = load_scenario(scenario_text="{world: world3, robots: [{number: 1}, {number: 2}]}")
    rescue_plant = AddRescuePlant(DiagramBuilder(), scenario)
    mission = MakeRescueDiagram(scenario=scenario)
    assert rescue_plant.plant.num_bodies() == mission.plant.num_bodies()
    assert rescue_plant.plant.num_positions() == mission.plant.num_positions()
    assert sorted(rescue_plant.instances) == ["robot1", "robot2"]
    rtf, time_step = plant_only_real_time_factor(scenario, sim_time=0.5)
    assert rtf > 0 and time_step == scenario.plant_config.time_step
    with pytest.raises(ValueError, match="robot 7 has no start cell"):
        AddRescuePlant(DiagramBuilder(), load_scenario(scenario_text="{robots: [{number: 7}]}"))
