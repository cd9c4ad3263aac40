"""MakeGamebotsDiagram and GamebotsRunner: a world driven by USARSim clients over TCP.

The diagram holds the world, a pool of ``pool_size`` P3ATs waiting on a parking pad
(:data:`PARKING_OFFSET` south of the world, out of every sensor's range), and per robot its
GroundTruth, INS, wheel sensors and battery, WheelDrive, four range scanners and victim sensor
(no MoveController: the wheels take the clients' DRIVE commands), all read and driven by one
:class:`systems.gamebots.system.GamebotsServer`. A finalized plant cannot gain robots, so a
client's INIT takes a parked robot: :class:`GamebotsRunner` advances the simulator one server pump
at a time and, between two pumps, moves the robots the session marked SPAWNING into the world
(restarting their INS there) and those of closed connections back to the pad.

Use::

    link = GamebotsListener(3000)
    gamebots = MakeGamebotsDiagram(world="world3", link=link)
    runner = GamebotsRunner(gamebots, realtime_rate=1.0)
    runner.run(duration=60.0)

Replaying a recorded session (:mod:`systems.gamebots.replay`) with the same pool and scenario
gives the same trajectories.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.geometry import (Box, Meshcat, MeshcatParams, MeshcatVisualizer,
                              MeshcatVisualizerParams, SceneGraph)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from diagrams.rescue import ROBOT_VICTIM_FRAMES, resolve_world
from diagrams.robot import AXLE_HEIGHT, DROP_CLEARANCE, AddP3at, AddRobotSystems, RobotSystems
from diagrams.scenario import Scenario
from diagrams.static_geometry import AnchorStaticGeometry
from models import PACKAGE_XML
from systems.gamebots.session import Phase, SessionInfo
from systems.gamebots.system import GamebotsConfig, GamebotsServer
from systems.gamebots.vehicle import describe_p3at
from systems.range_scanner import (SCANNER_DIRECTIONS, AddRangeScanners, AddSensorRenderers,
                                   RangeScannerConfig)
from systems.victim_sensor import AddVictimSensor, detection_size
from worlds.sdf import AddWorld
from worlds.spec import WorldSpec, load_world_spec

PARKING_OFFSET = 20.0  # m: the parking pad's centre line, south of the world's south edge
PARKING_SPACING = 1.5  # m between parked robots
SPAWN_HEIGHT = AXLE_HEIGHT + DROP_CLEARANCE  # m: the lowest chassis height a spawn uses


@dataclasses.dataclass
class GamebotsDiagram:
    """What :func:`MakeGamebotsDiagram` built."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    spec: WorldSpec
    server: GamebotsServer
    robots: dict  # pool robot name -> diagrams.robot.RobotSystems
    parking: dict  # pool robot name -> its RigidTransform on the pad
    info: SessionInfo
    link: object
    meshcat: Meshcat | None = None


def start_poses(spec: WorldSpec) -> tuple:
    """The world's robot starts as (tag ``Start<n>``, Drake xyz, Drake rpy), facing east."""
    out = []
    for number, (row, col) in spec.starts.items():
        x, y = spec.cell_center(row, col)
        out.append((f"Start{number}", (x, y, SPAWN_HEIGHT), (0.0, 0.0, 0.0)))
    return tuple(out)


def frame_origin(plant: MultibodyPlant, instance, frame: str) -> np.ndarray:
    """The origin of a model frame in its body's frame (in m)."""
    return plant.GetFrameByName(frame, instance).GetFixedPoseInBodyFrame().translation()


def _add_parking(plant: MultibodyPlant, spec: WorldSpec, pool_size: int) -> list:
    """Registers the pad (a static box whose top is at z = 0) and returns the parked poses."""
    y = -PARKING_OFFSET
    length = pool_size * PARKING_SPACING + 1.0
    X_pad = RigidTransform([length / 2, y, -0.05])
    pad = Box(length, 3.0, 0.1)
    plant.RegisterCollisionGeometry(plant.world_body(), X_pad, pad, "gamebots_parking",
                                    CoulombFriction(1.0, 1.0))
    plant.RegisterVisualGeometry(plant.world_body(), X_pad, pad, "gamebots_parking",
                                 np.array([0.4, 0.4, 0.45, 1.0]))
    return [RigidTransform([1.0 + k * PARKING_SPACING, y, SPAWN_HEIGHT])
            for k in range(pool_size)]


