"""MakeRescueDiagram: the plant, the world, N robots and their systems, from a Scenario."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pydrake.geometry import (Meshcat, MeshcatParams, MeshcatVisualizer,
                              MeshcatVisualizerParams, SceneGraph)
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from diagrams.faults import AddFaultSchedule
from diagrams.robot import AddP3at, AddRobotSystems, RobotSystems
from diagrams.scenario import Scenario
from diagrams.senses import AddRobotSenses
from diagrams.static_geometry import AnchorStaticGeometry
from fileio import UserError
from models import PACKAGE_XML
from systems.primitives import Primitive, command
from systems.range_scanner import AddSensorRenderers
from worlds.headings import heading_yaw
from worlds.scenes import scene_seed, scene_spec_path
from worlds.sdf import AddWorld, WorldModels
from worlds.spec import NAMED_WORLDS, WORLDS_DIR, WorldSpec, load_world_spec

REPO_DIR = WORLDS_DIR.parent


# The frames of the robots' four victim-sensor cameras (Scenario.victim_sensor: 90 deg wide
# each, looking all around).
ROBOT_VICTIM_FRAMES = ("scanner_front", "scanner_left", "scanner_back", "scanner_right")


def resolve_world(world: str) -> Path | str:
    """A named world (world1..world4), a spec in ``worlds/`` by stem (``fig13_corridor``), a
    spec file path (absolute, relative to the working directory or to the repository), or a
    held-out random scene ``scene:<seed>`` (its spec file, generated into the cache:
    :func:`worlds.scenes.scene_spec_path`)."""
    if world in NAMED_WORLDS:
        return world
    seed = scene_seed(world)
    if seed is not None:
        return scene_spec_path(seed)
    for candidate in (Path(world), REPO_DIR / world, WORLDS_DIR / f"{world}.yaml"):
        if candidate.suffix in (".yaml", ".yml") and candidate.is_file():
            return candidate
        if candidate.is_dir() and candidate.suffix in (".yaml", ".yml"):
            raise UserError(str(candidate), "is a folder; expected a world-spec file")
    in_dir = sorted(p.stem for p in WORLDS_DIR.glob("*.yaml"))
    raise UserError("Scenario.world", f"unknown world {world!r}; expected one of "
                     f"{', '.join(in_dir) or ', '.join(NAMED_WORLDS)}, scene:<seed> or the "
                     "path of a world-spec .yaml file")


@dataclasses.dataclass
class RescueDiagram:
    """What :func:`MakeRescueDiagram` built."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    spec: WorldSpec
    world: WorldModels
    robots: dict[str, RobotSystems]
    # Anchored collision geometry of the static world -> the world body it came from (contacts
    # with walls, floor and objects report the world body; see diagrams.static_geometry).
    anchored_geometry_bodies: dict
    meshcat: Meshcat | None = None
    # Robot name -> its senses (diagrams.senses.RobotSenses) when Scenario.senses is set.
    senses: dict = dataclasses.field(default_factory=dict)
    # The FaultSchedule of Scenario.faults (systems.fault_schedule), None without faults.
    faults: object = None

    def body_of_geometry(self, geometry_id):
        """The plant body a collision geometry belongs to, seeing through the anchoring: a wall
        gives the world structure's ``walls`` body, a rubble box its ``small_rubble_r*_c*``
        body, a wheel the robot's wheel body."""
        if geometry_id in self.anchored_geometry_bodies:
            return self.plant.get_body(self.anchored_geometry_bodies[geometry_id])
        frame_id = self.scene_graph.model_inspector().GetFrameId(geometry_id)
        return self.plant.GetBodyFromFrameId(frame_id)


@dataclasses.dataclass
class RescuePlant:
    """What :func:`AddRescuePlant` added: the finalized plant with the world and the robots."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    spec: WorldSpec
    world: WorldModels
    # Anchored collision geometry of the static world -> the world body it came from.
    anchored_geometry_bodies: dict
    # Robot name -> its model instance.
    instances: dict


def AddRescuePlant(builder: DiagramBuilder, scenario: Scenario) -> RescuePlant:
    """Adds the MultibodyPlant and SceneGraph of ``scenario`` to ``builder``: the world's SDF
    (static geometry anchored for speed, see :mod:`diagrams.static_geometry`) and one P3AT per
    robot on its start cell; finalizes the plant. Nothing else: :func:`MakeRescueDiagram` adds
    the robots' systems, and ``scripts/benchmarks/mission.py`` times the plant alone."""
    world = resolve_world(scenario.world)
    spec = load_world_spec(world)
    starts = spec.starts
    for r in scenario.robots:
        if r.number not in starts:
            raise ValueError(f"Scenario.robots: robot {r.number} has no start cell in world "
                             f"{spec.name!r} ({spec.source}); its starts are robots "
                             f"{sorted(starts)}")
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    world_models = AddWorld(plant, world, seed=scenario.world_seed, parser=parser)
    anchored = AnchorStaticGeometry(
        plant, scene_graph, [world_models.structure, *world_models.objects.values()])
    instances = {}
    for r in scenario.robots:
        x, y = spec.cell_center(*starts[r.number])
        instances[r.name] = AddP3at(plant, name=r.name, x=x, y=y, yaw=heading_yaw(r.heading),
                                    parser=parser)
    plant.Finalize()
    return RescuePlant(plant=plant, scene_graph=scene_graph, spec=spec, world=world_models,
                       anchored_geometry_bodies=anchored, instances=instances)


