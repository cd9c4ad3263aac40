"""MakeSocketRescueDiagram: the robots' own systems on what a Gamebots server sends.

The client side of the thesis's architecture (Figure 8): the plant, the world and the sensors
live in the server's process (``scripts/usarsim_server.py``); this diagram holds what ran on
the robot in the thesis's Controller Application: per robot the MoveController, the
ScanAssembler and the TerrainCategorizer, fed by a
:class:`systems.gamebots.socket_sensors.SocketSensors` (the ``SEN`` messages as the in-diagram
sensors' ports) and driving a :class:`systems.gamebots.socket_sensors.DriveSink` (the move
controllers' wheel speeds as ``DRIVE`` lines).

It exports the ports of :func:`diagrams.rescue.MakeRescueDiagram` that the mission's systems
read (``<robot>.command`` in; ``<robot>.ins_pose``, ``.ground_truth_pose``, ``.status``,
``.terrain_observations``, ``.victim_detections``, ``.depth_scan``, ``.scan_count``,
``.drive``, and ``contact_results`` out), so :func:`diagrams.mission.MakeMissionDiagram`
(``rescue=``) wraps it with the FrontierMap, the MaxqExecutive and the MissionMonitor as it
wraps the in-diagram plant. ``contact_results`` is always empty: no contact reaches the wire
(USARSim's Touch sensor is not served), so a socket mission counts no collisions.

Use (what :class:`diagrams.socket_client.SocketMissionClient` does)::

    rescue = MakeSocketRescueDiagram(scenario=scenario, mounts=X_BS, victim_mount=p_BV,
                                     send=lambda robot, line: ...)
    mission = MakeMissionDiagram(scenario=scenario, learner=learner, rescue=rescue)
"""

from __future__ import annotations

import dataclasses

from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, Multiplexer

from diagrams.rescue import resolve_world
from diagrams.scenario import Scenario
from models.p3at import POSE_SIZE, SCANNER_DIRECTIONS
from systems.depth_scan import ScanConfig
from systems.gamebots.socket_sensors import DriveSink, SocketSensors
from systems.move_controller import MoveController
from systems.range_scanner import RangeScannerConfig
from systems.scan_assembler import ScanAssembler
from systems.terrain_categorizer import TerrainCategorizer
from systems.victim_sensor import detection_size
from worlds.spec import WorldSpec, load_world_spec


@dataclasses.dataclass
class SocketRobot:
    """One robot's systems in the client diagram."""

    name: str
    move_controller: MoveController
    assembler: ScanAssembler
    categorizer: TerrainCategorizer

    def port_name(self, signal: str) -> str:
        """The exported diagram port name of a signal, e.g. ``robot1.ins_pose``."""
        return f"{self.name}.{signal}"


@dataclasses.dataclass
class SocketRescueDiagram:
    """What :func:`MakeSocketRescueDiagram` built (``plant`` and ``scene_graph`` are None:
    they are in the server's process)."""

    diagram: Diagram
    spec: WorldSpec
    robots: dict  # name -> SocketRobot
    sensors: SocketSensors
    sink: DriveSink
    plant: None = None
    scene_graph: None = None

    def collision_labels(self) -> dict:
        """The MissionMonitor's collision labels: a fresh GeometryId per robot, which no
        contact carries (``contact_results`` is empty), so no collision is ever counted."""
        return {GeometryId.get_new_id(): name for name in self.robots}