def _add_robot(builder, plant, scene_graph, server_inputs, *, name, instance, renderer,
               scenario, spec):
    """One pool robot's systems (noise stream: its number); returns its RobotSystems and
    records its ports for the server in ``server_inputs``."""
    stream = int(name.removeprefix("robot"))
    robot = AddRobotSystems(
        builder, plant, name=name, model_instance=instance, cell_size=spec.cell_size,
        seed=scenario.random_seed, stream=stream, ins_config=scenario.ins,
        wheel_sensors_config=scenario.wheel_sensors,
        move_config=scenario.move, max_wheel_speed=scenario.max_wheel_speed, export=False,
        move_controller=False)
    scanners = AddRangeScanners(builder=builder, plant=plant, scene_graph=scene_graph,
                                model_instance=instance, renderer_name=renderer,
                                seed=scenario.random_seed, stream=stream)
    _, victim = AddVictimSensor(builder=builder, plant=plant, scene_graph=scene_graph,
                                model_instance=instance, renderer_name=renderer,
                                config=scenario.victim_sensor, seed=scenario.random_seed,
                                stream=stream, frame_names=ROBOT_VICTIM_FRAMES)
    builder.Connect(robot.ins.GetOutputPort("ins_pose"), victim.GetInputPort("ins_pose"))
    sources = {"ground_truth_pose": robot.ground_truth.GetOutputPort("ground_truth_pose"),
               "ins_pose": robot.ins.GetOutputPort("ins_pose"),
               "battery": robot.wheel_sensors.GetOutputPort("battery"),
               "victim_detections": victim.GetOutputPort("detections")}
    for (_, scanner), d in zip(scanners, SCANNER_DIRECTIONS):
        sources[f"ranges_{d}"] = scanner.get_output_port(0)
    server_inputs[name] = (sources, robot, victim)
    return robot


def MakeGamebotsDiagram(*, world: str, link, pool_size: int = 4,
                        scenario: Scenario | None = None, config: GamebotsConfig | None = None,
                        meshcat: Meshcat | None = None, use_meshcat: bool = False
                        ) -> GamebotsDiagram:
    """The Gamebots diagram of ``world`` (a name or spec path) with ``pool_size`` P3ATs.

    ``link``: the server's link (a :class:`systems.gamebots.server.GamebotsListener`, a
    :class:`systems.gamebots.replay.ReplayLink`, ...). ``scenario`` gives the plant, INS,
    battery and wheel settings and the seed (its ``world`` and ``robots`` are not used; it is not
    modified). With ``use_meshcat`` (or a ``meshcat``) the scene is drawn in Meshcat."""
    scenario = copy.deepcopy(scenario) if scenario is not None else Scenario()
    if not 1 <= pool_size <= 9:
        raise ValueError(f"pool_size must be in 1..9 (robot1..robot9), got {pool_size!r}")
    spec = load_world_spec(resolve_world(world))
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    world_models = AddWorld(plant, resolve_world(world), seed=scenario.world_seed, parser=parser)
    AnchorStaticGeometry(plant, scene_graph,
                         [world_models.structure, *world_models.objects.values()])
    parked = _add_parking(plant, spec, pool_size)
    names = [f"robot{k + 1}" for k in range(pool_size)]
    instances = {}
    for name, X in zip(names, parked):
        x, y, _ = X.translation()
        instances[name] = AddP3at(plant, name=name, x=x, y=y, yaw=0.0, parser=parser)
    plant.Finalize()
    renderers = AddSensorRenderers(plant=plant, scene_graph=scene_graph,
                                   robots=list(instances.values()))
    parts = {}
    robots = {name: _add_robot(builder, plant, scene_graph, parts, name=name,
                               instance=instances[name], renderer=renderer, scenario=scenario,
                               spec=spec)
              for name, renderer in zip(names, renderers)}
    scanner = RangeScannerConfig()
    vehicle = describe_p3at(plant, scene_graph, instances[names[0]],
                            max_wheel_speed=scenario.max_wheel_speed, scanner=scanner,
                            victim=scenario.victim_sensor)
    info = SessionInfo(level=spec.name, starts=start_poses(spec),
                       max_wheel_speed=scenario.max_wheel_speed, conf=vehicle.conf,
                       geo=vehicle.geo, names=vehicle.names)
    server = builder.AddNamedSystem("gamebots", GamebotsServer(
        link, info, names, config=config, scanner=scanner,
        detection_size=detection_size(scenario.victim_sensor),
        idle_power=scenario.wheel_sensors.idle_power,
        victim_mount=frame_origin(plant, instances[names[0]], ROBOT_VICTIM_FRAMES[0])))
    for name, (sources, robot, victim) in parts.items():
        for signal, port in sources.items():
            builder.Connect(port, server.GetInputPort(f"{name}.{signal}"))
        builder.Connect(server.GetOutputPort(f"{name}.drive"),
                        robot.wheel_drive.GetInputPort("drive"))
        builder.Connect(server.GetOutputPort(f"{name}.active"), victim.GetInputPort("enabled"))
    if use_meshcat or meshcat is not None:
        meshcat = meshcat or Meshcat(MeshcatParams(host="localhost"))
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams(
            publish_period=scenario.meshcat_publish_period))
    diagram = builder.Build()
    diagram.set_name("gamebots")
    return GamebotsDiagram(diagram=diagram, plant=plant, scene_graph=scene_graph, spec=spec,
                           server=server, robots=robots, parking=dict(zip(names, parked)),
                           info=info, link=link, meshcat=meshcat)


