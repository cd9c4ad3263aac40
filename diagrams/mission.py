"""MakeMissionDiagram: the rescue diagram with senses, the team's FrontierMap, the MissionMonitor
and (with a Meshcat) the MapVisualizer, from a Scenario.

Decision makers: with a ``learner`` (a :class:`maxq.maxq_q.MaxqLearner`, trained or not), a
:class:`systems.executive.MaxqExecutive` commands every robot (its ``robotK.command``
drives the move controller, its ``robotK.victim_tags`` feed the FrontierMap) and the diagram
also exports ``executive_summary``, ``mission_done`` and each robot's optional
``robotK.operator_victim_tags`` input of the FrontierMap (the tags of a person operating the
robot, same format, own serial; leave it unconnected for none). Without one, every robot's
``robotK.command`` input is exported (drive it with :class:`diagrams.driver.PrimitiveDriver`),
as is its optional ``robotK.victim_tags`` input of the FrontierMap (``[serial, row, col]``,
:func:`systems.frontier_map.victim_tag`).

Layout: the :func:`diagrams.rescue.MakeRescueDiagram` diagram (scenario with ``senses`` on) is
one subsystem named ``rescue``; every port it exports is exported again under the same name, so
:func:`diagrams.rescue.MakeSimulator` and :class:`diagrams.driver.PrimitiveDriver` take a
:class:`MissionDiagram` as they take a RescueDiagram. Added outputs: ``team_map`` (the TeamMap,
abstract), ``victim_tags`` (the tag log, abstract), ``map_summary``
(:data:`systems.frontier_map.SUMMARY_FIELDS`) and ``metrics``
(:data:`systems.mission_monitor.METRIC_FIELDS`).
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.framework import Diagram, DiagramBuilder

from diagrams.rescue import MakeRescueDiagram, RescueDiagram
from diagrams.scenario import Scenario
from systems.command_arbiter import AUTONOMY, CommandArbiter, encode_seq
from systems.frontier_map import FrontierMap
from systems.human_operator import HumanOperator
from systems.map_visualizer import MapVisualizer
from systems.executive import MaxqExecutive
from systems.mission_monitor import MissionMonitor, collision_labels
from systems.range_scanner import scanner_mounts


def LocalMeshcat() -> Meshcat:
    """A Meshcat server bound to localhost only (Drake's default listens on every interface)."""
    return Meshcat(MeshcatParams(host="localhost"))


@dataclasses.dataclass
class MissionDiagram:
    """What :func:`MakeMissionDiagram` built."""

    diagram: Diagram
    rescue: RescueDiagram  # or a diagrams.socket_rescue.SocketRescueDiagram
    frontier_map: FrontierMap
    monitor: MissionMonitor
    visualizer: MapVisualizer | None = None
    meshcat: Meshcat | None = None
    executive: MaxqExecutive | None = None

    @property
    def robots(self):
        """Robot name -> :class:`diagrams.robot.RobotSystems` (as RescueDiagram.robots)."""
        return self.rescue.robots

    @property
    def spec(self):
        return self.rescue.spec

    @property
    def plant(self):
        return self.rescue.plant

    def monitor_context(self, root_context):
        return self.monitor.GetMyContextFromRoot(root_context)

    def map_state(self, root_context):
        """The FrontierMap's :class:`~systems.frontier_map.MapState` in ``root_context``."""
        return self.frontier_map.get_map_state(
            self.frontier_map.GetMyContextFromRoot(root_context))

    def write_metrics(self, root_context, out_dir, **kwargs):
        """``metrics.json`` and ``timeseries.csv`` of the monitor (see
        :meth:`systems.mission_monitor.MissionMonitor.write`)."""
        return self.monitor.write(self.monitor_context(root_context), out_dir, **kwargs)


def MakeMissionDiagram(*, scenario: Scenario, meshcat: Meshcat | None = None,
                       learner=None, rescue=None) -> MissionDiagram:
    """Builds the mission diagram of ``scenario`` (which is not modified; its ``senses`` is
    turned on in a copy). With ``scenario.meshcat`` (a localhost Meshcat is made when none is
    given) or a given ``meshcat``, the robots and the team map are drawn in it
    (``scenario.map_visualizer``), and with ``scenario.point_clouds`` also every robot's latest
    depth scan. With ``learner``, a MaxqExecutive (``scenario.executive``, ``scenario.task``,
    seeded by ``scenario.random_seed``) drives the robots through a
    :class:`~systems.command_arbiter.CommandArbiter` per robot; with ``scenario.operator`` a
    scripted :class:`~systems.human_operator.HumanOperator` serves its Human Control requests,
    otherwise each robot's ``robotK.operator_command`` and ``robotK.operator_status`` inputs are
    exported (fix them to [0, 0] for no operator, or connect a person's
    :class:`~systems.teleop.MeshcatTeleop`).

    ``rescue``: a prebuilt diagram with the rescue diagram's robot ports instead of
    :func:`diagrams.rescue.MakeRescueDiagram` (a
    :class:`diagrams.socket_rescue.SocketRescueDiagram`, whose plant is in a Gamebots server's
    process: no Meshcat then, and its own ``collision_labels()``)."""
    draw = scenario.meshcat or meshcat is not None
    if rescue is not None and draw:
        raise ValueError("MakeMissionDiagram: a prebuilt rescue diagram is not drawn (no "
                         "Meshcat with rescue=)")
    scenario = dataclasses.replace(scenario, senses=True, meshcat=draw)
    if draw and meshcat is None:
        meshcat = LocalMeshcat()
    if rescue is None:
        rescue = MakeRescueDiagram(scenario=scenario, meshcat=meshcat)
    builder = DiagramBuilder()
    inner = builder.AddNamedSystem("rescue", rescue.diagram)
    commanded = set()
    if learner is not None:
        commanded = {f"{name}.command" for name in rescue.robots}
    for i in range(inner.num_input_ports()):
        if inner.get_input_port(i).get_name() not in commanded:
            builder.ExportInput(inner.get_input_port(i), inner.get_input_port(i).get_name())
    for i in range(inner.num_output_ports()):
        builder.ExportOutput(inner.get_output_port(i), inner.get_output_port(i).get_name())
    fmap, mon = _add_map_and_monitor(builder, inner, rescue, scenario,
                                     export_victim_tags=learner is None)
    exe = None
    if learner is not None:
        exe = _add_executive(builder, inner, fmap, rescue, scenario, learner)
    visualizer = None
    if draw:
        visualizer = _add_visualizer(builder, inner, fmap, rescue, scenario, meshcat)
    diagram = builder.Build()
    diagram.set_name("mission")
    return MissionDiagram(diagram=diagram, rescue=rescue, frontier_map=fmap, monitor=mon,
                          visualizer=visualizer, meshcat=meshcat if draw else None,
                          executive=exe)


def _add_map_and_monitor(builder, inner, rescue, scenario, *, export_victim_tags: bool):
    """The team's FrontierMap and the MissionMonitor, wired to the rescue diagram ``inner``."""
    spec, names = rescue.spec, list(rescue.robots)
    starts = [spec.starts[int(name.removeprefix("robot"))] for name in names]
    fmap = builder.AddNamedSystem("frontier_map", FrontierMap(
        names, starts, cell_size=spec.cell_size, num_rows=spec.height,
        config=scenario.frontier_map))
    labels = collision_labels(rescue) if rescue.scene_graph is not None else \
        rescue.collision_labels()
    mon = builder.AddNamedSystem("mission_monitor", MissionMonitor(
        spec, names, labels, config=scenario.monitor))
    builder.Connect(inner.GetOutputPort("contact_results"), mon.GetInputPort("contact_results"))
    builder.Connect(fmap.GetOutputPort("team_map"), mon.GetInputPort("team_map"))
    builder.Connect(fmap.GetOutputPort("victim_tags"), mon.GetInputPort("victim_tags"))
    for name in names:
        builder.Connect(inner.GetOutputPort(f"{name}.terrain_observations"),
                        fmap.observations_input(name))
        builder.Connect(inner.GetOutputPort(f"{name}.ins_pose"), fmap.ins_pose_input(name))
        if inner.HasOutputPort(f"{name}.comms"):  # a faulted robot (diagrams.faults)
            builder.Connect(inner.GetOutputPort(f"{name}.comms"), fmap.comms_input(name))
            builder.Connect(inner.GetOutputPort(f"{name}.untrusted_scan"),
                            fmap.untrusted_scan_input(name))
        if export_victim_tags:
            builder.ExportInput(fmap.victim_tags_input(name), f"{name}.victim_tags")
        for signal in ("ground_truth_pose", "ins_pose", "status"):
            builder.Connect(inner.GetOutputPort(f"{name}.{signal}"),
                            mon.GetInputPort(f"{name}.{signal}"))
    builder.ExportOutput(fmap.GetOutputPort("team_map"), "team_map")
    builder.ExportOutput(fmap.GetOutputPort("victim_tags"), "victim_tags")
    builder.ExportOutput(fmap.GetOutputPort("summary"), "map_summary")
    builder.ExportOutput(mon.GetOutputPort("metrics"), "metrics")
    return fmap, mon


def _add_executive(builder, inner, fmap, rescue, scenario, learner) -> MaxqExecutive:
    """The MaxqExecutive, a CommandArbiter per robot and the scripted operator, if any."""
    spec, names = rescue.spec, list(rescue.robots)
    exe = builder.AddNamedSystem("maxq_executive", MaxqExecutive(
        spec, names, learner, cell_size=spec.cell_size, num_rows=spec.height,
        config=scenario.executive, task_config=scenario.task, seed=scenario.random_seed,
        status_seq=lambda seq: encode_seq(seq, AUTONOMY)))
    human = None
    if scenario.operator is not None:
        human = builder.AddNamedSystem("human_operator", HumanOperator(
            spec, names, scenario.operator))
        builder.Connect(fmap.GetOutputPort("team_map"), human.GetInputPort("team_map"))
    for name in names:
        for signal in ("status", "ins_pose", "terrain_observations", "victim_detections"):
            builder.Connect(inner.GetOutputPort(f"{name}.{signal}"), exe.input(name, signal))
        arbiter = builder.AddNamedSystem(f"{name}.command_arbiter", CommandArbiter())
        builder.Connect(exe.GetOutputPort(f"{name}.command"),
                        arbiter.GetInputPort("autonomy_command"))
        builder.Connect(arbiter.GetOutputPort("command"), inner.GetInputPort(f"{name}.command"))
        builder.Connect(exe.GetOutputPort(f"{name}.victim_tags"), fmap.victim_tags_input(name))
        builder.ExportInput(fmap.operator_victim_tags_input(name),
                            f"{name}.operator_victim_tags")
        if human is not None:
            _connect_operator(builder, inner, exe, human, arbiter, name)
        else:
            builder.ExportInput(arbiter.GetInputPort("operator_command"),
                                f"{name}.operator_command")
            status_in = builder.ExportInput(arbiter.GetInputPort("operator_status"),
                                            f"{name}.operator_status")
            builder.ConnectInput(status_in, exe.input(name, "operator_status"))
        builder.ExportOutput(exe.GetOutputPort(f"{name}.help_request"), f"{name}.help_request")
    builder.ExportOutput(exe.GetOutputPort("summary"), "executive_summary")
    builder.ExportOutput(exe.GetOutputPort("mission_done"), "mission_done")
    return exe


def _connect_operator(builder, inner, exe, human, arbiter, name: str) -> None:
    """Robot ``name``'s scripted operator: its commands to the arbiter, its status to the
    executive, the executive's help requests and the robot's status and pose to it."""
    for signal in ("operator_command", "operator_status"):
        builder.Connect(human.GetOutputPort(f"{name}.{signal}"), arbiter.GetInputPort(signal))
    builder.Connect(human.GetOutputPort(f"{name}.operator_status"),
                    exe.input(name, "operator_status"))
    builder.Connect(exe.GetOutputPort(f"{name}.help_request"),
                    human.GetInputPort(f"{name}.help_request"))
    builder.Connect(inner.GetOutputPort(f"{name}.status"), human.GetInputPort(f"{name}.status"))
    builder.Connect(inner.GetOutputPort(f"{name}.ground_truth_pose"),
                    human.GetInputPort(f"{name}.ground_truth_pose"))


def _add_visualizer(builder, inner, fmap, rescue, scenario, meshcat) -> MapVisualizer:
    """The MapVisualizer of the team map (and of the depth scans with ``point_clouds``)."""
    names = list(rescue.robots)
    mounts = None
    if scenario.point_clouds:
        mounts = {name: scanner_mounts(rescue.plant, robot.model_instance)
                  for name, robot in rescue.robots.items()}
    visualizer = builder.AddNamedSystem("map_visualizer", MapVisualizer(
        meshcat, rescue.spec, names, config=scenario.map_visualizer, scanner_mounts=mounts))
    builder.Connect(fmap.GetOutputPort("team_map"), visualizer.GetInputPort("team_map"))
    builder.Connect(fmap.GetOutputPort("victim_tags"), visualizer.GetInputPort("victim_tags"))
    for name in names:
        for signal in ("ground_truth_pose", "ins_pose"):
            builder.Connect(inner.GetOutputPort(f"{name}.{signal}"),
                            visualizer.GetInputPort(f"{name}.{signal}"))
        if scenario.point_clouds:
            builder.Connect(inner.GetOutputPort(f"{name}.depth_scan"),
                            visualizer.GetInputPort(f"{name}.depth_scan"))
    return visualizer

__all__ = ["LocalMeshcat", "MakeMissionDiagram", "MissionDiagram"]