def MakeSocketRescueDiagram(*, scenario: Scenario, mounts, victim_mount, send,
                            scanner: RangeScannerConfig | None = None,
                            scan: ScanConfig | None = None) -> SocketRescueDiagram:
    """The client diagram of ``scenario``'s robots (its world, move, categorizer and victim
    sensor settings; not modified).

    Args:
        scenario: the mission's scenario (``robots`` names the server connections).
        mounts: the four scanners' X_BS (4 x 4 x 4, front, left, back, right) in the chassis
            frame, from the server's ``GETGEO {Type RangeScanner}``.
        victim_mount: the victim sensor's origin in the chassis frame (Drake axes, in m), from
            ``GETGEO {Type VictSensor}``.
        send: ``send(robot, line)`` writes a DRIVE line to that robot's connection.
        scanner, scan: the range scanners' and the scan's shapes (defaults: the server's).
    """
    spec = load_world_spec(resolve_world(scenario.world))
    names = [r.name for r in scenario.robots]
    scanner = scanner or RangeScannerConfig()
    builder = DiagramBuilder()
    sensors = builder.AddNamedSystem("socket_sensors", SocketSensors(
        names, scanner=scanner, detection_size=detection_size(scenario.victim_sensor),
        victim_mount=victim_mount))
    sink = builder.AddNamedSystem("drive_sink", DriveSink(names, send))
    robots = {name: _add_robot(builder, sensors, sink, name, names, scenario, spec, mounts,
                               scanner, scan) for name in names}
    contacts = builder.AddNamedSystem("contact_results", ConstantValueSource(
        AbstractValue.Make(ContactResults())))
    builder.ExportOutput(contacts.get_output_port(0), "contact_results")
    diagram = builder.Build()
    diagram.set_name("socket_rescue")
    return SocketRescueDiagram(diagram=diagram, spec=spec, robots=robots, sensors=sensors,
                               sink=sink)


def _add_robot(builder, sensors, sink, name, names, scenario, spec, mounts, scanner, scan):
    """One robot's MoveController, ScanAssembler and TerrainCategorizer, wired and exported."""
    move = builder.AddNamedSystem(f"{name}.move_controller", MoveController(
        scenario.move, cell_size=spec.cell_size))
    mates = [other for other in names if other != name]
    assembler = builder.AddNamedSystem(f"{name}.scan_assembler",
                                       ScanAssembler(scan, num_teammates=len(mates)))
    config = dataclasses.replace(scenario.categorizer)
    config.cell_size, config.num_rows = float(spec.cell_size), int(spec.height)
    terrain = builder.AddNamedSystem(f"{name}.terrain_categorizer", TerrainCategorizer(
        mounts, config, scanner=scanner, scan=scan))

    def out(signal):
        return sensors.GetOutputPort(f"{name}.{signal}")

    builder.Connect(out("ins_pose"), move.GetInputPort("ins_pose"))
    builder.Connect(move.GetOutputPort("drive"), sink.GetInputPort(f"{name}.drive"))
    builder.Connect(move.GetOutputPort("scan_capture"), assembler.GetInputPort("scan_capture"))
    builder.Connect(out("scan_pose"), assembler.GetInputPort("ins_pose"))
    for d in SCANNER_DIRECTIONS:
        builder.Connect(out(f"ranges_{d}"), assembler.ranges_input(d))
    if mates:
        mux = builder.AddNamedSystem(f"{name}.teammate_poses",
                                     Multiplexer([POSE_SIZE] * len(mates)))
        for i, other in enumerate(mates):
            builder.Connect(sensors.GetOutputPort(f"{other}.ins_pose"), mux.get_input_port(i))
        builder.Connect(mux.get_output_port(0), assembler.GetInputPort("teammate_poses"))
    builder.Connect(assembler.GetOutputPort("depth_scan"), terrain.GetInputPort("depth_scan"))
    builder.ExportInput(move.GetInputPort("command"), f"{name}.command")
    for signal, port in (("ins_pose", out("ins_pose")),
                         ("ground_truth_pose", out("ground_truth_pose")),
                         ("victim_detections", out("victim_detections")),
                         ("status", move.GetOutputPort("status")),
                         ("drive", move.GetOutputPort("drive")),
                         ("scan_capture", move.GetOutputPort("scan_capture")),
                         ("depth_scan", assembler.GetOutputPort("depth_scan")),
                         ("scan_count", assembler.GetOutputPort("scan_count")),
                         ("terrain_observations", terrain.GetOutputPort("observations"))):
        builder.ExportOutput(port, f"{name}.{signal}")
    return SocketRobot(name=name, move_controller=move, assembler=assembler,
                       categorizer=terrain)


__all__ = ["MakeSocketRescueDiagram", "SocketRescueDiagram", "SocketRobot"]