def MakeRescueDiagram(*, scenario: Scenario, meshcat: Meshcat | None = None) -> RescueDiagram:
    """Builds the diagram of ``scenario`` (which is not modified).

    Exported ports per robot ``robotK`` (see ``diagrams.robot.EXPORTED_*``): input
    ``robotK.command``; outputs ``robotK.ground_truth_pose``, ``robotK.ground_truth_velocity``,
    ``robotK.ins_pose``, ``robotK.wheel_speeds``, ``robotK.wheel_angles``, ``robotK.battery``,
    ``robotK.drive``, ``robotK.status``, ``robotK.scan_capture``, ``robotK.target``; and the
    plant's ``query_object``, ``contact_results`` and ``plant_state``. With ``scenario.senses``
    also the senses' ports of ``diagrams.senses.SENSES_OUTPUTS`` / ``SENSES_INPUTS``
    (``robotK.terrain_observations``, ``robotK.victim_detections``, ...). With
    ``scenario.faults`` a FaultSchedule (:func:`diagrams.faults.AddFaultSchedule`) and each
    faulted robot's ``robotK.comms``.

    The world's static geometry (structure and objects) is anchored for speed (see
    :mod:`diagrams.static_geometry`): contacts with it report the world body; use
    :meth:`RescueDiagram.body_of_geometry` to name the body a geometry came from.
    """
    scenario.validate()
    builder = DiagramBuilder()
    rescue_plant = AddRescuePlant(builder, scenario)
    plant, scene_graph, spec = rescue_plant.plant, rescue_plant.scene_graph, rescue_plant.spec
    world_models, anchored, instances = (rescue_plant.world, rescue_plant.anchored_geometry_bodies,
                                         rescue_plant.instances)
    renderers = {}
    if scenario.senses:
        names = AddSensorRenderers(plant=plant, scene_graph=scene_graph,
                                   robots=list(instances.values()))
        renderers = dict(zip(instances, names))
    robots, senses = {}, {}
    for r in scenario.robots:
        robots[r.name] = AddRobotSystems(
            builder, plant, name=r.name, model_instance=instances[r.name],
            cell_size=spec.cell_size, seed=scenario.random_seed, stream=r.number,
            ins_config=scenario.ins, wheel_sensors_config=scenario.wheel_sensors,
            move_config=scenario.move, max_wheel_speed=scenario.max_wheel_speed)
    if scenario.senses:  # after every robot's INS exists: each scan filters out its teammates
        for r in scenario.robots:
            senses[r.name] = AddRobotSenses(
                builder=builder, plant=plant, scene_graph=scene_graph, name=r.name,
                model_instance=instances[r.name], renderer_name=renderers[r.name],
                scan_capture_port=robots[r.name].move_controller.GetOutputPort("scan_capture"),
                scanning_port=robots[r.name].move_controller.GetOutputPort("scanning"),
                categorizer=scenario.categorizer, victim=scenario.victim_sensor,
                victim_frames=ROBOT_VICTIM_FRAMES,
                ins_pose_port=robots[r.name].ins.GetOutputPort("ins_pose"),
                cell_size=spec.cell_size, num_rows=spec.height, seed=scenario.random_seed,
                stream=r.number,
                teammate_pose_ports=[robots[o.name].ins.GetOutputPort("ins_pose")
                                     for o in scenario.robots if o.name != r.name])
    faults = AddFaultSchedule(builder, plant, scenario=scenario, spec=spec, robots=robots,
                              senses=senses, instances=instances)
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    if scenario.meshcat:
        if meshcat is None:
            meshcat = Meshcat(MeshcatParams(host="localhost"))  # not every interface
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=scenario.meshcat_publish_period))
    diagram = builder.Build()
    diagram.set_name("rescue")
    return RescueDiagram(diagram=diagram, plant=plant, scene_graph=scene_graph, spec=spec,
                         world=world_models, robots=robots,
                         anchored_geometry_bodies=anchored,
                         meshcat=meshcat if scenario.meshcat else None, senses=senses,
                         faults=faults)


def MakeSimulator(*, rescue: RescueDiagram, scenario: Scenario,
                  idle_commands: bool = True) -> Simulator:
    """A Simulator for the diagram with the scenario's SimulatorConfig. With ``idle_commands``
    every unconnected ``robotK.command`` input is fixed to the idle command [NONE, 0]."""
    simulator = Simulator(rescue.diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    context = simulator.get_mutable_context()
    if idle_commands:
        for robot in rescue.robots.values():
            name = robot.port_name("command")
            if not rescue.diagram.HasInputPort(name):
                continue  # commanded inside the diagram (an executive)
            port = rescue.diagram.GetInputPort(name)
            if not port.HasValue(context):
                port.FixValue(context, command(Primitive.NONE, 0))
    return simulator


__all__ = ["MakeRescueDiagram", "MakeSimulator", "RescueDiagram", "resolve_world"]