class GamebotsRunner:
    """Runs a :class:`GamebotsDiagram` one server pump at a time, spawning and parking robots
    between pumps.

    Args:
        gamebots: the diagram.
        realtime_rate: the simulator's target real-time rate (1 = wall clock, as USARSim clients
            expect; 0 = as fast as possible).
    """

    def __init__(self, gamebots: GamebotsDiagram, *, realtime_rate: float = 1.0):
        if not realtime_rate >= 0:
            raise ValueError(f"realtime_rate must be >= 0, got {realtime_rate!r}")
        self.gamebots = gamebots
        self.simulator = Simulator(gamebots.diagram)
        self.simulator.set_target_realtime_rate(realtime_rate)
        self._period = gamebots.server.config.pump_period
        self._pumps = 0
        self.simulator.Initialize()

    @property
    def context(self):
        return self.simulator.get_context()

    def step(self) -> None:
        """Advances to the next pump time, then moves the robots the session asked for."""
        self._pumps += 1
        self.simulator.AdvanceTo(self._pumps * self._period)
        self._move_robots()

    def run(self, *, duration: float, stop=None) -> None:
        """Steps for ``duration`` simulated seconds, or until ``stop()`` is true."""
        end = self.context.get_time() + duration
        while self.context.get_time() < end - 1e-9 and not (stop is not None and stop()):
            self.step()

    def pose(self, name: str) -> np.ndarray:
        """A pool robot's ground-truth pose [x, y, z, roll, pitch, yaw] (Drake frame)."""
        robot = self.gamebots.robots[name]
        return np.array(robot.ground_truth.GetOutputPort("ground_truth_pose").Eval(
            robot.ground_truth.GetMyContextFromRoot(self.context)))

    def _move_robots(self) -> None:
        g = self.gamebots
        root = self.simulator.get_mutable_context()
        server_context = g.server.GetMyMutableContextFromRoot(root)
        session = copy.deepcopy(g.server.session(server_context))
        moved = False
        for slot in session.robots:
            if slot.phase == Phase.SPAWNING:
                xyz = list(slot.spawn_xyz)
                xyz[2] = max(xyz[2], SPAWN_HEIGHT)
                self._place(root, slot.model, RigidTransform(RollPitchYaw(slot.spawn_rpy), xyz))
                robot = g.robots[slot.model]
                battery = robot.wheel_sensors.GetOutputPort("battery").Eval(
                    robot.wheel_sensors.GetMyContextFromRoot(root))
                slot.phase, slot.spawn_time = Phase.ACTIVE, root.get_time()
                slot.spawn_charge = float(battery[0])
                moved = True
            elif slot.phase == Phase.PARKING:
                self._place(root, slot.model, g.parking[slot.model])
                slot.phase, slot.name = Phase.PARKED, ""
                moved = True
        if moved:
            g.server.set_session(server_context, session)

    def _place(self, root, name: str, X_WB: RigidTransform) -> None:
        g = self.gamebots
        robot: RobotSystems = g.robots[name]
        plant_context = g.plant.GetMyMutableContextFromRoot(root)
        chassis = g.plant.GetBodyByName("chassis", robot.model_instance)
        g.plant.SetFreeBodyPose(plant_context, chassis, X_WB)
        g.plant.SetVelocities(plant_context, robot.model_instance,
                              np.zeros(g.plant.num_velocities(robot.model_instance)))
        truth = robot.ground_truth.GetOutputPort("ground_truth_pose").Eval(
            robot.ground_truth.GetMyContextFromRoot(root))
        robot.ins.reset_estimate(robot.ins.GetMyMutableContextFromRoot(root), truth)


__all__ = ["GamebotsDiagram", "GamebotsRunner", "MakeGamebotsDiagram", "start_poses"]
